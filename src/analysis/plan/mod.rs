//! Calibration pose planning: which N poses to measure so that identification determines
//! the 42 parameters best. Each candidate pose contributes the six whitened rows `A_c` of
//! the fk-loop identification (`calib::whitened_sensitivity`); a design's information
//! matrix is `F = Σ A_cᵀ A_c` and its parameter covariance `F⁻¹`. The design maximises
//! `log det F` (D-optimality) by exchange (Fedorov): each chosen pose in turn is replaced by
//! the candidate that adds most information to the others, `log det(I + A_c F₋ᵢ⁻¹ A_cᵀ)`,
//! until no exchange helps. A random choice of the same size from the same candidates is
//! kept for comparison.
//!
//! That is the paper's set-up, a CMM in the base frame; [`instrument`] plans for any
//! instrument, sessions, model parts and tool on the identification's own rows
//! ([`PlanOptions::setup`]). The paper's set-up keeps the fixed-size 42-parameter code
//! below, so its plans stay what they were to the last digit.

pub mod instrument;

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{DMatrix, SMatrix};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::AnalysisError;
use crate::calib::PARAMETERS;
use crate::calib::error_model::{ParameterMatrix, pose_sensitivity};
use crate::calib::identify::{NoiseModel, euler_to_rotation_rows, whitened_sensitivity};
use crate::calib::setup::Layout;
use crate::measurement::DEFAULT_SESSION;
use crate::model::{LEGS, Pose, Robot};

pub use instrument::{Instrument, PartGroup, PlanSetup, instrument_noise, part_groups};

type Information = SMatrix<f64, PARAMETERS, PARAMETERS>;

/// The most candidates a plan draws (each holds a 6 × 42 block: 20 MB per 10,000).
pub const MAX_CANDIDATES: usize = 1_000_000;

/// The box around home that candidates are drawn from, and the limits they must meet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CandidateBox {
    pub xy_mm: f64,
    pub z_mm: f64,
    pub tilt_rad: f64,
    pub yaw_rad: f64,
    /// Commanded legs stay this far inside the stroke (mm).
    pub margin_mm: f64,
    /// Poses whose Jacobian condition number exceeds this are not candidates.
    pub max_condition: f64,
}

impl Default for CandidateBox {
    /// The box forward kinematics was swept over (README): ±40 mm, ±26° tilt, ±46° yaw,
    /// cut to the stroke.
    fn default() -> Self {
        Self {
            xy_mm: 40.0,
            z_mm: 40.0,
            tilt_rad: 26f64.to_radians(),
            yaw_rad: 46f64.to_radians(),
            margin_mm: 0.5,
            max_condition: 100.0,
        }
    }
}

/// Settings of [`plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    pub poses: usize,
    pub candidates: usize,
    pub seed: u64,
    pub region: CandidateBox,
    /// The legs' and the instrument's noise ([`instrument_noise`] for an instrument's).
    pub noise: NoiseModel,
    /// The instrument, sessions, model parts and tool (the paper's by default).
    pub setup: PlanSetup,
    /// Most exchange sweeps over the design.
    pub max_sweeps: usize,
    /// Poses the predicted post-calibration error is evaluated on.
    pub check_poses: usize,
}

impl Default for PlanOptions {
    fn default() -> Self {
        Self {
            poses: 13,
            candidates: 10_000,
            seed: 1,
            region: CandidateBox::default(),
            noise: NoiseModel::default(),
            setup: PlanSetup::default(),
            max_sweeps: 30,
            check_poses: 200,
        }
    }
}

/// How well a design determines the parameters, before any measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignQuality {
    /// `log det F` (natural log; larger is better).
    pub log_det: f64,
    /// Predicted standard deviation of each of the 42 joint parameters (mm), `sqrt(diag F⁻¹)`.
    pub std_dev: Vec<f64>,
    /// The same for the layout's parameters after the 42 (leg scales, quadratic terms,
    /// session frames, tool; [`Plan::layout`] names them), each in its own unit: empty for
    /// the paper's set-up.
    pub parts_std_dev: Vec<f64>,
    /// Singular values of the stacked whitened rows (in the solver's gauge-free
    /// coordinates beyond the paper's set-up).
    pub singular_values: Vec<f64>,
    /// Noise amplification index `σ_min² / σ_max` (larger is better).
    pub noise_amplification: f64,
    /// Predicted position error the identified model leaves (1σ, from `F⁻¹`) at the check
    /// poses: largest and rms (mm). For an instrument in its own frame, the error of the
    /// target's position the model predicts in the session's frame, the frame identified
    /// with it (the platform's origin for a CMM without a tool).
    pub worst_position_mm: f64,
    pub rms_position_mm: f64,
}

