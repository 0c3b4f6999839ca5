//! Calibration planning against the simulator: the poses `analysis::plan` chooses must
//! leave a smaller error after calibration than random choices of the same size from the
//! same box (a new draw per robot), on true robots the planner has never seen (several seeds), with the
//! paper's clearance and CMM noise on every measurement.

use std::sync::atomic::AtomicBool;

use hexcal::analysis::plan::{PlanOptions, candidates, plan};
use hexcal::calib::{IdentifyOptions, compensation_errors, identify};
use hexcal::model::{Pose, Robot};
use hexcal::sim::{SimOptions, Simulator};

fn sspm() -> Robot {
    hexcal::io::parse_robot(
        include_str!("../assets/robots/sspm.toml"),
        std::path::Path::new("sspm.toml"),
    )
    .unwrap()
    .robot
}

/// The worst position error left at `check` poses when `model` compensates the true robot.
fn compensated_worst_mm(truth: &Robot, model: &Robot, check: &[Pose]) -> f64 {
    let e = compensation_errors(truth, model, check);
    assert!(e.iter().all(|v| v.is_finite()), "forward kinematics failed");
    e.into_iter().fold(0.0, f64::max)
}

/// Measures `targets` on the simulated robot of `seed`, identifies, and returns the worst
/// compensated error on `check`.
fn calibrate(nominal: &Robot, seed: u64, targets: &[Pose], check: &[Pose]) -> f64 {
    let mut sim = Simulator::new(nominal, SimOptions::default(), seed).unwrap();
    let data: Vec<_> = sim
        .measure(targets, 1)
        .unwrap()
        .into_iter()
        .map(|(m, _)| m)
        .collect();
    let id = identify(nominal, &data, &IdentifyOptions::default()).unwrap();
    compensated_worst_mm(&sim.truth, &id.robot, check)
}

#[test]
fn planned_poses_beat_random_poses_on_the_simulator() {
    let nominal = sspm();
    let options = PlanOptions {
        candidates: 3000,
        check_poses: 50,
        ..PlanOptions::default()
    };
    let p = plan(&nominal, &options, &AtomicBool::new(false), &|_, _| {}).unwrap();
    let check = candidates(&nominal, &options.region, 100, 77).unwrap();
    let (mut planned, mut random) = (Vec::new(), Vec::new());
    for seed in 11..16 {
        planned.push(calibrate(&nominal, seed, &p.targets, &check));
        let draw = candidates(&nominal, &options.region, 13, 1000 + seed).unwrap();
        random.push(calibrate(&nominal, seed, &draw, &check));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let ratio = mean(&random) / mean(&planned);
    assert!(
        ratio >= 1.5,
        "worst compensated error, planned {planned:?} mm against random {random:?} mm: only {ratio:.2}×"
    );
    // The prediction orders the two designs the same way.
    assert!(p.quality.worst_position_mm < p.random_quality.worst_position_mm);
}
