//! The Analysis tab: the paper's Sec. 4 for the loaded robot. Repeatability (ISO 9283) of an
//! imported points file (drawn in 3D as a magnified cloud around its barycentre); the legs'
//! clearance at the jog pose (per-leg backlash and joint clearance, worst cases, the 64
//! corners, leg angles, a Monte Carlo draw); worst-case maps over a slice of the workspace
//! as a heat map with the jog pose marked (click to jog there); and calibration pose
//! planning (the planned poses drawn as ghost platforms). A view over
//! [`AnalysisState`]; its long work runs as jobs.

use eframe::egui;
use egui_plot::{Bar, BarChart, Legend, Plot};

use crate::analysis::clearance::{ClearanceMap, ClearanceModel, MapValue, Slice};
use crate::analysis::plan::{Instrument, Plan, part_groups};
use crate::analysis::repeatability::shrink_ratio;
use crate::calib::{PARAMETERS, params};
use crate::model::{LEGS, Pose, Robot};

use super::super::colors::{error_color, linear_to_color32};
use super::super::format::count;
use super::super::request::{Dialog, Request};
use super::super::state::analysis::{AnalysisState, DEMO_POINTS, DEMO_POINTS_NAME, SliceKind};

fn progress_row(
    ui: &mut egui::Ui,
    fraction: Option<f32>,
    text: String,
    cancel_label: &str,
) -> bool {
    let mut cancel = false;
    ui.horizontal(|ui| {
        match fraction {
            Some(f) => {
                ui.add(egui::ProgressBar::new(f).desired_width(160.0).text(text));
            }
            None => {
                ui.spinner();
                ui.label(text);
            }
        }
        cancel = ui.button(cancel_label).clicked();
    });
    cancel
}

/// The Analysis tab.
pub fn panel(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    requests: &mut Vec<Request>,
) {
    let ctx = ui.ctx().clone();
    let wake = move || ctx.request_repaint();
    egui::CollapsingHeader::new("Repeatability (ISO 9283)")
        .default_open(true)
        .show(ui, |ui| repeatability_section(ui, a, requests));
    egui::CollapsingHeader::new("Clearance at the jog pose")
        .default_open(true)
        .show(ui, |ui| clearance_section(ui, a, robot, jog, wake.clone()));
    egui::CollapsingHeader::new("Worst-case map")
        .default_open(true)
        .show(ui, |ui| {
            if let Some(p) = map_section(ui, a, robot, jog, wake.clone()) {
                requests.push(Request::JogTo(p));
            }
        });
    egui::CollapsingHeader::new("Calibration plan")
        .default_open(true)
        .show(ui, |ui| plan_section(ui, a, robot, requests, wake));
}

