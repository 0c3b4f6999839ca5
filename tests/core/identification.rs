//! Identification against the simulator's known truth: exact recovery without noise,
//! estimates within their predicted standard deviations with noise, the paper's 13-pose
//! experiment, and the refusals (too few poses, data that cannot determine everything).

use crate::common::fixtures::sspm;
use hexcal::calib::{
    self, CalibError, IdentifyOptions, Method, PARAMETERS, Weighting, params::to_vector,
};
use hexcal::sim::{SimOptions, simulate_experiment};

fn options(method: Method) -> IdentifyOptions {
    IdentifyOptions {
        method,
        ..Default::default()
    }
}

#[test]
fn noise_free_data_recovers_the_injected_errors() {
    let nominal = sspm();
    for method in [Method::FkLoop, Method::IkResidual] {
        for seed in [3, 11] {
            let exp =
                simulate_experiment(&nominal, SimOptions::default().noise_free(), seed, 13, 0)
                    .unwrap();
            let id = calib::identify(&nominal, &exp.calibration_measurements(), &options(method))
                .unwrap();
            assert!(id.converged);
            assert_eq!(id.rank, PARAMETERS);
            let diff = to_vector(&id.robot) - to_vector(&exp.simulator.truth);
            assert!(
                diff.amax() < 1e-6,
                "{method:?} seed {seed}: largest parameter error {:.3e} mm",
                diff.amax()
            );
        }
    }
}

#[test]
fn noisy_estimates_lie_within_their_predicted_standard_deviations() {
    let nominal = sspm();
    let mut normalised = Vec::new();
    for seed in 20..26 {
        let exp = simulate_experiment(&nominal, SimOptions::default(), seed, 40, 0).unwrap();
        let id = calib::identify(
            &nominal,
            &exp.calibration_measurements(),
            &options(Method::FkLoop),
        )
        .unwrap();
        assert_eq!(id.rank, PARAMETERS);
        assert!(
            (0.5..2.0).contains(&id.variance_factor),
            "variance factor {}: the weighting does not match the noise",
            id.variance_factor
        );
        let diff = to_vector(&id.robot) - to_vector(&exp.simulator.truth);
        for k in 0..PARAMETERS {
            normalised.push(diff[k] / id.std_dev[k]);
        }
    }
    let within3 = normalised.iter().filter(|z| z.abs() < 3.0).count() as f64;
    let frac = within3 / normalised.len() as f64;
    assert!(frac > 0.97, "only {:.1} % within 3σ", 100.0 * frac);
    let worst = normalised.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    assert!(worst < 5.0, "an estimate lies {worst:.1}σ from the truth");
    // The σ are not grossly pessimistic either: the normalised errors have unit spread.
    let rms = (normalised.iter().map(|z| z * z).sum::<f64>() / normalised.len() as f64).sqrt();
    assert!(
        (0.6..1.5).contains(&rms),
        "rms of normalised errors {rms:.2}"
    );
}

#[test]
fn the_papers_experiment_is_reproduced() {
    // 13 poses, errors at the paper's scale: 0.3459 mm → 0.0121 mm worst position error.
    let nominal = sspm();
    for seed in 1..=5 {
        let exp = simulate_experiment(&nominal, SimOptions::default(), seed, 13, 0).unwrap();
        let data = exp.calibration_measurements();
        let before = calib::summarize(&calib::pose_errors(&nominal, &data).unwrap());
        let id = calib::identify(&nominal, &data, &options(Method::FkLoop)).unwrap();
        let after = calib::summarize(&calib::pose_errors(&id.robot, &data).unwrap());
        assert!(
            before.max_position_mm > 0.15,
            "seed {seed}: before {:.4} mm",
            before.max_position_mm
        );
        assert!(
            after.max_position_mm <= 0.0121,
            "seed {seed}: after {:.4} mm",
            after.max_position_mm
        );
        assert!(after.max_angle_rad.unwrap() <= 0.0011, "seed {seed}");
        assert!(
            id.iterations <= 6,
            "seed {seed}: {} iterations",
            id.iterations
        );
    }
}