/// A planned design, with the random design it is compared against.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub targets: Vec<Pose>,
    pub quality: DesignQuality,
    pub random_targets: Vec<Pose>,
    pub random_quality: DesignQuality,
    /// `log det F` after each sweep.
    pub history: Vec<f64>,
    pub exchanges: usize,
    pub candidates: usize,
    /// The session of each target (and of the random design's target at the same place):
    /// target k in session k mod N.
    pub sessions: Vec<String>,
    /// The parameters identification will fit, and how many of them the gauge takes.
    pub layout: Layout,
    pub gauge: usize,
    /// What the plan was made for, and the noise it assumed.
    pub setup: PlanSetup,
    pub noise: NoiseModel,
}

/// Up to `n` candidate poses from the box: inside the stroke by the margin, condition number
/// within the limit, and with an invertible identification block.
pub fn candidates(
    robot: &Robot,
    region: &CandidateBox,
    n: usize,
    seed: u64,
) -> Result<Vec<Pose>, AnalysisError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let home = robot.home.to_array();
    let half = [
        region.xy_mm,
        region.xy_mm,
        region.z_mm,
        region.tilt_rad,
        region.tilt_rad,
        region.yaw_rad,
    ];
    for (name, v) in [
        ("xy half-width", region.xy_mm),
        ("z half-height", region.z_mm),
        ("tilt", region.tilt_rad),
        ("yaw", region.yaw_rad),
        ("stroke margin", region.margin_mm),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(AnalysisError::Negative {
                what: name.into(),
                value: v,
            });
        }
    }
    let n = n.min(MAX_CANDIDATES);
    let mut out = Vec::with_capacity(n);
    let tries = 200 * n.max(1);
    for _ in 0..tries {
        if out.len() == n {
            break;
        }
        let p = Pose::from_array(std::array::from_fn(|k| {
            home[k]
                + if half[k] > 0.0 {
                    rng.random_range(-half[k]..half[k])
                } else {
                    0.0
                }
        }));
        // The stroke limits the joint-to-joint lengths (FORMATS.md).
        let legs = robot.inverse_kinematics(&p);
        let inside = legs.iter().all(|l| {
            *l >= robot.leg_min + region.margin_mm && *l <= robot.leg_max - region.margin_mm
        });
        if inside && robot.condition_number(&p) <= region.max_condition {
            out.push(p);
        }
    }
    Ok(out)
}

fn information(rows: &[&ParameterMatrix]) -> Information {
    let mut f = Information::zeros();
    for a in rows {
        f += a.transpose() * *a;
    }
    f
}

