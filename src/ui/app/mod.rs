//! The eframe application: the app's struct, its start-up from the command line and the
//! saved state, and each frame's layout (menu bar, side panel, status bar, charts, 3D view)
//! with the polling of the background work. What the frame does is in the children, one
//! thing each: `menus` (menu bar and shortcuts), `status_bar`, `dialogs` (file
//! dialogs, drag and drop, opening a file by its kind), `requests` (carrying out every
//! [`Request`] a view, menu or shortcut makes), `recovery` (the recovery file and its
//! offer) and `scripted` (screenshots, `--bench-frames`, waiting for `--identify`).
//!
//! [`Request`]: super::request::Request

mod dialogs;
mod menus;
mod recovery;
mod requests;
mod scripted;
mod status_bar;

use std::path::PathBuf;
use std::sync::mpsc::Receiver;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use eframe::egui;

use super::request::Dialog;
use super::state::Workbench;
use super::state::paths;
use super::state::session::{RecentFiles, Recovery, Session};
use super::viewport;

use super::views::tabs::{self, TabContext, TabEntry};
use super::views::{self, Tab};

/// What the window was started for, from the command line.
#[derive(Debug, Clone, Default)]
pub struct LaunchOptions {
    pub robot: Option<PathBuf>,
    pub measurements: Option<PathBuf>,
    pub identify: bool,
    /// `--plan`: plan calibration poses on the Analysis tab once the window is up, as its
    /// Plan poses button does (the time goes to the log: `planning finished in … s`).
    pub plan: bool,
    pub screenshot: Option<PathBuf>,
    pub bench_frames: Option<usize>,
    pub bench_baseline: bool,
    /// 4× multisampling of the 3D view; `None` chooses by adapter (or the saved choice).
    pub msaa: Option<bool>,
    /// Feature files to open the import wizard with, and its map and plan.
    pub import_features: Vec<PathBuf>,
    pub import_labels: Option<PathBuf>,
    pub import_plan: Option<PathBuf>,
    /// The Identify tab's model parts and noise to start with (`--model`, `--cmm-noise`).
    pub identify_settings: Option<super::state::settings::IdentifySettings>,
}

impl LaunchOptions {
    /// Screenshots and benchmarks: repeatable runs that leave the user's state alone.
    pub fn scripted(&self) -> bool {
        self.screenshot.is_some() || self.bench_frames.is_some()
    }
}

/// A file dialog running on a helper thread.
struct PendingDialog {
    dialog: Dialog,
    /// The chosen paths (one, or several for a multi-select); `None` when cancelled.
    rx: Receiver<Option<Vec<PathBuf>>>,
}

struct Bench {
    frames: usize,
    baseline: bool,
    done: bool,
    last: Option<Instant>,
    times_ms: Vec<f64>,
    /// The window's own work of each timed frame (its panels laid out, before the
    /// renderer): what a run's presentation costs, apart from the rasteriser's share.
    ui_ms: Vec<f64>,
}

#[derive(serde::Serialize, serde::Deserialize, Default)]
struct Persisted {
    recent: RecentFiles,
    tab: Tab,
    #[serde(default)]
    msaa: Option<bool>,
}

const PERSIST_KEY: &str = "hexcal";

pub struct HexcalApp {
    pub wb: Workbench,
    gpu: bool,
    tab: Tab,
    /// The side panel's tabs: the table the tab bar and the panel are drawn from.
    tabs: Vec<TabEntry>,
    recent: RecentFiles,
    dialog: Option<PendingDialog>,
    /// A screenshot being taken: the image arrives here, then a path is chosen.
    screenshot_image: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
    pending_screenshot_save: Option<Arc<egui::ColorImage>>,
    /// `--screenshot OUT.png`: write and exit once the scene is complete.
    auto_screenshot: Option<PathBuf>,
    auto_screenshot_requested: bool,
    /// `--identify`: identify once at start, and let scripted runs wait for it.
    wait_for_identify: bool,
    /// `--plan`: start planning at the first frame.
    plan_at_start: bool,
    frames: u64,
    bench: Option<Bench>,
    /// 4× multisampling of the 3D view.
    pub msaa: bool,
    msaa_changed: bool,
    /// The recovery file (none for scripted runs and UI tests unless enabled).
    recovery: Option<Recovery>,
    /// The session a crashed run left, until the user restores or discards it.
    pub recovery_offer: Option<Session>,
    note_times: Vec<(u64, f64)>,
    show_messages: bool,
    /// A screenshot or benchmark run: it leaves the user's saved state alone.
    scripted: bool,
}

