//! Builds the renderer's [`Scene`] from the model: the one place where the core's nalgebra
//! f64 becomes glam f32. Knows the look of things (colours, sizes), not how they are drawn.
//!
//! The file is over 700 lines with its unit tests, which stay beside the private items they
//! check; the code itself is under.

use glam::{Mat3, Mat4, Vec3};

use crate::cmm::{Feature, Geometry, MeasuredPose, Role};
use crate::measurement::PoseId;
use crate::model::{Axes, LEGS, Pose, Robot};
use crate::render::{Instance, OrbitCamera, Scene};

use super::colors::{
    BACKGROUND_SRGB, OUTLIER_SRGB, WARNING_SRGB, error_color, leg_color, srgb, stroke_fraction,
};
use super::state::view::{ErrorShow, OverlayPose, robot_size};

/// `world_from_platform` of a pose as a glam matrix (world = the base frame).
pub fn world_from_pose(pose: &Pose) -> Mat4 {
    let r = pose.rotation();
    let col = |j: usize| Vec3::new(r[(0, j)] as f32, r[(1, j)] as f32, r[(2, j)] as f32);
    let m = Mat3::from_cols(col(0), col(1), col(2));
    Mat4::from_cols(
        m.x_axis.extend(0.0),
        m.y_axis.extend(0.0),
        m.z_axis.extend(0.0),
        v3(&pose.position).extend(1.0),
    )
}

pub fn v3(v: &nalgebra::Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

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
    super::format::nice_ceiling(f64::from(robot_size(robot)) / 12.0).max(1.0) as f32
}

/// A scene with the camera, the light (over the viewer's shoulder) and the background.
pub fn empty_scene(camera: &OrbitCamera, aspect: f32) -> Scene {
    let [br, bg, bb] = BACKGROUND_SRGB;
    Scene {
        clip_from_world: camera.clip_from_world(aspect),
        eye_position: camera.eye(),
        light_direction: (camera.target() - camera.eye()).normalize_or_zero()
            + Vec3::new(0.3, -0.2, -0.8),
        background: srgb(br, bg, bb, 1.0),
        ..Default::default()
    }
}

