//! The probing program of a live measurement (docs/FORMATS.md, "Live measurement"): where
//! the robot stands in the machine and how its plates are probed ([`ProbeSetup`]), the probe
//! targets of a plate ([`plate_targets`]) and the features that the touched points give
//! ([`plate_features`]): plane points as they are, each hole's centre as the least-squares
//! circle of its wall points in the plate's plane, with its diameter checked against the
//! nominal one. The frames are then built as the CMM import builds them ([`super::measure_pose`]).
//!
//! No I/O and no protocol here: `crate::measure` drives a CMM with these targets.

use nalgebra::{Matrix3, Matrix4, Vector3};

use super::{Feature, FittedPlane, Geometry, Role, fit_plane};
use crate::model::Pose;

/// Where the robot stands in the machine and how the plates are probed. The defaults are
/// the simulator's: the robot on its side on an L-shaped fixture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProbeSetup {
    /// `mcs_from_base` (approximately: the base is probed and gives the real one).
    pub base_pose: Pose,
    /// Radius of the circle on which plane points are probed, on each plate (mm).
    pub base_points_radius_mm: f64,
    pub platform_points_radius_mm: f64,
    /// Distance of the marker hole from the centre hole, on +y of each plate (mm).
    pub base_marker_mm: f64,
    pub platform_marker_mm: f64,
    /// Nominal diameter of every hole (mm).
    pub hole_diameter_mm: f64,
    /// How far below the face the hole walls are probed (mm).
    pub hole_depth_mm: f64,
    pub points_per_plane: usize,
    pub points_per_circle: usize,
    /// How far moves between features retract along the face normal (mm).
    pub clearance_mm: f64,
    /// A server that reports the tip's centre instead of the touched surface (NIST's
    /// simulator, 3 mm) makes every hole this much smaller in radius; 0 for a server that
    /// corrects the tip radius, as the spec's servers do. Only the diameter check uses it.
    pub tip_radius_mm: f64,
    /// Speeds sent as `SetProp(Tool.GoToPar.Speed(..))` and `SetProp(Tool.PtMeasPar.Speed(..))`
    /// before the first move (mm/s); the server's own when not given.
    pub move_speed_mm_s: Option<f64>,
    pub probe_speed_mm_s: Option<f64>,
    /// Accelerations for the same (mm/s²).
    pub move_accel_mm_s2: Option<f64>,
    pub probe_accel_mm_s2: Option<f64>,
    /// How far from a target each touch starts and retracts to along IJK
    /// (`Tool.PtMeasPar.Approach` and `.Retract`, mm). A server's own default (NIST's is 10 mm)
    /// would start a touch in a 10 mm hole on its far wall; see [`ProbeSetup::approach`].
    pub approach_mm: Option<f64>,
    /// A point in machine coordinates (mm) the probe goes to after each plate, so it stands
    /// clear while the robot moves; without it the probe waits `clearance_mm` above the last hole.
    pub park_mm: Option<Vector3<f64>>,
    /// How far a touched point may lie from its target (mm) before the touch is taken for
    /// another surface's, or for a server's wild report; see [`ProbeSetup::point_tolerance`].
    pub point_tolerance_mm: Option<f64>,
    /// The largest flatness (the largest distance of a plane point from the fitted plane, mm)
    /// a plate may show before its probing is taken as failed.
    pub max_flatness_mm: f64,
    /// The CMM's work volume (machine coordinates, mm; the lower and the upper corner): no
    /// point outside it is sent, and a plan that would need one is refused before any move.
    pub work_volume_mm: Option<[Vector3<f64>; 2]>,
}

/// A hole whose measured diameter differs from the nominal one by more than this fraction
/// is not the hole the prediction points at (docs/FORMATS.md: "a diameter 10 % off").
pub const DIAMETER_TOLERANCE: f64 = 0.10;

/// The default of `max_flatness_mm`: a plate's face, lapped or ground, is flat to a few µm;
/// a tenth of a millimetre is a touch on something else.
pub const DEFAULT_MAX_FLATNESS_MM: f64 = 0.1;

