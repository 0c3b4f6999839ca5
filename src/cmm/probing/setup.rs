//! [`ProbeSetup`]: where the robot stands in the machine and how its plates are probed (the
//! probe set-up TOML's values, `io::live` reads them), their defaults (the simulator's) and
//! their checks, each failure naming its key ([`SetupError`]).

use nalgebra::{Matrix4, Vector3};

use crate::cmm::homogeneous;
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
    /// Checks what would make a program impossible or unsafe, in the order a user reads the
    /// file's keys: the lengths, the optional values, then how the points lie.
    pub fn validate(&self) -> Result<(), SetupError> {
        self.check_lengths()?;
        self.check_options()?;
        self.check_layout()
    }

    /// The lengths every program needs, positive, and a tip that fits the holes.
    fn check_lengths(&self) -> Result<(), SetupError> {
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
        Ok(())
    }

    /// The values a set-up may leave out (speeds, approach, park point, point tolerance,
    /// work volume) and the flatness limit.
    fn check_options(&self) -> Result<(), SetupError> {
        let err = |key: &'static str, message: String| Err(SetupError { key, message });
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
        Ok(())
    }

    /// The points' counts, the base pose, and plane points clear of the holes.
    fn check_layout(&self) -> Result<(), SetupError> {
        let err = |key: &'static str, message: String| Err(SetupError { key, message });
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