pub fn build_scene(input: &SceneInput<'_>) -> Scene {
    let mut s = empty_scene(input.camera, input.aspect);
    let robot = input.robot;
    let size = robot_size(robot);
    let base_z = robot
        .base_joints
        .iter()
        .map(|b| b.z as f32)
        .fold(f32::INFINITY, f32::min);

    // Ground grid just under the base plate.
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

    // Base plate and its frame.
    let plate = srgb(120, 124, 130, 1.0);
    let base_r = robot.base_radius() as f32 + 10.0;
    s.cylinders.extend(Instance::along(
        Vec3::new(0.0, 0.0, base_z - 5.0),
        Vec3::new(0.0, 0.0, base_z - 1.0),
        base_r,
        plate,
    ));
    s.triad(Mat4::IDENTITY, size * 0.22, size * 0.006, 1.0);

    // Platform, legs, joints.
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

    // The other model as a wireframe.
    if let Some((ghost, pose)) = &input.ghost {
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

    // Measured frames, predictions and magnified error vectors. Past a few thousand poses
    // (a tracker sweep) each is drawn as lines only, bar the selected and hovered ones:
    // the instanced arrows would cost the software renderer a frame per second, and at
    // that density the lines read as well.
    let detailed = input.overlay.len() <= DETAIL_LIMIT;
    let k = input.magnification;
    // Dense sets draw the measured triads of every n-th pose only (the arrows of all end at
    // the measured positions): ten thousand triads overlap into a blob, and a software
    // renderer pays per line, not per pixel.
    let triad_every = input.overlay.len().div_ceil(DETAIL_LIMIT).max(1);
    let triad_len = size * 0.06;
    let thin = size * 0.005;
    let scale = input.scale_max_mm.max(1e-9);
    for (j, o) in input.overlay.iter().enumerate() {
        let measured = world_from_pose(&o.measured);
        let pm = v3(&o.measured.position);
        let emphasis: f32 = if Some(j) == input.selected {
            2.2
        } else if Some(j) == input.hovered {
            1.6
        } else {
            1.0
        };
        let full = detailed || emphasis > 1.0;
        if o.point {
            // A reflector or marker has no orientation to draw.
            s.markers.push(Instance::sphere(
                pm,
                thin * 2.2 * emphasis,
                srgb(235, 235, 240, 1.0),
            ));
        } else if full || j % triad_every == 0 {
            s.line_triad(measured, triad_len * emphasis.min(1.6));
        }
        if o.outlier {
            // The poses to re-measure, in the colour the tables mark them with.
            s.translucent_cylinders.extend(Instance::along(
                pm - Vec3::Z * thin,
                pm + Vec3::Z * thin,
                triad_len * 0.45,
                srgb(OUTLIER_SRGB[0], OUTLIER_SRGB[1], OUTLIER_SRGB[2], 0.45),
            ));
        }
        let mut predicted = |model: &Option<Pose>, draw: bool| {
            let Some(model) = model else { return };
            if !draw {
                return;
            }
            let error = pm - v3(&model.position);
            let at = pm - error * k;
            let color = error_color(error.length() / scale);
            if !full {
                s.line(at, pm, color);
                return;
            }
            if o.point {
                s.markers
                    .push(Instance::sphere(at, thin * 1.8 * emphasis, color));
                s.arrow(at, pm, thin * 1.2 * emphasis, color);
                return;
            }
            // The predicted frame, moved with the magnified error so it sits at the arrow's
            // tail, in dimmed axis colours.
            let frame = world_from_pose(model);
            let shifted = Mat4::from_translation(at - frame.transform_point3(Vec3::ZERO)) * frame;
            let o = shifted.transform_point3(Vec3::ZERO);
            for (axis, c) in [
                (Vec3::X, srgb(150, 90, 80, 1.0)),
                (Vec3::Y, srgb(90, 140, 90, 1.0)),
                (Vec3::Z, srgb(90, 110, 160, 1.0)),
            ] {
                s.line(o, shifted.transform_point3(axis * triad_len * 0.7), c);
            }
            s.markers
                .push(Instance::sphere(at, thin * 1.8 * emphasis, color));
            s.arrow(at, pm, thin * 1.2 * emphasis, color);
        };
        predicted(
            &o.before,
            matches!(input.show, ErrorShow::Before | ErrorShow::Both),
        );
        predicted(
            &o.after,
            matches!(input.show, ErrorShow::After | ErrorShow::Both),
        );
        if Some(j) == input.selected {
            s.spheres
                .push(Instance::sphere(pm, thin * 5.0, srgb(255, 210, 60, 1.0)));
        }
    }
    s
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

/// A repeatability cloud: every point at `barycentre + magnification · deviation`, coloured
/// by its distance from the barycentre (the error scale up to the largest), with the
/// barycentre marked.
pub fn add_cloud(
    s: &mut Scene,
    rep: &crate::analysis::repeatability::Repeatability,
    magnification: f32,
    size: f32,
) {
    let c = v3(&rep.barycentre);
    let largest = rep.max_distance_mm.max(1e-15) as f32;
    let dot = size * 0.005;
    for d in &rep.deviations {
        let dv = v3(d);
        s.points.push(Instance::sphere(
            c + dv * magnification,
            dot,
            error_color(dv.length() / largest),
        ));
    }
    s.spheres
        .push(Instance::sphere(c, dot * 2.5, srgb(255, 255, 255, 1.0)));
    // The RP sphere's outline: three rings of radius RP (magnified).
    let r = rep.rp_mm as f32 * magnification;
    let ring_c = srgb(255, 210, 60, 1.0);
    for (u, v) in [(Vec3::X, Vec3::Y), (Vec3::Y, Vec3::Z), (Vec3::Z, Vec3::X)] {
        let n = 48;
        for k in 0..n {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            let b = (k + 1) as f32 / n as f32 * std::f32::consts::TAU;
            s.line(
                c + (u * a.cos() + v * a.sin()) * r,
                c + (u * b.cos() + v * b.sin()) * r,
                ring_c,
            );
        }
    }
}

/// A worst-case map on an x–y slice drawn where it lies: flat tiles at the slice height,
/// coloured like the panel's heat map (at most 64 × 64 tiles; a finer map is sampled).
pub fn add_map_tiles(s: &mut Scene, map: &crate::analysis::clearance::ClearanceMap) {
    let crate::analysis::clearance::Slice::Height { z_mm, .. } = map.slice else {
        return;
    };
    let Some((lo, hi)) = map.value_range() else {
        return;
    };
    let n = map.n.max(1);
    let stride = n.div_ceil(64).max(1);
    let (x0, x1) = map.range[0];
    let (y0, y1) = map.range[1];
    let step = |a: f64, b: f64| if n > 1 { (b - a) / (n - 1) as f64 } else { 0.0 };
    let (dx, dy) = (step(x0, x1), step(y0, y1));
    let radius = (dx.max(dy) * stride as f64 * 0.72) as f32;
    let z = z_mm as f32;
    for row in (0..n).step_by(stride) {
        for col in (0..n).step_by(stride) {
            let v = map.values[row * n + col];
            if !v.is_finite() {
                continue;
            }
            let c = Vec3::new(
                (x0 + dx * col as f64) as f32,
                (y0 + dy * row as f64) as f32,
                z,
            );
            let t = ((v - lo) / (hi - lo).max(1e-15)) as f32;
            s.cylinders.extend(Instance::along(
                c - Vec3::Z * 0.15,
                c + Vec3::Z * 0.15,
                radius,
                error_color(t),
            ));
        }
    }
}

/// Planned poses as ghost platforms: the platform hexagon and a small triad at each.
pub fn add_ghost_platforms(s: &mut Scene, robot: &Robot, poses: &[Pose]) {
    let c = srgb(150, 230, 180, 1.0);
    let size = robot_size(robot);
    for p in poses {
        let w = world_from_pose(p);
        let corners: Vec<Vec3> = robot
            .platform_joints
            .iter()
            .map(|a| w.transform_point3(v3(a)))
            .collect();
        for i in 0..LEGS {
            s.line(corners[i], corners[(i + 1) % LEGS], c);
        }
        s.line_triad(w, size * 0.05);
    }
}

/// The jog's pivot: a magenta marker at the point α, β, γ turn about (`pivot` in the
/// platform frame, mm) and a short cross along the axes the steps use (the base's or the
/// platform's), so the user sees both what stays put and which way + goes.
pub fn add_pivot(
    s: &mut Scene,
    robot: &Robot,
    pose: &Pose,
    pivot: &nalgebra::Vector3<f64>,
    axes: Axes,
) {
    let size = robot_size(robot);
    let c = v3(&pose.point_in_base(pivot));
    let colour = srgb(230, 80, 220, 1.0);
    s.markers.push(Instance::sphere(c, size * 0.014, colour));
    let r = match axes {
        Axes::Base => Mat3::IDENTITY,
        Axes::Platform => Mat3::from_mat4(world_from_pose(pose)),
    };
    let arm = size * 0.07;
    for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
        let d = r * axis * arm;
        s.line(c - d, c + d, colour);
    }
}

/// The points a live measurement's probe touched, in the base frame: the base plate's in
/// the import preview's blue, the platform's in its orange, drawn as they arrive.
pub fn add_touched_points(s: &mut Scene, points: &[(nalgebra::Vector3<f64>, bool)], size: f32) {
    let base = srgb(110, 170, 255, 1.0);
    let platform = srgb(235, 170, 70, 1.0);
    let r = size * 0.012;
    for (p, on_platform) in points {
        let c = if *on_platform { platform } else { base };
        s.markers.push(Instance::sphere(v3(p), r, c));
    }
}

/// The import wizard's preview: features and frames in machine coordinates (MCS).
pub struct McsSceneInput<'a> {
    pub features: &'a [Feature],
    /// The role each feature takes under the current map, and the pose it belongs to.
    pub roles: &'a [Option<(Role, Option<String>)>],
    pub poses: &'a [(PoseId, MeasuredPose)],
    /// Per pose: whether it goes into the measurement set, and whether its checks flag it.
    pub used: &'a [bool],
    pub flagged: &'a [bool],
    /// The nominal robot, drawn as a wireframe at the selected (or first) pose.
    /// The nominal robot drawn as a wireframe at the shown pose, when one is loaded.
    pub robot: Option<&'a Robot>,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    pub camera: &'a OrbitCamera,
    pub aspect: f32,
}

