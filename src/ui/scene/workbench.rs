//! The workbench's 3D view: the ground grid, the base and platform plates with their frames,
//! the legs coloured by stroke use, the other model as a wireframe, and every measured pose
//! with its predictions and magnified error vectors (lines only past [`DETAIL_LIMIT`]).

use glam::{Mat4, Vec3};

use crate::model::{LEGS, Pose, Robot};
use crate::render::{Instance, OrbitCamera, Scene};

use super::super::colors::{OUTLIER_SRGB, error_color, leg_color, srgb, stroke_fraction};
use super::super::state::view::{ErrorShow, OverlayPose, robot_size};
use super::convert::{empty_scene, v3, world_from_pose};

/// Everything the 3D view shows this frame.
pub struct SceneInput<'a> {
    /// The model being jogged and its pose.
    pub robot: &'a Robot,
    pub pose: Pose,
    /// The other model at the same commanded legs, drawn as a wireframe.
    pub ghost: Option<(&'a Robot, Pose)>,
    pub overlay: &'a [OverlayPose],
    pub show: ErrorShow,
    pub magnification: f32,
    /// Error (mm) that maps to the top of the colour scale.
    pub scale_max_mm: f32,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    pub camera: &'a OrbitCamera,
    pub aspect: f32,
}

/// Above this many measured poses, error vectors are drawn as lines (level of detail).
pub const DETAIL_LIMIT: usize = 2000;

/// Spacing of the ground grid (mm): 10 mm for the demo's 120 mm base, 1-2-5 steps that
/// keep about 12 cells across the base of any robot (a 10 mm grid under a 1 m hexapod is a
/// grey blur).
pub fn grid_mm(robot: &Robot) -> f32 {
    super::super::format::nice_ceiling(f64::from(robot_size(robot)) / 12.0).max(1.0) as f32
}

pub fn build_scene(input: &SceneInput<'_>) -> Scene {
    let mut s = empty_scene(input.camera, input.aspect);
    let robot = input.robot;
    let base_z = robot
        .base_joints
        .iter()
        .map(|b| b.z as f32)
        .fold(f32::INFINITY, f32::min);
    add_ground_grid(&mut s, robot, base_z);
    add_base(&mut s, robot, base_z);
    add_platform_and_legs(&mut s, input);
    if let Some((ghost, pose)) = &input.ghost {
        add_wireframe(&mut s, ghost, pose);
    }
    add_measured(&mut s, input);
    s
}

/// The ground grid just under the base plate, major lines every five.
fn add_ground_grid(s: &mut Scene, robot: &Robot, base_z: f32) {
    let size = robot_size(robot);
    let grid_z = base_z - 6.0;
    let grid = grid_mm(robot);
    let half = (size * 1.25 / grid).ceil() * grid;
    let minor = srgb(70, 75, 82, 1.0);
    let major = srgb(105, 110, 118, 1.0);
    let n = (half / grid) as i32;
    for i in -n..=n {
        let t = i as f32 * grid;
        let c = if i % 5 == 0 { major } else { minor };
        s.line(Vec3::new(t, -half, grid_z), Vec3::new(t, half, grid_z), c);
        s.line(Vec3::new(-half, t, grid_z), Vec3::new(half, t, grid_z), c);
    }
}

/// The base plate and the base frame.
fn add_base(s: &mut Scene, robot: &Robot, base_z: f32) {
    let size = robot_size(robot);
    let plate = srgb(120, 124, 130, 1.0);
    let base_r = robot.base_radius() as f32 + 10.0;
    s.cylinders.extend(Instance::along(
        Vec3::new(0.0, 0.0, base_z - 5.0),
        Vec3::new(0.0, 0.0, base_z - 1.0),
        base_r,
        plate,
    ));
    s.triad(Mat4::IDENTITY, size * 0.22, size * 0.006, 1.0);
}