/// `log det` of a symmetric positive definite matrix; `-inf` when it is not.
fn log_det(f: &Information) -> f64 {
    match f.cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// What adding `a` to a design with information `f` (Cholesky factor `l`) gains:
/// `log det(I + a F⁻¹ aᵀ)`.
fn gain(l: &SMatrix<f64, PARAMETERS, PARAMETERS>, a: &ParameterMatrix) -> f64 {
    let Some(b) = l.solve_lower_triangular(&a.transpose()) else {
        return f64::NEG_INFINITY;
    };
    let g = nalgebra::Matrix6::identity() + b.transpose() * b;
    match g.cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// The quality of the design `rows` (whitened), predicted on `check` poses of `robot`.
pub fn quality(robot: &Robot, rows: &[&ParameterMatrix], check: &[Pose]) -> DesignQuality {
    let f = information(rows);
    let mut stacked = DMatrix::zeros(6 * rows.len(), PARAMETERS);
    for (j, a) in rows.iter().enumerate() {
        stacked.view_mut((6 * j, 0), (6, PARAMETERS)).copy_from(*a);
    }
    let mut sv: Vec<f64> = stacked.singular_values().iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    let (smax, smin) = (
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
    );
    let cov = f.try_inverse();
    let std_dev = match &cov {
        Some(c) => (0..PARAMETERS).map(|k| c[(k, k)].max(0.0).sqrt()).collect(),
        None => vec![f64::INFINITY; PARAMETERS],
    };
    let (mut worst, mut ss, mut n) = (0.0f64, 0.0, 0usize);
    if let Some(c) = &cov {
        for p in check {
            let Some(g) = pose_sensitivity(robot, p) else {
                continue;
            };
            let a = euler_to_rotation_rows(p) * g;
            let pos = a.fixed_rows::<3>(0);
            let var = (pos * c * pos.transpose()).trace().max(0.0);
            worst = worst.max(var.sqrt());
            ss += var;
            n += 1;
        }
    }
    DesignQuality {
        log_det: log_det(&f),
        std_dev,
        parts_std_dev: Vec::new(),
        noise_amplification: if smax > 0.0 { smin * smin / smax } else { 0.0 },
        singular_values: sv,
        worst_position_mm: if cov.is_some() { worst } else { f64::INFINITY },
        rms_position_mm: if n > 0 {
            (ss / n as f64).sqrt()
        } else {
            f64::INFINITY
        },
    }
}

/// The candidate count against its limit and the poses asked for.
fn check_counts(options: &PlanOptions) -> Result<(), AnalysisError> {
    let n = options.poses;
    if options.candidates > MAX_CANDIDATES {
        return Err(AnalysisError::Plan(format!(
            "{} candidates asked for, at most {MAX_CANDIDATES} are drawn",
            options.candidates
        )));
    }
    if n > options.candidates {
        return Err(AnalysisError::Plan(format!(
            "{n} poses were asked for, but only {} candidates are drawn: lower the number of poses or raise the candidates",
            options.candidates
        )));
    }
    Ok(())
}

fn too_few_candidates(n: usize, found: usize, options: &PlanOptions) -> AnalysisError {
    AnalysisError::Plan(format!(
        "{n} poses were asked for, but only {found} candidate poses inside the stroke (margin {} mm) and with condition number ≤ {} were found among {} draws: lower the number of poses or widen the box",
        options.region.margin_mm, options.region.max_condition, options.candidates
    ))
}

/// Plans `options.poses` calibration poses for `options.setup`. `progress(sweep, log_det)`
/// is called after each sweep; `cancel` stops the search.
pub fn plan(
    robot: &Robot,
    options: &PlanOptions,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Plan, AnalysisError> {
    if !options.setup.is_paper() {
        return instrument::plan_for_setup(robot, options, cancel, progress);
    }
    let n = options.poses;
    check_counts(options)?;
    if n.saturating_mul(6) < PARAMETERS {
        return Err(AnalysisError::Plan(format!(
            "{n} poses give {} equations for the {PARAMETERS} parameters: plan at least 7",
            n * 6
        )));
    }
    let poses = candidates(robot, &options.region, options.candidates, options.seed)?;
    let rows: Vec<(Pose, ParameterMatrix)> = poses
        .par_iter()
        .filter_map(|p| whitened_sensitivity(robot, p, &options.noise).map(|a| (*p, a)))
        .collect();
    if rows.len() < n {
        return Err(too_few_candidates(n, rows.len(), options));
    }
    let check = candidates(
        robot,
        &options.region,
        options.check_poses,
        options.seed.wrapping_add(0x5eed),
    )?;
    // The random design: the first n candidates, which are in random order.
    let mut design: Vec<usize> = (0..n).collect();
    let random_rows: Vec<&ParameterMatrix> = design.iter().map(|&i| &rows[i].1).collect();
    let random_quality = quality(robot, &random_rows, &check);
    let ridge = |f: &mut Information| {
        // Keeps a design that is rank-deficient without one of its poses factorable.
        let t = f.trace() / PARAMETERS as f64;
        for k in 0..PARAMETERS {
            f[(k, k)] += 1e-9 * t.max(1e-300);
        }
    };
    let mut history = vec![random_quality.log_det];
    let mut exchanges = 0;
    for sweep in 0..options.max_sweeps {
        let mut changed = false;
        for slot in 0..n {
            if cancel.load(Ordering::Relaxed) {
                return Err(AnalysisError::Cancelled);
            }
            let others: Vec<&ParameterMatrix> = design
                .iter()
                .enumerate()
                .filter(|(k, _)| *k != slot)
                .map(|(_, &i)| &rows[i].1)
                .collect();
            let mut f = information(&others);
            ridge(&mut f);
            let Some(chol) = f.cholesky() else { continue };
            let l = chol.l();
            let current = gain(&l, &rows[design[slot]].1);
            let (best, best_gain) = rows
                .par_iter()
                .enumerate()
                .filter(|(i, _)| !design.contains(i))
                .map(|(i, (_, a))| (i, gain(&l, a)))
                .reduce(
                    || (usize::MAX, f64::NEG_INFINITY),
                    |a, b| {
                        if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                            b
                        } else {
                            a
                        }
                    },
                );
            if best != usize::MAX && best_gain > current + 1e-9 {
                design[slot] = best;
                exchanges += 1;
                changed = true;
            }
        }
        let chosen: Vec<&ParameterMatrix> = design.iter().map(|&i| &rows[i].1).collect();
        let ld = log_det(&information(&chosen));
        history.push(ld);
        progress(sweep + 1, ld);
        if !changed {
            break;
        }
    }
    let chosen: Vec<&ParameterMatrix> = design.iter().map(|&i| &rows[i].1).collect();
    let quality = quality(robot, &chosen, &check);
    Ok(Plan {
        targets: design.iter().map(|&i| rows[i].0).collect(),
        quality,
        random_targets: (0..n).map(|i| rows[i].0).collect(),
        random_quality,
        history,
        exchanges,
        candidates: rows.len(),
        sessions: vec![DEFAULT_SESSION.to_string(); n],
        layout: Layout::joints_only(),
        gauge: 0,
        setup: options.setup,
        noise: options.noise,
    })
}

/// The commanded legs of each target on `robot` (for the robot's controller).
pub fn commanded_legs(robot: &Robot, targets: &[Pose]) -> Vec<[f64; LEGS]> {
    targets.iter().map(|t| robot.commanded_legs(t)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sspm() -> Robot {
        crate::sspm_robot()
    }

    #[test]
    fn the_plan_determines_the_parameters_better_than_a_random_choice() {
        let r = sspm();
        let o = PlanOptions {
            candidates: 1500,
            check_poses: 50,
            ..PlanOptions::default()
        };
        let p = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        assert_eq!(p.targets.len(), 13);
        assert!(p.quality.log_det > p.random_quality.log_det);
        // log det never decreases over the sweeps.
        for w in p.history.windows(2) {
            assert!(w[1] >= w[0] - 1e-6, "{:?}", p.history);
        }
        assert!(p.quality.worst_position_mm < p.random_quality.worst_position_mm);
        for t in &p.targets {
            assert!(r.legs_outside_stroke(&r.inverse_kinematics(t)).is_empty());
        }
    }

    #[test]
    fn the_general_rows_plan_the_papers_set_up_as_the_42_parameter_code_does() {
        // The identification's rows through a Layout, scaled and in a basis, against the
        // fixed-size code: the same information, so the same design.
        let r = sspm();
        let o = PlanOptions {
            candidates: 600,
            check_poses: 40,
            ..PlanOptions::default()
        };
        let fast = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        let general =
            instrument::plan_for_setup(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        assert_eq!(fast.targets, general.targets);
        assert_eq!(fast.random_targets, general.random_targets);
        for (a, b) in [
            (&fast.quality, &general.quality),
            (&fast.random_quality, &general.random_quality),
        ] {
            assert!(
                (a.log_det - b.log_det).abs() < 1e-6 * a.log_det.abs(),
                "{} {}",
                a.log_det,
                b.log_det
            );
            assert!((a.worst_position_mm / b.worst_position_mm - 1.0).abs() < 1e-6);
            for (x, y) in a.std_dev.iter().zip(&b.std_dev) {
                assert!((x / y - 1.0).abs() < 1e-6, "{x} {y}");
            }
            assert!(b.parts_std_dev.is_empty());
        }
        assert_eq!(general.gauge, 0);
    }

    #[test]
    fn a_tracker_plan_puts_sessions_in_turn_and_beats_random() {
        let r = sspm();
        let setup = PlanSetup {
            sessions: 2,
            tool: Some(crate::model::Tool::Point(nalgebra::Vector3::new(
                30.0, -20.0, 15.0,
            ))),
            ..PlanSetup::for_instrument(Instrument::Points)
        };
        let o = PlanOptions {
            poses: 20,
            candidates: 600,
            check_poses: 40,
            noise: instrument_noise(Instrument::Points, 0.005, &r),
            setup,
            ..PlanOptions::default()
        };
        let t = std::time::Instant::now();
        let p = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap();
        eprintln!("tracker plan in {:.2} s", t.elapsed().as_secs_f64());
        assert_eq!(p.targets.len(), 20);
        assert_eq!(p.sessions.len(), 20);
        for (k, s) in p.sessions.iter().enumerate() {
            assert_eq!(s, &format!("session-{}", k % 2 + 1));
        }
        // 42 joints, two frames, a point tool; 12 rigid motions in the gauge.
        assert_eq!(p.layout.len(), 42 + 12 + 3);
        assert_eq!(p.gauge, 12);
        assert_eq!(p.quality.parts_std_dev.len(), 15);
        assert!(p.quality.log_det > p.random_quality.log_det);
        for w in p.history.windows(2) {
            assert!(w[1] >= w[0] - 1e-6, "{:?}", p.history);
        }
        assert!(p.quality.worst_position_mm < p.random_quality.worst_position_mm);
        assert!(p.quality.worst_position_mm.is_finite() && p.quality.worst_position_mm > 0.0);
    }

    #[test]
    fn set_ups_an_instrument_cannot_measure_are_refused() {
        let r = sspm();
        let run = |setup: PlanSetup, poses: usize| {
            let o = PlanOptions {
                poses,
                candidates: 200,
                setup,
                ..PlanOptions::default()
            };
            plan(&r, &o, &AtomicBool::new(false), &|_, _| {})
                .unwrap_err()
                .to_string()
        };
        let cmm = PlanSetup::default();
        let e = run(PlanSetup { sessions: 2, ..cmm }, 13);
        assert!(e.contains("a CMM measures in the base frame"), "{e}");
        let e = run(
            PlanSetup {
                parts: crate::calib::ModelParts {
                    base_frame: true,
                    ..Default::default()
                },
                ..cmm
            },
            13,
        );
        assert!(e.contains("base-frame"), "{e}");
        let points = PlanSetup {
            sessions: 2,
            ..PlanSetup::for_instrument(Instrument::Points)
        };
        // 45 free parameters over 3 rows a point: 15 poses.
        let e = run(points, 14);
        assert!(e.contains("plan at least 15"), "{e}");
        let e = run(
            PlanSetup {
                sessions: 0,
                ..points
            },
            20,
        );
        assert!(e.contains("at least one session"), "{e}");
        // Six frames: 69 free parameters, 23 points.
        let e = run(
            PlanSetup {
                sessions: 6,
                ..points
            },
            22,
        );
        assert!(e.contains("plan at least 23"), "{e}");
        // Fifteen frames: 36 + 90 free over 3 rows gives 42 points, but 3 per session are 45.
        let e = run(
            PlanSetup {
                sessions: 15,
                ..points
            },
            44,
        );
        assert!(
            e.contains("plan at least 45") && e.contains("15 sessions"),
            "{e}"
        );
    }

    #[test]
    fn too_many_or_too_few_poses_are_refused() {
        let r = sspm();
        let o = PlanOptions {
            poses: 6,
            ..PlanOptions::default()
        };
        let e = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap_err();
        assert!(e.to_string().contains("at least 7"), "{e}");
        let o = PlanOptions {
            poses: 50,
            candidates: 20,
            ..PlanOptions::default()
        };
        let e = plan(&r, &o, &AtomicBool::new(false), &|_, _| {}).unwrap_err();
        assert!(e.to_string().contains("50 poses were asked for"), "{e}");
    }
}
