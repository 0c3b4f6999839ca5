//! Frames from probed CMM features (docs/MODEL.md, "Measuring a pose on a CMM"; docs/FORMATS.md,
//! "CMM features"). No I/O: parsers in `io` turn exports into [`Feature`]s, this module turns
//! features into the platform frame in the base frame, with the checks a metrologist looks
//! at (flatness, hole-to-plane distance, marker distance, base drift).
//!
//! On each plate: a plane (≥ 3 probed points, fitted by SVD, or one fitted plane given as
//! point + normal), a centre hole (origin, projected onto the plane) and a marker hole (the
//! y direction, projected into the plane); z is the plane normal and x = y × z. The base
//! normal is oriented toward the platform and the platform normal to agree with it.
//! `base_from_platform = mcs_from_base⁻¹ · mcs_from_platform`.

pub mod assemble;
pub mod probing;
pub mod roles;

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::measurement::PoseId;
use crate::model::Pose;

/// The six roles of docs/FORMATS.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Role {
    BasePlane,
    BaseCenter,
    BaseMarker,
    PlatformPlane,
    PlatformCenter,
    PlatformMarker,
}

impl Role {
    pub const ALL: [Role; 6] = [
        Role::BasePlane,
        Role::BaseCenter,
        Role::BaseMarker,
        Role::PlatformPlane,
        Role::PlatformCenter,
        Role::PlatformMarker,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            Role::BasePlane => "base_plane",
            Role::BaseCenter => "base_center",
            Role::BaseMarker => "base_marker",
            Role::PlatformPlane => "platform_plane",
            Role::PlatformCenter => "platform_center",
            Role::PlatformMarker => "platform_marker",
        }
    }

    pub fn parse(s: &str) -> Option<Role> {
        Role::ALL.into_iter().find(|r| r.name() == s)
    }

    pub fn is_base(&self) -> bool {
        matches!(self, Role::BasePlane | Role::BaseCenter | Role::BaseMarker)
    }

    pub fn is_plane(&self) -> bool {
        matches!(self, Role::BasePlane | Role::PlatformPlane)
    }
}

/// What a probed feature is, in machine coordinates (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// A probed point.
    Point(Vector3<f64>),
    /// A fitted plane: a point on it and its normal.
    Plane {
        point: Vector3<f64>,
        normal: Vector3<f64>,
    },
    /// A hole or boss: its centre, axis and diameter where known.
    Circle {
        center: Vector3<f64>,
        normal: Option<Vector3<f64>>,
        diameter: Option<f64>,
    },
}

impl Geometry {
    /// The feature's location: the point, the plane's point, the circle's centre.
    pub fn location(&self) -> Vector3<f64> {
        match self {
            Geometry::Point(p) => *p,
            Geometry::Plane { point, .. } => *point,
            Geometry::Circle { center, .. } => *center,
        }
    }
}

/// One probed feature as read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Feature {
    /// The label the CMM program gave it (or the role name in a features CSV).
    pub label: String,
    /// The pose it belongs to, when the file says (features CSV `pose` column; `None` for
    /// base features).
    pub pose: Option<String>,
    pub geometry: Geometry,
    /// Where it came from, for messages: "file:line".
    pub source: String,
}

/// Why a frame could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error(
        "{role}: a plane needs at least 3 points or one fitted plane, found {found} point(s) ({sources})"
    )]
    TooFewPlanePoints {
        role: &'static str,
        found: usize,
        sources: String,
    },
    #[error("{role}: the points are collinear or coincident, they define no plane ({sources})")]
    DegeneratePlane { role: &'static str, sources: String },
    #[error("{role}: the normal is not a direction (zero length) ({at})")]
    BadNormal { role: &'static str, at: String },
    #[error(
        "{role} lies {distance_mm:.3} mm from its plane (more than {limit_mm} mm): is it a hole in that plate? ({at})"
    )]
    HoleOffPlane {
        role: &'static str,
        distance_mm: f64,
        limit_mm: f64,
        at: String,
    },
    #[error(
        "the marker hole coincides with the centre hole after projection: no y direction ({at})"
    )]
    MarkerAtCenter { at: String },
}

/// A plane fitted to probed points, with its flatness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedPlane {
    pub point: Vector3<f64>,
    /// Unit normal (orientation not yet decided).
    pub normal: Vector3<f64>,
    /// Rms and largest distance of the points from the plane (mm); 0 for a given plane.
    pub flatness_rms_mm: f64,
    pub flatness_max_mm: f64,
    pub points: usize,
}

