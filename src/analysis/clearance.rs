//! How the legs' clearance reaches the platform (docs/MODEL.md, "Published results"; Sec. 4 of
//! the paper). Each leg's length lies anywhere in a band of width `δ_i = ΔB_i + 2ΔU_i`
//! (ball-screw backlash plus the two joints); to first order the platform error is
//! `δX = J⁻¹ δl` (Eq. 4–5), so the worst case per axis is `Σ_j |J⁻¹_kj| δ_j/2`, the worst
//! position over the 64 corners of the band box is found by enumeration, and a Monte Carlo
//! draw shows the distribution inside the bounds. The leg's angle φ to the platform plane
//! gives the vertical part `δ_i |sin φ_i|` of Sec. 4.2. Over the workspace, worst-case maps
//! on slices are computed on all cores with progress and cancel.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use nalgebra::{Matrix6, Vector3, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::AnalysisError;
use crate::model::{LEGS, Pose, Robot};

/// Backlash and joint clearance of each leg (mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClearanceModel {
    /// `ΔB_i`: the ball screw's backlash.
    pub backlash_mm: [f64; LEGS],
    /// `ΔU_i`: the clearance of one spherical joint (each leg has two).
    pub joint_clearance_mm: [f64; LEGS],
}

/// The paper's ball-screw backlash ΔB per leg (mm).
pub const PAPER_BACKLASH_MM: f64 = 0.003;
/// The paper's range of one spherical joint's clearance ΔU (mm): 2.65–3.45 µm.
pub const PAPER_JOINT_CLEARANCE_MM: (f64, f64) = (0.00265, 0.00345);

impl Default for ClearanceModel {
    /// The paper's figures: its backlash and the upper end of its joint clearance, which
    /// gives δ = 9.9 µm.
    fn default() -> Self {
        Self::uniform(PAPER_BACKLASH_MM, PAPER_JOINT_CLEARANCE_MM.1)
    }
}

impl ClearanceModel {
    pub fn uniform(backlash_mm: f64, joint_clearance_mm: f64) -> Self {
        Self {
            backlash_mm: [backlash_mm; LEGS],
            joint_clearance_mm: [joint_clearance_mm; LEGS],
        }
    }

    /// `δ_i = ΔB_i + 2ΔU_i`, the full band of each leg's length.
    pub fn leg_clearance(&self) -> [f64; LEGS] {
        std::array::from_fn(|i| self.backlash_mm[i] + 2.0 * self.joint_clearance_mm[i])
    }

