//! Identification of the 42 parameters from measured poses (Sec. 1.3, Fig. 3, Eq. 13–14).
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

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

use super::error_model::pose_sensitivity;
use super::params::{PARAMETERS, parameter_name, to_vector, with_vector};
use crate::measurement::{Measurement, PoseId};
use crate::model::pose::{angular_velocity_from_euler_rates, rotation_vector_between};
use crate::model::{FkFailure, FkOptions, LEGS, Pose, Robot};

/// Fewest poses that give at least as many equations as parameters (Eq. 13).
pub const MIN_POSES: usize = 7;

/// Residual formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The paper's loop: forward kinematics from the recorded commanded legs.
    #[default]
    FkLoop,
    /// Inverse-kinematics residual at the measured poses.
    IkResidual,
}

impl Method {
    pub fn name(&self) -> &'static str {
        match self {
            Method::FkLoop => "fk-loop",
            Method::IkResidual => "ik-residual",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "fk-loop" => Some(Method::FkLoop),
            "ik-residual" => Some(Method::IkResidual),
            _ => None,
        }
    }
}

/// How residual rows are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weighting {
    /// Inverse square root of each pose's residual covariance from [`NoiseModel`].
    #[default]
    Covariance,
    /// Angle rows times the platform joint radius, every row divided by the leg noise: the
    /// simple unit-balancing weight MODEL.md mentions, kept for comparison.
    Radius,
}

impl Weighting {
    pub fn name(&self) -> &'static str {
        match self {
            Weighting::Covariance => "covariance",
            Weighting::Radius => "radius",
        }
    }
}

/// The random errors of one measurement, as standard deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Leg-length noise (mm): the clearance band `δ` uniform over ±δ/2 has σ = δ/√12.
    pub leg_mm: f64,
    /// CMM position noise per axis (mm).
    pub cmm_position_mm: f64,
    /// CMM orientation noise per axis (rad).
    pub cmm_angle_rad: f64,
}

impl Default for NoiseModel {
    /// The paper's machine: 8.3–9.9 µm leg clearance (9.1 µm mid band), a 0.6 µm CMM, and an
    /// orientation error of 0.6 µm over a 40 mm plate.
    fn default() -> Self {
        Self {
            leg_mm: 0.0091 / 12f64.sqrt(),
            cmm_position_mm: 0.0006,
            cmm_angle_rad: 0.0006 / 40.0,
        }
    }
}

/// Settings of [`identify`].
#[derive(Debug, Clone, Copy)]
pub struct IdentifyOptions {
    pub method: Method,
    pub weighting: Weighting,
    pub noise: NoiseModel,
    /// Most Levenberg–Marquardt steps.
    pub max_iterations: usize,
    /// Singular values below `rcond · σ_max` are numerically zero.
    pub rcond: f64,
    /// A parameter combination whose predicted standard deviation exceeds this (mm) is
    /// called undetermined and left at its starting value rather than fitted to noise.
    pub max_std_mm: f64,
    pub fk: FkOptions,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            method: Method::FkLoop,
            weighting: Weighting::Covariance,
            noise: NoiseModel::default(),
            max_iterations: 50,
            rcond: 1e-10,
            max_std_mm: 1.0,
            fk: FkOptions::default(),
        }
    }
}

/// Why identification could not run or finish.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibError {
    #[error(
        "identification needs at least {MIN_POSES} poses (6 equations each for 42 parameters), found {found}"
    )]
    TooFewPoses { found: usize },
    #[error("forward kinematics did not converge for pose {pose}{}: {reason}", line_note(*.line))]
    ForwardKinematics {
        pose: PoseId,
        /// Line of the measurement in its file (0 when not from a file).
        line: usize,
        reason: FkFailure,
    },
    #[error("pose {pose} is singular: its Jacobian cannot be inverted")]
    SingularPose { pose: PoseId },
    #[error("the residuals are not finite numbers (check the input for extreme values)")]
    NonFinite,
    #[error("identification was cancelled")]
    Cancelled,
}

fn line_note(line: usize) -> String {
    if line > 0 {
        format!(" (line {line})")
    } else {
        String::new()
    }
}

/// A parameter combination the data cannot determine: a right singular vector of the
/// weighted Jacobian with a negligible singular value.
#[derive(Debug, Clone, PartialEq)]
pub struct Combination {
    pub singular_value: f64,
    /// Predicted standard deviation of the combination (mm), infinite for a null direction.
    pub std_mm: f64,
    /// `(parameter index, coefficient)`, largest first, coefficients of magnitude ≥ 0.1.
    pub terms: Vec<(usize, f64)>,
}