fn repeatability_section(ui: &mut egui::Ui, a: &mut AnalysisState, requests: &mut Vec<Request>) {
    ui.horizontal(|ui| {
        if ui
            .button("Import points…")
            .on_hover_text("Points CSV: cycle,x,y,z (mm), optional pose")
            .clicked()
        {
            requests.push(Request::Dialog(Dialog::ImportPoints));
        }
        if ui
            .button("Demo run")
            .on_hover_text("475 simulated cycles at three poses, from the clearance model")
            .clicked()
            && let Err(e) = a.load_points_text(DEMO_POINTS, DEMO_POINTS_NAME.into())
        {
            eprintln!("error: {e}");
        }
    });
    let Some(set) = &a.repeatability else {
        ui.label("No points yet: import a points CSV or load the demo run.");
        return;
    };
    ui.small(format!("from {}", set.name));
    let mut select = None;
    egui::Grid::new("rep-table")
        .striped(true)
        .num_columns(6)
        .show(ui, |ui| {
            for h in [
                "pose",
                "n",
                "RP (µm)",
                "3σ x (µm)",
                "3σ y (µm)",
                "3σ z (µm)",
            ] {
                ui.label(egui::RichText::new(h).strong());
            }
            ui.end_row();
            for (j, r) in set.results.iter().enumerate() {
                let name = r
                    .pose
                    .as_ref()
                    .map_or_else(|| "–".into(), |p| p.to_string());
                if ui.selectable_label(a.selected == j, name).clicked() {
                    select = Some(j);
                }
                ui.label(r.n.to_string());
                ui.monospace(format!("{:.3}", r.rp_mm * 1e3));
                for k in 0..3 {
                    ui.monospace(format!("{:.3}", r.axis_mm[k] * 1e3));
                }
                ui.end_row();
            }
        });
    if let Some(j) = select {
        a.selected = j;
    }
    let Some(r) = set.results.get(a.selected) else {
        return;
    };
    let delta = a.model.leg_clearance();
    if let Some(ratio) = shrink_ratio(r.rp_mm, &delta) {
        ui.label(format!(
            "RP {:.2} µm against the mean leg clearance δ {:.2} µm: ratio {:.2} ({})",
            r.rp_mm * 1e3,
            delta.iter().sum::<f64>() / LEGS as f64 * 1e3,
            ratio,
            if ratio < 1.0 {
                "the structure shrinks the legs' error"
            } else {
                "larger than one leg's band"
            }
        ));
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut a.show_cloud, "Cloud in 3D");
        ui.label("×");
        ui.add(
            egui::DragValue::new(&mut a.cloud_magnification)
                .range(1.0..=100_000.0)
                .speed(10.0),
        )
        .on_hover_text("Magnification of the deviations from the barycentre");
    });
    // Per-axis histograms of the deviations (µm).
    let w = (ui.available_width() / 3.0 - 6.0).max(60.0);
    ui.horizontal(|ui| {
        for (k, (axis, color)) in [
            ("x", egui::Color32::from_rgb(230, 90, 80)),
            ("y", egui::Color32::from_rgb(100, 200, 100)),
            ("z", egui::Color32::from_rgb(90, 140, 240)),
        ]
        .into_iter()
        .enumerate()
        {
            ui.vertical(|ui| {
                ui.set_width(w);
                ui.small(format!("δ{axis} (µm)"));
                let bars = histogram(r.deviations.iter().map(|d| d[k] * 1e3), 21);
                Plot::new(("rep-hist", k))
                    .height(90.0)
                    .allow_scroll(false)
                    .allow_drag(false)
                    .show_y(false)
                    .show(ui, |p| p.bar_chart(BarChart::new(axis, bars).color(color)));
            });
        }
    });
}

/// Bars of a histogram of `values` over `bins` equal bins.
pub fn histogram(values: impl Iterator<Item = f64> + Clone, bins: usize) -> Vec<Bar> {
    let (lo, hi) = values
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) || bins == 0 {
        return Vec::new();
    }
    let width = ((hi - lo) / bins as f64).max(1e-12);
    let mut counts = vec![0usize; bins];
    for v in values {
        let i = (((v - lo) / width) as usize).min(bins - 1);
        counts[i] += 1;
    }
    counts
        .iter()
        .enumerate()
        .map(|(i, c)| Bar::new(lo + (i as f64 + 0.5) * width, *c as f64).width(width))
        .collect()
}

