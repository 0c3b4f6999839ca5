//! Planned against random calibration poses on the simulator: for each of 10 simulated
//! true robots, 13 planned and 13 random poses (a new random draw from the same box for
//! each robot) are
//! measured with the paper's clearance and CMM noise, identified, and the worst error left
//! after compensation is taken over 200 other poses. Prints the figures in the README.
//!
//! `cargo run --release --example plan_vs_random`

use std::sync::atomic::AtomicBool;

use hexcal::analysis::plan::{PlanOptions, candidates, plan};
use hexcal::calib::{IdentifyOptions, compensation_errors, identify};
use hexcal::model::{Pose, Robot};
use hexcal::sim::{SimOptions, Simulator};

fn compensated(truth: &Robot, model: &Robot, check: &[Pose]) -> (f64, f64) {
    let errs = compensation_errors(truth, model, check);
    let worst = errs.iter().copied().fold(0.0, f64::max);
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    (worst, rms)
}

fn main() {
    let nominal = hexcal::io::parse_robot(
        include_str!("../assets/robots/sspm.toml"),
        std::path::Path::new("sspm.toml"),
    )
    .expect("the SSPM robot")
    .robot;
    let options = PlanOptions::default();
    let t = std::time::Instant::now();
    let p = plan(&nominal, &options, &AtomicBool::new(false), &|_, _| {}).expect("a plan");
    println!(
        "plan: {} poses from {} candidates in {:.2} s; predicted worst 1σ error {:.2} µm (random {:.2} µm)",
        p.targets.len(),
        p.candidates,
        t.elapsed().as_secs_f64(),
        p.quality.worst_position_mm * 1e3,
        p.random_quality.worst_position_mm * 1e3
    );
    let check = candidates(&nominal, &options.region, 200, 4242).expect("check poses");
    let mut sums = [0.0; 4];
    println!("seed  planned worst / rms (µm)   random worst / rms (µm)");
    for seed in 1..=10u64 {
        let mut row = [0.0; 4];
        let random = candidates(&nominal, &options.region, 13, 1000 + seed).expect("random poses");
        for (k, targets) in [&p.targets, &random].into_iter().enumerate() {
            let mut sim = Simulator::new(&nominal, SimOptions::default(), seed).expect("sim");
            let data: Vec<_> = sim
                .measure(targets, 1)
                .expect("measured")
                .into_iter()
                .map(|(m, _)| m)
                .collect();
            let id = identify(&nominal, &data, &IdentifyOptions::default()).expect("identified");
            let (w, r) = compensated(&sim.truth, &id.robot, &check);
            row[2 * k] = w;
            row[2 * k + 1] = r;
        }
        println!(
            "{seed:>4}  {:>10.2} / {:<10.2}      {:>10.2} / {:<10.2}",
            row[0] * 1e3,
            row[1] * 1e3,
            row[2] * 1e3,
            row[3] * 1e3
        );
        for k in 0..4 {
            sums[k] += row[k] / 10.0;
        }
    }
    println!(
        "mean  {:>10.2} / {:<10.2}      {:>10.2} / {:<10.2}   worst ratio {:.2}×",
        sums[0] * 1e3,
        sums[1] * 1e3,
        sums[2] * 1e3,
        sums[3] * 1e3,
        sums[2] / sums[0]
    );
}