impl HexcalApp {
    pub fn new(cc: &eframe::CreationContext<'_>, launch: LaunchOptions) -> Self {
        let msaa_default = cc
            .wgpu_render_state
            .as_ref()
            .is_some_and(viewport::msaa_by_default);
        let gpu = cc.wgpu_render_state.is_some();
        let persisted: Persisted = cc
            .storage
            .and_then(|s| eframe::get_value(s, PERSIST_KEY))
            .unwrap_or_default();
        let scripted = launch.scripted();
        if scripted {
            // A screenshot or benchmark must not inherit panel sizes from the user's runs.
            cc.egui_ctx.memory_mut(|m| *m = egui::Memory::default());
        }
        let launch_msaa = launch.msaa;
        let mut app = Self::from_launch(launch, gpu);
        app.scripted = scripted;
        app.recent = persisted.recent;
        // Scripted runs (screenshots, benchmarks) start from the defaults so they repeat.
        if !app.wait_for_identify && !scripted {
            app.tab = persisted.tab;
        }
        if !scripted && let Some(dir) = Recovery::default_dir() {
            app.enable_recovery(&dir);
        }
        app.msaa = match (launch_msaa, scripted, persisted.msaa) {
            (Some(m), _, _) => m,
            (None, false, Some(m)) => m,
            _ => msaa_default,
        };
        if let Some(rs) = cc.wgpu_render_state.as_ref() {
            viewport::install_renderer(rs, app.msaa);
            eprintln!(
                "3D view on {} ({:?}), anti-aliasing {}",
                rs.adapter.get_info().name,
                rs.adapter.get_info().device_type,
                if app.msaa { "MSAA 4×" } else { "off" }
            );
        }
        app
    }

    /// The app without a window (UI tests): the demo, or the files of `launch`.
    pub fn from_launch(mut launch: LaunchOptions, gpu: bool) -> Self {
        // Files are named from where hexcal was started, however they were given.
        for p in launch
            .robot
            .iter_mut()
            .chain(launch.measurements.iter_mut())
            .chain(launch.import_features.iter_mut())
            .chain(launch.import_labels.iter_mut())
            .chain(launch.import_plan.iter_mut())
        {
            *p = paths::from_start(p);
        }
        // The user's own files start from an empty document, not from the demo's data.
        let mut wb = if launch.robot.is_some() || launch.measurements.is_some() {
            let mut wb = Workbench::with_document(super::state::Document::demo_robot());
            if let Some(robot) = &launch.robot
                && let Err(e) = wb.open_robot(robot)
            {
                wb.notes.report(&e);
            }
            wb
        } else {
            Workbench::demo()
        };
        if let Some(m) = &launch.measurements
            && let Err(e) = wb.import_measurements(m)
        {
            wb.notes.report(&e);
        }
        if let Some(settings) = launch.identify_settings {
            wb.settings = settings;
        }
        let bench = launch.bench_frames.map(|frames| Bench {
            frames,
            baseline: launch.bench_baseline,
            done: false,
            last: None,
            times_ms: Vec::with_capacity(frames),
            ui_ms: Vec::with_capacity(frames),
        });
        let mut app = Self {
            wb,
            gpu,
            tab: Tab::Jog,
            tabs: tabs::tabs(),
            recent: RecentFiles::default(),
            dialog: None,
            screenshot_image: Arc::new(Mutex::new(None)),
            pending_screenshot_save: None,
            auto_screenshot: launch.screenshot.clone(),
            auto_screenshot_requested: false,
            wait_for_identify: launch.identify,
            plan_at_start: launch.plan,
            frames: 0,
            bench,
            msaa: true,
            msaa_changed: false,
            recovery: None,
            recovery_offer: None,
            note_times: Vec::new(),
            show_messages: false,
            scripted: false,
        };
        if launch.identify {
            app.tab = Tab::Identify;
        } else if launch.plan {
            app.tab = Tab::Analysis;
        }
        if !launch.import_features.is_empty() {
            app.add_feature_files(&launch.import_features);
            for (path, plan) in launch
                .import_labels
                .iter()
                .map(|p| (p, false))
                .chain(launch.import_plan.iter().map(|p| (p, true)))
            {
                let r = app.wb.wizard().and_then(|w| {
                    if plan {
                        w.load_plan(path)
                    } else {
                        w.load_map(path)
                    }
                });
                if let Err(e) = r {
                    app.wb.notes.report(&e);
                }
            }
        }
        app
    }

    pub fn tab(&self) -> Tab {
        self.tab
    }

    pub fn set_tab(&mut self, tab: Tab) {
        self.tab = tab;
    }

    /// The background work: identification, the model check, the Analysis tab's jobs and
    /// the live measurement, each polled once a frame.
    fn poll_jobs(&mut self, ctx: &egui::Context) {
        self.wb.poll_identify();
        self.wb.poll_model_check();
        if self.wb.model_check.is_some() {
            // Its worker has no waker: look again soon, so the hint shows when it is done.
            ctx.request_repaint_after(views::busy::BUSY_REPAINT);
        }
        for (text, error) in self.wb.analysis.poll() {
            if error {
                self.wb.notes.error(text);
            } else {
                self.wb.notes.info(text);
            }
        }
        let waker = ctx.clone();
        self.wb.poll_measure(move || waker.request_repaint());
    }

