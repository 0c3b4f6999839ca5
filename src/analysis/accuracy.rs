//! Pose accuracy after ISO 9283 (docs/FORMATS.md, "Accuracy after deployment"): how far a
//! deployed robot lands from the poses it is commanded to. Rows of a measurement file are
//! grouped by their commanded pose (the six `cmd_*` values equal); per target, the
//! barycentre of the measured positions, `AP_P = |barycentre − commanded|` and per axis
//! `AP_x = x̄ − x_c` …; for a measured frame, per angle the mean measured angle minus the
//! commanded one; with three or more cycles the repeatability `RP = l̄ + 3·S_l` as
//! [`super::repeatability`] computes it.
//!
//! Accuracy is the other half of what a calibration promises: repeatability says how close
//! the robot comes back to where it was, accuracy how close it comes to where it was sent.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use nalgebra::Vector3;

use super::AnalysisError;
use super::repeatability::repeatability;
use crate::measurement::{MeasuredKind, PoseId};
use crate::model::Pose;

/// One measured row of a pose commanded as a target: what the robot was told and what the
/// instrument found.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandedMeasurement {
    pub id: PoseId,
    /// The commanded pose (`cmd_x … cmd_gamma`, mm and rad).
    pub commanded: Pose,
    /// The measured frame, its angles read as poses are (`R = Rz(γ) Ry(β) Rx(α)`); for a
    /// point measurement only the position (its angles are zero and unused).
    pub measured: Pose,
    pub kind: MeasuredKind,
    /// Line of the source file, for messages (0 when not from a file).
    pub line: usize,
}

/// The accuracy of one commanded target (mm, rad).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseAccuracy {
    /// The id of the target's first row.
    pub pose: PoseId,
    /// Line of that first row (0 when not from a file).
    pub line: usize,
    /// Rows measured at this target (cycles).
    pub n: usize,
    pub commanded: Pose,
    /// The barycentre of the measured positions.
    pub barycentre: Vector3<f64>,
    /// `AP_P = |barycentre − commanded position|`.
    pub ap_mm: f64,
    /// `[AP_x, AP_y, AP_z]`: the barycentre minus the commanded position.
    pub ap_axis_mm: [f64; 3],
    /// `[AP_a, AP_b, AP_c]`: mean measured α, β, γ minus the commanded ones, in (−π, π];
    /// none for a point measurement, which has no angles.
    pub ap_angle_rad: Option<[f64; 3]>,
    /// `RP = l̄ + 3·S_l` of the measured positions; none below three cycles, which ISO 9283
    /// repeatability cannot be computed from (`hexcal repeatability` refuses them).
    pub rp_mm: Option<f64>,
}

/// The accuracy of every target, in the order of their first rows, with mean and worst AP.
#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    pub poses: Vec<PoseAccuracy>,
    /// The mean of `ap_mm` over the targets (0 without targets).
    pub mean_ap_mm: f64,
    /// The largest `ap_mm` (0 without targets).
    pub worst_ap_mm: f64,
    /// How many rows the targets came from.
    pub rows: usize,
}

impl Accuracy {
    /// The target with the largest AP (the first of equals), if any.
    pub fn worst(&self) -> Option<&PoseAccuracy> {
        self.poses
            .iter()
            .fold(None, |best: Option<&PoseAccuracy>, p| match best {
                Some(b) if b.ap_mm >= p.ap_mm => Some(b),
                _ => Some(p),
            })
    }

    /// Whether the rows measured frames (angles) rather than points.
    pub fn has_angles(&self) -> bool {
        self.poses.iter().any(|p| p.ap_angle_rad.is_some())
    }
}

/// An angle in (−π, π]: a difference of angles is an error, not a number of turns, so a
/// measured γ of −π + ε against a commanded π − ε is 2ε off, not 2π − 2ε.
pub fn wrap_angle(a: f64) -> f64 {
    // rem_euclid gives [0, 2π) (2π itself by rounding for a tiny negative a: then 0).
    let t = a.rem_euclid(TAU);
    if t > PI { t - TAU } else { t }
}

/// The key two rows share when their commanded poses are equal: the bits of the six values,
/// −0 read as 0 (they compare equal as numbers, so they command the same pose).
fn key(p: &Pose) -> [u64; 6] {
    p.to_array().map(|v| (v + 0.0).to_bits())
}

