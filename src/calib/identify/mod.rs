//! Identification of the 42 parameters from measured poses (Sec. 1.3, Fig. 3, Eq. 13–14),
//! and of the parts real set-ups add (leg scale and quadratic terms, each session's
//! instrument frame, the target on the platform: [`super::setup`]).
//!
//! Two residual formulations share one solver:
//! - **fk-loop** (the paper's): for each pose, forward kinematics of the current model from the
//!   recorded commanded legs, residual = measured − model pose, Jacobian `Q⁻¹M` (Eq. 12);
//!   iterating is Gauss–Newton on the forward-kinematics residual.
//! - **ik-residual**: `(l_cmd + δl_i) − |p + R a_i − b_i|` at the measured pose; no forward
//!   kinematics, and each leg's 7 parameters decouple.
//!
//! The solver is Levenberg–Marquardt on a rank-revealing SVD (QR first, so a tall problem of
//! thousands of poses costs `O(m n²)` and its memory is the Jacobian itself). Rows are
//! weighted by the inverse square root of the residual's covariance: the random part of a
//! measurement is the legs' clearance (and the CMM's noise), and a pose error is those leg
//! errors seen through the pose's Jacobian, so `Σ_X = J⁻¹ Σ_l J⁻ᵀ + Σ_CMM`. With that weight
//! the fk-loop residual is, to first order, the ik-residual one, and both estimates are the
//! same best linear unbiased estimate.
//!
//! With frames or a tool, the instruments are registered first (frames and tool fitted to
//! the nominal joints: the "before" of such a set-up), the rigid motions of the joints the
//! frames and tool absorb are projected out (the gauge), and what is undetermined is judged
//! on each parameter's own scale and the noise the fit actually shows. `--robust` re-weights
//! poses by Huber's rule until the weights settle.
//!
//! By what each part holds: `options` the settings and the errors (a leaf), `weights` the
//! noise model as row weights, `problem` the residual rows and their Jacobian, `solver` the
//! Levenberg–Marquardt fit, `registration` the instruments' frames and tool fitted alone,
//! `results` the [`Identification`]; this module runs them in turn.

mod options;
mod problem;
mod registration;
mod results;
mod solver;
mod weights;

use nalgebra::Vector3;

pub use options::{
    CalibError, HUBER_K, IdentifyOptions, MIN_POSES, Method, NoiseModel, OUTLIER_LIMIT,
    PAPER_CMM_NOISE_MM, PAPER_LEG_CLEARANCE_MM, PAPER_PLATE_MM, Weighting, poses_needed,
};
pub(crate) use problem::Problem;
pub use registration::register_frames;
pub use results::{Combination, Identification, Outlier, Registered};
pub(crate) use solver::solver_jacobian;
pub use weights::{euler_to_rotation_rows, pose_covariance, whitened_sensitivity};

use crate::calib::setup::{Layout, ModelParts, SessionFrames, machine_size};
use crate::measurement::{MeasuredKind, Measurement};
use crate::model::{Pose, Robot, Tool};
use registration::{first_frames, register};
use results::report;
use solver::{LmFit, Solver};

