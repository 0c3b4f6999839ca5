//! The camera under the mouse: orbit, pan, zoom and focus, picking the measured pose under
//! the cursor, the view's preset buttons, and the screen ↔ clip-space conversions they
//! share.

use eframe::egui;
use glam::{Vec2, Vec3};

use crate::render::OrbitCamera;
use crate::render::camera::ViewPreset;

use super::super::command::Command;
use super::super::state::view::FitTarget;

pub(super) fn to_ndc(rect: egui::Rect, pos: egui::Pos2) -> Vec2 {
    Vec2::new(
        (pos.x - rect.left()) / rect.width() * 2.0 - 1.0,
        1.0 - (pos.y - rect.top()) / rect.height() * 2.0,
    )
}

pub(super) fn to_screen(rect: egui::Rect, ndc: Vec3) -> egui::Pos2 {
    egui::pos2(
        rect.left() + (ndc.x + 1.0) * 0.5 * rect.width(),
        rect.top() + (1.0 - ndc.y) * 0.5 * rect.height(),
    )
}

/// Index of the point of `targets` drawn nearest `pos`, within 14 points.
pub(super) fn pick(
    rect: egui::Rect,
    pos: egui::Pos2,
    camera: &OrbitCamera,
    aspect: f32,
    targets: &[Vec3],
) -> Option<usize> {
    let m = camera.clip_from_world(aspect);
    targets
        .iter()
        .enumerate()
        .filter_map(|(j, t)| {
            let p = m.project_point3(*t);
            (p.z > 0.0 && p.z < 1.0).then(|| (j, to_screen(rect, p).distance(pos)))
        })
        .filter(|(_, d)| *d < 14.0)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(j, _)| j)
}

/// World point under the cursor: the nearest target near the ray, else the ray's crossing
/// of the ground plane `z = ground_z`, else a point at the target's distance.
pub(super) fn point_under(
    rect: egui::Rect,
    pos: egui::Pos2,
    camera: &OrbitCamera,
    aspect: f32,
    targets: &[Vec3],
    ground_z: f32,
) -> Vec3 {
    let (o, d) = camera.ray(to_ndc(rect, pos), aspect);
    if let Some(j) = pick(rect, pos, camera, aspect, targets) {
        return targets[j];
    }
    if d.z.abs() > 1e-6 {
        let t = (ground_z - o.z) / d.z;
        if t > 0.0 && t < camera.distance * 10.0 {
            return o + d * t;
        }
    }
    o + d * camera.distance
}

/// What the pointer did to the pickable points this frame.
pub(super) struct Picked {
    pub(super) hovered: Option<usize>,
    pub(super) clicked: Option<usize>,
}

/// Orbit, pan, zoom toward the cursor and double-click focus on `camera`; hover and click
/// on `targets`.
pub(super) fn handle_camera_input(
    ui: &mut egui::Ui,
    response: &egui::Response,
    rect: egui::Rect,
    camera: &mut OrbitCamera,
    aspect: f32,
    targets: &[Vec3],
    ground_z: f32,
) -> Picked {
    if response.dragged_by(egui::PointerButton::Primary) {
        let d = response.drag_delta();
        camera.orbit(Vec2::new(d.x, d.y) * 0.008);
    }
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
    {
        let d = response.drag_delta();
        camera.pan(Vec2::new(d.x, d.y), rect.height());
    }
    let mut hovered = None;
    if let Some(pos) = response.hover_pos() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            let toward = point_under(rect, pos, camera, aspect, targets, ground_z);
            camera.zoom_toward((-scroll * 0.0025).exp(), Some(toward));
        }
        hovered = pick(rect, pos, camera, aspect, targets);
    }
    let mut clicked = None;
    if response.double_clicked() {
        if let Some(pos) = response.interact_pointer_pos() {
            let p = point_under(rect, pos, camera, aspect, targets, ground_z);
            camera.target = p.to_array();
        }
    } else if response.clicked()
        && let Some(pos) = response.interact_pointer_pos()
    {
        clicked = pick(rect, pos, camera, aspect, targets);
    }
    Picked { hovered, clicked }
}

/// The view preset and fit buttons, top left of the view. `measured` adds "Fit measured".
pub(super) fn view_buttons(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    camera: &mut OrbitCamera,
    measured: bool,
) -> Option<FitTarget> {
    let mut child = ui.new_child(
        egui::UiBuilder::new()
            .max_rect(rect.shrink(8.0))
            .layout(egui::Layout::left_to_right(egui::Align::Min)),
    );
    // Named as in the View menu, but without the shortcut beside each: the row stays small
    // over the view, and the shortcut is in the hover text.
    let button = |ui: &mut egui::Ui, c: Command| c.with_hover(ui.button(c.spec().button)).clicked();
    for preset in [
        ViewPreset::Iso,
        ViewPreset::Top,
        ViewPreset::Front,
        ViewPreset::Side,
    ] {
        if button(&mut child, Command::View(preset)) {
            camera.preset(preset);
        }
    }
    let mut fit = None;
    if button(&mut child, Command::Fit) {
        fit = Some(FitTarget::Scene);
    }
    if measured && button(&mut child, Command::FitMeasured) {
        fit = Some(FitTarget::Measured);
    }
    fit
}
