//! Property tests of the kinematic model over the SSPM workspace: IK∘FK round trip, the
//! Jacobian and `∂R/∂θ` against finite differences, and the error model's `Q⁻¹M` against
//! finite differences of forward kinematics in the 42 parameters.

use crate::common::fixtures::sspm;
use crate::common::strategies::reachable_pose;
use approx::assert_relative_eq;
use hexcal::calib::error_model::pose_sensitivity;
use hexcal::calib::params::{PARAMETERS, parameter_name, to_vector, with_vector};
use hexcal::model::pose::{rotation_derivatives, rotation_from_euler};
use hexcal::model::{FkFailure, FkOptions, Pose};
use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn forward_kinematics_inverts_inverse_kinematics_from_home(pose in reachable_pose()) {
        let robot = sspm();
        let legs = robot.inverse_kinematics(&pose);
        let fk = robot.forward_kinematics(&legs);
        prop_assert!(fk.converged, "no convergence at {pose:?}: {:?}", fk.failure);
        prop_assert!(fk.iterations <= 12, "{} iterations", fk.iterations);
        prop_assert!((fk.pose.position - pose.position).amax() < 1e-8);
        prop_assert!((fk.pose.angles - pose.angles).amax() < 1e-10);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn warm_start_converges_in_few_steps(pose in reachable_pose(), dx in -0.5..0.5f64, da in -0.01..0.01f64) {
        let robot = sspm();
        let start = Pose::new(pose.position.x + dx, pose.position.y - dx, pose.position.z + dx,
            pose.angles.x + da, pose.angles.y - da, pose.angles.z + da);
        let fk = robot.forward_kinematics_from(&robot.inverse_kinematics(&pose), &start, &FkOptions::default());
        prop_assert!(fk.converged);
        prop_assert!(fk.iterations <= 5, "{} iterations", fk.iterations);
        prop_assert!((fk.pose.position - pose.position).amax() < 1e-8);
    }

    #[test]
    fn jacobian_matches_finite_differences(pose in reachable_pose()) {
        let robot = sspm();
        let j = robot.jacobian(&pose);
        let l0 = robot.inverse_kinematics(&pose);
        let h = 1e-6;
        for k in 0..6 {
            let mut moved = pose;
            if k < 3 {
                moved.position[k] += h;
            } else {
                let w = Vector3::from_fn(|i, _| if i == k - 3 { h } else { 0.0 });
                let r = Rotation3::new(w).matrix() * pose.rotation();
                moved = Pose::from_position_rotation(pose.position, &r);
            }
            let l1 = robot.inverse_kinematics(&moved);
            for i in 0..6 {
                let fd = (l1[i] - l0[i]) / h;
                prop_assert!((fd - j[(i, k)]).abs() < 1e-4, "J[{i},{k}] = {} vs {fd}", j[(i, k)]);
            }
        }
    }

    #[test]
    fn rotation_derivatives_match_finite_differences(a in -0.5..0.5f64, b in -0.5..0.5f64, g in -3.0..3.0f64) {
        let angles = Vector3::new(a, b, g);
        let d = rotation_derivatives(&angles);
        let h = 1e-7;
        for k in 0..3 {
            let mut hi = angles;
            let mut lo = angles;
            hi[k] += h;
            lo[k] -= h;
            let fd = (rotation_from_euler(&hi) - rotation_from_euler(&lo)) / (2.0 * h);
            prop_assert!((fd - d[k]).amax() < 1e-8);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// `Q⁻¹M` (Eq. 12) is the derivative of the pose reached with fixed commanded legs.
    #[test]
    fn error_model_matches_finite_differences_of_forward_kinematics(pose in reachable_pose()) {
        let robot = sspm();
        let commanded = robot.commanded_legs(&pose);
        let g = pose_sensitivity(&robot, &pose).expect("regular pose");
        let s0 = to_vector(&robot);
        let h = 1e-4;
        // The default tolerance (1e-9 mm) would let a parameter whose effect on the legs is
        // below it leave the start pose unchanged; solve to rounding instead.
        let tight = FkOptions { tolerance_mm: 1e-12, ..FkOptions::default() };
        for k in 0..PARAMETERS {
            let fk = |sign: f64| {
                let mut s = s0.clone();
                s[k] += sign * h;
                let r = with_vector(&robot, &s);
                let fk = r.forward_kinematics_from(&r.geometric_from_commanded(&commanded), &pose, &tight);
                assert!(fk.converged);
                fk.pose.to_vector()
            };
            let fd = (fk(1.0) - fk(-1.0)) / (2.0 * h);
            let col = g.column(k);
            prop_assert!((fd - col).amax() < 1e-6, "{}: {:?} vs {:?}", parameter_name(k), fd.as_slice(), col.as_slice());
        }
    }
}

#[test]
fn home_round_trip_and_condition_number() {
    let robot = sspm();
    let legs = robot.inverse_kinematics(&robot.home);
    for l in legs {
        // Equal up to the four decimals the joint coordinates are written with.
        assert_relative_eq!(l, legs[0], epsilon = 1e-3);
    }
    let fk = robot.forward_kinematics(&legs);
    assert!(fk.converged);
    assert_eq!(fk.iterations, 0, "home is already the solution");
    let c = robot.condition_number(&robot.home);
    assert!(c.is_finite() && c > 1.0 && c < 20.0, "condition number {c}");
}

#[test]
fn unreachable_legs_are_reported_not_returned() {
    let robot = sspm();
    // Legs 1–3 very short and 4–6 very long: no pose near home fits them.
    let fk = robot.forward_kinematics(&[10.0, 10.0, 10.0, 300.0, 300.0, 300.0]);
    assert!(!fk.converged);
    assert!(fk.failure.is_some());
    assert!(fk.residual_mm > 1.0);
    let fk = robot.forward_kinematics(&[f64::NAN, 100.0, 100.0, 100.0, 100.0, 100.0]);
    assert_eq!(fk.failure, Some(FkFailure::NonFiniteInput));
}