/// Where the CMM table is drawn and how fine its grid is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableGrid {
    pub z: f32,
    pub min: Vec3,
    pub max: Vec3,
    pub spacing: f32,
}

fn mcs_matrix(m: &nalgebra::Matrix4<f64>) -> Mat4 {
    Mat4::from_cols_array(&std::array::from_fn(|i| m[(i % 4, i / 4)] as f32))
}

/// Bounds of the features and frames in machine coordinates: the box and its centre.
pub fn mcs_bounds(features: &[Feature], poses: &[(PoseId, MeasuredPose)]) -> Option<(Vec3, Vec3)> {
    let pts = features
        .iter()
        .map(|f| v3(&f.geometry.location()))
        .chain(poses.iter().flat_map(|(_, m)| {
            [m.base.origin(), m.platform.origin()]
                .into_iter()
                .map(|p| v3(&p))
        }));
    let (lo, hi) = pts.fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p), hi.max(p)),
    );
    (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
}

/// The table below everything, with a grid of a round spacing about a tenth of the extent.
pub fn table_grid(lo: Vec3, hi: Vec3) -> TableGrid {
    let extent = (hi - lo).max_element().max(1.0);
    let spacing = super::format::nice_ceiling(f64::from(extent) / 8.0) as f32;
    let margin = spacing;
    let snap_lo = |v: f32| (v / spacing).floor() * spacing - margin;
    let snap_hi = |v: f32| (v / spacing).ceil() * spacing + margin;
    let z = lo.z - 0.1 * extent;
    TableGrid {
        z,
        min: Vec3::new(snap_lo(lo.x), snap_lo(lo.y), z),
        max: Vec3::new(snap_hi(hi.x), snap_hi(hi.y), z),
        spacing,
    }
}