impl Default for ProbeSetup {
    fn default() -> Self {
        Self {
            base_pose: Pose::new(420.0, 310.0, 180.0, std::f64::consts::FRAC_PI_2, 0.0, 0.35),
            base_points_radius_mm: 70.0,
            platform_points_radius_mm: 35.0,
            base_marker_mm: 50.0,
            platform_marker_mm: 25.0,
            hole_diameter_mm: 10.0,
            hole_depth_mm: 2.0,
            points_per_plane: 4,
            points_per_circle: 4,
            clearance_mm: 20.0,
            tip_radius_mm: 0.0,
            move_speed_mm_s: None,
            probe_speed_mm_s: None,
            move_accel_mm_s2: None,
            probe_accel_mm_s2: None,
            approach_mm: None,
            park_mm: None,
            point_tolerance_mm: None,
            max_flatness_mm: DEFAULT_MAX_FLATNESS_MM,
            work_volume_mm: None,
        }
    }
}

/// A set-up value that cannot be probed with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct SetupError {
    pub key: &'static str,
    pub message: String,
}

impl ProbeSetup {
    /// `mcs_from_base` as a matrix.
    pub fn mcs_from_base(&self) -> Matrix4<f64> {
        homogeneous(&self.base_pose.rotation(), &self.base_pose.position)
    }

    /// The approach and retract distance sent to the server (mm): `approach_mm`, or half the
    /// room between the tip and a hole's wall, so a touch in a hole starts and ends on the
    /// near side of its axis.
    pub fn approach(&self) -> f64 {
        self.approach_mm
            .unwrap_or((self.hole_diameter_mm / 2.0 - self.tip_radius_mm) / 2.0)
    }

    /// How far a touched point may lie from its target (mm): `point_tolerance_mm`, or the
    /// approach distance, the probe's travel before it reaches the target (a point farther
    /// than that is not the touch that was asked for).
    pub fn point_tolerance(&self) -> f64 {
        self.point_tolerance_mm.unwrap_or_else(|| self.approach())
    }

    /// Whether `p` (machine coordinates) lies in the work volume; everywhere without one.
    pub fn in_work_volume(&self, p: &Vector3<f64>) -> bool {
        self.work_volume_mm
            .is_none_or(|[lo, hi]| (0..3).all(|k| (lo[k]..=hi[k]).contains(&p[k])))
    }

    /// Checks what would make a program impossible or unsafe.
    pub fn validate(&self) -> Result<(), SetupError> {
        let err = |key: &'static str, message: String| Err(SetupError { key, message });
        for (key, v) in [
            ("base_points_radius_mm", self.base_points_radius_mm),
            ("platform_points_radius_mm", self.platform_points_radius_mm),
            ("base_marker_mm", self.base_marker_mm),
            ("platform_marker_mm", self.platform_marker_mm),
            ("hole_diameter_mm", self.hole_diameter_mm),
            ("hole_depth_mm", self.hole_depth_mm),
            ("clearance_mm", self.clearance_mm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return err(key, format!("expected a positive length in mm, found {v}"));
            }
        }
        if !(self.tip_radius_mm.is_finite() && self.tip_radius_mm >= 0.0) {
            return err(
                "tip_radius_mm",
                format!(
                    "expected 0 or a positive length in mm, found {}",
                    self.tip_radius_mm
                ),
            );
        }
        if 2.0 * self.tip_radius_mm >= self.hole_diameter_mm {
            return err(
                "tip_radius_mm",
                format!(
                    "a tip of radius {} mm does not fit a hole of {} mm",
                    self.tip_radius_mm, self.hole_diameter_mm
                ),
            );
        }
        for (key, v) in [
            ("move_speed_mm_s", self.move_speed_mm_s),
            ("probe_speed_mm_s", self.probe_speed_mm_s),
            ("move_accel_mm_s2", self.move_accel_mm_s2),
            ("probe_accel_mm_s2", self.probe_accel_mm_s2),
        ] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return err(key, format!("expected a positive number, found {v}"));
            }
        }
        if let Some(a) = self.approach_mm {
            let room = self.hole_diameter_mm / 2.0 - self.tip_radius_mm;
            if !(a.is_finite() && a > 0.0 && a < room) {
                return err(
                    "approach_mm",
                    format!(
                        "expected a length above 0 and below {room} mm (the hole's radius less the tip's), found {a}"
                    ),
                );
            }
        }
        if let Some(p) = self.park_mm.filter(|p| !p.iter().all(|x| x.is_finite())) {
            return err(
                "park_mm",
                format!("expected a point [x, y, z] in mm, found {p:?}"),
            );
        }
        if let Some(t) = self
            .point_tolerance_mm
            .filter(|t| !(t.is_finite() && *t > 0.0))
        {
            return err(
                "point_tolerance_mm",
                format!("expected a positive length in mm, found {t}"),
            );
        }
        if !(self.max_flatness_mm.is_finite() && self.max_flatness_mm > 0.0) {
            return err(
                "max_flatness_mm",
                format!(
                    "expected a positive length in mm, found {}",
                    self.max_flatness_mm
                ),
            );
        }
        if let Some([lo, hi]) = self.work_volume_mm {
            let finite = lo.iter().chain(hi.iter()).all(|x| x.is_finite());
            if !finite || (0..3).any(|k| lo[k] >= hi[k]) {
                return err(
                    "work_volume_mm",
                    format!(
                        "expected [[x, y, z], [x, y, z]] (mm): the lower corner below the upper \
                         on each axis, found [{}, {}, {}] to [{}, {}, {}]",
                        lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
                    ),
                );
            }
            if let Some(p) = self.park_mm.filter(|p| !self.in_work_volume(p)) {
                return err(
                    "park_mm",
                    format!(
                        "[{}, {}, {}] is outside the work volume (work_volume_mm)",
                        p.x, p.y, p.z
                    ),
                );
            }
        }
        if self.points_per_plane < 3 {
            return err(
                "points_per_plane",
                format!(
                    "a plane needs at least 3 points, found {}",
                    self.points_per_plane
                ),
            );
        }
        if self.points_per_circle < 3 {
            return err(
                "points_per_circle",
                format!(
                    "a circle needs at least 3 points, found {}",
                    self.points_per_circle
                ),
            );
        }
        if !self.base_pose.is_finite() {
            return err("base_pose", "expected six finite numbers".into());
        }
        let hole = 0.5 * self.hole_diameter_mm;
        for (key, points, marker) in [
            (
                "base_points_radius_mm",
                self.base_points_radius_mm,
                self.base_marker_mm,
            ),
            (
                "platform_points_radius_mm",
                self.platform_points_radius_mm,
                self.platform_marker_mm,
            ),
        ] {
            if points <= hole || (points - marker).abs() <= hole {
                return err(
                    key,
                    format!(
                        "plane points on a circle of {points} mm would fall into a hole \
                         (holes of {} mm at 0 and {marker} mm)",
                        self.hole_diameter_mm
                    ),
                );
            }
        }
        Ok(())
    }

    /// The expected diameter of a hole as this server reports it.
    pub fn reported_hole_diameter_mm(&self) -> f64 {
        self.hole_diameter_mm - 2.0 * self.tip_radius_mm
    }
}

