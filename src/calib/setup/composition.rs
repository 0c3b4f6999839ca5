//! The composition a measured row predicts, `meas_from_base · base_from_platform(legs) ·
//! platform_from_target` (docs/MODEL.md, "Beyond the paper"), its inverse, the residual
//! against a measurement and the derivatives the solver's rows need (how a platform motion
//! moves the target, the left Jacobian of SO(3)). With no frame and no tool each function
//! returns its input untouched, so the paper's case is computed exactly as before.

use nalgebra::{DVector, Matrix3, Matrix6, Vector3};

use crate::measurement::MeasuredKind;
use crate::model::pose::rotation_vector_between;
use crate::model::{Pose, Tool};

/// What a robot, its tool and the session frames predict for a measured row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predicted {
    /// The platform in the base frame (`base_from_platform`), from forward kinematics.
    pub platform: Pose,
    /// What the instrument should have measured, in its own frame (for a point target only
    /// the position means anything).
    pub measured: Pose,
}

/// The target in the instrument frame for platform `x`: `meas_from_base · x · tool`, or `x`
/// itself (untouched, so that the paper's case is computed exactly as before).
pub fn target_pose(frame: Option<&Pose>, x: &Pose, tool: Option<&Tool>) -> Pose {
    let with_tool = match tool {
        None => *x,
        Some(t) => {
            let r = x.rotation();
            Pose::from_position_rotation(x.position + r * t.position(), &(r * t.rotation()))
        }
    };
    match frame {
        None => with_tool,
        Some(m) => {
            let rm = m.rotation();
            Pose::from_position_rotation(
                m.position + rm * with_tool.position,
                &(rm * with_tool.rotation()),
            )
        }
    }
}

/// The platform in the base frame that would show `measured` to the instrument:
/// `meas_from_base⁻¹ · measured · tool⁻¹` (frames only).
pub fn platform_from_measured(frame: Option<&Pose>, measured: &Pose, tool: Option<&Tool>) -> Pose {
    let in_base = match frame {
        None => *measured,
        Some(m) => {
            let rmt = m.rotation().transpose();
            Pose::from_position_rotation(
                rmt * (measured.position - m.position),
                &(rmt * measured.rotation()),
            )
        }
    };
    match tool {
        None => in_base,
        Some(t) => {
            let r = in_base.rotation() * t.rotation().transpose();
            Pose::from_position_rotation(in_base.position - r * t.position(), &r)
        }
    }
}

/// Residual `measured − predicted`: `[Δp; Δω]` (Δω the instrument-frame rotation vector)
/// for a frame, `Δp` alone for a point.
pub fn target_residual(kind: MeasuredKind, measured: &Pose, predicted: &Pose) -> DVector<f64> {
    let dp = measured.position - predicted.position;
    match kind {
        MeasuredKind::Point => DVector::from_column_slice(dp.as_slice()),
        MeasuredKind::Frame => {
            let dw = rotation_vector_between(&predicted.rotation(), &measured.rotation());
            DVector::from_column_slice(&[dp.x, dp.y, dp.z, dw.x, dw.y, dw.z])
        }
    }
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// How a small motion of the platform `[δp; δω]` (base frame) moves the measured target
/// `[δp; δω]` (instrument frame): `[Rm, −Rm [R t]×; 0, Rm]`. `None` when it is the identity.
pub fn target_from_platform_motion(
    frame: Option<&Pose>,
    platform: &Pose,
    tool: Option<&Tool>,
) -> Option<Matrix6<f64>> {
    if frame.is_none() && tool.is_none() {
        return None;
    }
    let rm = frame.map_or(Matrix3::identity(), |m| m.rotation());
    let lever = tool.map_or(Vector3::zeros(), |t| platform.rotation() * t.position());
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 0).copy_from(&rm);
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-rm * skew(&lever)));
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(&rm);
    Some(a)
}

/// The left Jacobian of SO(3): `d/dε exp(w + ε δ) = [J(w) δ]× exp(w)`, the angular velocity
/// a change of a rotation vector gives.
pub fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let t = w.norm();
    let k = w.cross_matrix();
    if t < 1e-8 {
        return Matrix3::identity() + k * 0.5;
    }
    Matrix3::identity() + k * ((1.0 - t.cos()) / (t * t)) + k * k * ((t - t.sin()) / (t * t * t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn target_and_platform_are_inverse() {
        let m = Pose::new(100.0, -50.0, 20.0, 0.1, -0.2, 1.3);
        let x = Pose::new(1.0, 2.0, 300.0, 0.05, 0.02, -0.1);
        let t = Tool::Frame(Pose::new(5.0, -3.0, 40.0, 0.3, 0.0, 0.2));
        let seen = target_pose(Some(&m), &x, Some(&t));
        let back = platform_from_measured(Some(&m), &seen, Some(&t));
        assert_relative_eq!(back.position, x.position, epsilon = 1e-10);
        assert_relative_eq!(back.rotation(), x.rotation(), epsilon = 1e-12);
    }
    #[test]
    fn target_motion_matches_finite_differences() {
        let m = Pose::new(100.0, -50.0, 20.0, 0.1, -0.2, 1.3);
        let x = Pose::new(1.0, 2.0, 300.0, 0.05, 0.02, -0.1);
        let t = Tool::Point(Vector3::new(10.0, 20.0, 30.0));
        let a = target_from_platform_motion(Some(&m), &x, Some(&t)).unwrap();
        let base = target_pose(Some(&m), &x, Some(&t));
        for k in 0..6 {
            let h = 1e-6;
            let mut d = nalgebra::Vector6::zeros();
            d[k] = h;
            let moved = Pose::from_position_rotation(
                x.position + d.fixed_rows::<3>(0),
                &(nalgebra::Rotation3::new(d.fixed_rows::<3>(3).into_owned()).matrix()
                    * x.rotation()),
            );
            let seen = target_pose(Some(&m), &moved, Some(&t));
            let r = target_residual(MeasuredKind::Frame, &seen, &base) / h;
            for row in 0..6 {
                assert_relative_eq!(r[row], a[(row, k)], epsilon = 1e-5, max_relative = 1e-5);
            }
        }
    }
    #[test]
    fn left_jacobian_matches_finite_differences() {
        for w in [Vector3::new(0.3, -0.2, 0.9), Vector3::new(1e-10, 0.0, 0.0)] {
            let j = left_jacobian(&w);
            let r = *nalgebra::Rotation3::new(w).matrix();
            for c in 0..3 {
                let h = 1e-7;
                let mut wh = w;
                wh[c] += h;
                let d = rotation_vector_between(&r, nalgebra::Rotation3::new(wh).matrix()) / h;
                assert_relative_eq!(d, j.column(c).into_owned(), epsilon = 1e-6);
            }
        }
    }
}
