//! The Analysis tab's worst-case map over a slice of the workspace: the heat map with the jog
//! pose marked, clicked to jog there.

use eframe::egui;

use crate::analysis::clearance::{ClearanceMap, MapValue, Slice};
use crate::model::{Pose, Robot};
use crate::ui::colors::{error_color, linear_to_color32};
use crate::ui::state::analysis::{AnalysisState, SliceKind};

use super::widgets::progress_row;

/// The map's settings, its job, and the map once computed; the pose to jog to when the
/// user clicks a reachable cell.
pub(super) fn section(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    wake: impl Fn() + Send + Sync + 'static,
) -> Option<Pose> {
    settings(ui, a, jog);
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
    let side = ui.available_width().min(360.0);
    let texture = texture(ui, map, a.map_generation);
    let action = heat_map(ui, map, &texture, side, robot, jog);
    legend(ui, map, side);
    action
}

/// The slice (x–y at a height or α–β), its size, the value mapped and the cells.
fn settings(ui: &mut egui::Ui, a: &mut AnalysisState, jog: &Pose) {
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
}

/// The map as an image, made once per map and kept in egui's memory with the map's number.
fn texture(ui: &egui::Ui, map: &ClearanceMap, generation: u64) -> egui::TextureHandle {
    let key = egui::Id::unique("clearance-map-texture");
    let cached = ui
        .ctx()
        .data(|d| d.get_temp::<(u64, egui::TextureHandle)>(key))
        .filter(|(g, _)| *g == generation);
    match cached {
        Some((_, t)) => t,
        None => {
            let t = ui.ctx().load_texture(
                "clearance-map",
                map_image(map),
                egui::TextureOptions::NEAREST,
            );
            ui.ctx()
                .data_mut(|d| d.insert_temp(key, (generation, t.clone())));
            t
        }
    }
}

/// The heat map with the jog pose marked; hovering names a cell's value, clicking a
/// reachable one returns its pose.
fn heat_map(
    ui: &mut egui::Ui,
    map: &ClearanceMap,
    texture: &egui::TextureHandle,
    side: f32,
    robot: &Robot,
    jog: &Pose,
) -> Option<Pose> {
    let response = ui
        .add(egui::Image::new((texture.id(), egui::vec2(side, side))).sense(egui::Sense::click()));
    let rect = response.rect;
    let (unit, scale) = slice_unit(map.slice);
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
    action
}

/// The colour bar with the values at its ends, and the axes' names and ranges.
fn legend(ui: &mut egui::Ui, map: &ClearanceMap, side: f32) {
    let (unit, scale) = slice_unit(map.slice);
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
}

/// The unit of a slice's axes and the factor from mm or rad to it.
fn slice_unit(slice: Slice) -> (&'static str, f64) {
    match slice {
        Slice::Height { .. } => ("mm", 1.0),
        Slice::Tilt { .. } => ("°", 180.0 / std::f64::consts::PI),
    }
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
fn map_image(map: &ClearanceMap) -> egui::ColorImage {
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
