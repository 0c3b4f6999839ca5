//! The workbench's 3D view: the robot and the measured poses (the scene cached until what
//! it shows changes), the hover box, the colour legend and the notes drawn over it.

use std::hash::{Hash, Hasher};
use std::sync::Arc;

use eframe::egui;
use glam::Vec3;

use crate::model::Robot;
use crate::present::analyses;
use crate::render::{FrameCamera, Scene};

use super::super::colors::{error_color, linear_to_color32};
use super::super::command::Command;
use super::super::format::{magnification as format_magnification, nice_ceiling};
use super::super::request::Request;
use super::super::scene::{
    SceneInput, build_scene, empty_scene, grid_mm, measured_bounds, scene_bounds, v3,
};
use super::super::state::Workbench;
use super::super::state::view::{ErrorShow, FitTarget, OverlayPose, robot_size};
use super::bridge::{paint_scene, paint_shared};
use super::input::{handle_camera_input, to_screen, view_buttons};

/// Shows the 3D view in the remaining space of `ui`. `gpu` says whether a wgpu renderer
/// is installed (it is not in UI tests).
pub fn show(ui: &mut egui::Ui, wb: &mut Workbench, gpu: bool, requests: &mut Vec<Request>) {
    let rect = ui.available_rect_before_wrap();
    let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
    let aspect = rect.width() / rect.height().max(1.0);
    let overlay = wb.overlay();
    let Some(robot) = wb.jog_robot().cloned() else {
        let scene = empty_scene(&wb.view.camera, aspect);
        paint_scene(ui, rect, scene, gpu);
        let ctx = ui.ctx().clone();
        ui.painter_at(rect).text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            format!(
                "No robot loaded: {} or {}",
                Command::OpenRobot.named(&ctx),
                Command::OpenDemo.named(&ctx)
            ),
            egui::FontId::proportional(16.0),
            egui::Color32::from_gray(200),
        );
        return;
    };

    let largest = largest_shown_error(&overlay, wb.view.show);
    let scale_max_mm = nice_ceiling(largest.max(1e-6)) as f32;
    match wb.view.fit.take() {
        Some(FitTarget::Scene) => {
            let (c, r) = scene_bounds(&robot, &wb.jog.pose, &overlay);
            wb.view.camera.fit(c, r, aspect);
        }
        Some(FitTarget::Measured) => {
            match measured_bounds(&overlay, wb.view.show, wb.view.magnification) {
                Some((c, r)) => wb.view.camera.fit(c, r, aspect),
                None => {
                    let (c, r) = scene_bounds(&robot, &wb.jog.pose, &overlay);
                    wb.view.camera.fit(c, r, aspect);
                }
            }
        }
        None => {}
    }
    let targets: Vec<Vec3> = overlay.iter().map(|o| v3(&o.measured.position)).collect();
    let picked = handle_camera_input(
        ui,
        &response,
        rect,
        &mut wb.view.camera,
        aspect,
        &targets,
        0.0,
    );
    wb.view.hovered = picked.hovered;
    if picked.clicked.is_some() {
        wb.select_pose(picked.clicked);
    }

    let key = scene_key(wb);
    let cache_id = egui::Id::unique("hexcal-scene-cache");
    let cached = ui
        .ctx()
        .data(|d| d.get_temp::<(u64, Arc<Scene>)>(cache_id))
        .filter(|(k, _)| *k == key)
        .map(|(_, s)| s);
    let content = match cached {
        Some(s) => s,
        None => {
            let s = Arc::new(world_scene(wb, &robot, &overlay, scale_max_mm, aspect));
            ui.ctx()
                .data_mut(|d| d.insert_temp(cache_id, (key, s.clone())));
            s
        }
    };
    let cloud_note = cloud_note(wb);
    let camera = FrameCamera::of(&empty_scene(&wb.view.camera, aspect));
    paint_shared(ui, rect, content, camera, gpu);
    draw_overlays(ui, rect, wb, &targets, scale_max_mm, requests);
    if let Some(note) = cloud_note {
        ui.painter_at(rect).text(
            rect.left_top() + egui::vec2(10.0, 40.0),
            egui::Align2::LEFT_TOP,
            note,
            OVERLAY_FONT,
            OVERLAY_TEXT,
        );
    }
}