impl Combination {
    /// E.g. `0.71·δl1 − 0.70·b1.z`.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for (n, (k, c)) in self.terms.iter().enumerate() {
            if n == 0 {
                s.push_str(&format!("{:.2}·{}", c, parameter_name(*k)));
            } else {
                let sign = if *c < 0.0 { '−' } else { '+' };
                s.push_str(&format!(" {} {:.2}·{}", sign, c.abs(), parameter_name(*k)));
            }
        }
        s
    }
}

/// Result of [`identify`].
#[derive(Debug, Clone)]
pub struct Identification {
    pub method: Method,
    pub weighting: Weighting,
    /// The identified model: the starting robot with its 42 parameters replaced.
    pub robot: Robot,
    pub converged: bool,
    /// Accepted Levenberg–Marquardt steps (each a round of the paper's loop).
    pub iterations: usize,
    /// Weighted cost `½‖W r‖²` at the start and after each accepted step.
    pub cost_history: Vec<f64>,
    pub poses: usize,
    /// Singular values of the weighted Jacobian at the solution, largest first.
    pub singular_values: Vec<f64>,
    /// `σ_max / σ_min` over all 42 (infinite when some are zero).
    pub condition_number: f64,
    /// Number of determined parameter combinations.
    pub rank: usize,
    /// A-posteriori standard deviation of each parameter (mm), in the `ΔS` layout.
    pub std_dev: DVector<f64>,
    /// A-posteriori variance factor `2·cost / (m − rank)`: ≈ 1 when the noise model is right.
    pub variance_factor: f64,
    pub undetermined: Vec<Combination>,
}

/// Residuals and their Jacobian in the parameters, already weighted.
trait Residuals {
    fn rows(&self) -> usize;
    fn residual(&mut self, robot: &Robot) -> Result<DVector<f64>, CalibError>;
    fn residual_and_jacobian(
        &mut self,
        robot: &Robot,
    ) -> Result<(DVector<f64>, DMatrix<f64>), CalibError>;
}

/// `L⁻¹` with `Σ = L Lᵀ`: multiplying a residual by it gives unit covariance.
fn whitening(cov: Matrix6<f64>) -> Option<Matrix6<f64>> {
    let l = cov.cholesky()?.l();
    l.try_inverse()
}

fn cmm_covariance(noise: &NoiseModel) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for k in 0..3 {
        s[(k, k)] = noise.cmm_position_mm.powi(2);
        s[(3 + k, 3 + k)] = noise.cmm_angle_rad.powi(2);
    }
    s
}

/// Pose residual `[Δp; Δω]` (measured − model), Δω the base-frame rotation vector.
fn pose_residual(measured: &Pose, model: &Pose) -> Vector6<f64> {
    let dp = measured.position - model.position;
    let dw = rotation_vector_between(&model.rotation(), &measured.rotation());
    Vector6::new(dp.x, dp.y, dp.z, dw.x, dw.y, dw.z)
}

struct FkLoop<'a> {
    data: &'a [Measurement],
    weights: Vec<Matrix6<f64>>,
    fk: FkOptions,
}

impl FkLoop<'_> {
    fn model_pose(&self, robot: &Robot, m: &Measurement) -> Result<Pose, CalibError> {
        let legs = robot.geometric_from_commanded(&m.commanded_legs);
        // Started at the measured pose: it lies within the calibration error of the answer,
        // on the same assembly mode as the model's home.
        let fk = robot.forward_kinematics_from(&legs, &m.measured, &self.fk);
        if fk.converged {
            Ok(fk.pose)
        } else {
            Err(CalibError::ForwardKinematics {
                pose: m.id.clone(),
                line: m.line,
                reason: fk.failure.unwrap_or(FkFailure::IterationLimit),
            })
        }
    }
}

impl Residuals for FkLoop<'_> {
    fn rows(&self) -> usize {
        6 * self.data.len()
    }

    fn residual(&mut self, robot: &Robot) -> Result<DVector<f64>, CalibError> {
        let mut r = DVector::zeros(self.rows());
        for (j, m) in self.data.iter().enumerate() {
            let model = self.model_pose(robot, m)?;
            let w = self.weights[j] * pose_residual(&m.measured, &model);
            r.fixed_rows_mut::<6>(6 * j).copy_from(&w);
        }
        Ok(r)
    }

    fn residual_and_jacobian(
        &mut self,
        robot: &Robot,
    ) -> Result<(DVector<f64>, DMatrix<f64>), CalibError> {
        let mut r = DVector::zeros(self.rows());
        let mut a = DMatrix::zeros(self.rows(), PARAMETERS);
        for (j, m) in self.data.iter().enumerate() {
            let model = self.model_pose(robot, m)?;
            let w = self.weights[j];
            r.fixed_rows_mut::<6>(6 * j)
                .copy_from(&(w * pose_residual(&m.measured, &model)));
            let g = pose_sensitivity(robot, &model)
                .ok_or(CalibError::SingularPose { pose: m.id.clone() })?;
            // Euler-angle derivatives → base-frame rotation derivatives, and the residual is
            // measured − model, hence the minus.
            let e = angular_velocity_from_euler_rates(&model.angles);
            let mut d = Matrix6::identity();
            d.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
            let block = -(w * d) * g;
            a.fixed_view_mut::<6, PARAMETERS>(6 * j, 0)
                .copy_from(&block);
        }
        Ok((r, a))
    }
}