impl FittedPlane {
    /// A plate's flatness as every front end says it (live base and poses, the CLI, the
    /// window, the import wizard): the largest distance of a point from the plane, which the
    /// set-up's `max_flatness_mm` limits, in µm to a tenth.
    pub fn describe(&self) -> String {
        format!("plane flatness {:.1} µm", self.flatness_max_mm * 1e3)
    }
}

fn sources(features: &[&Feature]) -> String {
    features
        .iter()
        .map(|f| f.source.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Fits the plane of `role` from its features: ≥ 3 points by SVD, or one fitted plane. A
/// file that gives both (a QIF plane: its probed points and its own fit) is fitted from the
/// points.
pub fn fit_plane(role: Role, features: &[&Feature]) -> Result<FittedPlane, FrameError> {
    let name = role.name();
    let probed: Vec<&Feature> = features
        .iter()
        .copied()
        .filter(|f| !matches!(f.geometry, Geometry::Plane { .. }))
        .collect();
    let features: &[&Feature] = if probed.len() >= 3 && probed.len() < features.len() {
        &probed
    } else {
        features
    };
    if let [f] = features
        && let Geometry::Plane { point, normal } = f.geometry
    {
        let n = normal.norm();
        if !(n > 1e-12 && n.is_finite()) {
            return Err(FrameError::BadNormal {
                role: name,
                at: f.source.clone(),
            });
        }
        return Ok(FittedPlane {
            point,
            normal: normal / n,
            flatness_rms_mm: 0.0,
            flatness_max_mm: 0.0,
            points: 1,
        });
    }
    let pts: Vec<Vector3<f64>> = features.iter().map(|f| f.geometry.location()).collect();
    if pts.len() < 3 {
        return Err(FrameError::TooFewPlanePoints {
            role: name,
            found: pts.len(),
            sources: sources(features),
        });
    }
    let centroid = pts.iter().sum::<Vector3<f64>>() / pts.len() as f64;
    let mut scatter = Matrix3::zeros();
    for p in &pts {
        let d = p - centroid;
        scatter += d * d.transpose();
    }
    // The normal is the direction of least spread: the eigenvector of the smallest
    // eigenvalue of the scatter matrix (the last right singular vector of the points).
    let eig = scatter.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let (l0, l1, l2) = (
        eig.eigenvalues[order[0]],
        eig.eigenvalues[order[1]],
        eig.eigenvalues[order[2]],
    );
    let spread = l2.max(0.0).sqrt();
    // Collinear or coincident points: the second direction has no spread either.
    if !(spread > 1e-9 && l1.max(0.0).sqrt() > 1e-6 * spread.max(1.0)) {
        return Err(FrameError::DegeneratePlane {
            role: name,
            sources: sources(features),
        });
    }
    let _ = l0;
    let normal = eig.eigenvectors.column(order[0]).normalize();
    let distances: Vec<f64> = pts.iter().map(|p| (p - centroid).dot(&normal)).collect();
    let rms = (distances.iter().map(|d| d * d).sum::<f64>() / distances.len() as f64).sqrt();
    let max = distances.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    Ok(FittedPlane {
        point: centroid,
        normal,
        flatness_rms_mm: rms,
        flatness_max_mm: max,
        points: pts.len(),
    })
}

/// Largest distance (mm) a hole centre may lie from its plate's plane.
pub const HOLE_PLANE_LIMIT_MM: f64 = 2.0;

/// A plate's frame in machine coordinates, and what went into it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateFrame {
    /// `mcs_from_plate`: columns x, y, z axes and the origin.
    pub mcs_from_plate: Matrix4<f64>,
    pub plane: FittedPlane,
    /// Distance of the centre and marker holes from the plane (mm, signed along the normal).
    pub center_offset_mm: f64,
    pub marker_offset_mm: f64,
    /// Distance from the centre to the marker hole in the plane (mm).
    pub marker_distance_mm: f64,
}

impl PlateFrame {
    pub fn origin(&self) -> Vector3<f64> {
        self.mcs_from_plate.fixed_view::<3, 1>(0, 3).into_owned()
    }

    pub fn rotation(&self) -> Matrix3<f64> {
        self.mcs_from_plate.fixed_view::<3, 3>(0, 0).into_owned()
    }

    pub fn normal(&self) -> Vector3<f64> {
        self.rotation().column(2).into_owned()
    }
}

pub(crate) fn homogeneous(r: &Matrix3<f64>, t: &Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(t);
    m
}

/// Builds a plate's frame from its plane, centre hole and marker hole. `up` orients the
/// normal (it must have a positive component along it).
pub fn plate_frame(
    plane_role: Role,
    plane: FittedPlane,
    center: &Feature,
    marker: &Feature,
    up: &Vector3<f64>,
) -> Result<PlateFrame, FrameError> {
    let n = if plane.normal.dot(up) < 0.0 {
        -plane.normal
    } else {
        plane.normal
    };
    let (center_role, marker_role) = if plane_role == Role::BasePlane {
        (Role::BaseCenter, Role::BaseMarker)
    } else {
        (Role::PlatformCenter, Role::PlatformMarker)
    };
    let project = |f: &Feature, role: Role| -> Result<(Vector3<f64>, f64), FrameError> {
        let p = f.geometry.location();
        let d = (p - plane.point).dot(&n);
        if d.abs() > HOLE_PLANE_LIMIT_MM {
            return Err(FrameError::HoleOffPlane {
                role: role.name(),
                distance_mm: d.abs(),
                limit_mm: HOLE_PLANE_LIMIT_MM,
                at: f.source.clone(),
            });
        }
        Ok((p - n * d, d))
    };
    let (origin, center_offset_mm) = project(center, center_role)?;
    let (m, marker_offset_mm) = project(marker, marker_role)?;
    let toward = m - origin;
    let marker_distance_mm = toward.norm();
    if marker_distance_mm < 1e-6 {
        return Err(FrameError::MarkerAtCenter {
            at: marker.source.clone(),
        });
    }
    let y = toward / marker_distance_mm;
    let x = y.cross(&n);
    let r = Matrix3::from_columns(&[x, y, n]);
    Ok(PlateFrame {
        mcs_from_plate: homogeneous(&r, &origin),
        plane: FittedPlane { normal: n, ..plane },
        center_offset_mm,
        marker_offset_mm,
        marker_distance_mm,
    })
}

/// The features of one plate, by role.
#[derive(Debug, Clone, Copy)]
pub struct PlateFeatures<'a> {
    pub plane: &'a [&'a Feature],
    pub center: &'a Feature,
    pub marker: &'a Feature,
}