pub(crate) fn homogeneous(r: &Matrix3<f64>, t: &Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(t);
    m
}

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

/// A hole's least-squares circle: centre (projected onto the plate's plane), diameter and
/// the largest distance of a wall point from the circle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedCircle {
    pub center: Vector3<f64>,
    pub diameter_mm: f64,
    pub roundness_mm: f64,
}

/// Why a plate's touched points give no features.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlateError {
    #[error(transparent)]
    Plane(#[from] super::FrameError),
    #[error("{role}: {found} wall point(s), a circle needs 3")]
    TooFewWallPoints { role: &'static str, found: usize },
    #[error("{role}: the wall points lie on no circle (collinear)")]
    DegenerateCircle { role: &'static str },
    #[error(
        "{role}: plane flatness {:.1} µm, above the set-up's limit of {:.1} µm (max_flatness_mm): a point is not on the face",
        flatness_mm * 1e3,
        limit_mm * 1e3
    )]
    Flatness {
        role: &'static str,
        flatness_mm: f64,
        limit_mm: f64,
    },
    #[error(
        "{role}: diameter {measured_mm:.3} mm, expected {expected_mm:.3} mm (more than {percent:.0} % off): not the hole the prediction points at"
    )]
    Diameter {
        role: &'static str,
        measured_mm: f64,
        expected_mm: f64,
        percent: f64,
    },
}