struct IkResidual<'a> {
    data: &'a [Measurement],
    weights: Vec<Matrix6<f64>>,
}

impl IkResidual<'_> {
    fn leg_residual(
        robot: &Robot,
        m: &Measurement,
    ) -> (Vector6<f64>, [nalgebra::Vector3<f64>; LEGS]) {
        let legs = robot.leg_vectors(&m.measured);
        let r =
            Vector6::from_fn(|i, _| m.commanded_legs[i] + robot.leg_offsets[i] - legs[i].norm());
        (r, legs)
    }
}

impl Residuals for IkResidual<'_> {
    fn rows(&self) -> usize {
        6 * self.data.len()
    }

    fn residual(&mut self, robot: &Robot) -> Result<DVector<f64>, CalibError> {
        let mut r = DVector::zeros(self.rows());
        for (j, m) in self.data.iter().enumerate() {
            let (res, _) = Self::leg_residual(robot, m);
            r.fixed_rows_mut::<6>(6 * j)
                .copy_from(&(self.weights[j] * res));
        }
        Ok(r)
    }

    fn residual_and_jacobian(
        &mut self,
        robot: &Robot,
    ) -> Result<(DVector<f64>, DMatrix<f64>), CalibError> {
        use super::params::{base_joint_index, leg_offset_index, platform_joint_index};
        let mut r = DVector::zeros(self.rows());
        let mut a = DMatrix::zeros(self.rows(), PARAMETERS);
        for (j, m) in self.data.iter().enumerate() {
            let (res, legs) = Self::leg_residual(robot, m);
            let w = self.weights[j];
            r.fixed_rows_mut::<6>(6 * j).copy_from(&(w * res));
            let rot = m.measured.rotation();
            let mut block = nalgebra::SMatrix::<f64, 6, PARAMETERS>::zeros();
            for i in 0..LEGS {
                let u = legs[i] / legs[i].norm();
                let ur = u.transpose() * rot;
                block[(i, leg_offset_index(i))] = 1.0;
                for k in 0..3 {
                    block[(i, base_joint_index(i, k))] = u[k];
                    block[(i, platform_joint_index(i, k))] = -ur[k];
                }
            }
            a.fixed_view_mut::<6, PARAMETERS>(6 * j, 0)
                .copy_from(&(w * block));
        }
        Ok((r, a))
    }
}