/// A number that changes whenever what the 3D scene shows changes (not the camera): the
/// document, the jog, the display choices, the selection, the Analysis and Measure tabs' overlays.
fn scene_key(wb: &Workbench) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    wb.doc.generation.hash(&mut h);
    for v in wb.jog.pose.to_array() {
        v.to_bits().hash(&mut h);
    }
    (wb.jog.model == super::super::state::jog::JogModel::Calibrated).hash(&mut h);
    for v in wb.jog.pivot.iter() {
        v.to_bits().hash(&mut h);
    }
    (wb.jog.axes == crate::model::Axes::Platform).hash(&mut h);
    (wb.view.show as u8).hash(&mut h);
    wb.view.magnification.to_bits().hash(&mut h);
    wb.view.selected.hash(&mut h);
    wb.view.hovered.hash(&mut h);
    let a = &wb.analysis;
    (
        a.visible,
        a.show_cloud,
        a.selected,
        a.cloud_magnification.to_bits(),
        a.show_map_3d,
        a.show_plan,
        a.map_generation,
        a.results_generation,
        a.inputs_generation,
    )
        .hash(&mut h);
    (wb.measure.visible, wb.measure.generation).hash(&mut h);
    h.finish()
}

/// The world part of the scene: robot, measured frames, arrows, the Analysis overlays.
fn world_scene(
    wb: &Workbench,
    robot: &Robot,
    overlay: &[OverlayPose],
    scale_max_mm: f32,
    aspect: f32,
) -> Scene {
    let input = SceneInput {
        robot,
        pose: wb.jog.pose,
        ghost: wb.ghost(),
        overlay,
        show: wb.view.show,
        magnification: wb.view.magnification,
        scale_max_mm,
        selected: wb.view.selected,
        hovered: wb.view.hovered,
        camera: &wb.view.camera,
        aspect,
    };
    let mut scene = build_scene(&input);
    super::super::scene::add_pivot(&mut scene, robot, &wb.jog.pose, &wb.jog.pivot, wb.jog.axes);
    let a = &wb.analysis;
    if a.visible {
        let size = robot_size(robot);
        if a.show_cloud
            && let Some(r) = a
                .repeatability
                .as_ref()
                .and_then(|s| s.results.get(a.selected))
        {
            super::super::scene::add_cloud(&mut scene, r, a.cloud_magnification, size);
        }
        if a.show_map_3d
            && let Some(m) = &a.map
        {
            super::super::scene::add_map_tiles(&mut scene, m);
        }
        if a.show_plan
            && let Some(p) = &a.plan
        {
            super::super::scene::add_ghost_platforms(&mut scene, robot, &p.targets);
        }
    }
    if wb.measure.visible {
        // The probed points as they arrive, and the platform where the next pose should be.
        let points = wb.measure.touched_in_base();
        super::super::scene::add_touched_points(&mut scene, &points, robot_size(robot));
        if let Some(ghost) = wb.measure_ghost() {
            super::super::scene::add_ghost_platforms(&mut scene, robot, &[ghost]);
        }
    }
    scene
}

/// The line under the view buttons naming the repeatability cloud on show.
fn cloud_note(wb: &Workbench) -> Option<String> {
    let a = &wb.analysis;
    if !(a.visible && a.show_cloud) {
        return None;
    }
    let r = a.repeatability.as_ref()?.results.get(a.selected)?;
    Some(format!(
        "repeatability cloud of pose {} ×{}: RP {} (yellow rings)",
        r.pose
            .as_ref()
            .map_or_else(|| "–".into(), |p| p.to_string()),
        format_magnification(a.cloud_magnification),
        analyses::repeatability_figure(r.rp_mm).with_unit()
    ))
}

/// The largest error among the vectors on show (mm).
fn largest_shown_error(overlay: &[OverlayPose], show: ErrorShow) -> f64 {
    overlay
        .iter()
        .flat_map(|o| {
            let m = o.measured.position;
            let d = |p: &Option<crate::model::Pose>| p.map(|p| (m - p.position).norm());
            let before = (show != ErrorShow::After).then(|| d(&o.before)).flatten();
            let after = (show != ErrorShow::Before).then(|| d(&o.after)).flatten();
            [before, after]
        })
        .flatten()
        .fold(0.0f64, f64::max)
}

fn draw_overlays(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    wb: &mut Workbench,
    targets: &[Vec3],
    scale_max_mm: f32,
    requests: &mut Vec<Request>,
) {
    let painter = ui.painter_at(rect);
    let has_overlay = !targets.is_empty();
    let grid = wb.robot().map_or(10.0, grid_mm);

    if let Some(fit) = view_buttons(ui, rect, &mut wb.view.camera, has_overlay) {
        requests.push(match fit {
            FitTarget::Scene => Request::Fit,
            FitTarget::Measured => Request::FitMeasured,
        });
    }

    // Grid scale, bottom left.
    painter.text(
        rect.left_bottom() + egui::vec2(10.0, -10.0),
        egui::Align2::LEFT_BOTTOM,
        format!(
            "grid {grid:.0} mm (major {:.0} mm) · drag: orbit · right drag: pan · wheel: zoom · double-click: focus",
            grid * 5.0
        ),
        OVERLAY_FONT,
        egui::Color32::from_gray(160),
    );
    draw_pose_box(&painter, rect, wb, targets);
    if has_overlay {
        draw_error_legend(&painter, rect, scale_max_mm, wb.view.magnification);
    }
}

