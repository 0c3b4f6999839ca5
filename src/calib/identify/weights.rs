//! The noise model as row weights (ARCHITECTURE.md, "Covariance weighting"): each pose's
//! residual is whitened by the inverse square root of its covariance, the legs' clearance
//! seen through the pose's Jacobian plus the instrument's noise,
//! `Σ = J⁻¹ J⁻ᵀ σ_l² + Σ_CMM` (fk-loop) or `Σ = σ_l² I + J Σ_CMM Jᵀ` (ik-residual), so that
//! both formulations give the same best linear unbiased estimate; or docs/MODEL.md's simple
//! radius balance for comparison. Also the whitened rows the planner stacks.

use nalgebra::{Matrix3, Matrix6, Vector3};

use super::options::{IdentifyOptions, Method, NoiseModel, Weighting};
use crate::calib::error_model::{ParameterMatrix, pose_sensitivity};
use crate::calib::setup::target_from_platform_motion;
use crate::model::pose::angular_velocity_from_euler_rates;
use crate::model::{Pose, Robot, Tool};

/// `L⁻¹` with `Σ = L Lᵀ`: multiplying a residual by it gives unit covariance.
fn whitening(cov: Matrix6<f64>) -> Option<Matrix6<f64>> {
    let l = cov.cholesky()?.l();
    l.try_inverse()
}

/// The whitening of a point's 3 rows, in the top-left block of a 6×6 (zero elsewhere), so
/// that points and frames share one per-pose type.
fn whitening_top3(cov: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let c3: Matrix3<f64> = cov.fixed_view::<3, 3>(0, 0).into_owned();
    let w3 = c3.cholesky()?.l().try_inverse()?;
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).copy_from(&w3);
    Some(w)
}

fn cmm_covariance(noise: &NoiseModel) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for k in 0..3 {
        s[(k, k)] = noise.position_noise_mm.powi(2);
        s[(3 + k, 3 + k)] = noise.angle_noise_rad.powi(2);
    }
    s
}

/// The weighting of [`IdentifyOptions`] with its variances computed once for all poses.
pub(super) struct PoseWeighting {
    weighting: Weighting,
    method: Method,
    leg_mm: f64,
    leg_var: f64,
    cmm: Matrix6<f64>,
}

impl PoseWeighting {
    pub(super) fn new(options: &IdentifyOptions) -> Self {
        let noise = options.noise;
        Self {
            weighting: options.weighting,
            method: options.method,
            leg_mm: noise.leg_mm,
            leg_var: noise.leg_mm.powi(2),
            cmm: cmm_covariance(&noise),
        }
    }

    /// The whitening of one pose's residual rows (top-left 3×3 for a point): the platform
    /// `at` (base frame), the session's `frame` and the `tool` of `robot`, the `measured`
    /// target. `None` at a singular pose.
    pub(super) fn pose(
        &self,
        robot: &Robot,
        at: &Pose,
        frame: Option<&Pose>,
        measured: &Pose,
        point: bool,
    ) -> Option<Matrix6<f64>> {
        let tool = robot.tool.as_ref();
        let (leg_var, cmm) = (self.leg_var, self.cmm);
        Some(match self.weighting {
            Weighting::Radius => {
                let s = robot.platform_radius();
                let mut w = Matrix6::identity() / self.leg_mm;
                if self.method == Method::FkLoop {
                    for k in 3..6 {
                        w[(k, k)] = if point { 0.0 } else { w[(k, k)] * s };
                    }
                }
                w
            }
            Weighting::Covariance => {
                let jac = robot.jacobian(at);
                match self.method {
                    Method::FkLoop => {
                        let ji = jac.try_inverse()?;
                        let cov = match target_from_platform_motion(frame, at, tool) {
                            None => ji * ji.transpose() * leg_var + cmm,
                            Some(t) => t * (ji * ji.transpose() * leg_var) * t.transpose() + cmm,
                        };
                        if point {
                            whitening_top3(&cov)?
                        } else {
                            whitening(cov)?
                        }
                    }
                    Method::IkResidual => {
                        let inst = match instrument_to_platform(frame, measured, tool) {
                            None => cmm,
                            Some(g) => g * cmm * g.transpose(),
                        };
                        whitening(Matrix6::identity() * leg_var + jac * inst * jac.transpose())?
                    }
                }
            }
        })
    }
}

/// How the instrument's noise on the measured target (instrument frame) moves the platform
/// pose it implies (base frame): `[Rmᵀ, Rmᵀ[k]×; 0, Rmᵀ]`, `k` the lever from the platform
/// origin to the target. `None` when it is the identity.
fn instrument_to_platform(
    frame: Option<&Pose>,
    measured: &Pose,
    tool: Option<&Tool>,
) -> Option<Matrix6<f64>> {
    if frame.is_none() && tool.is_none() {
        return None;
    }
    let rmt = frame.map_or(Matrix3::identity(), |f| f.rotation().transpose());
    let k = tool.map_or(Vector3::zeros(), |t| {
        measured.rotation() * t.rotation().transpose() * t.position()
    });
    let mut g = Matrix6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&rmt);
    g.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(rmt * k.cross_matrix()));
    g.fixed_view_mut::<3, 3>(3, 3).copy_from(&rmt);
    Some(g)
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
) -> Option<ParameterMatrix> {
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