    /// Refuses negative or non-finite sizes, naming the leg.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        for i in 0..LEGS {
            for (what, v) in [
                ("backlash", self.backlash_mm[i]),
                ("joint clearance", self.joint_clearance_mm[i]),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(AnalysisError::Negative {
                        what: format!("{what} of leg {}", i + 1),
                        value: v,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The clearance analysis at one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceAtPose {
    pub pose: Pose,
    pub leg_clearance_mm: [f64; LEGS],
    /// `J⁻¹`: platform `[δp; δω]` per unit leg-length change.
    pub jacobian_inverse: Matrix6<f64>,
    /// `Σ_j |J⁻¹_kj| δ_j/2` for k = x, y, z (mm).
    pub worst_case_axis_mm: [f64; 3],
    /// The same for the rotation rows: small rotations about x, y, z (rad).
    pub worst_case_angle_rad: [f64; 3],
    /// The largest |δp| over the 64 corners of the band box, and that corner (signs of δl).
    pub worst_case_position_mm: f64,
    pub worst_corner: [i8; LEGS],
    /// φ_i: the angle of leg i against the platform plane (rad).
    pub leg_angles_rad: [f64; LEGS],
    /// `δ_i |sin φ_i|` (mm).
    pub vertical_mm: [f64; LEGS],
}

/// Beyond this gain (mm of platform per mm of leg, or rad per mm) a pose counts as singular:
/// the clearance analysis there would report a number, but not one to build on.
pub const SINGULAR_GAIN: f64 = 1e6;

/// `J⁻¹` at `pose`, or `None` at or near a singularity.
pub fn jacobian_inverse(robot: &Robot, pose: &Pose) -> Option<Matrix6<f64>> {
    robot
        .jacobian(pose)
        .try_inverse()
        .filter(|m| m.iter().all(|v| v.is_finite()) && m.amax() <= SINGULAR_GAIN)
}

impl ClearanceAtPose {
    /// The per-axis bounds as people read them (µm, mrad): the CLI, the tab and the report
    /// say the same.
    pub fn axes_text(&self) -> String {
        let (p, a) = (self.worst_case_axis_mm, self.worst_case_angle_rad);
        format!(
            "worst case per axis: x {:.3} y {:.3} z {:.3} µm; about x {:.4} y {:.4} z {:.4} mrad",
            p[0] * 1e3,
            p[1] * 1e3,
            p[2] * 1e3,
            a[0] * 1e3,
            a[1] * 1e3,
            a[2] * 1e3
        )
    }

    /// The 64-corner worst case and the signs of its leg errors.
    pub fn corners_text(&self) -> String {
        format!(
            "worst |δp| over the 64 corners: {:.3} µm (leg signs {})",
            self.worst_case_position_mm * 1e3,
            self.worst_corner
                .iter()
                .map(|s| if *s > 0 { '+' } else { '−' })
                .collect::<String>()
        )
    }
}

/// The platform error `J⁻¹ δl` of one leg-length error.
pub fn platform_error(jinv: &Matrix6<f64>, dl: &[f64; LEGS]) -> Vector6<f64> {
    jinv * Vector6::from_column_slice(dl)
}

/// The largest |δp| over the 64 corners `δl_i = ±δ_i/2`, and the corner.
fn worst_corner(jinv: &Matrix6<f64>, delta: &[f64; LEGS]) -> (f64, [i8; LEGS]) {
    let mut best = (0.0, [1; LEGS]);
    for bits in 0u32..(1 << LEGS) {
        let signs: [i8; LEGS] = std::array::from_fn(|i| if bits >> i & 1 == 1 { 1 } else { -1 });
        let dl: [f64; LEGS] = std::array::from_fn(|i| f64::from(signs[i]) * delta[i] / 2.0);
        let dx = platform_error(jinv, &dl);
        let d = Vector3::new(dx[0], dx[1], dx[2]).norm();
        if d > best.0 {
            best = (d, signs);
        }
    }
    best
}

/// The clearance analysis of `robot` at `pose`.
pub fn clearance_at(
    robot: &Robot,
    pose: &Pose,
    model: &ClearanceModel,
) -> Result<ClearanceAtPose, AnalysisError> {
    model.validate()?;
    let delta = model.leg_clearance();
    let singular = || AnalysisError::Singular {
        pose: pose.describe(3),
    };
    let jinv = jacobian_inverse(robot, pose).ok_or_else(singular)?;
    let bound = |k: usize| (0..LEGS).map(|j| jinv[(k, j)].abs() * delta[j] / 2.0).sum();
    let (worst_case_position_mm, worst_corner) = worst_corner(&jinv, &delta);
    let normal = pose.rotation() * Vector3::z();
    let legs = robot.leg_vectors(pose);
    let leg_angles_rad: [f64; LEGS] = std::array::from_fn(|i| {
        let u = legs[i].normalize();
        u.dot(&normal).abs().clamp(0.0, 1.0).asin()
    });
    Ok(ClearanceAtPose {
        pose: *pose,
        leg_clearance_mm: delta,
        jacobian_inverse: jinv,
        worst_case_axis_mm: std::array::from_fn(bound),
        worst_case_angle_rad: std::array::from_fn(|k| bound(3 + k)),
        worst_case_position_mm,
        worst_corner,
        leg_angles_rad,
        vertical_mm: std::array::from_fn(|i| delta[i] * leg_angles_rad[i].sin().abs()),
    })
}

/// A Monte Carlo draw of the platform error: leg lengths uniform in their bands.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// `[δp; δω]` of every sample (mm, rad).
    pub samples: Vec<Vector6<f64>>,
    /// Largest |δp_k| seen per axis and largest |δp|.
    pub max_axis_mm: [f64; 3],
    pub max_position_mm: f64,
    /// Standard deviation per axis (mm).
    pub std_axis_mm: [f64; 3],
}

impl MonteCarlo {
    /// The draw as people read it (µm): the command line and the tab say the same.
    pub fn text(&self) -> String {
        let (m, s) = (self.max_axis_mm, self.std_axis_mm);
        format!(
            "{} samples: largest x {:.3} y {:.3} z {:.3} µm, |δp| {:.3} µm; σ x {:.3} y {:.3} z {:.3} µm",
            self.samples.len(),
            m[0] * 1e3,
            m[1] * 1e3,
            m[2] * 1e3,
            self.max_position_mm * 1e3,
            s[0] * 1e3,
            s[1] * 1e3,
            s[2] * 1e3
        )
    }
}

/// `n` draws of `δl_i ~ U(−δ_i/2, δ_i/2)` through the linear map of `at`.
pub fn monte_carlo(at: &ClearanceAtPose, n: usize, seed: u64) -> MonteCarlo {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let delta = at.leg_clearance_mm;
    let samples: Vec<Vector6<f64>> = (0..n)
        .map(|_| {
            let dl: [f64; LEGS] = std::array::from_fn(|i| {
                let h = delta[i] / 2.0;
                if h > 0.0 {
                    rng.random_range(-h..h)
                } else {
                    0.0
                }
            });
            platform_error(&at.jacobian_inverse, &dl)
        })
        .collect();
    let mut max_axis_mm = [0.0f64; 3];
    let mut max_position_mm = 0.0f64;
    for s in &samples {
        for k in 0..3 {
            max_axis_mm[k] = max_axis_mm[k].max(s[k].abs());
        }
        max_position_mm = max_position_mm.max(Vector3::new(s[0], s[1], s[2]).norm());
    }
    let std_axis_mm = std::array::from_fn(|k| {
        let m = samples.iter().map(|s| s[k]).sum::<f64>() / n.max(1) as f64;
        (samples.iter().map(|s| (s[k] - m).powi(2)).sum::<f64>() / (n.max(2) - 1) as f64).sqrt()
    });
    MonteCarlo {
        samples,
        max_axis_mm,
        max_position_mm,
        std_axis_mm,
    }
}

/// Which slice of the workspace a map covers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Slice {
    /// x and y over `±half_mm` around home at height `z_mm`, home orientation.
    Height { z_mm: f64, half_mm: f64 },
    /// α and β over `±half_rad` at the home position and yaw.
    Tilt { half_rad: f64 },
}

/// What a map shows per pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapValue {
    /// The largest |δp| over the 64 corners (mm).
    WorstPosition,
    /// The worst case along one axis, 0 = x, 1 = y, 2 = z (mm).
    WorstAxis(usize),
}

/// A worst-case map: `values[row * n + col]`, NaN where the pose is out of the legs'
/// stroke or singular.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceMap {
    pub slice: Slice,
    pub value: MapValue,
    pub n: usize,
    /// The axes' ranges: (x or α, y or β), each (min, max) in mm or rad.
    pub range: [(f64, f64); 2],
    pub values: Vec<f64>,
    /// Cells that are singular (as opposed to out of the stroke).
    pub singular: usize,
    pub unreachable: usize,
}