fn clearance_section(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    wake: impl Fn() + Send + Sync + 'static,
) {
    ui.small("δ = ΔB + 2ΔU per leg; the platform error is δX = inv(J) δl with δl in ±δ/2.");
    let at = a.clearance_at(robot, jog);
    egui::Grid::new("clearance-legs")
        .striped(true)
        .num_columns(6)
        .show(ui, |ui| {
            for h in [
                "leg",
                "ΔB (µm)",
                "ΔU (µm)",
                "δ (µm)",
                "φ (°)",
                "δ·|sin φ| (µm)",
            ] {
                ui.label(egui::RichText::new(h).strong());
            }
            ui.end_row();
            for i in 0..LEGS {
                let leg = ui.label((i + 1).to_string());
                let mut b = a.model.backlash_mm[i] * 1e3;
                if ui
                    .add(
                        egui::DragValue::new(&mut b)
                            .range(0.0..=1000.0)
                            .speed(0.05)
                            .max_decimals(3),
                    )
                    .labelled_by(leg.id)
                    .on_hover_text(format!("Ball-screw backlash of leg {} (µm)", i + 1))
                    .changed()
                {
                    a.model.backlash_mm[i] = b * 1e-3;
                }
                let mut u = a.model.joint_clearance_mm[i] * 1e3;
                if ui
                    .add(
                        egui::DragValue::new(&mut u)
                            .range(0.0..=1000.0)
                            .speed(0.05)
                            .max_decimals(3),
                    )
                    .labelled_by(leg.id)
                    .on_hover_text(format!("Clearance of one joint of leg {} (µm)", i + 1))
                    .changed()
                {
                    a.model.joint_clearance_mm[i] = u * 1e-3;
                }
                ui.monospace(format!("{:.3}", a.model.leg_clearance()[i] * 1e3));
                match &at {
                    Ok(c) => {
                        ui.monospace(format!("{:.2}", c.leg_angles_rad[i].to_degrees()));
                        ui.monospace(format!("{:.3}", c.vertical_mm[i] * 1e3));
                    }
                    Err(_) => {
                        ui.label("–");
                        ui.label("–");
                    }
                }
                ui.end_row();
            }
        });
    if ui
        .button("Paper's values")
        .on_hover_text("ΔB 3 µm and ΔU 3.45 µm (the upper end of 2.65–3.45 µm) on every leg")
        .clicked()
    {
        a.model = ClearanceModel::default();
    }
    let c = match at {
        Ok(c) => c,
        Err(e) => {
            ui.colored_label(egui::Color32::from_rgb(240, 120, 100), e.to_string());
            return;
        }
    };
    ui.label(c.axes_text());
    ui.label(c.corners_text());
    ui.horizontal(|ui| {
        let samples = ui.label("Monte Carlo samples");
        ui.add(
            egui::DragValue::new(&mut a.mc_samples)
                .range(1000..=5_000_000)
                .speed(1000),
        )
        .labelled_by(samples.id);
        if a.mc_job.is_none() && ui.button("Run").clicked() {
            a.start_monte_carlo(robot, *jog, wake);
        }
    });
    if let Some(j) = &a.mc_job
        && progress_row(ui, None, j.what.clone(), "Cancel Monte Carlo")
    {
        j.cancel();
    }
    if let Some((pose, mc)) = &a.monte_carlo {
        let here = (pose.to_vector() - jog.to_vector()).norm() < 1e-9;
        ui.label(format!(
            "{} samples{}: largest x {:.3} y {:.3} z {:.3} µm (bounds {:.3} {:.3} {:.3}), σ x {:.3} y {:.3} z {:.3} µm",
            mc.samples.len(),
            if here { "" } else { " (at an earlier jog pose)" },
            mc.max_axis_mm[0] * 1e3,
            mc.max_axis_mm[1] * 1e3,
            mc.max_axis_mm[2] * 1e3,
            c.worst_case_axis_mm[0] * 1e3,
            c.worst_case_axis_mm[1] * 1e3,
            c.worst_case_axis_mm[2] * 1e3,
            mc.std_axis_mm[0] * 1e3,
            mc.std_axis_mm[1] * 1e3,
            mc.std_axis_mm[2] * 1e3
        ));
        let colors = [
            egui::Color32::from_rgba_unmultiplied(230, 90, 80, 160),
            egui::Color32::from_rgba_unmultiplied(100, 200, 100, 160),
            egui::Color32::from_rgba_unmultiplied(90, 140, 240, 160),
        ];
        Plot::new("mc-hist")
            .height(110.0)
            .legend(Legend::default())
            .allow_scroll(false)
            .x_axis_label("platform error (µm)")
            .show_y(false)
            .show(ui, |p| {
                for (k, name) in ["δx", "δy", "δz"].into_iter().enumerate() {
                    let bars = histogram(mc.samples.iter().map(|s| s[k] * 1e3), 41);
                    p.bar_chart(BarChart::new(name, bars).color(colors[k]));
                }
            });
    }
}