/// ISO 9283 pose accuracy of every commanded target of `rows`: rows with equal commanded
/// poses are the cycles of one target, named by the id of its first row.
pub fn accuracy(rows: &[CommandedMeasurement]) -> Result<Accuracy, AnalysisError> {
    let mut order: Vec<Vec<&CommandedMeasurement>> = Vec::new();
    let mut index: HashMap<[u64; 6], usize> = HashMap::new();
    for r in rows {
        let k = *index.entry(key(&r.commanded)).or_insert_with(|| {
            order.push(Vec::new());
            order.len() - 1
        });
        order[k].push(r);
    }
    let poses = order
        .iter()
        .map(|group| target_accuracy(group))
        .collect::<Result<Vec<_>, _>>()?;
    let n = poses.len();
    let mean_ap_mm = if n == 0 {
        0.0
    } else {
        poses.iter().map(|p| p.ap_mm).sum::<f64>() / n as f64
    };
    let worst_ap_mm = poses.iter().map(|p| p.ap_mm).fold(0.0, f64::max);
    Ok(Accuracy {
        poses,
        mean_ap_mm,
        worst_ap_mm,
        rows: rows.len(),
    })
}

/// One target's accuracy from its rows (at least one, all commanding the same pose).
fn target_accuracy(group: &[&CommandedMeasurement]) -> Result<PoseAccuracy, AnalysisError> {
    let first = group[0];
    let n = group.len();
    let overflow = || AnalysisError::Overflow {
        pose: first.id.to_string(),
    };
    let positions: Vec<Vector3<f64>> = group.iter().map(|r| r.measured.position).collect();
    let barycentre = positions.iter().sum::<Vector3<f64>>() / n as f64;
    let ap = barycentre - first.commanded.position;
    let ap_mm = ap.norm();
    // Every row of a file is of one kind; a frame is needed in every row for an angle.
    let ap_angle_rad = group
        .iter()
        .all(|r| r.kind == MeasuredKind::Frame)
        .then(|| {
            std::array::from_fn(|k| {
                // The mean of the wrapped differences: the mean measured angle taken on the
                // branch nearest the commanded one, so a target at γ = π is not averaged to 0.
                let mean = group
                    .iter()
                    .map(|r| wrap_angle(r.measured.angles[k] - r.commanded.angles[k]))
                    .sum::<f64>()
                    / n as f64;
                wrap_angle(mean)
            })
        });
    let finite = ap_mm.is_finite()
        && ap.iter().all(|v| v.is_finite())
        && ap_angle_rad.is_none_or(|a| a.iter().all(|v| v.is_finite()));
    if !finite {
        return Err(overflow());
    }
    let rp_mm = if n >= 3 {
        Some(repeatability(Some(first.id.clone()), &positions)?.rp_mm)
    } else {
        None
    };
    Ok(PoseAccuracy {
        pose: first.id.clone(),
        line: first.line,
        n,
        commanded: first.commanded,
        barycentre,
        ap_mm,
        ap_axis_mm: [ap.x, ap.y, ap.z],
        ap_angle_rad,
        rp_mm,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(
        id: &str,
        cmd: [f64; 6],
        measured: [f64; 6],
        kind: MeasuredKind,
    ) -> CommandedMeasurement {
        CommandedMeasurement {
            id: PoseId::parse(id),
            commanded: Pose::from_array(cmd),
            measured: Pose::from_array(measured),
            kind,
            line: 0,
        }
    }

    fn close(a: f64, b: f64, what: &str) {
        assert!((a - b).abs() < 1e-12, "{what}: {a} against {b}");
    }

    const TARGET_A: [f64; 6] = [0.0, 0.0, 100.0, 0.0, 0.0, 0.0];
    const TARGET_B: [f64; 6] = [10.0, -5.0, 110.0, 0.01, -0.02, 0.03];

    /// Target A cycled three times (interleaved with B), B measured once.
    fn two_targets(kind: MeasuredKind) -> Vec<CommandedMeasurement> {
        vec![
            row("1", TARGET_A, [0.0, 0.0, 100.0, 0.001, 0.0, 0.0], kind),
            row(
                "2",
                TARGET_B,
                [10.003, -5.004, 110.0, 0.011, -0.02, 0.027],
                kind,
            ),
            row("3", TARGET_A, [0.0, 0.0, 101.0, 0.002, 0.0, -0.003], kind),
            row("4", TARGET_A, [0.0, 0.0, 105.0, 0.003, 0.0, 0.0], kind),
        ]
    }

    #[test]
    fn two_targets_by_hand() {
        let a = accuracy(&two_targets(MeasuredKind::Frame)).unwrap();
        assert_eq!(a.rows, 4);
        assert_eq!(a.poses.len(), 2);
        // Target A: z = 100, 101, 105, barycentre (0, 0, 102): AP = 2, along z.
        let t = &a.poses[0];
        assert_eq!(t.pose, PoseId::parse("1"));
        assert_eq!(t.n, 3);
        assert_eq!(t.barycentre, Vector3::new(0.0, 0.0, 102.0));
        close(t.ap_mm, 2.0, "AP of A");
        assert_eq!(t.ap_axis_mm, [0.0, 0.0, 2.0]);
        // α 0.001, 0.002, 0.003: mean 0.002; γ 0, −0.003, 0: mean −0.001.
        let ang = t.ap_angle_rad.unwrap();
        close(ang[0], 0.002, "AP a of A");
        close(ang[1], 0.0, "AP b of A");
        close(ang[2], -0.001, "AP c of A");
        // Distances from the barycentre 2, 1, 3: l̄ = 2, S_l = 1, RP = 5.
        close(t.rp_mm.unwrap(), 5.0, "RP of A");
        // Target B once: (0.003, −0.004, 0) off, AP = 0.005; no RP.
        let t = &a.poses[1];
        assert_eq!(t.pose, PoseId::parse("2"));
        assert_eq!(t.n, 1);
        close(t.ap_mm, 0.005, "AP of B");
        close(t.ap_axis_mm[0], 0.003, "AP x of B");
        close(t.ap_axis_mm[1], -0.004, "AP y of B");
        assert_eq!(t.ap_axis_mm[2], 0.0);
        let ang = t.ap_angle_rad.unwrap();
        close(ang[0], 0.001, "AP a of B");
        close(ang[1], 0.0, "AP b of B");
        close(ang[2], -0.003, "AP c of B");
        assert_eq!(t.rp_mm, None);
        close(a.mean_ap_mm, (2.0 + 0.005) / 2.0, "mean AP");
        assert_eq!(a.worst_ap_mm, 2.0);
        assert_eq!(a.worst().map(|p| p.pose.to_string()), Some("1".into()));
    }

    #[test]
    fn points_have_no_angles() {
        let a = accuracy(&two_targets(MeasuredKind::Point)).unwrap();
        assert!(!a.has_angles());
        assert!(a.poses.iter().all(|p| p.ap_angle_rad.is_none()));
        close(a.poses[0].ap_mm, 2.0, "AP of A");
    }

    #[test]
    fn two_cycles_have_no_rp_and_minus_zero_commands_the_same_pose() {
        let mut b = TARGET_A;
        b[3] = -0.0;
        let rows = [
            row(
                "a",
                TARGET_A,
                [1.0, 0.0, 100.0, 0.0, 0.0, 0.0],
                MeasuredKind::Point,
            ),
            row(
                "b",
                b,
                [0.0, 3.0, 100.0, 0.0, 0.0, 0.0],
                MeasuredKind::Point,
            ),
        ];
        let a = accuracy(&rows).unwrap();
        assert_eq!(a.poses.len(), 1);
        assert_eq!(a.poses[0].n, 2);
        // Barycentre (0.5, 1.5, 100): AP = √(0.25 + 2.25).
        close(a.poses[0].ap_mm, 2.5f64.sqrt(), "AP");
        assert_eq!(a.poses[0].rp_mm, None);
    }

    #[test]
    fn angle_errors_wrap_across_pi() {
        assert_eq!(wrap_angle(PI), PI);
        close(wrap_angle(-PI), PI, "−π");
        close(wrap_angle(3.0 * PI / 2.0), -PI / 2.0, "3π/2");
        close(wrap_angle(-1e-3), -1e-3, "small negative");
        close(wrap_angle(TAU + 1e-3), 1e-3, "a turn and a bit");
        // Commanded γ = π − 0.001; measured −π + 0.001 and π − 0.002: errors +0.002 and
        // −0.001, mean +0.0005 (the plain mean of the angles would be 0.5 rad off π).
        let cmd = [0.0, 0.0, 100.0, 0.0, 0.0, PI - 0.001];
        let rows = [
            row(
                "1",
                cmd,
                [0.0, 0.0, 100.0, 0.0, 0.0, -PI + 0.001],
                MeasuredKind::Frame,
            ),
            row(
                "2",
                cmd,
                [0.0, 0.0, 100.0, 0.0, 0.0, PI - 0.002],
                MeasuredKind::Frame,
            ),
        ];
        let a = accuracy(&rows).unwrap();
        let c = a.poses[0].ap_angle_rad.unwrap()[2];
        assert!((c - 0.0005).abs() < 1e-9, "AP c {c}");
    }

    #[test]
    fn overflowing_coordinates_name_the_pose() {
        let rows = [
            row(
                "7",
                TARGET_A,
                [1e308, 0.0, 0.0, 0.0, 0.0, 0.0],
                MeasuredKind::Point,
            ),
            row(
                "8",
                TARGET_A,
                [1e308, 0.0, 0.0, 0.0, 0.0, 0.0],
                MeasuredKind::Point,
            ),
        ];
        assert_eq!(
            accuracy(&rows).unwrap_err(),
            AnalysisError::Overflow { pose: "7".into() }
        );
    }

    #[test]
    fn no_rows_no_targets() {
        let a = accuracy(&[]).unwrap();
        assert!(a.poses.is_empty() && a.worst().is_none());
        assert_eq!((a.mean_ap_mm, a.worst_ap_mm), (0.0, 0.0));
    }
}
