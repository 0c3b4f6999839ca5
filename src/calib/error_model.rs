//! The linear error model of Eq. 7–12: how the 42 parameters move the platform.
//!
//! For each leg `F_i = l_i² − C_iᵀ C_i = 0` with `C_i = p + R a_i − b_i`. Its total
//! differential gives, per pose, `Q ΔX = M ΔS` (Eq. 10–12) with `Q = ∂F/∂X` (6×6, X the
//! pose in Euler angles) and `M = −∂F/∂S` (6×42). `Q⁻¹ M` is the exact derivative of forward
//! kinematics with respect to the parameters, which is what the paper's loop (Sec. 1.3)
//! uses as its Gauss–Newton Jacobian.

use nalgebra::{Matrix6, SMatrix};

use super::params::{PARAMETERS, base_joint_index, leg_offset_index, platform_joint_index};
use crate::model::pose::rotation_derivatives;
use crate::model::{LEGS, Pose, Robot};

/// `M_j`: 6 × 42.
pub type ParameterMatrix = SMatrix<f64, 6, PARAMETERS>;

/// `Q_j` and `M_j` of Eq. 10–12 at `pose`, the pose the model reaches with real legs
/// `|C_i|`. Rows are legs; `Q` columns are `[x y z α β γ]`, `M` columns follow `ΔS`.
pub fn q_and_m(robot: &Robot, pose: &Pose) -> (Matrix6<f64>, ParameterMatrix) {
    let r = pose.rotation();
    let dr = rotation_derivatives(&pose.angles);
    let legs = robot.leg_vectors(pose);
    let mut q = Matrix6::zeros();
    let mut m = ParameterMatrix::zeros();
    for i in 0..LEGS {
        let c = legs[i];
        let a = robot.platform_joints[i];
        // ∂F/∂p = −2Cᵀ, ∂F/∂θ_k = −2Cᵀ (∂R/∂θ_k) a_i
        for k in 0..3 {
            q[(i, k)] = -2.0 * c[k];
            q[(i, 3 + k)] = -2.0 * c.dot(&(dr[k] * a));
        }
        // M = −[∂F/∂l_i, ∂F/∂b_i, ∂F/∂a_i] = −[2 l_i, 2Cᵀ, −2CᵀR]
        m[(i, leg_offset_index(i))] = -2.0 * c.norm();
        let ctr = c.transpose() * r;
        for k in 0..3 {
            m[(i, base_joint_index(i, k))] = -2.0 * c[k];
            m[(i, platform_joint_index(i, k))] = 2.0 * ctr[k];
        }
    }
    (q, m)
}

/// `∂X/∂S = Q⁻¹ M` (Eq. 12): how the pose reached with fixed commanded legs moves with each
/// parameter. `None` at a singular pose.
pub fn pose_sensitivity(robot: &Robot, pose: &Pose) -> Option<ParameterMatrix> {
    let (q, m) = q_and_m(robot, pose);
    q.lu().solve(&m)
}