#[test]
fn the_two_methods_agree_with_covariance_weighting() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default(), 7, 13, 0).unwrap();
    let data = exp.calibration_measurements();
    let fk = calib::identify(&nominal, &data, &options(Method::FkLoop)).unwrap();
    let ik = calib::identify(&nominal, &data, &options(Method::IkResidual)).unwrap();
    let diff = to_vector(&fk.robot) - to_vector(&ik.robot);
    for k in 0..PARAMETERS {
        assert!(
            diff[k].abs() < 0.05 * fk.std_dev[k],
            "parameter {k}: fk-loop and ik-residual differ by {:.2e} mm (σ {:.2e})",
            diff[k],
            fk.std_dev[k]
        );
    }
}

#[test]
fn radius_weighting_also_calibrates() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default(), 2, 13, 0).unwrap();
    let data = exp.calibration_measurements();
    let opts = IdentifyOptions {
        weighting: Weighting::Radius,
        ..Default::default()
    };
    let id = calib::identify(&nominal, &data, &opts).unwrap();
    let after = calib::summarize(&calib::pose_errors(&id.robot, &data).unwrap());
    assert!(after.max_position_mm < 0.0121);
}

#[test]
fn fewer_than_seven_poses_are_refused() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default(), 1, 6, 0).unwrap();
    let err = calib::identify(
        &nominal,
        &exp.calibration_measurements(),
        &options(Method::FkLoop),
    )
    .unwrap_err();
    assert_eq!(err, CalibError::too_few(6));
    assert!(err.to_string().contains("at least 7 poses"));
}

#[test]
fn repeated_poses_name_the_undetermined_combinations() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default(), 1, 3, 0).unwrap();
    // Three distinct poses, each measured four times: 72 equations but only 18 independent.
    let mut data = Vec::new();
    for rep in 0..4 {
        for (k, m) in exp.calibration_measurements().into_iter().enumerate() {
            let mut m = m;
            m.id = (rep * 3 + k + 1).into();
            data.push(m);
        }
    }
    for method in [Method::FkLoop, Method::IkResidual] {
        let id = calib::identify(&nominal, &data, &options(method)).unwrap();
        assert!(id.rank <= 18, "{method:?}: rank {}", id.rank);
        assert_eq!(id.undetermined.len(), PARAMETERS - id.rank);
        assert!(id.undetermined.iter().all(|c| !c.terms.is_empty()));
        // The undetermined directions are left alone, not fitted to noise.
        let change = to_vector(&id.robot) - to_vector(&nominal);
        assert!(
            change.amax() < 2.0,
            "{method:?}: a parameter moved {:.3} mm",
            change.amax()
        );
    }
}

#[test]
fn cancelling_stops_identification() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default(), 1, 13, 0).unwrap();
    let err = calib::identify_with_progress(
        &nominal,
        &exp.calibration_measurements(),
        &options(Method::FkLoop),
        &mut |_, _| false,
    )
    .unwrap_err();
    assert_eq!(err, CalibError::Cancelled);
}

#[test]
fn calibration_reduces_validation_error() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default(), 1, 13, 20).unwrap();
    let id = calib::identify(
        &nominal,
        &exp.calibration_measurements(),
        &options(Method::FkLoop),
    )
    .unwrap();
    let v = exp.validation_measurements();
    let before = calib::summarize(&calib::pose_errors(&nominal, &v).unwrap());
    let after = calib::summarize(&calib::pose_errors(&id.robot, &v).unwrap());
    assert!(after.max_position_mm < before.max_position_mm / 8.0);
}

#[test]
fn compensation_puts_the_true_robot_on_target() {
    let nominal = sspm();
    let exp = simulate_experiment(&nominal, SimOptions::default().noise_free(), 5, 13, 0).unwrap();
    let id = calib::identify(
        &nominal,
        &exp.calibration_measurements(),
        &options(Method::FkLoop),
    )
    .unwrap();
    let truth = &exp.simulator.truth;
    let target = hexcal::model::Pose::new(3.0, -4.0, 104.0, 0.02, -0.03, 0.05);
    let commanded = id.robot.commanded_legs(&target);
    let reached = truth.forward_kinematics_commanded(&commanded);
    assert!(reached.converged);
    assert!((reached.pose.position - target.position).amax() < 1e-6);
    // Without compensation the nominal legs miss by the calibration error.
    let missed = truth.forward_kinematics_commanded(&nominal.commanded_legs(&target));
    assert!((missed.pose.position - target.position).amax() > 0.01);
}