/// The platform pose in the base frame, and both plate frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasuredPose {
    pub base: PlateFrame,
    pub platform: PlateFrame,
    /// `base_from_platform`.
    pub pose: Pose,
    /// Whether the base was probed again for this pose (then its drift is checked).
    pub base_per_pose: bool,
}

/// Builds `base_from_platform` from the base and platform features of one pose.
pub fn measure_pose(
    base: PlateFeatures<'_>,
    platform: PlateFeatures<'_>,
) -> Result<MeasuredPose, FrameError> {
    let base_plane = fit_plane(Role::BasePlane, base.plane)?;
    let platform_plane = fit_plane(Role::PlatformPlane, platform.plane)?;
    // The base normal points toward the platform; the platform normal agrees with it.
    let toward_platform = platform_plane.point - base_plane.point;
    let base_frame = plate_frame(
        Role::BasePlane,
        base_plane,
        base.center,
        base.marker,
        &toward_platform,
    )?;
    let platform_frame = plate_frame(
        Role::PlatformPlane,
        platform_plane,
        platform.center,
        platform.marker,
        &base_frame.normal(),
    )?;
    let pose = base_from_platform(&base_frame.mcs_from_plate, &platform_frame.mcs_from_plate);
    Ok(MeasuredPose {
        base: base_frame,
        platform: platform_frame,
        pose,
        base_per_pose: false,
    })
}

/// `base_from_platform = mcs_from_base⁻¹ · mcs_from_platform`, as a pose.
pub fn base_from_platform(mcs_from_base: &Matrix4<f64>, mcs_from_platform: &Matrix4<f64>) -> Pose {
    let rb = mcs_from_base.fixed_view::<3, 3>(0, 0).into_owned();
    let tb = mcs_from_base.fixed_view::<3, 1>(0, 3).into_owned();
    let rp = mcs_from_platform.fixed_view::<3, 3>(0, 0).into_owned();
    let tp = mcs_from_platform.fixed_view::<3, 1>(0, 3).into_owned();
    // The inverse of a rigid transform is its transpose and a rotated translation.
    let r = rb.transpose() * rp;
    let t = rb.transpose() * (tp - tb);
    Pose::from_position_rotation(t, &r)
}