    /// The whole window, without eframe's frame: what UI tests drive.
    pub fn ui_contents(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.frames += 1;
        self.poll_jobs(&ctx);
        // Once a frame, after the jobs: what a finished run changed is made before any view.
        self.wb.shown.refresh(&self.wb.doc);
        self.wb.analysis.visible = self.tab == Tab::Analysis && self.wb.import.is_none();
        self.wb.measure.visible = self.tab == Tab::Measure && self.wb.import.is_none();
        self.poll_dialog();
        self.dropped_files(&ctx);
        let mut requests = Vec::new();
        self.shortcuts(&ctx, &mut requests);
        self.recovery_dialog(&ctx, &mut requests);

        egui::Panel::top("menu").show(ui, |ui| self.menu(ui, &mut requests));
        // The wizard has wider tables than the tabs: its own panel, with its own width.
        let (side_id, side_width) = if self.wb.import.is_some() {
            ("import-side", 560.0)
        } else {
            ("side", 380.0)
        };
        egui::Panel::left(side_id)
            .resizable(true)
            .default_size(side_width)
            .min_size(300.0)
            .show(ui, |ui| {
                if let Some(w) = &mut self.wb.import {
                    egui::ScrollArea::vertical()
                        .show(ui, |ui| views::import::panel(ui, w, &mut requests));
                    return;
                }
                ui.horizontal(|ui| {
                    for t in &self.tabs {
                        ui.selectable_value(&mut self.tab, t.tab, t.name);
                    }
                });
                ui.separator();
                let mut cx = TabContext {
                    wb: &mut self.wb,
                    recent: &self.recent.files,
                    requests: &mut requests,
                };
                if let Some(t) = self.tabs.iter_mut().find(|t| t.tab == self.tab) {
                    egui::ScrollArea::vertical().show(ui, |ui| t.view.ui(ui, &mut cx));
                }
            });
        egui::Panel::bottom("status")
            .resizable(false)
            .show(ui, |ui| self.status_bar(ui));
        // The charts are of the loaded measurements; the wizard's preview needs the room.
        if self.wb.import.is_none() {
            egui::Panel::bottom("charts")
                .resizable(true)
                .default_size(210.0)
                .min_size(120.0)
                .show(ui, |ui| {
                    views::charts::charts(ui, &self.wb.doc, &mut self.wb.shown)
                });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| match &mut self.wb.import {
            Some(w) => viewport::show_preview(ui, w, self.wb.doc.robot(), self.gpu),
            None => viewport::show(ui, &mut self.wb, self.gpu, &mut requests),
        });

        for r in requests {
            self.handle_request(&ctx, r);
        }
        self.save_recovery();
        self.screenshot_arrived(&ctx);
        if self.wb.job.is_some()
            || self.dialog.is_some()
            || self.wb.analysis.busy()
            || self.wb.measure.busy()
        {
            ctx.request_repaint_after(views::busy::BUSY_REPAINT);
        }
    }
}

impl eframe::App for HexcalApp {
    fn ui(&mut self, ui: &mut egui::Ui, frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        if std::mem::take(&mut self.msaa_changed)
            && let Some(rs) = frame.wgpu_render_state()
        {
            viewport::install_renderer(rs, self.msaa);
            eprintln!(
                "anti-aliasing {}",
                if self.msaa { "MSAA 4×" } else { "off" }
            );
        }
        // `--identify`: start identification once the window is up (scripted runs also
        // wait for it before their screenshot or their timing).
        self.waiting_for_identify(&ctx);
        self.plan_once(&ctx);
        if self.bench_frame(&ctx) {
            // The baseline: the same window and options with an empty central panel.
            egui::CentralPanel::default().show(ui, |_| {});
            return;
        }
        let started = Instant::now();
        self.ui_contents(ui);
        if let Some(b) = self.bench.as_mut().filter(|b| b.last.is_some() && !b.done) {
            b.ui_ms.push(started.elapsed().as_secs_f64() * 1e3);
        }
        self.auto_screenshot(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        if self.scripted {
            return;
        }
        let p = Persisted {
            recent: self.recent.clone(),
            tab: self.tab,
            msaa: Some(self.msaa),
        };
        eframe::set_value(storage, PERSIST_KEY, &p);
    }

    fn persist_egui_memory(&self) -> bool {
        !self.scripted
    }

    fn on_exit(&mut self) {
        self.wb.measure.end_on_exit();
        // A clean exit: nothing to recover next time.
        if let Some(r) = &mut self.recovery {
            r.clear();
        }
    }
}