/// The text drawn over a 3D view (this one and the import preview): size and colour.
pub(super) const OVERLAY_FONT: egui::FontId = egui::FontId::proportional(13.0);
pub(super) const OVERLAY_TEXT: egui::Color32 = egui::Color32::from_rgb(220, 222, 226);

/// The hovered or selected pose's numbers, in a box beside it, kept inside the view.
fn draw_pose_box(painter: &egui::Painter, rect: egui::Rect, wb: &Workbench, targets: &[Vec3]) {
    let (text, font) = (OVERLAY_TEXT, OVERLAY_FONT);
    if let (Some(j), Some(f)) = (
        wb.view.hovered.or(wb.view.selected),
        wb.doc.calibration_fitted(),
    ) && let (Some(before), Some(meas), Some(at)) =
        (f.before.get(j), f.data.get(j), targets.get(j))
    {
        let mut lines = vec![format!("pose {}", before.id)];
        lines.extend(wb.doc.pose_error_lines(j, &wb.shown.error_scale(&wb.doc)));
        let p = meas.measured.position;
        lines.push(format!(
            "measured at x {:.3}, y {:.3}, z {:.3} mm",
            p.x, p.y, p.z
        ));
        let aspect = rect.width() / rect.height().max(1.0);
        let ndc = wb.view.camera.clip_from_world(aspect).project_point3(*at);
        let anchor = if ndc.z > 0.0 && ndc.z < 1.0 {
            to_screen(rect, ndc) + egui::vec2(16.0, -16.0)
        } else {
            rect.right_bottom() + egui::vec2(-300.0, -100.0)
        };
        let galley = painter.layout_no_wrap(lines.join("\n"), font.clone(), text);
        let size = galley.size() + egui::vec2(12.0, 8.0);
        // Keep the box inside the view, flipping to the left or below when needed.
        let mut min = anchor - egui::vec2(0.0, size.y);
        if min.x + size.x > rect.right() - 4.0 {
            min.x = anchor.x - 32.0 - size.x;
        }
        min.y = min.y.clamp(
            rect.top() + 40.0,
            (rect.bottom() - size.y - 24.0).max(rect.top()),
        );
        min.x = min.x.max(rect.left() + 4.0);
        let frame = egui::Rect::from_min_size(min, size);
        painter.rect_filled(
            frame,
            4.0,
            egui::Color32::from_rgba_unmultiplied(20, 22, 26, 225),
        );
        painter.rect_stroke(
            frame,
            4.0,
            egui::Stroke::new(1.0, egui::Color32::from_gray(90)),
            egui::StrokeKind::Inside,
        );
        painter.galley(min + egui::vec2(6.0, 4.0), galley, text);
    }
}

/// The error colour legend, top right, in the unit of the largest error it spans.
fn draw_error_legend(
    painter: &egui::Painter,
    rect: egui::Rect,
    scale_max_mm: f32,
    magnification: f32,
) {
    let (text, font) = (OVERLAY_TEXT, OVERLAY_FONT);
    let legend_unit = crate::present::ErrorScale::of(f64::from(scale_max_mm)).position;
    let w = 200.0;
    let bar = egui::Rect::from_min_size(
        egui::pos2(rect.right() - w - 16.0, rect.top() + 34.0),
        egui::vec2(w, 12.0),
    );
    painter.text(
        bar.left_top() - egui::vec2(0.0, 4.0),
        egui::Align2::LEFT_BOTTOM,
        format!(
            "position error ({}), arrows ×{}",
            legend_unit.symbol,
            format_magnification(magnification)
        ),
        font.clone(),
        text,
    );
    let steps = 40;
    for i in 0..steps {
        let t0 = i as f32 / steps as f32;
        let c = error_color(t0);
        let srgb = linear_to_color32(c);
        let r = egui::Rect::from_min_max(
            egui::pos2(bar.left() + t0 * w, bar.top()),
            egui::pos2(
                bar.left() + (i + 1) as f32 / steps as f32 * w + 0.5,
                bar.bottom(),
            ),
        );
        painter.rect_filled(r, 0.0, srgb);
    }
    for (t, align) in [
        (0.0f32, egui::Align2::LEFT_TOP),
        (0.5, egui::Align2::CENTER_TOP),
        (1.0, egui::Align2::RIGHT_TOP),
    ] {
        let v = f64::from(scale_max_mm * t) * legend_unit.scale;
        painter.text(
            egui::pos2(bar.left() + t * w, bar.bottom() + 3.0),
            align,
            crate::present::units::significant(v, 3),
            font.clone(),
            text,
        );
    }
}
