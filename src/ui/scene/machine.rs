//! The import wizard's preview in machine coordinates (MCS): the CMM table and its grid,
//! the probed features coloured by the role the label map gives them, the base and
//! platform frames of every pose, and the nominal robot as a wireframe where the shown pose
//! put it.

use glam::{Mat4, Vec3};

use crate::cmm::{Feature, Geometry, MeasuredPose, Role};
use crate::measurement::PoseId;
use crate::model::{LEGS, Robot};
use crate::render::{Instance, OrbitCamera, Scene};

use super::super::colors::{WARNING_SRGB, srgb};
use super::convert::{empty_scene, v3};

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
    let spacing = super::super::format::nice_ceiling(f64::from(extent) / 8.0) as f32;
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
    add_table(&mut s, &table_grid(lo, hi), extent);
    add_features(&mut s, input, extent);
    add_frames(&mut s, input, extent);
    add_robot(&mut s, input);
    s
}

/// The CMM table: a granite slab, its grid and the machine's axes at its corner.
fn add_table(s: &mut Scene, grid: &TableGrid, extent: f32) {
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
}

/// The probed features, coloured by role: the base's, the shown pose's platform features,
/// the other poses' dimmed, and those the map gives no role.
fn add_features(s: &mut Scene, input: &McsSceneInput<'_>, extent: f32) {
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
                ring(s, v3(center), n, radius, color);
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
}

/// The base frame once, and every pose's platform frame (unused ones grey, flagged ones
/// marked in the warning colour).
fn add_frames(s: &mut Scene, input: &McsSceneInput<'_>, extent: f32) {
    let dot = extent * 0.009;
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
}

/// The nominal robot as a wireframe where the selected (or first) pose put it, so the
/// picture reads as a hexapod.
fn add_robot(s: &mut Scene, input: &McsSceneInput<'_>) {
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