fn map_section(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    wake: impl Fn() + Send + Sync + 'static,
) -> Option<Pose> {
    ui.horizontal(|ui| {
        ui.selectable_value(&mut a.slice_kind, SliceKind::Height, "x–y at a height");
        ui.selectable_value(&mut a.slice_kind, SliceKind::Tilt, "α–β tilt");
    });
    ui.horizontal(|ui| match a.slice_kind {
        SliceKind::Height => {
            let zl = ui.label("z (mm)");
            ui.add(egui::DragValue::new(&mut a.map_z_mm).speed(0.5))
                .labelled_by(zl.id);
            let hl = ui.label("± (mm)");
            ui.add(
                egui::DragValue::new(&mut a.map_half_mm)
                    .range(0.1..=1000.0)
                    .speed(0.5),
            )
            .labelled_by(hl.id);
            if ui
                .small_button("jog z")
                .on_hover_text("Use the jog pose's height")
                .clicked()
            {
                a.map_z_mm = jog.position.z;
            }
        }
        SliceKind::Tilt => {
            let dl = ui.label("± (°)");
            ui.add(
                egui::DragValue::new(&mut a.map_half_deg)
                    .range(0.1..=80.0)
                    .speed(0.2),
            )
            .labelled_by(dl.id);
        }
    });
    ui.horizontal(|ui| {
        let value_label = ui.label("value");
        egui::ComboBox::from_id_salt("map-value")
            .selected_text(value_name(a.map_value))
            .show_ui(ui, |ui| {
                for v in [
                    MapValue::WorstPosition,
                    MapValue::WorstAxis(0),
                    MapValue::WorstAxis(1),
                    MapValue::WorstAxis(2),
                ] {
                    ui.selectable_value(&mut a.map_value, v, value_name(v));
                }
            })
            .response
            .labelled_by(value_label.id);
        let cells = ui.label("cells");
        ui.add(egui::DragValue::new(&mut a.map_n).range(10..=1000))
            .labelled_by(cells.id);
    });
    if a.map_job.is_none() && ui.button("Compute map").clicked() {
        a.start_map(robot, wake);
    }
    if let Some(j) = &a.map_job {
        let done = j.done();
        if progress_row(
            ui,
            j.fraction(),
            format!("{done}/{} rows", j.total),
            "Cancel map",
        ) {
            j.cancel();
        }
    }
    if a.map
        .as_ref()
        .is_some_and(|m| matches!(m.slice, Slice::Height { .. }))
    {
        ui.checkbox(&mut a.show_map_3d, "Map at its height in 3D");
    }
    let map = a.map.as_ref()?;
    // The image is made once per map and kept in egui's memory with the map's number.
    let key = egui::Id::unique("clearance-map-texture");
    let cached = ui
        .ctx()
        .data(|d| d.get_temp::<(u64, egui::TextureHandle)>(key))
        .filter(|(g, _)| *g == a.map_generation);
    let texture = match cached {
        Some((_, t)) => t,
        None => {
            let t = ui.ctx().load_texture(
                "clearance-map",
                map_image(map),
                egui::TextureOptions::NEAREST,
            );
            let g = a.map_generation;
            ui.ctx().data_mut(|d| d.insert_temp(key, (g, t.clone())));
            t
        }
    };
    let side = ui.available_width().min(360.0);
    let response = ui
        .add(egui::Image::new((texture.id(), egui::vec2(side, side))).sense(egui::Sense::click()));
    let rect = response.rect;
    let (unit, scale) = match map.slice {
        Slice::Height { .. } => ("mm", 1.0),
        Slice::Tilt { .. } => ("°", 180.0 / std::f64::consts::PI),
    };
    // Where the jog pose is on the map.
    let (jx, jy) = match map.slice {
        Slice::Height { .. } => (jog.position.x, jog.position.y),
        Slice::Tilt { .. } => (jog.angles.x, jog.angles.y),
    };
    let to_screen = |x: f64, y: f64| {
        let u = (x - map.range[0].0) / (map.range[0].1 - map.range[0].0);
        let v = (y - map.range[1].0) / (map.range[1].1 - map.range[1].0);
        egui::pos2(
            rect.left() + u as f32 * rect.width(),
            rect.bottom() - v as f32 * rect.height(),
        )
    };
    let p = to_screen(jx, jy);
    if rect.expand(1.0).contains(p) {
        let painter = ui.painter_at(rect);
        let c = egui::Color32::WHITE;
        painter.circle_stroke(p, 6.0, egui::Stroke::new(2.0, c));
        painter.line_segment(
            [p - egui::vec2(10.0, 0.0), p + egui::vec2(10.0, 0.0)],
            (1.0, c),
        );
        painter.line_segment(
            [p - egui::vec2(0.0, 10.0), p + egui::vec2(0.0, 10.0)],
            (1.0, c),
        );
    }
    let cell_at = |pos: egui::Pos2| -> Option<(usize, usize)> {
        let u = ((pos.x - rect.left()) / rect.width()).clamp(0.0, 0.999_999);
        let v = ((rect.bottom() - pos.y) / rect.height()).clamp(0.0, 0.999_999);
        Some(((v * map.n as f32) as usize, (u * map.n as f32) as usize))
    };
    let mut action = None;
    if let Some(pos) = response.hover_pos()
        && let Some((row, col)) = cell_at(pos)
    {
        let pose = ClearanceMap::pose_at(&robot.home, map.slice, map.n, row, col);
        let v = map.values[row * map.n + col];
        let (x, y) = match map.slice {
            Slice::Height { .. } => (pose.position.x, pose.position.y),
            Slice::Tilt { .. } => (pose.angles.x, pose.angles.y),
        };
        let text = if v.is_finite() {
            format!("{:.3} µm", v * 1e3)
        } else {
            "out of the stroke or singular".into()
        };
        response.clone().on_hover_text(format!(
            "{:.2}, {:.2} {unit}: {text}\nclick to jog there",
            x * scale,
            y * scale
        ));
        if response.clicked() && v.is_finite() {
            action = Some(pose);
        }
    }
    // Colour bar and axes.
    if let Some((lo, hi)) = map.value_range() {
        let (bar, _) = ui.allocate_exact_size(egui::vec2(side, 12.0), egui::Sense::hover());
        let painter = ui.painter_at(bar);
        let steps = 48;
        for i in 0..steps {
            let t = i as f32 / steps as f32;
            let r = egui::Rect::from_min_max(
                egui::pos2(bar.left() + t * bar.width(), bar.top()),
                egui::pos2(
                    bar.left() + (t + 1.0 / steps as f32) * bar.width() + 0.5,
                    bar.bottom(),
                ),
            );
            painter.rect_filled(r, 0.0, linear_to_color32(error_color(t)));
        }
        ui.horizontal(|ui| {
            ui.small(format!("{:.3} µm", lo * 1e3));
            ui.small(format!(
                "…  {:.3} µm  ({})",
                hi * 1e3,
                value_name(map.value)
            ));
        });
    }
    let names = match map.slice {
        Slice::Height { z_mm, .. } => format!("x right, y up (mm) at z {z_mm:.1} mm"),
        Slice::Tilt { .. } => "α right, β up (°) at the home position".to_string(),
    };
    ui.small(format!(
        "{names}: {:.1} … {:.1} × {:.1} … {:.1} {unit}; {} cells out of the stroke, {} singular (dark); the white circle is the jog pose",
        map.range[0].0 * scale,
        map.range[0].1 * scale,
        map.range[1].0 * scale,
        map.range[1].1 * scale,
        map.unreachable,
        map.singular
    ));
    action
}