/// The platform plate and frame at the jogged pose, the legs coloured by stroke use and
/// the twelve joints.
fn add_platform_and_legs(s: &mut Scene, input: &SceneInput<'_>) {
    let robot = input.robot;
    let size = robot_size(robot);
    let world_from_platform = world_from_pose(&input.pose);
    let plat_r = robot.platform_radius() as f32 + 7.0;
    let p0 = world_from_platform.transform_point3(Vec3::new(0.0, 0.0, 1.0));
    let p1 = world_from_platform.transform_point3(Vec3::new(0.0, 0.0, 5.0));
    // With measurements on show the plate would hide the frames near it: see through it.
    let plate_alpha = if input.overlay.is_empty() { 1.0 } else { 0.35 };
    let plate = Instance::along(p0, p1, plat_r, srgb(150, 154, 160, plate_alpha));
    if plate_alpha < 1.0 {
        s.translucent_cylinders.extend(plate);
    } else {
        s.cylinders.extend(plate);
    }
    s.triad(world_from_platform, size * 0.16, size * 0.005, 1.0);
    let legs = robot.leg_vectors(&input.pose);
    let joint = srgb(200, 200, 205, 1.0);
    let leg_r = size * 0.018;
    for (i, c) in legs.iter().enumerate() {
        let b = v3(&robot.base_joints[i]);
        let a = b + v3(c);
        let color = leg_color(stroke_fraction(robot, c.norm()));
        s.cylinders.extend(Instance::along(b, a, leg_r, color));
        s.spheres.push(Instance::sphere(b, leg_r * 1.7, joint));
        s.spheres.push(Instance::sphere(a, leg_r * 1.7, joint));
    }
}

/// The other model at the same commanded legs, as a wireframe.
fn add_wireframe(s: &mut Scene, ghost: &Robot, pose: &Pose) {
    let c = srgb(190, 210, 255, 1.0);
    let g = world_from_pose(pose);
    let corners: Vec<Vec3> = ghost
        .platform_joints
        .iter()
        .map(|a| g.transform_point3(v3(a)))
        .collect();
    for i in 0..LEGS {
        s.line(v3(&ghost.base_joints[i]), corners[i], c);
        s.line(corners[i], corners[(i + 1) % LEGS], c);
    }
}

/// How one measured pose is drawn: sizes from the robot's, and whether it is drawn in full.
struct PoseStyle {
    /// The error vectors' magnification.
    magnification: f32,
    /// The error (mm) at the top of the colour scale.
    scale_mm: f32,
    triad_len: f32,
    thin: f32,
    /// Selected 2.2, hovered 1.6, else 1.
    emphasis: f32,
    /// Arrows and predicted frames, or lines only (a dense set's other poses).
    full: bool,
}

/// Measured frames, predictions and magnified error vectors. Past a few thousand poses
/// (a tracker sweep) each is drawn as lines only, bar the selected and hovered ones: the
/// instanced arrows would cost the software renderer a frame per second, and at that
/// density the lines read as well.
fn add_measured(s: &mut Scene, input: &SceneInput<'_>) {
    let size = robot_size(input.robot);
    let detailed = input.overlay.len() <= DETAIL_LIMIT;
    // Dense sets draw the measured triads of every n-th pose only (the arrows of all end at
    // the measured positions): ten thousand triads overlap into a blob, and a software
    // renderer pays per line, not per pixel.
    let triad_every = input.overlay.len().div_ceil(DETAIL_LIMIT).max(1);
    for (j, o) in input.overlay.iter().enumerate() {
        let emphasis: f32 = if Some(j) == input.selected {
            2.2
        } else if Some(j) == input.hovered {
            1.6
        } else {
            1.0
        };
        let style = PoseStyle {
            magnification: input.magnification,
            scale_mm: input.scale_max_mm.max(1e-9),
            triad_len: size * 0.06,
            thin: size * 0.005,
            emphasis,
            full: detailed || emphasis > 1.0,
        };
        let pm = v3(&o.measured.position);
        if o.point {
            // A reflector or marker has no orientation to draw.
            s.markers.push(Instance::sphere(
                pm,
                style.thin * 2.2 * emphasis,
                srgb(235, 235, 240, 1.0),
            ));
        } else if style.full || j % triad_every == 0 {
            s.line_triad(
                world_from_pose(&o.measured),
                style.triad_len * emphasis.min(1.6),
            );
        }
        if o.outlier {
            // The poses to re-measure, in the colour the tables mark them with.
            s.translucent_cylinders.extend(Instance::along(
                pm - Vec3::Z * style.thin,
                pm + Vec3::Z * style.thin,
                style.triad_len * 0.45,
                srgb(OUTLIER_SRGB[0], OUTLIER_SRGB[1], OUTLIER_SRGB[2], 0.45),
            ));
        }
        if matches!(input.show, ErrorShow::Before | ErrorShow::Both) {
            add_prediction(s, o, o.before.as_ref(), &style);
        }
        if matches!(input.show, ErrorShow::After | ErrorShow::Both) {
            add_prediction(s, o, o.after.as_ref(), &style);
        }
        if Some(j) == input.selected {
            s.spheres.push(Instance::sphere(
                pm,
                style.thin * 5.0,
                srgb(255, 210, 60, 1.0),
            ));
        }
    }
}