/// Per-pose quality checks, in mm.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseChecks {
    pub pose: PoseId,
    pub platform_flatness_rms_mm: f64,
    pub platform_flatness_max_mm: f64,
    pub platform_center_offset_mm: f64,
    pub platform_marker_offset_mm: f64,
    pub marker_distance_mm: f64,
    /// Marker distance minus the median over the poses.
    pub marker_distance_deviation_mm: f64,
    /// Movement of the base frame origin from the first pose's (when base features repeat).
    pub base_drift_mm: Option<f64>,
    /// Reasons the pose is flagged; empty when it passes.
    pub flags: Vec<String>,
}

/// Limits of the checks (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckLimits {
    pub flatness_mm: f64,
    pub hole_offset_mm: f64,
    pub marker_deviation_mm: f64,
    pub base_drift_mm: f64,
}

impl Default for CheckLimits {
    /// Limits that a machined plate on a 0.6 µm CMM passes with margin.
    fn default() -> Self {
        Self {
            flatness_mm: 0.02,
            hole_offset_mm: 0.5,
            marker_deviation_mm: 0.05,
            base_drift_mm: 0.01,
        }
    }
}

/// Checks every pose against the others and the limits.
pub fn check_poses(poses: &[(PoseId, MeasuredPose)], limits: &CheckLimits) -> Vec<PoseChecks> {
    let mut distances: Vec<f64> = poses
        .iter()
        .map(|(_, m)| m.platform.marker_distance_mm)
        .collect();
    distances.sort_by(f64::total_cmp);
    let median = if distances.is_empty() {
        0.0
    } else if distances.len() % 2 == 1 {
        distances[distances.len() / 2]
    } else {
        0.5 * (distances[distances.len() / 2 - 1] + distances[distances.len() / 2])
    };
    let first_base = poses
        .iter()
        .find(|(_, m)| m.base_per_pose)
        .map(|(_, m)| m.base.origin());
    poses
        .iter()
        .map(|(id, m)| {
            let p = &m.platform;
            let drift = first_base
                .filter(|_| m.base_per_pose)
                .map(|b| (m.base.origin() - b).norm());
            let deviation = p.marker_distance_mm - median;
            let mut flags = Vec::new();
            if p.plane.flatness_max_mm > limits.flatness_mm {
                flags.push(format!(
                    "platform plane flatness {:.4} mm exceeds {} mm",
                    p.plane.flatness_max_mm, limits.flatness_mm
                ));
            }
            for (what, off) in [
                ("centre hole", p.center_offset_mm),
                ("marker hole", p.marker_offset_mm),
            ] {
                if off.abs() > limits.hole_offset_mm {
                    flags.push(format!(
                        "{what} lies {:.4} mm from the platform plane (limit {} mm)",
                        off.abs(),
                        limits.hole_offset_mm
                    ));
                }
            }
            if deviation.abs() > limits.marker_deviation_mm {
                flags.push(format!(
                    "marker-to-centre distance {:.4} mm is {:+.4} mm from the median",
                    p.marker_distance_mm, deviation
                ));
            }
            if let Some(d) = drift
                && d > limits.base_drift_mm
            {
                flags.push(format!(
                    "the base frame moved {d:.4} mm since the first pose (limit {} mm)",
                    limits.base_drift_mm
                ));
            }
            PoseChecks {
                pose: id.clone(),
                platform_flatness_rms_mm: p.plane.flatness_rms_mm,
                platform_flatness_max_mm: p.plane.flatness_max_mm,
                platform_center_offset_mm: p.center_offset_mm,
                platform_marker_offset_mm: p.marker_offset_mm,
                marker_distance_mm: p.marker_distance_mm,
                marker_distance_deviation_mm: deviation,
                base_drift_mm: drift,
                flags,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;

    fn point(label: &str, p: Vector3<f64>) -> Feature {
        Feature {
            label: label.into(),
            pose: None,
            geometry: Geometry::Point(p),
            source: format!("test:{label}"),
        }
    }

    fn hole(label: &str, p: Vector3<f64>) -> Feature {
        Feature {
            label: label.into(),
            pose: None,
            geometry: Geometry::Circle {
                center: p,
                normal: None,
                diameter: Some(4.0),
            },
            source: format!("test:{label}"),
        }
    }

    /// Features of a plate whose frame is `mcs_from_plate`.
    fn plate(mcs: &Matrix4<f64>, prefix: &str) -> Vec<Feature> {
        let at = |x: f64, y: f64| (mcs * nalgebra::Vector4::new(x, y, 0.0, 1.0)).xyz();
        vec![
            point(&format!("{prefix}p1"), at(30.0, 0.0)),
            point(&format!("{prefix}p2"), at(-15.0, 26.0)),
            point(&format!("{prefix}p3"), at(-15.0, -26.0)),
            point(&format!("{prefix}p4"), at(10.0, 10.0)),
            hole(&format!("{prefix}c"), at(0.0, 0.0)),
            hole(&format!("{prefix}m"), at(0.0, 20.0)),
        ]
    }

    #[test]
    fn frames_recover_the_platform_pose_in_any_machine_placement() {
        let truth = Pose::new(3.0, -2.0, 101.0, 0.05, -0.03, 0.2);
        // The robot on its side: base z along the machine's −y, somewhere on the table.
        let mcs_from_base = homogeneous(
            Rotation3::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.1, 0.3).matrix(),
            &Vector3::new(400.0, 250.0, 120.0),
        );
        let base_from_platform = homogeneous(&truth.rotation(), &truth.position);
        let mcs_from_platform = mcs_from_base * base_from_platform;
        let b = plate(&mcs_from_base, "b");
        let p = plate(&mcs_from_platform, "p");
        let bp: Vec<&Feature> = b[..4].iter().collect();
        let pp: Vec<&Feature> = p[..4].iter().collect();
        let m = measure_pose(
            PlateFeatures {
                plane: &bp,
                center: &b[4],
                marker: &b[5],
            },
            PlateFeatures {
                plane: &pp,
                center: &p[4],
                marker: &p[5],
            },
        )
        .unwrap();
        assert_relative_eq!(m.pose.position, truth.position, epsilon = 1e-9);
        assert_relative_eq!(m.pose.angles, truth.angles, epsilon = 1e-12);
        assert!(m.platform.plane.flatness_max_mm < 1e-9);
        assert_relative_eq!(m.platform.marker_distance_mm, 20.0, epsilon = 1e-9);
    }

    #[test]
    fn degenerate_planes_are_refused() {
        let line: Vec<Feature> = (0..4)
            .map(|i| point("l", Vector3::new(i as f64, 2.0 * i as f64, 0.0)))
            .collect();
        let refs: Vec<&Feature> = line.iter().collect();
        assert!(matches!(
            fit_plane(Role::BasePlane, &refs),
            Err(FrameError::DegeneratePlane { .. })
        ));
        let same: Vec<Feature> = (0..3)
            .map(|_| point("s", Vector3::new(1.0, 1.0, 1.0)))
            .collect();
        let refs: Vec<&Feature> = same.iter().collect();
        assert!(fit_plane(Role::BasePlane, &refs).is_err());
        let two: Vec<&Feature> = line.iter().take(2).collect();
        assert!(matches!(
            fit_plane(Role::PlatformPlane, &two),
            Err(FrameError::TooFewPlanePoints { found: 2, .. })
        ));
    }

    #[test]
    fn flatness_is_the_points_distance_from_the_fit() {
        let pts = [
            Vector3::new(0.0, 0.0, 0.001),
            Vector3::new(10.0, 0.0, -0.001),
            Vector3::new(10.0, 10.0, 0.001),
            Vector3::new(0.0, 10.0, -0.001),
        ];
        let f: Vec<Feature> = pts.iter().map(|p| point("q", *p)).collect();
        let refs: Vec<&Feature> = f.iter().collect();
        let plane = fit_plane(Role::BasePlane, &refs).unwrap();
        assert_relative_eq!(plane.flatness_rms_mm, 0.001, epsilon = 1e-9);
        assert_relative_eq!(plane.flatness_max_mm, 0.001, epsilon = 1e-9);
        assert_relative_eq!(plane.normal.z.abs(), 1.0, epsilon = 1e-9);
    }
}