fn value_name(v: MapValue) -> &'static str {
    match v {
        MapValue::WorstPosition => "worst |δp|, 64 corners",
        MapValue::WorstAxis(0) => "worst δx",
        MapValue::WorstAxis(1) => "worst δy",
        MapValue::WorstAxis(_) => "worst δz",
    }
}

/// The map as an image: row 0 at the bottom, the colour scale over the finite values,
/// cells without a value dark grey.
pub fn map_image(map: &ClearanceMap) -> egui::ColorImage {
    let n = map.n;
    let (lo, hi) = map.value_range().unwrap_or((0.0, 1.0));
    let span = (hi - lo).max(1e-15);
    let mut pixels = Vec::with_capacity(n * n);
    for img_row in 0..n {
        let row = n - 1 - img_row;
        for col in 0..n {
            let v = map.values[row * n + col];
            pixels.push(if v.is_finite() {
                linear_to_color32(error_color(((v - lo) / span) as f32))
            } else {
                egui::Color32::from_gray(40)
            });
        }
    }
    egui::ColorImage::new([n, n], pixels)
}

fn plan_section(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    requests: &mut Vec<Request>,
    wake: impl Fn() + Send + Sync + 'static,
) {
    ui.small("D-optimal choice of poses inside the stroke, by exchange from random candidates.");
    plan_setup(ui, a, robot);
    ui.horizontal(|ui| {
        let poses = ui.label("poses");
        ui.add(egui::DragValue::new(&mut a.plan_options.poses).range(7..=500))
            .labelled_by(poses.id);
        let cands = ui.label("candidates");
        ui.add(
            egui::DragValue::new(&mut a.plan_options.candidates)
                .range(100..=200_000)
                .speed(100),
        )
        .labelled_by(cands.id);
        let seed = ui.label("seed");
        ui.add(egui::DragValue::new(&mut a.plan_options.seed))
            .labelled_by(seed.id);
    });
    if a.plan_job.is_none() && ui.button("Plan poses").clicked() {
        a.start_plan(robot, wake);
    }
    if let Some(j) = &a.plan_job {
        let sweeps = j.done();
        if progress_row(
            ui,
            None,
            format!("{}: sweep {sweeps}", j.what),
            "Cancel planning",
        ) {
            j.cancel();
        }
    }
    let Some(p) = &a.plan else { return };
    if !p.setup.is_paper() {
        ui.small(setup_line(p));
    }
    egui::Grid::new("plan-table")
        .striped(true)
        .num_columns(6)
        .show(ui, |ui| {
            for (h, tip) in [
                ("design", "The planned poses, or a random choice of as many"),
                ("log det", "log det of the information matrix (D-optimality; larger is better)"),
                ("NAI", "Noise amplification index σ_min²/σ_max of the weighted Jacobian (larger is better)"),
                ("max σ (µm)", "Largest predicted standard deviation of the 42 parameters"),
                ("pred. worst (µm)", "Predicted 1σ position error of the identified model, worst over the check poses"),
                ("pred. rms (µm)", "The same, rms over the check poses"),
            ] {
                ui.label(egui::RichText::new(h).strong()).on_hover_text(tip);
            }
            ui.end_row();
            for (name, q) in [("planned", &p.quality), ("random", &p.random_quality)] {
                ui.label(name);
                ui.monospace(format!("{:.1}", q.log_det));
                ui.monospace(format!("{:.3}", q.noise_amplification));
                ui.monospace(format!(
                    "{:.2}",
                    q.std_dev.iter().copied().fold(0.0, f64::max) * 1e3
                ));
                ui.monospace(format!("{:.2}", q.worst_position_mm * 1e3));
                ui.monospace(format!("{:.2}", q.rms_position_mm * 1e3));
                ui.end_row();
            }
        });
    plan_parts_table(ui, p);
    ui.small(format!(
        "{} poses from {} candidates, {} exchanges; predicted errors are 1σ of the identified model's position{} over {} other poses",
        p.targets.len(),
        p.candidates,
        p.exchanges,
        if p.setup.instrument.has_own_frame() {
            " (of the target, in the instrument's frame)"
        } else {
            ""
        },
        a.plan_options.check_poses
    ));
    ui.label("Predicted σ per parameter (µm, log scale)");
    let bars = |q: &crate::analysis::plan::DesignQuality, off: f64| -> Vec<Bar> {
        (0..PARAMETERS)
            .map(|k| {
                Bar::new(k as f64 + off, (q.std_dev[k] * 1e3).max(1e-6).log10())
                    .width(0.4)
                    .name(params::parameter_name(k))
            })
            .collect()
    };
    Plot::new("plan-std")
        .height(120.0)
        .legend(Legend::default())
        .allow_scroll(false)
        .y_axis_label("log₁₀ µm")
        .show(ui, |pl| {
            pl.bar_chart(
                BarChart::new("planned", bars(&p.quality, -0.2))
                    .color(egui::Color32::from_rgb(70, 170, 220)),
            );
            pl.bar_chart(
                BarChart::new("random", bars(&p.random_quality, 0.2))
                    .color(egui::Color32::from_rgb(230, 140, 60)),
            );
        });
    ui.horizontal(|ui| {
        ui.checkbox(&mut a.show_plan, "Planned poses in 3D");
        if ui.button("Export targets…").clicked() {
            requests.push(Request::Dialog(Dialog::ExportPlanTargets));
        }
        if ui.button("Export legs…").clicked() {
            requests.push(Request::Dialog(Dialog::ExportPlanLegs));
        }
    });
}

