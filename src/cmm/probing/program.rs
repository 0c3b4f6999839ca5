//! A plate's probing program: which plate ([`Plate`]) and its roles, the points to probe in
//! machine coordinates ([`Target`]) from where the plate is predicted, the safe points and
//! hole bottoms between them ([`PlateProgram`], [`plate_targets`]), and the whole path the
//! probe is sent along (checked against the work volume before any move).

use nalgebra::{Matrix4, Vector3};

use super::setup::ProbeSetup;
use crate::cmm::Role;

fn transform(m: &Matrix4<f64>, p: Vector3<f64>) -> Vector3<f64> {
    m.fixed_view::<3, 3>(0, 0) * p + m.fixed_view::<3, 1>(0, 3)
}

/// Which plate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plate {
    Base,
    Platform,
}

impl Plate {
    /// The plane, centre and marker roles.
    pub fn roles(self) -> [Role; 3] {
        match self {
            Plate::Base => [Role::BasePlane, Role::BaseCenter, Role::BaseMarker],
            Plate::Platform => [
                Role::PlatformPlane,
                Role::PlatformCenter,
                Role::PlatformMarker,
            ],
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Plate::Base => "base",
            Plate::Platform => "platform",
        }
    }
}

/// One point to probe, in machine coordinates: the nominal surface point and the
/// direction the probe comes from (`IJK`, away from the surface).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    pub role: Role,
    pub point: Vector3<f64>,
    pub ijk: Vector3<f64>,
}

/// What to probe on one plate, feature by feature, and the safe points between them.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateProgram {
    pub plate: Plate,
    /// `mcs_from_plate` as predicted.
    pub mcs_from_plate: Matrix4<f64>,
    /// The plane's points, then the centre hole's wall points, then the marker hole's.
    pub features: [Vec<Target>; 3],
    /// `clearance_mm` above the face, over each feature's first target (plane) or over the
    /// hole's axis: where moves between features go through.
    pub safe_points: [Vector3<f64>; 3],
    /// For each hole (centre, marker): the point on its axis at the probing depth, where the
    /// probe goes down to before touching the walls.
    pub hole_bottoms: [Vector3<f64>; 2],
    /// The face normal (the plate's +z), in machine coordinates.
    pub normal: Vector3<f64>,
}

/// The targets of a plate whose frame is `mcs_from_plate`: plane points evenly on a circle
/// of the set-up's radius, the first on +x, `IJK` the face normal; each hole on its wall
/// `hole_depth_mm` below the face, evenly from +x, `IJK` toward the hole's axis.
pub fn plate_targets(
    plate: Plate,
    mcs_from_plate: &Matrix4<f64>,
    setup: &ProbeSetup,
) -> PlateProgram {
    let (radius, marker) = match plate {
        Plate::Base => (setup.base_points_radius_mm, setup.base_marker_mm),
        Plate::Platform => (setup.platform_points_radius_mm, setup.platform_marker_mm),
    };
    let roles = plate.roles();
    let r = mcs_from_plate.fixed_view::<3, 3>(0, 0).into_owned();
    let normal = r.column(2).into_owned();
    let around = |k: usize, n: usize| {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        Vector3::new(a.cos(), a.sin(), 0.0)
    };
    let plane: Vec<Target> = (0..setup.points_per_plane)
        .map(|k| Target {
            role: roles[0],
            point: transform(mcs_from_plate, around(k, setup.points_per_plane) * radius),
            ijk: normal,
        })
        .collect();
    let hole_radius = 0.5 * setup.hole_diameter_mm;
    let hole = |role: Role, at: Vector3<f64>| -> Vec<Target> {
        (0..setup.points_per_circle)
            .map(|k| {
                let out = around(k, setup.points_per_circle);
                let local = at + out * hole_radius - Vector3::z() * setup.hole_depth_mm;
                Target {
                    role,
                    point: transform(mcs_from_plate, local),
                    ijk: -(r * out),
                }
            })
            .collect()
    };
    let marker_at = Vector3::new(0.0, marker, 0.0);
    let centre = hole(roles[1], Vector3::zeros());
    let marker_hole = hole(roles[2], marker_at);
    let above =
        |local: Vector3<f64>| transform(mcs_from_plate, local + Vector3::z() * setup.clearance_mm);
    let bottom =
        |local: Vector3<f64>| transform(mcs_from_plate, local - Vector3::z() * setup.hole_depth_mm);
    let first_plane = around(0, setup.points_per_plane) * radius;
    PlateProgram {
        plate,
        mcs_from_plate: *mcs_from_plate,
        features: [plane, centre, marker_hole],
        safe_points: [
            above(first_plane),
            above(Vector3::zeros()),
            above(marker_at),
        ],
        hole_bottoms: [bottom(Vector3::zeros()), bottom(marker_at)],
        normal,
    }
}

impl PlateProgram {
    /// Every point the probe is sent to for this plate, in machine coordinates, as
    /// `crate::measure` drives it: above each plane point, each touch's start (the approach
    /// distance along IJK) and target, above each hole and down to its bottom, then the park
    /// point.
    pub fn path(&self, setup: &ProbeSetup) -> Vec<Vector3<f64>> {
        let approach = setup.approach();
        let mut points: Vec<Vector3<f64>> = self
            .features
            .iter()
            .flatten()
            .flat_map(|t| [t.point, t.point + t.ijk * approach])
            .collect();
        points.extend(
            self.features[0]
                .iter()
                .map(|t| t.point + self.normal * setup.clearance_mm),
        );
        points.extend(self.safe_points);
        points.extend(self.hole_bottoms);
        points.extend(setup.park_mm);
        points
    }
}