/// The least-squares circle (algebraic fit, then Gauss–Newton on the distances) of points
/// projected onto the plane.
pub fn fit_circle(
    role: Role,
    points: &[Vector3<f64>],
    plane: &FittedPlane,
) -> Result<FittedCircle, PlateError> {
    if points.len() < 3 {
        return Err(PlateError::TooFewWallPoints {
            role: role.name(),
            found: points.len(),
        });
    }
    let n = plane.normal.normalize();
    // An orthonormal basis of the plane.
    let seed = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = n.cross(&seed).normalize();
    let v = n.cross(&u);
    let origin = plane.point;
    let local: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            let d = p - origin;
            (d.dot(&u), d.dot(&v))
        })
        .collect();
    // Kåsa: x² + y² + D x + E y + F = 0, linear in D, E, F; shifted to the mean for
    // conditioning.
    let (mx, my) = local
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (mx / local.len() as f64, my / local.len() as f64);
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (x, y) in &local {
        let (x, y) = (x - mx, y - my);
        let row = Vector3::new(x, y, 1.0);
        ata += row * row.transpose();
        atb += row * -(x * x + y * y);
    }
    let sol = ata
        .lu()
        .solve(&atb)
        .filter(|s| s.iter().all(|x| x.is_finite()))
        .ok_or(PlateError::DegenerateCircle { role: role.name() })?;
    let (mut cx, mut cy) = (-0.5 * sol.x, -0.5 * sol.y);
    let r2 = cx * cx + cy * cy - sol.z;
    if r2.is_nan() || r2 <= 0.0 {
        return Err(PlateError::DegenerateCircle { role: role.name() });
    }
    let mut r = r2.sqrt();
    // Gauss–Newton on the geometric distances |p − c| − r.
    for _ in 0..20 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for (x, y) in &local {
            let (dx, dy) = (x - mx - cx, y - my - cy);
            let d = (dx * dx + dy * dy).sqrt().max(1e-12);
            let row = Vector3::new(-dx / d, -dy / d, -1.0);
            let res = d - r;
            jtj += row * row.transpose();
            jtr += row * res;
        }
        let Some(step) = jtj.lu().solve(&(-jtr)) else {
            break;
        };
        cx += step.x;
        cy += step.y;
        r += step.z;
        if step.norm() < 1e-13 {
            break;
        }
    }
    if !(r.is_finite() && r > 0.0) {
        return Err(PlateError::DegenerateCircle { role: role.name() });
    }
    let roundness_mm = local
        .iter()
        .map(|(x, y)| (((x - mx - cx).powi(2) + (y - my - cy).powi(2)).sqrt() - r).abs())
        .fold(0.0, f64::max);
    Ok(FittedCircle {
        center: origin + u * (cx + mx) + v * (cy + my),
        diameter_mm: 2.0 * r,
        roundness_mm,
    })
}

/// A plate's features from its touched points (in the program's order): the plane's points,
/// and each hole as a circle feature with the plane's normal and its diameter. The holes'
/// diameters are checked against the set-up's.
pub fn plate_features(
    program: &PlateProgram,
    touched: &[Vec<Vector3<f64>>; 3],
    pose: Option<&str>,
    setup: &ProbeSetup,
) -> Result<PlateResult, PlateError> {
    let roles = program.plate.roles();
    let source = |what: &str| match pose {
        Some(p) => format!("pose {p}, {what}"),
        None => format!("base, {what}"),
    };
    let plane_features: Vec<Feature> = touched[0]
        .iter()
        .enumerate()
        .map(|(i, p)| Feature {
            label: roles[0].name().into(),
            pose: pose.map(str::to_string),
            geometry: Geometry::Point(*p),
            source: source(&format!("{} point {}", roles[0].name(), i + 1)),
        })
        .collect();
    let refs: Vec<&Feature> = plane_features.iter().collect();
    let mut plane = fit_plane(roles[0], &refs)?;
    if plane.normal.dot(&program.normal) < 0.0 {
        plane.normal = -plane.normal;
    }
    if plane.flatness_max_mm > setup.max_flatness_mm {
        return Err(PlateError::Flatness {
            role: roles[0].name(),
            flatness_mm: plane.flatness_max_mm,
            limit_mm: setup.max_flatness_mm,
        });
    }
    let expected = setup.reported_hole_diameter_mm();
    let mut circles = Vec::with_capacity(2);
    for (k, role) in [roles[1], roles[2]].into_iter().enumerate() {
        let c = fit_circle(role, &touched[k + 1], &plane)?;
        let off = (c.diameter_mm - expected).abs() / expected;
        if off > DIAMETER_TOLERANCE {
            return Err(PlateError::Diameter {
                role: role.name(),
                measured_mm: c.diameter_mm,
                expected_mm: expected,
                percent: DIAMETER_TOLERANCE * 100.0,
            });
        }
        circles.push((role, c));
    }
    let mut features = plane_features;
    for (role, c) in &circles {
        features.push(Feature {
            label: role.name().into(),
            pose: pose.map(str::to_string),
            geometry: Geometry::Circle {
                center: c.center,
                normal: Some(plane.normal),
                diameter: Some(c.diameter_mm),
            },
            source: source(role.name()),
        });
    }
    Ok(PlateResult {
        features,
        plane,
        circles: [circles[0].1, circles[1].1],
    })
}