/// What the plan is for: the instrument, its sessions, the parts identified, the target's
/// place and the instrument's noise (`hexcal plan`'s --instrument … --noise), in rows short
/// enough for the side panel.
fn plan_setup(ui: &mut egui::Ui, a: &mut AnalysisState, robot: &Robot) {
    let busy = a.plan_job.is_some();
    ui.add_enabled_ui(!busy, |ui| {
        ui.horizontal(|ui| {
            let label = ui.label("instrument");
            let mut instrument = a.plan_options.setup.instrument;
            egui::ComboBox::from_id_salt("plan-instrument")
                .selected_text(instrument_name(instrument))
                .show_ui(ui, |ui| {
                    for i in Instrument::ALL {
                        ui.selectable_value(&mut instrument, i, instrument_name(i))
                            .on_hover_text(i.describe());
                    }
                })
                .response
                .labelled_by(label.id)
                .on_hover_text(instrument.describe());
            a.set_plan_instrument(instrument, Some(robot));
        });
        // Switching to the CMM resets sessions and base-frame (`set_plan_instrument`), so
        // the disabled controls never hide a choice.
        let own_frame = a.plan_options.setup.instrument.has_own_frame();
        ui.horizontal(|ui| {
            let label = ui.label("sessions");
            ui.add_enabled(
                own_frame,
                egui::DragValue::new(&mut a.plan_options.setup.sessions).range(1..=20),
            )
            .labelled_by(label.id)
            .on_hover_text("Placements of the instrument, each with its own frame; the poses go to them in turn")
            .on_disabled_hover_text("A CMM measures in the base frame: one session");
            let l = ui.label("noise σ");
            let mut um = a.plan_noise_mm * 1e3;
            if ui
                .add(
                    egui::DragValue::new(&mut um)
                        .range(0.01..=1000.0)
                        .speed(0.05)
                        .suffix(" µm"),
                )
                .labelled_by(l.id)
                .on_hover_text("The instrument's standard deviation per axis")
                .changed()
            {
                a.plan_noise_mm = um / 1e3;
            }
        });
        let parts = &mut a.plan_options.setup.parts;
        ui.horizontal(|ui| {
            ui.label("model:");
            ui.add_enabled(false, egui::Checkbox::new(&mut true, "joints"));
            ui.checkbox(&mut parts.scale, "scale");
            ui.checkbox(&mut parts.quadratic, "quadratic");
            ui.add_enabled(own_frame, egui::Checkbox::new(&mut parts.base_frame, "base-frame"))
                .on_disabled_hover_text("A CMM measures in the base frame: no frame to identify");
            ui.checkbox(&mut parts.tool, "tool");
        });
        ui.horizontal(|ui| {
            for (k, axis) in ["tool x", "y", "z"].into_iter().enumerate() {
                let l = ui.label(axis);
                ui.add(
                    egui::DragValue::new(&mut a.plan_tool_mm[k])
                        .speed(0.5)
                        .suffix(" mm"),
                )
                .labelled_by(l.id)
                .on_hover_text("Where the measured target sits on the platform (platform frame)");
            }
        });
    });
}