/// The preview scene: the CMM table, base and platform features coloured by role, the base
/// frame, one platform frame per pose (flagged ones in the warning colour, unused ones
/// dimmed) and the nominal robot as a wireframe where the selected pose put it.
pub fn build_mcs_scene(input: &McsSceneInput<'_>) -> Scene {
    let mut s = empty_scene(input.camera, input.aspect);
    let Some((lo, hi)) = mcs_bounds(input.features, input.poses) else {
        return s;
    };
    let extent = (hi - lo).max_element().max(1.0);
    let grid = table_grid(lo, hi);

    // The CMM table: a granite slab and its grid.
    let granite = srgb(62, 64, 70, 1.0);
    let minor = srgb(84, 88, 96, 1.0);
    let centre = (grid.min + grid.max) * 0.5;
    let half = (grid.max - grid.min) * 0.5;
    let slab_r = half.x.max(half.y) * 1.05;
    // A flat cylinder is the slab; a square one would need a box mesh for one object.
    s.cylinders.extend(Instance::along(
        Vec3::new(centre.x, centre.y, grid.z - extent * 0.03),
        Vec3::new(centre.x, centre.y, grid.z - 0.05),
        slab_r,
        granite,
    ));
    let nx = ((grid.max.x - grid.min.x) / grid.spacing).round() as i32;
    let ny = ((grid.max.y - grid.min.y) / grid.spacing).round() as i32;
    for i in 0..=nx {
        let x = grid.min.x + i as f32 * grid.spacing;
        s.line(
            Vec3::new(x, grid.min.y, grid.z),
            Vec3::new(x, grid.max.y, grid.z),
            minor,
        );
    }
    for j in 0..=ny {
        let y = grid.min.y + j as f32 * grid.spacing;
        s.line(
            Vec3::new(grid.min.x, y, grid.z),
            Vec3::new(grid.max.x, y, grid.z),
            minor,
        );
    }
    // The machine's axes at the table's corner.
    s.triad(
        Mat4::from_translation(grid.min),
        grid.spacing,
        extent * 0.003,
        1.0,
    );

    let selected_id = input
        .selected
        .and_then(|j| input.poses.get(j))
        .map(|(id, _)| id);
    let dot = extent * 0.009;
    let base_c = srgb(110, 170, 255, 1.0);
    let plat_c = srgb(235, 170, 70, 1.0);
    let dim_c = srgb(120, 110, 95, 1.0);
    let none_c = srgb(110, 110, 110, 1.0);
    for (f, role) in input.features.iter().zip(input.roles) {
        let p = v3(&f.geometry.location());
        let (color, big) = match role {
            None => (none_c, false),
            Some((r, _)) if r.is_base() => (base_c, true),
            Some((_, pose)) => {
                let mine = match (pose, selected_id) {
                    (Some(p), Some(id)) => PoseId::parse(p) == *id,
                    (_, None) => true,
                    _ => false,
                };
                if mine { (plat_c, true) } else { (dim_c, false) }
            }
        };
        let r = if big { dot } else { dot * 0.6 };
        match &f.geometry {
            Geometry::Circle {
                center,
                normal,
                diameter,
            } => {
                let n = normal.map_or(Vec3::Z, |n| v3(&n).normalize_or(Vec3::Z));
                let radius = diameter.map_or(extent * 0.02, |d| (d as f32) * 0.5);
                ring(&mut s, v3(center), n, radius, color);
                s.markers.push(Instance::sphere(p, r * 0.7, color));
            }
            Geometry::Plane { point, normal } => {
                s.markers.push(Instance::sphere(v3(point), r, color));
                s.line(
                    v3(point),
                    v3(point) + v3(normal).normalize_or_zero() * extent * 0.05,
                    color,
                );
            }
            Geometry::Point(_) => s.markers.push(Instance::sphere(p, r, color)),
        }
    }

    // Frames: the base once (or per pose when it was probed again), every platform.
    let triad_len = extent * 0.08;
    if let Some((_, first)) = input.poses.first() {
        s.triad(
            mcs_matrix(&first.base.mcs_from_plate),
            triad_len * 1.6,
            extent * 0.004,
            1.0,
        );
    }
    let [wr, wg, wb] = WARNING_SRGB;
    for (j, (_, m)) in input.poses.iter().enumerate() {
        let w = mcs_matrix(&m.platform.mcs_from_plate);
        let used = input.used.get(j).copied().unwrap_or(true);
        let flagged = input.flagged.get(j).copied().unwrap_or(false);
        let emphasis = if Some(j) == input.selected {
            1.8
        } else if Some(j) == input.hovered {
            1.4
        } else {
            1.0
        };
        if used {
            s.line_triad(w, triad_len * emphasis);
        } else {
            let o = w.transform_point3(Vec3::ZERO);
            let grey = srgb(100, 100, 100, 1.0);
            for a in [Vec3::X, Vec3::Y, Vec3::Z] {
                s.line(o, w.transform_point3(a * triad_len), grey);
            }
        }
        let o = w.transform_point3(Vec3::ZERO);
        if flagged {
            s.spheres.push(Instance::sphere(
                o,
                dot * 1.6 * emphasis,
                srgb(wr, wg, wb, 1.0),
            ));
        } else if Some(j) == input.selected {
            s.spheres
                .push(Instance::sphere(o, dot * 1.6, srgb(255, 210, 60, 1.0)));
        }
    }

    // The robot where the selected pose put it, so the picture reads as a hexapod.
    let shown = input.selected.or(if input.poses.is_empty() {
        None
    } else {
        Some(0)
    });
    if let (Some((_, m)), Some(r)) = (shown.and_then(|j| input.poses.get(j)), input.robot) {
        let base = mcs_matrix(&m.base.mcs_from_plate);
        let plat = mcs_matrix(&m.platform.mcs_from_plate);
        let bj: Vec<Vec3> = r
            .base_joints
            .iter()
            .map(|b| base.transform_point3(v3(b)))
            .collect();
        let pj: Vec<Vec3> = r
            .platform_joints
            .iter()
            .map(|a| plat.transform_point3(v3(a)))
            .collect();
        let c = srgb(190, 210, 255, 1.0);
        for i in 0..LEGS {
            s.line(bj[i], pj[i], c);
            s.line(bj[i], bj[(i + 1) % LEGS], c);
            s.line(pj[i], pj[(i + 1) % LEGS], c);
        }
    }
    s
}

