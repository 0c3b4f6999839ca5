//! The 3D view inside egui: camera input, picking, overlays, and the one bridge to the
//! renderer, an `egui_wgpu::CallbackTrait` whose [`Renderer`] lives in egui-wgpu's
//! `callback_resources`, created once at start-up (egui's `custom3d_wgpu` pattern).

use std::hash::{Hash, Hasher};
use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;
use glam::{Vec2, Vec3};

use crate::cmm::MeasuredPose;
use crate::measurement::PoseId;
use crate::model::Robot;
use crate::present::analyses;
use crate::render::OrbitCamera;
use crate::render::camera::ViewPreset;
use crate::render::{FrameCamera, Renderer, Scene};

use super::colors::{error_color, linear_to_color32};
use super::command::Command;
use super::format::{magnification as format_magnification, nice_ceiling};
use super::request::Request;
use super::scene::{
    McsSceneInput, SceneInput, build_mcs_scene, build_scene, empty_scene, grid_mm, mcs_bounds,
    measured_bounds, scene_bounds, table_grid, v3,
};
use super::state::Workbench;
use super::state::import::ImportWizard;
use super::state::view::{ErrorShow, FitTarget, OverlayPose, robot_size};

/// Whether 4× multisampling is the sensible default on this adapter: yes on a GPU; no on
/// a software rasteriser (lavapipe, llvmpipe), where it triples the 3D view's cost.
pub fn msaa_by_default(render_state: &egui_wgpu::RenderState) -> bool {
    render_state.adapter.get_info().device_type != wgpu::DeviceType::Cpu
}

/// Registers the renderer in egui-wgpu's callback resources. Call at start-up, and again
/// only when the anti-aliasing setting changes (it rebuilds the pipelines).
pub fn install_renderer(render_state: &egui_wgpu::RenderState, msaa: bool) {
    let renderer = Renderer::new(&render_state.device, Some(render_state.target_format), msaa);
    render_state
        .renderer
        .write()
        .callback_resources
        .insert(renderer);
}

/// One frame's drawing request: plain data, uploaded in `prepare`, drawn in `paint`. The
/// content is shared between frames until the state it shows changes; only the camera is
/// per frame.
struct ViewCallback {
    content: Arc<Scene>,
    camera: FrameCamera,
    size_px: [u32; 2],
}

impl egui_wgpu::CallbackTrait for ViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(renderer) = resources.get_mut::<Renderer>() {
            renderer.render_shared(
                device,
                queue,
                encoder,
                &self.content,
                &self.camera,
                self.size_px,
            );
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(renderer) = resources.get::<Renderer>() {
            renderer.blit(pass);
        }
    }
}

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
            egui::FontId::proportional(13.0),
            egui::Color32::from_rgb(220, 222, 226),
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
    (wb.jog.model == super::state::jog::JogModel::Calibrated).hash(&mut h);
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
    super::scene::add_pivot(&mut scene, robot, &wb.jog.pose, &wb.jog.pivot, wb.jog.axes);
    let a = &wb.analysis;
    if a.visible {
        let size = robot_size(robot);
        if a.show_cloud
            && let Some(r) = a
                .repeatability
                .as_ref()
                .and_then(|s| s.results.get(a.selected))
        {
            super::scene::add_cloud(&mut scene, r, a.cloud_magnification, size);
        }
        if a.show_map_3d
            && let Some(m) = &a.map
        {
            super::scene::add_map_tiles(&mut scene, m);
        }
        if a.show_plan
            && let Some(p) = &a.plan
        {
            super::scene::add_ghost_platforms(&mut scene, robot, &p.targets);
        }
    }
    if wb.measure.visible {
        // The probed points as they arrive, and the platform where the next pose should be.
        let points = wb.measure.touched_in_base();
        super::scene::add_touched_points(&mut scene, &points, robot_size(robot));
        if let Some(ghost) = wb.measure_ghost() {
            super::scene::add_ghost_platforms(&mut scene, robot, &[ghost]);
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

/// Hands a one-off scene to the renderer (or says why it cannot).
fn paint_scene(ui: &mut egui::Ui, rect: egui::Rect, scene: Scene, gpu: bool) {
    let camera = FrameCamera::of(&scene);
    paint_shared(ui, rect, Arc::new(scene), camera, gpu);
}

/// Hands the content and this frame's camera to the renderer through the paint callback
/// (or says why it cannot).
fn paint_shared(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    content: Arc<Scene>,
    camera: FrameCamera,
    gpu: bool,
) {
    let ppp = ui.ctx().pixels_per_point();
    let size_px = [
        (rect.width() * ppp).round().max(1.0) as u32,
        (rect.height() * ppp).round().max(1.0) as u32,
    ];
    if gpu {
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            ViewCallback {
                content,
                camera,
                size_px,
            },
        ));
    } else {
        ui.painter()
            .rect_filled(rect, 0.0, egui::Color32::from_rgb(30, 33, 38));
        ui.painter().text(
            rect.center(),
            egui::Align2::CENTER_CENTER,
            "3D view needs the wgpu renderer",
            egui::FontId::proportional(14.0),
            egui::Color32::GRAY,
        );
    }
}

fn to_ndc(rect: egui::Rect, pos: egui::Pos2) -> Vec2 {
    Vec2::new(
        (pos.x - rect.left()) / rect.width() * 2.0 - 1.0,
        1.0 - (pos.y - rect.top()) / rect.height() * 2.0,
    )
}

fn to_screen(rect: egui::Rect, ndc: Vec3) -> egui::Pos2 {
    egui::pos2(
        rect.left() + (ndc.x + 1.0) * 0.5 * rect.width(),
        rect.top() + (1.0 - ndc.y) * 0.5 * rect.height(),
    )
}

/// Index of the point of `targets` drawn nearest `pos`, within 14 points.
fn pick(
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
fn point_under(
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
struct Picked {
    hovered: Option<usize>,
    clicked: Option<usize>,
}

/// Orbit, pan, zoom toward the cursor and double-click focus on `camera`; hover and click
/// on `targets`.
fn handle_camera_input(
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
fn view_buttons(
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

    let painter = ui.painter_at(rect);
    let text = egui::Color32::from_rgb(220, 222, 226);
    let font = egui::FontId::proportional(13.0);
    if view_buttons(ui, rect, &mut w.camera, false).is_some() {
        w.fit_requested = true;
    }
    let legend = if w.features.is_empty() {
        "Machine coordinates (MCS): add feature files to see them here".to_string()
    } else {
        format!(
            "Machine coordinates (MCS) · {} features · {} platform frames\n\
             blue: base features · orange: platform features{} · grey: no role\n\
             large triad: base frame · red dot: pose fails its checks · grey triad: left out\n\
             wireframe: nominal robot at the {} pose",
            w.features.len(),
            poses.len(),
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

fn draw_overlays(
    ui: &mut egui::Ui,
    rect: egui::Rect,
    wb: &mut Workbench,
    targets: &[Vec3],
    scale_max_mm: f32,
    requests: &mut Vec<Request>,
) {
    let painter = ui.painter_at(rect);
    let text = egui::Color32::from_rgb(220, 222, 226);
    let font = egui::FontId::proportional(13.0);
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
        font.clone(),
        egui::Color32::from_gray(160),
    );

    // The hovered or selected pose's numbers, in a box beside it.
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

    if !has_overlay {
        return;
    }
    // Error colour legend, top right, in the unit of the largest error it spans.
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
            format_magnification(wb.view.magnification)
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