/// The instrument as the chooser names it.
fn instrument_name(i: Instrument) -> &'static str {
    match i {
        Instrument::Cmm => "CMM (base frame)",
        Instrument::Points => "points (laser tracker)",
        Instrument::Frames => "frames (motion capture)",
    }
}

/// The set-up of a plan beyond the paper's, in one line.
fn setup_line(p: &Plan) -> String {
    let s = &p.setup;
    let tool = match s.tool {
        None => "at the platform's origin".to_string(),
        Some(t) => {
            let v = t.position();
            format!("at {:.1}, {:.1}, {:.1} mm", v.x, v.y, v.z)
        }
    };
    format!(
        "{}, {}, model {}: {} parameters, {} in the gauge; noise σ {:.2} µm; target {tool}",
        s.instrument.name(),
        count(s.sessions, "session", "sessions"),
        s.parts.names().join(","),
        p.layout.len(),
        p.gauge,
        p.noise.cmm_position_mm * 1e3,
    )
}

/// The largest σ of the parts beyond the joints, each group in its unit.
fn plan_parts_table(ui: &mut egui::Ui, p: &Plan) {
    let groups = part_groups(&p.layout);
    if groups.is_empty() {
        return;
    }
    egui::Grid::new("plan-parts")
        .striped(true)
        .num_columns(3)
        .show(ui, |ui| {
            for h in ["max σ of the other parts", "planned", "random"] {
                ui.label(egui::RichText::new(h).strong());
            }
            ui.end_row();
            for g in &groups {
                ui.label(format!("{} ({})", g.name, g.unit));
                ui.monospace(format!("{:.2}", g.max(&p.quality)));
                ui.monospace(format!("{:.2}", g.max(&p.random_quality)));
                ui.end_row();
            }
        });
}