impl ClearanceMap {
    /// The pose at cell `(row, col)`, the centre of the cell.
    pub fn pose_at(home: &Pose, slice: Slice, n: usize, row: usize, col: usize) -> Pose {
        let t = |i: usize| {
            if n <= 1 {
                0.0
            } else {
                -1.0 + 2.0 * i as f64 / (n - 1) as f64
            }
        };
        let mut p = *home;
        match slice {
            Slice::Height { z_mm, half_mm } => {
                p.position.x = home.position.x + half_mm * t(col);
                p.position.y = home.position.y + half_mm * t(row);
                p.position.z = z_mm;
            }
            Slice::Tilt { half_rad } => {
                p.angles.x = home.angles.x + half_rad * t(col);
                p.angles.y = home.angles.y + half_rad * t(row);
            }
        }
        p
    }

    /// The finite values' range.
    pub fn value_range(&self) -> Option<(f64, f64)> {
        let mut it = self.values.iter().copied().filter(|v| v.is_finite());
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
    }
}

/// The map of `value` on an `n × n` grid over `slice`, rows in parallel. `progress` counts
/// finished rows; setting `cancel` stops it with [`AnalysisError::Cancelled`].
pub fn clearance_map(
    robot: &Robot,
    model: &ClearanceModel,
    slice: Slice,
    value: MapValue,
    n: usize,
    progress: &AtomicUsize,
    cancel: &AtomicBool,
) -> Result<ClearanceMap, AnalysisError> {
    model.validate()?;
    let delta = model.leg_clearance();
    let home = robot.home;
    let rows: Vec<Option<(Vec<f64>, usize, usize)>> = (0..n)
        .into_par_iter()
        .map(|row| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let mut out = Vec::with_capacity(n);
            let (mut singular, mut unreachable) = (0, 0);
            for col in 0..n {
                let pose = ClearanceMap::pose_at(&home, slice, n, row, col);
                // The stroke limits the joint-to-joint lengths (docs/FORMATS.md).
                let legs = robot.inverse_kinematics(&pose);
                if !robot.legs_outside_stroke(&legs).is_empty() {
                    unreachable += 1;
                    out.push(f64::NAN);
                    continue;
                }
                let Some(jinv) = jacobian_inverse(robot, &pose) else {
                    singular += 1;
                    out.push(f64::NAN);
                    continue;
                };
                out.push(match value {
                    MapValue::WorstPosition => worst_corner(&jinv, &delta).0,
                    MapValue::WorstAxis(k) => (0..LEGS)
                        .map(|j| jinv[(k.min(2), j)].abs() * delta[j] / 2.0)
                        .sum(),
                });
            }
            progress.fetch_add(1, Ordering::Relaxed);
            Some((out, singular, unreachable))
        })
        .collect();
    let mut values = Vec::with_capacity(n * n);
    let (mut singular, mut unreachable) = (0, 0);
    for r in rows {
        let (v, s, u) = r.ok_or(AnalysisError::Cancelled)?;
        values.extend(v);
        singular += s;
        unreachable += u;
    }
    let range = match slice {
        Slice::Height { half_mm, .. } => [
            (home.position.x - half_mm, home.position.x + half_mm),
            (home.position.y - half_mm, home.position.y + half_mm),
        ],
        Slice::Tilt { half_rad } => [
            (home.angles.x - half_rad, home.angles.x + half_rad),
            (home.angles.y - half_rad, home.angles.y + half_rad),
        ],
    };
    Ok(ClearanceMap {
        slice,
        value,
        n,
        range,
        values,
        singular,
        unreachable,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sspm() -> Robot {
        crate::sspm_robot()
    }

    #[test]
    fn leg_clearance_is_backlash_plus_two_joints() {
        let m = ClearanceModel::default();
        for d in m.leg_clearance() {
            assert!((d - 0.0099).abs() < 1e-15);
        }
        let e = ClearanceModel::uniform(-0.001, 0.003)
            .validate()
            .unwrap_err();
        assert!(e.to_string().contains("backlash of leg 1"), "{e}");
    }

    #[test]
    fn the_corner_worst_case_equals_a_brute_force_search_and_bounds_every_axis() {
        let r = sspm();
        let m = ClearanceModel {
            backlash_mm: [0.001, 0.002, 0.003, 0.004, 0.0025, 0.0035],
            ..ClearanceModel::default()
        };
        let pose = Pose::new(3.0, -2.0, r.home.position.z + 4.0, 0.05, -0.03, 0.1);
        let at = clearance_at(&r, &pose, &m).unwrap();
        // Brute force on a fine grid of the band box includes the corners; the maximum of a
        // convex function over a box is at a corner, so no grid point may exceed it.
        let d = at.leg_clearance_mm;
        let mut best: f64 = 0.0;
        let steps = 3;
        let mut idx = [0usize; LEGS];
        loop {
            let dl: [f64; LEGS] =
                std::array::from_fn(|i| d[i] * (idx[i] as f64 / (steps - 1) as f64 - 0.5));
            let e = platform_error(&at.jacobian_inverse, &dl);
            best = best.max(Vector3::new(e[0], e[1], e[2]).norm());
            let mut k = 0;
            while k < LEGS {
                idx[k] += 1;
                if idx[k] < steps {
                    break;
                }
                idx[k] = 0;
                k += 1;
            }
            if k == LEGS {
                break;
            }
        }
        assert!((best - at.worst_case_position_mm).abs() < 1e-15);
        // Per axis: the bound is reached at the corner with the signs of that row.
        for k in 0..3 {
            let dl: [f64; LEGS] =
                std::array::from_fn(|j| at.jacobian_inverse[(k, j)].signum() * d[j] / 2.0);
            let e = platform_error(&at.jacobian_inverse, &dl);
            assert!((e[k] - at.worst_case_axis_mm[k]).abs() < 1e-15);
        }
    }

    #[test]
    fn monte_carlo_stays_inside_and_approaches_the_linear_bounds() {
        let r = sspm();
        let at = clearance_at(&r, &r.home, &ClearanceModel::default()).unwrap();
        let mc = monte_carlo(&at, 200_000, 3);
        for k in 0..3 {
            assert!(mc.max_axis_mm[k] <= at.worst_case_axis_mm[k] + 1e-15);
            assert!(
                mc.max_axis_mm[k] > 0.8 * at.worst_case_axis_mm[k],
                "axis {k}: {} of {}",
                mc.max_axis_mm[k],
                at.worst_case_axis_mm[k]
            );
        }
        assert!(mc.max_position_mm <= at.worst_case_position_mm + 1e-15);
        // σ of a sum of uniforms: sqrt(Σ (J⁻¹_kj δ_j)² / 12).
        for k in 0..3 {
            let sigma = (0..LEGS)
                .map(|j| (at.jacobian_inverse[(k, j)] * at.leg_clearance_mm[j]).powi(2) / 12.0)
                .sum::<f64>()
                .sqrt();
            assert!((mc.std_axis_mm[k] / sigma - 1.0).abs() < 0.02);
        }
    }

    #[test]
    fn the_linear_error_matches_forward_kinematics() {
        let r = sspm();
        let at = clearance_at(&r, &r.home, &ClearanceModel::default()).unwrap();
        let legs = r.inverse_kinematics(&r.home);
        let dl = [0.004, -0.003, 0.0049, -0.001, 0.002, -0.0045];
        let moved: [f64; LEGS] = std::array::from_fn(|i| legs[i] + dl[i]);
        let fk = r.forward_kinematics_from(&moved, &r.home, &Default::default());
        let lin = platform_error(&at.jacobian_inverse, &dl);
        let dp = fk.pose.position - r.home.position;
        // The second-order term is about |δl|²/leg length: micrometres squared over 100 mm.
        let lin = Vector3::new(lin[0], lin[1], lin[2]);
        assert!((dp - lin).norm() < 1e-3 * lin.norm(), "{dp} against {lin}");
    }

    #[test]
    fn leg_angles_and_vertical_parts() {
        let r = sspm();
        let at = clearance_at(&r, &r.home, &ClearanceModel::default()).unwrap();
        for i in 0..LEGS {
            let phi = at.leg_angles_rad[i];
            assert!(phi > 0.0 && phi <= std::f64::consts::FRAC_PI_2);
            let u = r.leg_vectors(&r.home)[i].normalize();
            assert!((phi.sin() - u.z.abs()).abs() < 1e-12, "home is level");
            assert!((at.vertical_mm[i] - at.leg_clearance_mm[i] * phi.sin()).abs() < 1e-15);
        }
    }

    #[test]
    fn maps_agree_with_the_pose_analysis_and_mark_unreachable_cells() {
        let r = sspm();
        let m = ClearanceModel::default();
        let slice = Slice::Height {
            z_mm: r.home.position.z,
            half_mm: 400.0,
        };
        let map = clearance_map(
            &r,
            &m,
            slice,
            MapValue::WorstPosition,
            21,
            &AtomicUsize::new(0),
            &AtomicBool::new(false),
        )
        .unwrap();
        assert_eq!(map.values.len(), 21 * 21);
        // The centre is home.
        let c = map.values[10 * 21 + 10];
        let at = clearance_at(&r, &r.home, &m).unwrap();
        assert!((c - at.worst_case_position_mm).abs() < 1e-15);
        // ±400 mm is far outside the stroke at the corners: marked, not computed.
        assert!(map.values[0].is_nan());
        assert!(map.unreachable > 0);
        let cancelled = clearance_map(
            &r,
            &m,
            slice,
            MapValue::WorstPosition,
            21,
            &AtomicUsize::new(0),
            &AtomicBool::new(true),
        );
        assert_eq!(cancelled.unwrap_err(), AnalysisError::Cancelled);
    }

    #[test]
    fn singular_cells_are_marked_not_computed() {
        // With the stroke opened up, the platform can be put into the base plane, where the
        // legs lie flat and cannot hold it along z: the Jacobian is singular there.
        let mut r = sspm();
        r.leg_min = 1.0;
        r.leg_max = 10_000.0;
        let z0 = r.base_joints[0].z;
        let map = clearance_map(
            &r,
            &ClearanceModel::default(),
            Slice::Height {
                z_mm: z0,
                half_mm: 10.0,
            },
            MapValue::WorstPosition,
            5,
            &AtomicUsize::new(0),
            &AtomicBool::new(false),
        )
        .unwrap();
        assert!(map.singular > 0, "{map:?}");
        assert_eq!(
            map.values.iter().filter(|v| v.is_nan()).count(),
            map.singular + map.unreachable
        );
        let mut home = r.home;
        home.position.z = z0;
        let e = clearance_at(&r, &home, &ClearanceModel::default()).unwrap_err();
        assert!(e.to_string().contains("singular"), "{e}");
    }
}
