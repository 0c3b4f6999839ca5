//! Jacobian (Eq. 2–5) and forward kinematics by damped Newton iteration (Fig. 2).
//!
//! Forward kinematics has no closed form, so it iterates on the leg-length residual from a
//! start pose (`home`, or the previous pose when jogging). The Newton step is taken in
//! `[δp; δω]` with `δω` the base-frame small rotation the Jacobian rows produce, and the
//! rotation is updated multiplicatively, `R ← exp([δω]×) R`, which is the exact angle update
//! docs/MODEL.md asks for. A backtracking line search on the residual and a cap on the step keep
//! the iteration on the assembly mode continuous with the start pose.

use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};

use super::pose::{Pose, euler_from_rotation};
use super::robot::{LEGS, Robot};

/// Settings of the forward-kinematics iteration.
#[derive(Debug, Clone, Copy)]
pub struct FkOptions {
    /// Converged when every leg residual is below this (mm).
    pub tolerance_mm: f64,
    /// Newton steps before giving up.
    pub max_iterations: usize,
    /// Largest translation of one step (mm); larger steps are scaled down.
    pub max_step_mm: f64,
    /// Largest rotation of one step (rad).
    pub max_step_rad: f64,
}

impl Default for FkOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-9,
            max_iterations: 60,
            max_step_mm: 25.0,
            max_step_rad: 0.35,
        }
    }
}

/// Outcome of forward kinematics. `pose` is the last iterate: use it only if `converged`.
#[derive(Debug, Clone, Copy)]
pub struct FkResult {
    pub pose: Pose,
    pub converged: bool,
    /// Newton steps taken.
    pub iterations: usize,
    /// Largest |l_i(pose) − l_i,target| at the returned pose (mm).
    pub residual_mm: f64,
    /// Why it stopped without converging, if it did.
    pub failure: Option<FkFailure>,
}

/// Why forward kinematics did not converge.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FkFailure {
    /// The Jacobian became singular (a singular configuration, or legs that no pose fits).
    SingularJacobian,
    /// No step reduced the residual: the leg lengths are not reachable from the start pose.
    NoDescent,
    /// The iteration limit was reached.
    IterationLimit,
    /// A leg length or the start pose was not a finite number.
    NonFiniteInput,
}

impl std::fmt::Display for FkFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FkFailure::SingularJacobian => "the Jacobian is singular on the way",
            FkFailure::NoDescent => "no pose near the start fits these leg lengths",
            FkFailure::IterationLimit => "the iteration limit was reached",
            FkFailure::NonFiniteInput => "a leg length or the start pose is not a finite number",
        })
    }
}

/// The Jacobian rows of Eq. 4–5 from the leg vectors: `[u_iᵀ, (R a_i × u_i)ᵀ]`, so that
/// `δl = J [δp; δω]` with `δω` a base-frame small rotation.
fn jacobian_from_legs(
    rotation: &Matrix3<f64>,
    robot: &Robot,
    legs: &[Vector3<f64>; LEGS],
    lengths: &[f64; LEGS],
) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    for i in 0..LEGS {
        let u = legs[i] / lengths[i];
        let ra = rotation * robot.platform_joints[i];
        let m = ra.cross(&u);
        j[(i, 0)] = u.x;
        j[(i, 1)] = u.y;
        j[(i, 2)] = u.z;
        j[(i, 3)] = m.x;
        j[(i, 4)] = m.y;
        j[(i, 5)] = m.z;
    }
    j
}

impl Robot {
    /// Kinematic Jacobian at `pose` (Eq. 4–5): `δl = J [δp; δω]`, rows `[u_iᵀ, (R a_i × u_i)ᵀ]`.
    pub fn jacobian(&self, pose: &Pose) -> Matrix6<f64> {
        let r = pose.rotation();
        let legs = self.leg_vectors_rotated(&pose.position, &r);
        let lengths = legs.map(|c| c.norm());
        jacobian_from_legs(&r, self, &legs, &lengths)
    }