/// A circle of line segments: a probed hole.
fn ring(s: &mut Scene, center: Vec3, normal: Vec3, radius: f32, color: [f32; 4]) {
    let u = normal.any_orthonormal_vector();
    let v = normal.cross(u);
    let n = 24;
    let at = |k: i32| {
        let t = k as f32 / n as f32 * std::f32::consts::TAU;
        center + (u * t.cos() + v * t.sin()) * radius
    };
    for k in 0..n {
        s.line(at(k), at(k + 1), color);
    }
}

#[cfg(test)]
mod tests {
    use super::super::state::view::default_magnification;
    use super::*;

    fn sspm() -> Robot {
        crate::sspm_robot()
    }

    #[test]
    fn magnification_makes_the_largest_arrow_about_a_sixth_of_the_robot() {
        let r = sspm();
        for err in [0.002, 0.007, 0.2, 0.35, 3.0] {
            let m = default_magnification(&r, err);
            let arrow = f64::from(m) * err;
            let sixth = f64::from(robot_size(&r)) / 6.0;
            assert!(
                (arrow / sixth) > 0.45 && (arrow / sixth) < 2.2,
                "error {err} mm: ×{m} gives {arrow:.1} mm against {sixth:.1} mm"
            );
        }
        assert_eq!(default_magnification(&r, 0.35), 50.0);
        // The control stops at ×10 000.
        assert_eq!(default_magnification(&r, 1e-5), 10_000.0);
    }