/// Weights of every pose for `method`, from the starting model at the measured poses.
fn weights(
    robot: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<Vec<Matrix6<f64>>, CalibError> {
    let noise = options.noise;
    let leg_var = noise.leg_mm.powi(2);
    let cmm = cmm_covariance(&noise);
    data.iter()
        .map(|m| {
            let singular = || CalibError::SingularPose { pose: m.id.clone() };
            match options.weighting {
                Weighting::Radius => {
                    let s = robot.platform_radius();
                    let mut w = Matrix6::identity() / noise.leg_mm;
                    if options.method == Method::FkLoop {
                        for k in 3..6 {
                            w[(k, k)] *= s;
                        }
                    }
                    Ok(w)
                }
                Weighting::Covariance => {
                    let j = robot.jacobian(&m.measured);
                    let cov = match options.method {
                        Method::FkLoop => {
                            let ji = j.try_inverse().ok_or_else(singular)?;
                            ji * ji.transpose() * leg_var + cmm
                        }
                        Method::IkResidual => {
                            Matrix6::identity() * leg_var + j * cmm * j.transpose()
                        }
                    };
                    whitening(cov).ok_or_else(singular)
                }
            }
        })
        .collect()
}

/// Identifies the 42 parameters of `start` from `data`, reporting `(iteration, cost)` to
/// `progress` after each accepted step; `progress` returning `false` cancels.
pub fn identify_with_progress(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<Identification, CalibError> {
    if data.len() < MIN_POSES {
        return Err(CalibError::TooFewPoses { found: data.len() });
    }
    let w = weights(start, data, options)?;
    let mut problem: Box<dyn Residuals + '_> = match options.method {
        Method::FkLoop => Box::new(FkLoop {
            data,
            weights: w,
            fk: options.fk,
        }),
        Method::IkResidual => Box::new(IkResidual { data, weights: w }),
    };
    let outcome = levenberg_marquardt(start, problem.as_mut(), options, progress)?;
    Ok(Identification {
        method: options.method,
        weighting: options.weighting,
        poses: data.len(),
        ..outcome
    })
}

/// [`identify_with_progress`] without progress reports.
pub fn identify(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<Identification, CalibError> {
    identify_with_progress(start, data, options, &mut |_, _| true)
}

/// SVD of the weighted Jacobian through its QR factor: `A = Q R`, `R = U Σ Vᵀ`.
struct Decomposition {
    /// `Uᵀ Qᵀ r`: the residual in the left singular basis.
    g: DVector<f64>,
    sigma: DVector<f64>,
    v: DMatrix<f64>,
}

fn decompose(a: DMatrix<f64>, r: &DVector<f64>) -> Result<Decomposition, CalibError> {
    let qr = a.qr();
    let mut qtr = r.clone();
    qr.q_tr_mul(&mut qtr);
    let rmat = qr.r();
    // Only V is formed: with R = UΣVᵀ, Uᵀc = Σ⁻¹Vᵀ(Rᵀc), which saves a quarter of the SVD.
    let rtc = rmat.transpose() * qtr.rows(0, PARAMETERS);
    let svd = rmat.svd(false, true);
    let Some(vt) = svd.v_t else {
        return Err(CalibError::NonFinite);
    };
    // nalgebra's SVD is not sorted; order by decreasing singular value.
    let mut order: Vec<usize> = (0..PARAMETERS).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let sigma = DVector::from_fn(PARAMETERS, |k, _| svd.singular_values[order[k]]);
    let v = DMatrix::from_fn(PARAMETERS, PARAMETERS, |row, k| vt[(order[k], row)]);
    let g = DVector::from_fn(PARAMETERS, |k, _| {
        if sigma[k] > 0.0 {
            v.column(k).dot(&rtc) / sigma[k]
        } else {
            0.0
        }
    });
    if !(sigma.iter().all(|s| s.is_finite()) && g.iter().all(|x| x.is_finite())) {
        return Err(CalibError::NonFinite);
    }
    Ok(Decomposition { g, sigma, v })
}

fn rank_of(sigma: &DVector<f64>, options: &IdentifyOptions) -> usize {
    let smax = sigma[0];
    sigma
        .iter()
        .take_while(|&&s| s > options.rcond * smax && 1.0 / s <= options.max_std_mm)
        .count()
}

fn levenberg_marquardt(
    start: &Robot,
    problem: &mut dyn Residuals,
    options: &IdentifyOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<Identification, CalibError> {
    let rows = problem.rows();
    let mut x = to_vector(start);
    let mut robot = start.clone();
    let mut cost_history = Vec::new();
    let mut iterations = 0;
    let mut lambda = 0.0;
    loop {
        let (r, a) = problem.residual_and_jacobian(&robot)?;
        let cost = 0.5 * r.norm_squared();
        if !cost.is_finite() {
            return Err(CalibError::NonFinite);
        }
        if cost_history.is_empty() {
            cost_history.push(cost);
        }
        let dec = decompose(a, &r)?;
        let rank = rank_of(&dec.sigma, options);
        let finish = |robot, cost, cost_history, iterations, converged| {
            Ok(report(
                robot,
                &dec,
                rank,
                rows,
                cost,
                cost_history,
                iterations,
                converged,
                options,
            ))
        };
        if iterations >= options.max_iterations {
            return finish(robot, cost, cost_history, iterations, false);
        }

        // Try the Gauss–Newton step first; raise the damping only when it fails to descend.
        let smax2 = dec.sigma[0].powi(2);
        let mut accepted = None;
        for _attempt in 0..12 {
            let mut step = DVector::zeros(PARAMETERS);
            for k in 0..rank {
                let s = dec.sigma[k];
                let f = s / (s * s + lambda);
                step -= dec.v.column(k) * (f * dec.g[k]);
            }
            let x_new = &x + &step;
            let robot_new = with_vector(start, &x_new);
            match problem.residual(&robot_new) {
                Ok(r_new) => {
                    let c_new = 0.5 * r_new.norm_squared();
                    if c_new.is_finite() && c_new <= cost {
                        accepted = Some((x_new, robot_new, c_new, step.amax()));
                        break;
                    }
                }
                // A trial model whose forward kinematics fails is a step too far.
                Err(CalibError::ForwardKinematics { .. }) => {}
                Err(e) => return Err(e),
            }
            lambda = if lambda == 0.0 {
                1e-6 * smax2
            } else {
                lambda * 10.0
            };
        }
        match accepted {
            Some((x_new, robot_new, c_new, step_max)) => {
                iterations += 1;
                x = x_new;
                robot = robot_new;
                cost_history.push(c_new);
                lambda = if lambda < 1e-9 * smax2 {
                    0.0
                } else {
                    lambda / 10.0
                };
                if !progress(iterations, c_new) {
                    return Err(CalibError::Cancelled);
                }
                let decrease = cost - c_new;
                if decrease <= 1e-8 * cost + 1e-300 || step_max < 1e-10 {
                    // The step changed nothing that matters: the Jacobian at the new point
                    // equals this one to that precision, so report from this decomposition
                    // rather than factorising again.
                    return finish(robot, c_new, cost_history, iterations, true);
                }
            }
            None => {
                // No damping gives descent: the cost is at its minimum to rounding.
                return finish(robot, cost, cost_history, iterations, true);
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn report(
    robot: Robot,
    dec: &Decomposition,
    rank: usize,
    rows: usize,
    cost: f64,
    cost_history: Vec<f64>,
    iterations: usize,
    converged: bool,
    options: &IdentifyOptions,
) -> Identification {
    let dof = rows.saturating_sub(rank);
    let variance_factor = if dof > 0 {
        2.0 * cost / dof as f64
    } else {
        1.0
    };
    let mut var = DVector::<f64>::zeros(PARAMETERS);
    for k in 0..rank {
        let s2 = dec.sigma[k].powi(2);
        for p in 0..PARAMETERS {
            var[p] += dec.v[(p, k)].powi(2) / s2;
        }
    }
    let std_dev = var.map(|v: f64| (v * variance_factor).sqrt());
    let undetermined = (rank..PARAMETERS)
        .map(|k| {
            let s = dec.sigma[k];
            let mut terms: Vec<(usize, f64)> = (0..PARAMETERS)
                .map(|p| (p, dec.v[(p, k)]))
                .filter(|(_, c)| c.abs() >= 0.1)
                .collect();
            terms.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            // A singular vector's sign is arbitrary; make the leading term positive.
            if terms.first().is_some_and(|t| t.1 < 0.0) {
                for t in &mut terms {
                    t.1 = -t.1;
                }
            }
            Combination {
                singular_value: s,
                std_mm: if s > 0.0 { 1.0 / s } else { f64::INFINITY },
                terms,
            }
        })
        .collect();
    let smax = dec.sigma[0];
    let smin = dec.sigma[PARAMETERS - 1];
    Identification {
        method: options.method,
        weighting: options.weighting,
        robot,
        converged,
        iterations,
        cost_history,
        poses: rows / 6,
        singular_values: dec.sigma.iter().copied().collect(),
        condition_number: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
        rank,
        std_dev,
        variance_factor,
        undetermined,
    }
}

/// How the pose residual `[Δp; Δω]` at `pose` (commanded legs fixed) moves with the 42
/// parameters, whitened by the pose's covariance under `noise`: the rows the fk-loop
/// identification stacks (Eq. 12 with the covariance weighting). `AᵀA` summed over poses is
/// the information matrix whose inverse is the parameters' covariance. `None` at a
/// singular pose.
pub fn whitened_sensitivity(
    robot: &Robot,
    pose: &Pose,
    noise: &NoiseModel,
) -> Option<crate::calib::error_model::ParameterMatrix> {
    let g = pose_sensitivity(robot, pose)?;
    let w = whitening(pose_covariance(robot, pose, noise)?)?;
    Some(w * euler_to_rotation_rows(pose) * g)
}

/// Maps `[δp; δθ]` (Euler angle changes) to `[δp; δω]` (base-frame rotation vector).
pub fn euler_to_rotation_rows(pose: &Pose) -> Matrix6<f64> {
    let mut d = Matrix6::identity();
    d.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&angular_velocity_from_euler_rates(&pose.angles));
    d
}

/// Rotation covariance is kept in the base frame; exposed for tests of the weighting.
pub fn pose_covariance(robot: &Robot, pose: &Pose, noise: &NoiseModel) -> Option<Matrix6<f64>> {
    let ji = robot.jacobian(pose).try_inverse()?;
    Some(ji * ji.transpose() * noise.leg_mm.powi(2) + cmm_covariance(noise))
}