/// A plate's features and the fits they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct PlateResult {
    /// Plane points, then the centre and marker circles (the features CSV's rows).
    pub features: Vec<Feature>,
    pub plane: FittedPlane,
    /// Centre hole, marker hole.
    pub circles: [FittedCircle; 2],
}

#[cfg(test)]
mod tests {
    use super::*;

    fn touched_exactly(program: &PlateProgram, offset_along_ijk: f64) -> [Vec<Vector3<f64>>; 3] {
        program.features.clone().map(|f| {
            f.iter()
                .map(|t| t.point + t.ijk * offset_along_ijk)
                .collect()
        })
    }

    #[test]
    fn exact_touches_give_the_plate_frame_back() {
        let setup = ProbeSetup::default();
        setup.validate().unwrap();
        let m = setup.mcs_from_base();
        let program = plate_targets(Plate::Base, &m, &setup);
        assert_eq!(program.features[0].len(), 4);
        // The first plane point on +x of the plate.
        let x_axis = m.fixed_view::<3, 1>(0, 0).into_owned();
        let first = program.features[0][0].point - setup.base_pose.position;
        assert!((first - x_axis * 70.0).norm() < 1e-12);
        let result =
            plate_features(&program, &touched_exactly(&program, 0.0), None, &setup).unwrap();
        assert!((result.circles[0].diameter_mm - 10.0).abs() < 1e-9);
        assert!((result.circles[0].center - setup.base_pose.position).norm() < 1e-9);
        assert!(result.plane.flatness_max_mm < 1e-9);
        assert_eq!(result.features.len(), 6);
    }

    #[test]
    fn a_server_reporting_tip_centres_needs_the_tip_radius() {
        let mut setup = ProbeSetup::default();
        let program = plate_targets(Plate::Platform, &setup.mcs_from_base(), &setup);
        let touched = touched_exactly(&program, 3.0);
        let e = plate_features(&program, &touched, Some("7"), &setup).unwrap_err();
        assert!(
            matches!(e, PlateError::Diameter { measured_mm, .. } if (measured_mm - 4.0).abs() < 1e-9),
            "{e}"
        );
        setup.tip_radius_mm = 3.0;
        let r = plate_features(&program, &touched, Some("7"), &setup).unwrap();
        // The hole centres stay on the axis; the plane moves by the radius.
        let n = program.normal;
        assert!((r.circles[0].center - (setup.base_pose.position + n * 3.0)).norm() < 1e-9);
    }

    #[test]
    fn bad_set_ups_name_their_key() {
        let s = ProbeSetup {
            points_per_plane: 2,
            ..Default::default()
        };
        assert_eq!(s.validate().unwrap_err().key, "points_per_plane");
        let s = ProbeSetup {
            platform_points_radius_mm: 25.0,
            ..Default::default()
        };
        assert_eq!(s.validate().unwrap_err().key, "platform_points_radius_mm");
        let s = ProbeSetup {
            hole_depth_mm: -1.0,
            ..Default::default()
        };
        assert_eq!(s.validate().unwrap_err().key, "hole_depth_mm");
    }

    #[test]
    fn circle_fit_is_exact_on_a_circle_and_reports_roundness() {
        let plane = FittedPlane {
            point: Vector3::new(1.0, 2.0, 3.0),
            normal: Vector3::new(0.0, 0.0, 1.0),
            flatness_rms_mm: 0.0,
            flatness_max_mm: 0.0,
            points: 3,
        };
        let c = Vector3::new(5.0, -4.0, 3.0);
        let pts: Vec<_> = (0..5)
            .map(|k| {
                let a = 0.3 + k as f64;
                c + Vector3::new(a.cos(), a.sin(), 0.0) * 4.5 - Vector3::z() * 2.0
            })
            .collect();
        let f = fit_circle(Role::BaseCenter, &pts, &plane).unwrap();
        assert!((f.center - c).norm() < 1e-10);
        assert!((f.diameter_mm - 9.0).abs() < 1e-10);
        assert!(f.roundness_mm < 1e-10);
        let line: Vec<_> = (0..4).map(|k| Vector3::new(k as f64, 0.0, 3.0)).collect();
        assert!(fit_circle(Role::BaseCenter, &line, &plane).is_err());
    }
}