/// Identifies `start`'s parameters from `data`, reporting `(iteration, cost)` to `progress`
/// after each accepted step; `progress` returning `false` cancels.
pub fn identify_with_progress(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<Identification, CalibError> {
    let kind = check_kinds(data, options)?;
    let parts = options.parts;
    let layout = Layout::for_data(parts, data);
    let basis = layout.gauge_free_basis(start);
    let free = basis.as_ref().map_or(layout.len(), |b| b.ncols());
    check_enough_poses(data.len(), parts, kind, free)?;
    let scale = layout.solver_scale(start);
    let threshold = options.max_relative_std * machine_size(start);
    let (start_robot, start_frames, registered) =
        starting_model(start, data, &layout, kind, options)?;

    let mut problem = Problem::new(
        data,
        options.method,
        &layout,
        (&start_robot, &start_frames),
        parts.base_frame,
        options.fk,
    );
    let x0 = layout.solver_vector(&start_robot, &start_frames);
    problem.set_weights(&x0, options)?;

    // Fit; judge what is determined on the noise the fit shows, and fit again from the start
    // when that changes the verdict (a combination fitted to noise is not kept).
    let mut solver = Solver::new(basis.as_ref(), &scale, threshold, options);
    let mut offset = 0;
    let mut fit;
    let mut rounds = 0;
    let mut robust_weights = vec![1.0; data.len()];
    loop {
        fit = solver.fit(&mut problem, x0.clone(), &mut |i, c| {
            progress(offset + i, c)
        })?;
        offset += fit.iterations;
        if options.robust {
            fit = reweighted(
                &solver,
                &mut problem,
                fit,
                &mut robust_weights,
                &mut offset,
                progress,
            )?;
        }
        rounds += 1;
        let factor = fit.variance_factor.max(1.0).sqrt();
        if rounds >= 3 || solver.rank(&fit.dec.sigma, factor) == fit.rank {
            break;
        }
        solver.noise_factor = factor;
    }

    let standardized = problem.standardized(&fit.residual);
    let outliers = outliers_of(data, &standardized, &robust_weights);
    let (robot, frames) = problem.model(&fit.x);
    let mut id = report(robot, frames, &layout, &fit, &solver, options);
    id.iterations = offset;
    id.poses = data.len();
    id.registered = registered;
    id.standardized_residuals = standardized;
    id.robust_weights = robust_weights;
    id.outliers = outliers;
    id.gauge = layout.len() - free;
    Ok(id)
}

/// The one kind of measurement in `data` (frames or points), which the method can use.
fn check_kinds(
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<MeasuredKind, CalibError> {
    let kind = data.first().map_or(MeasuredKind::Frame, |m| m.kind);
    if let Some(m) = data.iter().find(|m| m.kind != kind) {
        return Err(CalibError::MixedKinds {
            pose: m.id.clone(),
            line: m.line,
        });
    }
    if kind == MeasuredKind::Point && options.method == Method::IkResidual {
        return Err(CalibError::PointsNeedFkLoop);
    }
    Ok(kind)
}

/// Whether `poses` poses of `kind` give enough rows for the `free` parameters.
fn check_enough_poses(
    poses: usize,
    parts: ModelParts,
    kind: MeasuredKind,
    free: usize,
) -> Result<(), CalibError> {
    let rows_per_pose = kind.rows();
    let needed = poses_needed(free, rows_per_pose);
    if poses >= needed {
        return Ok(());
    }
    Err(if parts.is_joints_only() && kind == MeasuredKind::Frame {
        CalibError::too_few(poses)
    } else {
        CalibError::TooFewPoses {
            found: poses,
            needed,
            rows: rows_per_pose,
            parameters: free,
        }
    })
}

/// Where the fit starts: `start` with a tool at the platform's origin when one is fitted
/// and none is given, each session's first frame, and with frames or a tool the
/// instruments registered to the nominal joints first (the "before" of such a set-up, and
/// a start from which the joints' corrections are small).
fn starting_model(
    start: &Robot,
    data: &[Measurement],
    layout: &Layout,
    kind: MeasuredKind,
    options: &IdentifyOptions,
) -> Result<(Robot, SessionFrames, Option<Registered>), CalibError> {
    let parts = options.parts;
    let mut start_robot = start.clone();
    if parts.tool && start_robot.tool.is_none() {
        start_robot.tool = Some(if kind == MeasuredKind::Point {
            Tool::Point(Vector3::zeros())
        } else {
            Tool::Frame(Pose::default())
        });
    }
    let start_frames = if parts.base_frame {
        first_frames(&start_robot, data)
    } else {
        SessionFrames::none()
    };
    if !parts.registers() {
        return Ok((start_robot, start_frames, None));
    }
    let (robot, frames) = register(
        data,
        layout,
        (&start_robot, &start_frames),
        parts.base_frame,
        options,
    )?;
    Ok((
        robot.clone(),
        frames.clone(),
        Some(Registered { robot, frames }),
    ))
}

/// `--robust`: Huber weights from the standardized residuals and the fit redone from where it
/// is, until the weights settle (20 rounds at most); its cost history goes on from `fit`'s.
/// Re-weighted before the noise is judged: a gross pose is not noise the others have, and
/// must not make good directions look undetermined.
fn reweighted(
    solver: &Solver<'_>,
    problem: &mut Problem<'_>,
    mut fit: LmFit,
    robust_weights: &mut Vec<f64>,
    offset: &mut usize,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<LmFit, CalibError> {
    for _ in 0..20 {
        let r = problem.standardized(&fit.residual);
        let new: Vec<f64> = r
            .iter()
            .map(|&r| if r <= HUBER_K { 1.0 } else { HUBER_K / r })
            .collect();
        let change = new
            .iter()
            .zip(robust_weights.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        *robust_weights = new;
        problem.set_robust_weights(robust_weights);
        let history = fit.cost_history.clone();
        let at = *offset;
        let next = solver.fit(problem, fit.x.clone(), &mut |i, c| progress(at + i, c))?;
        *offset += next.iterations;
        fit = LmFit {
            cost_history: history
                .into_iter()
                .chain(next.cost_history.iter().copied().skip(1))
                .collect(),
            ..next
        };
        if change < 1e-3 {
            break;
        }
    }
    // The noise the fit shows is that of the poses it kept whole.
    if let Some(vf) = problem.inlier_variance_factor(&fit.residual, fit.rank, robust_weights) {
        fit.variance_factor = vf;
    }
    Ok(fit)
}

/// The poses whose standardized residual is beyond [`OUTLIER_LIMIT`], with their weights.
fn outliers_of(data: &[Measurement], standardized: &[f64], robust_weights: &[f64]) -> Vec<Outlier> {
    data.iter()
        .zip(standardized)
        .zip(robust_weights)
        .filter(|((_, r), _)| **r > OUTLIER_LIMIT)
        .map(|((m, r), w)| Outlier {
            id: m.id.clone(),
            weight: *w,
            standardized_residual: *r,
        })
        .collect()
}

/// [`identify_with_progress`] without progress reports.
pub fn identify(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<Identification, CalibError> {
    identify_with_progress(start, data, options, &mut |_, _| true)
}