/// One model's prediction of a measured pose: the magnified error vector from the predicted
/// position to the measured one, and for a frame the predicted triad at the arrow's tail.
fn add_prediction(s: &mut Scene, o: &OverlayPose, model: Option<&Pose>, style: &PoseStyle) {
    let Some(model) = model else { return };
    let pm = v3(&o.measured.position);
    let error = pm - v3(&model.position);
    let at = pm - error * style.magnification;
    let color = error_color(error.length() / style.scale_mm);
    let (thin, emphasis) = (style.thin, style.emphasis);
    if !style.full {
        s.line(at, pm, color);
        return;
    }
    if !o.point {
        // The predicted frame, moved with the magnified error so it sits at the arrow's
        // tail, in dimmed axis colours.
        let frame = world_from_pose(model);
        let shifted = Mat4::from_translation(at - frame.transform_point3(Vec3::ZERO)) * frame;
        let origin = shifted.transform_point3(Vec3::ZERO);
        for (axis, c) in [
            (Vec3::X, srgb(150, 90, 80, 1.0)),
            (Vec3::Y, srgb(90, 140, 90, 1.0)),
            (Vec3::Z, srgb(90, 110, 160, 1.0)),
        ] {
            s.line(
                origin,
                shifted.transform_point3(axis * style.triad_len * 0.7),
                c,
            );
        }
    }
    s.markers
        .push(Instance::sphere(at, thin * 1.8 * emphasis, color));
    s.arrow(at, pm, thin * 1.2 * emphasis, color);
}

/// Centre and radius of a sphere around the robot and the measured poses.
pub fn scene_bounds(robot: &Robot, pose: &Pose, overlay: &[OverlayPose]) -> (Vec3, f32) {
    let mut pts: Vec<Vec3> = robot.base_joints.iter().map(v3).collect();
    let w = world_from_pose(pose);
    pts.extend(
        robot
            .platform_joints
            .iter()
            .map(|a| w.transform_point3(v3(a))),
    );
    pts.extend(overlay.iter().map(|o| v3(&o.measured.position)));
    let (lo, hi) = pts.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let center = (lo + hi) * 0.5;
    let radius = pts
        .iter()
        .map(|p| (*p - center).length())
        .fold(0.0, f32::max);
    (center, radius + 10.0)
}

/// Centre and radius of a sphere around the measured positions and the tails of the
/// magnified arrows on show: the "Fit measured" view. `None` without measurements.
pub fn measured_bounds(
    overlay: &[OverlayPose],
    show: ErrorShow,
    magnification: f32,
) -> Option<(Vec3, f32)> {
    let mut pts = Vec::with_capacity(overlay.len() * 3);
    for o in overlay {
        let pm = v3(&o.measured.position);
        pts.push(pm);
        for (model, on) in [
            (&o.before, show != ErrorShow::After),
            (&o.after, show != ErrorShow::Before),
        ] {
            if let (Some(m), true) = (model, on) {
                pts.push(pm - (pm - v3(&m.position)) * magnification);
            }
        }
    }
    let (lo, hi) = pts.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    if !(lo.is_finite() && hi.is_finite()) {
        return None;
    }
    let center = (lo + hi) * 0.5;
    let radius = pts
        .iter()
        .map(|p| (*p - center).length())
        .fold(0.0, f32::max);
    // A few millimetres of margin so the triads at the edge are whole.
    Some((center, radius * 1.1 + 3.0))
}
