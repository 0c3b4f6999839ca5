//! Screenshots and scripted runs: Save screenshot… and `--screenshot OUT.png` (the image
//! egui hands back, written as a PNG), `--bench-frames` (frame times while the camera
//! orbits, against an empty-window baseline), and `--identify`, which such runs wait for so
//! that they show the calibrated scene; `--plan`, which starts the planner as its button
//! does.

use std::path::Path;
use std::time::{Duration, Instant};

use eframe::egui;
use image::ImageEncoder as _;

use crate::ui::request::{Dialog, Request};
use crate::ui::state::WorkbenchError;

use crate::ui::views::Tab;

use super::HexcalApp;

/// How long after start-up `--plan` starts the planner (see [`HexcalApp::plan_once`]).
const PLAN_AFTER: Duration = Duration::from_secs(3);

impl HexcalApp {
    /// Scripted runs with `--identify` start identification once and wait for it (and for
    /// the model comparison it may start), so the screenshot or the benchmark shows the
    /// calibrated scene. True while waiting.
    pub(super) fn waiting_for_identify(&mut self, ctx: &egui::Context) -> bool {
        if !self.wait_for_identify {
            return false;
        }
        if self.wb.doc.result.is_some() {
            // A plain run whose data want more parts starts the model comparison: its line
            // is part of what the run shows, and its work is not a frame's.
            if self.wb.model_check.is_some() {
                ctx.request_repaint_after(crate::ui::views::busy::BUSY_REPAINT);
                return true;
            }
            self.wait_for_identify = false;
            return false;
        }
        if self.wb.job.is_none() {
            self.start_identify(ctx);
            // A failed start leaves no job: go on, with the message on screen.
            if self.wb.job.is_none() {
                self.wait_for_identify = false;
                return false;
            }
        }
        ctx.request_repaint();
        true
    }

    /// `--plan`: opens the Analysis tab and starts its planner once, with its settings, as
    /// its button does; the frames go on meanwhile (what `--bench-frames` times then). It
    /// waits [`PLAN_AFTER`] as a user would: the first frames (shaders, fonts, the first 3D
    /// upload) take both cores for a second on a software renderer, and a plan started with
    /// them takes their time too.
    pub(super) fn plan_once(&mut self, ctx: &egui::Context) {
        if !self.plan_at_start {
            return;
        }
        // The tab first, as a user opens it before clicking its button.
        self.set_tab(Tab::Analysis);
        let up = Duration::from_secs_f64(ctx.input(|i| i.time));
        if up < PLAN_AFTER && self.bench.is_none() {
            ctx.request_repaint_after(PLAN_AFTER - up);
            return;
        }
        self.plan_at_start = false;
        let Some(robot) = self.wb.doc.robot().cloned() else {
            self.wb.notes.error("--plan: no robot to plan for");
            return;
        };
        let waker = ctx.clone();
        self.wb
            .analysis
            .start_plan(&robot, move || waker.request_repaint());
    }

    pub(super) fn auto_screenshot(&mut self, ctx: &egui::Context) {
        if self.auto_screenshot.is_none() || self.auto_screenshot_requested {
            return;
        }
        if self.waiting_for_identify(ctx) {
            return;
        }
        // A few frames for layout, fonts and the first GPU upload to settle.
        if self.frames < 6 {
            ctx.request_repaint();
            return;
        }
        self.auto_screenshot_requested = true;
        self.handle_request(ctx, Request::SaveScreenshot);
    }

    /// One frame of `--bench-frames`; true when it is the empty-window baseline.
    pub(super) fn bench_frame(&mut self, ctx: &egui::Context) -> bool {
        if self.bench.is_none() {
            return false;
        }
        if self.waiting_for_identify(ctx) {
            return self.bench.as_ref().is_some_and(|b| b.baseline);
        }
        let Some(b) = &mut self.bench else {
            return false;
        };
        let now = Instant::now();
        if let Some(last) = b.last {
            b.times_ms.push((now - last).as_secs_f64() * 1e3);
        }
        b.last = Some(now);
        self.wb.view.camera.orbit(glam::Vec2::new(0.01, 0.0));
        // The first frames include start-up work; time the rest.
        let warmup = 5;
        if !b.done && b.times_ms.len() >= b.frames + warmup {
            b.done = true;
            let (median, p95) = median_p95(&b.times_ms[warmup..]);
            println!("frames {} median {median:.2} ms p95 {p95:.2} ms", b.frames);
            if !b.baseline {
                let (median, p95) = median_p95(b.ui_ms.get(warmup..).unwrap_or_default());
                println!("ui median {median:.2} ms p95 {p95:.2} ms");
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        ctx.request_repaint();
        b.baseline
    }

    /// A screenshot egui has taken: written and the window closed for `--screenshot`, or
    /// kept for the save dialog.
    pub(super) fn screenshot_arrived(&mut self, ctx: &egui::Context) {
        let Some(img) = self.screenshot_image.lock().ok().and_then(|mut s| s.take()) else {
            return;
        };
        if let Some(path) = self.auto_screenshot.clone() {
            match write_png(&path, &img) {
                Ok(()) => eprintln!("wrote screenshot {}", path.display()),
                Err(e) => eprintln!("error: {e}"),
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        } else {
            self.pending_screenshot_save = Some(img);
            self.open_dialog(Dialog::SaveScreenshot);
        }
    }
}

pub(super) fn write_png(path: &Path, img: &egui::ColorImage) -> Result<(), WorkbenchError> {
    let [w, h] = img.size;
    let mut rgba = Vec::with_capacity(w * h * 4);
    for p in &img.pixels {
        rgba.extend_from_slice(&p.to_srgba_unmultiplied());
    }
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&rgba, w as u32, h as u32, image::ExtendedColorType::Rgba8)
        .map_err(|e| crate::io::FileError::new(path, format!("cannot encode PNG: {e}")))?;
    Ok(crate::io::write_atomic(path, &bytes)?)
}

/// The median and the 95th percentile of `times` (0 for none).
fn median_p95(times: &[f64]) -> (f64, f64) {
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    if t.is_empty() {
        return (0.0, 0.0);
    }
    let p95 = t[((t.len() as f64 * 0.95).ceil() as usize).clamp(1, t.len()) - 1];
    (t[t.len() / 2], p95)
}