    /// 2-norm condition number of the Jacobian with its rotation columns scaled by the
    /// platform radius, so that it does not depend on the choice of length unit. Infinite at
    /// a singularity.
    pub fn condition_number(&self, pose: &Pose) -> f64 {
        let mut j = self.jacobian(pose);
        let r = self.platform_radius().max(1e-9);
        for row in 0..LEGS {
            for col in 3..6 {
                j[(row, col)] /= r;
            }
        }
        let sv = j.singular_values();
        let (max, min) = (sv.max(), sv.min());
        if min <= f64::EPSILON * max {
            f64::INFINITY
        } else {
            max / min
        }
    }

    /// Forward kinematics from home for the real (geometric) leg lengths.
    pub fn forward_kinematics(&self, geometric_legs: &[f64; LEGS]) -> FkResult {
        self.forward_kinematics_from(geometric_legs, &self.home, &FkOptions::default())
    }

    /// Forward kinematics for commanded lengths: the real legs are `commanded + δl`
    /// (docs/FORMATS.md "Error measures"), started at `home`.
    pub fn forward_kinematics_commanded(&self, commanded: &[f64; LEGS]) -> FkResult {
        self.forward_kinematics(&self.geometric_from_commanded(commanded))
    }

    /// Forward kinematics warm-started at `start` (the previous pose when jogging).
    pub fn forward_kinematics_from(
        &self,
        geometric_legs: &[f64; LEGS],
        start: &Pose,
        options: &FkOptions,
    ) -> FkResult {
        let mut p = start.position;
        let mut r = start.rotation();
        let fail = |p: Vector3<f64>, r: &Matrix3<f64>, iterations, residual, why| FkResult {
            pose: Pose {
                position: p,
                angles: euler_from_rotation(r),
            },
            converged: false,
            iterations,
            residual_mm: residual,
            failure: Some(why),
        };
        if !(geometric_legs.iter().all(|l| l.is_finite() && *l > 0.0) && start.is_finite()) {
            return fail(p, &r, 0, f64::INFINITY, FkFailure::NonFiniteInput);
        }

        let eval = |p: &Vector3<f64>, r: &Matrix3<f64>| {
            let legs = self.leg_vectors_rotated(p, r);
            let lengths = legs.map(|c| c.norm());
            let f = Vector6::from_fn(|i, _| lengths[i] - geometric_legs[i]);
            (legs, lengths, f)
        };

        let (mut legs, mut lengths, mut f) = eval(&p, &r);
        let mut norm2 = f.norm_squared();
        let mut iterations = 0;
        loop {
            let residual = f.amax();
            if residual < options.tolerance_mm {
                return FkResult {
                    pose: Pose {
                        position: p,
                        angles: euler_from_rotation(&r),
                    },
                    converged: true,
                    iterations,
                    residual_mm: residual,
                    failure: None,
                };
            }
            if iterations >= options.max_iterations {
                return fail(p, &r, iterations, residual, FkFailure::IterationLimit);
            }
            let j = jacobian_from_legs(&r, self, &legs, &lengths);
            let Some(mut step) = j.lu().solve(&(-f)) else {
                return fail(p, &r, iterations, residual, FkFailure::SingularJacobian);
            };
            if !step.iter().all(|s| s.is_finite()) {
                return fail(p, &r, iterations, residual, FkFailure::SingularJacobian);
            }
            let dp = step.fixed_rows::<3>(0).norm();
            let dw = step.fixed_rows::<3>(3).norm();
            let cap = (options.max_step_mm / dp).min(options.max_step_rad / dw);
            if cap < 1.0 {
                step *= cap;
            }
            iterations += 1;

            // Backtracking: a full Newton step is taken whenever it reduces the residual,
            // which near the solution is always, so the quadratic convergence is kept.
            let mut t = 1.0;
            let mut accepted = false;
            for _ in 0..30 {
                let p_new = p + step.fixed_rows::<3>(0) * t;
                let w = step.fixed_rows::<3>(3) * t;
                let r_new = Rotation3::new(w.into_owned()).matrix() * r;
                let (l_new, len_new, f_new) = eval(&p_new, &r_new);
                let n_new = f_new.norm_squared();
                if n_new < norm2 {
                    p = p_new;
                    r = r_new;
                    legs = l_new;
                    lengths = len_new;
                    f = f_new;
                    norm2 = n_new;
                    accepted = true;
                    break;
                }
                t *= 0.5;
            }
            if !accepted {
                return fail(p, &r, iterations, residual, FkFailure::NoDescent);
            }
        }
    }
}
