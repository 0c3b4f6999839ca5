//! The import wizard's preview in place of the workbench's view: the CMM's features and
//! frames in machine coordinates, the camera fitted to them, picking a pose.

use eframe::egui;
use glam::Vec3;

use crate::cmm::MeasuredPose;
use crate::measurement::PoseId;
use crate::model::Robot;

use super::super::scene::{McsSceneInput, TableGrid, build_mcs_scene, mcs_bounds, table_grid, v3};
use super::super::state::import::ImportWizard;
use super::bridge::paint_scene;
use super::input::{handle_camera_input, view_buttons};
use super::workbench::{OVERLAY_FONT, OVERLAY_TEXT};

/// The import wizard's preview in machine coordinates, in place of the workbench's view.
pub fn show_preview(ui: &mut egui::Ui, w: &mut ImportWizard, robot: Option<&Robot>, gpu: bool) {
    let rect = ui.available_rect_before_wrap();
    let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
    let aspect = rect.width() / rect.height().max(1.0);
    let empty: Vec<(PoseId, MeasuredPose)> = Vec::new();
    let (poses, flagged): (&[(PoseId, MeasuredPose)], Vec<bool>) = match &w.preview {
        Some(Ok(p)) => (
            &p.poses,
            p.checks.iter().map(|c| !c.flags.is_empty()).collect(),
        ),
        _ => (&empty, Vec::new()),
    };
    let bounds = mcs_bounds(&w.features, poses);
    let grid = bounds.map(|(lo, hi)| table_grid(lo, hi));
    if w.fit_requested
        && let Some((lo, hi)) = bounds
    {
        let lo = lo.min(grid.map_or(lo, |g| g.min));
        let c = (lo + hi) * 0.5;
        w.camera.fit(c, (hi - lo).length() * 0.5 + 1.0, aspect);
        w.fit_requested = false;
    }
    let targets: Vec<Vec3> = poses
        .iter()
        .map(|(_, m)| v3(&m.platform.origin()))
        .collect();
    let ground = grid.map_or(0.0, |g| g.z);
    let picked = handle_camera_input(ui, &response, rect, &mut w.camera, aspect, &targets, ground);
    w.hovered = picked.hovered;
    if let Some(j) = picked.clicked {
        w.selected = if w.selected == Some(j) { None } else { Some(j) };
    }
    let used: Vec<bool> = (0..poses.len()).map(|j| w.is_used(j)).collect();
    let scene = build_mcs_scene(&McsSceneInput {
        features: &w.features,
        roles: &w.roles,
        poses,
        used: &used,
        flagged: &flagged,
        robot,
        selected: w.selected,
        hovered: w.hovered,
        camera: &w.camera,
        aspect,
    });
    paint_scene(ui, rect, scene, gpu);
    if view_buttons(ui, rect, &mut w.camera, false).is_some() {
        w.fit_requested = true;
    }
    draw_notes(&ui.painter_at(rect), rect, w, poses.len(), grid);
}

/// What the preview says over the picture: the legend (top right), the table's grid
/// (bottom left) and the hovered or selected pose's numbers and checks (bottom right).
fn draw_notes(
    painter: &egui::Painter,
    rect: egui::Rect,
    w: &ImportWizard,
    poses: usize,
    grid: Option<TableGrid>,
) {
    let (text, font) = (OVERLAY_TEXT, OVERLAY_FONT);
    let legend = if w.features.is_empty() {
        "Machine coordinates (MCS): add feature files to see them here".to_string()
    } else {
        format!(
            "Machine coordinates (MCS) · {} features · {} platform frames\n\
             blue: base features · orange: platform features{} · grey: no role\n\
             large triad: base frame · red dot: pose fails its checks · grey triad: left out\n\
             wireframe: nominal robot at the {} pose",
            w.features.len(),
            poses,
            if w.selected.is_some() {
                " of the selected pose"
            } else {
                ""
            },
            if w.selected.is_some() {
                "selected"
            } else {
                "first"
            },
        )
    };
    painter.text(
        rect.right_top() + egui::vec2(-12.0, 40.0),
        egui::Align2::RIGHT_TOP,
        legend,
        font.clone(),
        text,
    );
    if let Some(g) = grid {
        painter.text(
            rect.left_bottom() + egui::vec2(10.0, -10.0),
            egui::Align2::LEFT_BOTTOM,
            format!(
                "CMM table grid {:.0} mm, drawn below the lowest feature · machine axes at its corner · drag: orbit · wheel: zoom",
                g.spacing
            ),
            font.clone(),
            egui::Color32::from_gray(160),
        );
    }
    if let (Some(j), Some(Ok(p))) = (w.hovered.or(w.selected), &w.preview)
        && let Some((id, m)) = p.poses.get(j)
    {
        let o = m.platform.origin();
        let lines = [
            format!("pose {id}"),
            format!(
                "platform origin in MCS: {:.3}, {:.3}, {:.3} mm",
                o.x, o.y, o.z
            ),
            format!(
                "in the base frame: {:.3}, {:.3}, {:.3} mm",
                m.pose.position.x, m.pose.position.y, m.pose.position.z
            ),
            match p.checks.get(j) {
                Some(c) if !c.flags.is_empty() => c.flags.join("\n"),
                _ => "passes every check".into(),
            },
        ];
        // Above the table note, which runs along the bottom.
        painter.text(
            rect.right_bottom() + egui::vec2(-12.0, -34.0),
            egui::Align2::RIGHT_BOTTOM,
            lines.join("\n"),
            font,
            text,
        );
    }
}
