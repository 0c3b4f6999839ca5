//! What the analyses and the live measurement add to the workbench's scene: a
//! repeatability cloud, a clearance map's tiles, planned poses as ghost platforms, the
//! jog's pivot and the points a probe touched.

use glam::{Mat3, Vec3};

use crate::model::{Axes, LEGS, Pose, Robot};
use crate::render::{Instance, Scene};

use super::super::colors::{error_color, srgb};
use super::super::state::view::robot_size;
use super::convert::{v3, world_from_pose};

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