    #[test]
    fn legs_at_or_beyond_a_limit_take_the_warning_colour() {
        let [r, g, b] = WARNING_SRGB;
        let warn = srgb(r, g, b, 1.0);
        assert_eq!(leg_color(1.0), warn);
        assert_eq!(leg_color(1.2), warn);
        assert_eq!(leg_color(0.0), warn);
        assert_eq!(leg_color(-0.1), warn);
        assert_ne!(leg_color(0.5), warn);
        assert_ne!(leg_color(0.97), warn);
    }

    #[test]
    fn the_pivot_marker_sits_at_the_pivot_and_its_cross_follows_the_axes() {
        let robot = sspm();
        let pose = Pose::new(5.0, -3.0, 100.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let pivot = nalgebra::Vector3::new(10.0, 0.0, 20.0);
        let mut base = Scene::default();
        add_pivot(&mut base, &robot, &pose, &pivot, Axes::Base);
        assert_eq!(base.markers.len(), 1);
        // γ = 90°: the platform's x is the base's y, so the pivot is at (5, 7, 120).
        let at = base.markers[0].translation();
        assert!((at - Vec3::new(5.0, 7.0, 120.0)).length() < 1e-4, "{at}");
        let mut tool = Scene::default();
        add_pivot(&mut tool, &robot, &pose, &pivot, Axes::Platform);
        // The first arm is along x: the base's x, or the platform's (the base's y).
        let arm = |s: &Scene| {
            let p = |k: usize| Vec3::from_slice(&s.lines[k].position[..3]);
            (p(1) - p(0)).normalize()
        };
        assert!((arm(&base) - Vec3::X).length() < 1e-5);
        assert!((arm(&tool) - Vec3::Y).length() < 1e-5);
    }

    #[test]
    fn the_grid_follows_the_robot_size() {
        let r = crate::sspm_robot();
        assert_eq!(grid_mm(&r), 10.0, "the demo keeps its 10 mm grid");
        let mut big = r.clone();
        for b in &mut big.base_joints {
            *b *= 4.0;
        }
        assert_eq!(grid_mm(&big), 50.0);
    }

    #[test]
    fn many_poses_draw_their_errors_as_lines_but_the_selected_one_in_full() {
        let r = crate::sspm_robot();
        let cam = OrbitCamera::default();
        let scene_of = |n: usize| {
            let overlay: Vec<OverlayPose> = (0..n)
                .map(|i| {
                    let measured = Pose::new(i as f64 * 0.01, 0.0, 101.0, 0.0, 0.0, 0.0);
                    let mut before = measured;
                    before.position.x -= 0.2;
                    OverlayPose {
                        measured,
                        point: false,
                        outlier: false,
                        before: Some(before),
                        after: None,
                    }
                })
                .collect();
            build_scene(&SceneInput {
                robot: &r,
                pose: r.home,
                ghost: None,
                overlay: &overlay,
                show: ErrorShow::Before,
                magnification: 100.0,
                scale_max_mm: 0.5,
                selected: Some(0),
                hovered: None,
                camera: &cam,
                aspect: 1.5,
            })
        };
        // The robot's own triads have arrow heads too.
        let robot_cones = scene_of(0).cones.len();
        let few = scene_of(10);
        assert_eq!(few.cones.len() - robot_cones, 10, "an arrow head per error");
        let many = scene_of(DETAIL_LIMIT + 1);
        assert_eq!(
            many.cones.len() - robot_cones,
            1,
            "only the selected pose keeps its arrow"
        );
        // Each other pose: its error (1 line), and every second one its triad (3 lines).
        assert!(many.lines.len() / 2 >= DETAIL_LIMIT + DETAIL_LIMIT / 2 * 3);
        assert!(many.lines.len() / 2 < DETAIL_LIMIT * 3 + 100);
        assert!(many.instance_count() < few.instance_count() + 50);
    }

    #[test]
    fn points_are_drawn_without_triads_and_outliers_are_ringed() {
        let r = sspm();
        let cam = OrbitCamera::default();
        let scene_of = |point: bool, outlier: bool| {
            let measured = Pose::new(1.0, 2.0, 101.0, 0.0, 0.0, 0.0);
            let mut before = measured;
            before.position.x -= 0.2;
            let overlay = [OverlayPose {
                measured,
                before: Some(before),
                after: None,
                point,
                outlier,
            }];
            build_scene(&SceneInput {
                robot: &r,
                pose: r.home,
                ghost: None,
                overlay: &overlay,
                show: ErrorShow::Before,
                magnification: 100.0,
                scale_max_mm: 0.5,
                selected: None,
                hovered: None,
                camera: &cam,
                aspect: 1.5,
            })
        };
        let frame = scene_of(false, false);
        let point = scene_of(true, false);
        // A frame: its measured triad (3 lines) and the predicted one (3); a point: neither,
        // a marker instead, and the same error arrow.
        assert_eq!(frame.lines.len() - point.lines.len(), 2 * 6);
        assert_eq!(point.markers.len(), frame.markers.len() + 1);
        assert_eq!(point.cones.len(), frame.cones.len());
        let ringed = scene_of(true, true);
        assert_eq!(
            ringed.translucent_cylinders.len(),
            point.translucent_cylinders.len() + 1
        );
    }

    #[test]
    fn the_scene_has_the_robot_and_an_arrow_per_error() {
        let r = sspm();
        let cam = OrbitCamera::default();
        let measured = Pose::new(1.0, 2.0, 101.0, 0.0, 0.0, 0.0);
        let mut before = measured;
        before.position.x -= 0.2;
        let overlay = [OverlayPose {
            measured,
            before: Some(before),
            after: None,
            point: false,
            outlier: false,
        }];
        let input = SceneInput {
            robot: &r,
            pose: r.home,
            ghost: None,
            overlay: &overlay,
            show: ErrorShow::Both,
            magnification: 100.0,
            scale_max_mm: 0.5,
            selected: None,
            hovered: None,
            camera: &cam,
            aspect: 1.5,
        };
        let s = build_scene(&input);
        // 12 joints, and a marker at the predicted position.
        assert_eq!(s.spheres.len(), 12);
        assert_eq!(s.markers.len(), 1);
        // Base triad (3) and platform triad (3) shafts, 6 legs, base plate, one error shaft.
        assert_eq!(s.cylinders.len(), 3 + 3 + 6 + 1 + 1);
        assert_eq!(s.translucent_cylinders.len(), 1, "the platform plate");
        // The error arrow starts 100 × 0.2 mm = 20 mm before the measured point.
        let start = s.markers[0].translation();
        assert!((start - Vec3::new(1.0 - 20.0, 2.0, 101.0)).length() < 1e-3);
    }

    #[test]
    fn the_machine_preview_marks_flagged_and_selected_poses() {
        use crate::cmm::assemble::{LabelMap, assemble};
        use crate::cmm::probing::ProbeSetup;
        use crate::sim::features::probe;
        let r = sspm();
        let data = crate::io::parse_measurements(
            super::super::state::document::DEMO_MEASUREMENTS,
            std::path::Path::new("m.csv"),
            &r,
        )
        .unwrap()
        .measurements;
        let features = probe(&data, &ProbeSetup::default());
        let map = LabelMap::default();
        let ids: Vec<PoseId> = data.iter().map(|m| m.id.clone()).collect();
        let poses = assemble(&features, &map, &ids).unwrap();
        let roles: Vec<_> = features.iter().map(|f| map.classify(f)).collect();
        let n = poses.len();
        let mut flagged = vec![false; n];
        flagged[2] = true;
        let mut used = vec![true; n];
        used[2] = false;
        let cam = OrbitCamera::default();
        let input = McsSceneInput {
            features: &features,
            roles: &roles,
            poses: &poses,
            used: &used,
            flagged: &flagged,
            robot: Some(&r),
            selected: None,
            hovered: None,
            camera: &cam,
            aspect: 1.5,
        };
        let s = build_mcs_scene(&input);
        let [wr, wg, wb] = WARNING_SRGB;
        let warn = srgb(wr, wg, wb, 1.0);
        assert_eq!(s.spheres.len(), 1, "one flagged pose");
        assert_eq!(s.spheres[0].color, warn);
        let origin = v3(&poses[2].1.platform.origin());
        assert!((s.spheres[0].translation() - origin).length() < 1e-3);
        // Every feature is drawn; the table lies below the lowest of them.
        let lowest = features
            .iter()
            .map(|f| f.geometry.location().z as f32)
            .fold(f32::INFINITY, f32::min);
        let (lo, hi) = mcs_bounds(&features, &poses).unwrap();
        assert!(table_grid(lo, hi).z < lowest);
        assert!(s.markers.len() >= features.len());
        let selected = build_mcs_scene(&McsSceneInput {
            selected: Some(5),
            ..input
        });
        assert_eq!(
            selected.spheres.len(),
            2,
            "the flagged and the selected pose"
        );
    }

    #[test]
    fn an_xy_map_becomes_tiles_at_its_height_and_a_tilt_map_none() {
        use crate::analysis::clearance::{ClearanceMap, MapValue, Slice};
        let values: Vec<f64> = (0..9)
            .map(|k| if k == 4 { f64::NAN } else { k as f64 * 1e-3 })
            .collect();
        let mut map = ClearanceMap {
            slice: Slice::Height {
                z_mm: 100.0,
                half_mm: 10.0,
            },
            value: MapValue::WorstPosition,
            n: 3,
            range: [(-10.0, 10.0), (-10.0, 10.0)],
            values,
            singular: 1,
            unreachable: 0,
        };
        let mut s = Scene::default();
        add_map_tiles(&mut s, &map);
        assert_eq!(s.cylinders.len(), 8, "the NaN cell is left out");
        for t in &s.cylinders {
            assert!((t.translation().z - 99.85).abs() < 1e-4);
        }
        assert_eq!(s.cylinders[0].color, error_color(0.0));
        assert_eq!(s.cylinders[7].color, error_color(1.0));
        map.slice = Slice::Tilt { half_rad: 0.1 };
        let mut s = Scene::default();
        add_map_tiles(&mut s, &map);
        assert!(s.cylinders.is_empty());
    }
}
