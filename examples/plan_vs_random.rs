//! Planned against random calibration poses on the simulator: for each of 10 simulated
//! true robots, 13 planned and 13 random poses (a new random draw from the same box for
//! each robot) are
//! measured with the paper's clearance and CMM noise, identified, and the worst error left
//! after compensation is taken over 200 other poses. Prints the figures in the README.
//!
//! `cargo run --release --example plan_vs_random`
//!
//! With `points` (`cargo run --release --example plan_vs_random -- points`), the same for a
//! laser tracker: 20 points in two sessions (the tracker moved once, each session its own
//! frame), the reflector at 30, -20, 15 mm on the platform, 5 µm tracker noise, and the
//! default model for points (joints, base-frame, tool); the plan is `hexcal plan
//! --instrument points --sessions 2 --tool 30,-20,15 --poses 20`, and the error is the
//! reflector's as the tracker sees it when the identified model places it (both sessions).

use std::sync::atomic::AtomicBool;

use hexcal::analysis::plan::{
    Instrument, PlanOptions, PlanSetup, candidates, instrument_noise, plan,
};
use hexcal::calib::identify::NoiseModel;
use hexcal::calib::{IdentifyOptions, compensation_errors, identify};
use hexcal::measurement::MeasuredKind;
use hexcal::model::{Pose, Robot, Tool};
use hexcal::sim::tracker::{ToolChoice, TrackerOptions, simulate_tracker_experiment};
use hexcal::sim::{SimOptions, Simulator};

fn compensated(truth: &Robot, model: &Robot, check: &[Pose]) -> (f64, f64) {
    worst_and_rms(&compensation_errors(truth, model, check))
}

fn worst_and_rms(errs: &[f64]) -> (f64, f64) {
    let worst = errs.iter().copied().fold(0.0, f64::max);
    let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
    (worst, rms)
}

/// The tracker's case (see the module's doc).
fn points(nominal: &Robot) {
    let noise = 0.005;
    let tool = Tool::Point(nalgebra::Vector3::new(30.0, -20.0, 15.0));
    let setup = PlanSetup {
        sessions: 2,
        tool: Some(tool),
        ..PlanSetup::for_instrument(Instrument::Points)
    };
    let options = PlanOptions {
        poses: 20,
        noise: instrument_noise(Instrument::Points, noise, nominal),
        setup,
        ..PlanOptions::default()
    };
    let t = std::time::Instant::now();
    let p = plan(nominal, &options, &AtomicBool::new(false), &|_, _| {}).expect("a plan");
    println!(
        "plan: {} points in 2 sessions from {} candidates in {:.2} s; predicted worst 1σ error {:.2} µm (random {:.2} µm)",
        p.targets.len(),
        p.candidates,
        t.elapsed().as_secs_f64(),
        p.quality.worst_position_mm * 1e3,
        p.random_quality.worst_position_mm * 1e3
    );
    let check = candidates(nominal, &options.region, 200, 4242).expect("check poses");
    let still = vec![[0.0; 6]; check.len()];
    let identify_options = IdentifyOptions {
        parts: setup.parts,
        noise: NoiseModel {
            position_noise_mm: noise,
            ..NoiseModel::default()
        },
        ..IdentifyOptions::default()
    };
    let mut sums = [0.0; 4];
    println!("seed  planned worst / rms (µm)   random worst / rms (µm)");
    for seed in 1..=10u64 {
        let mut row = [0.0; 4];
        let random = candidates(nominal, &options.region, 20, 1000 + seed).expect("random poses");
        let mut exp = simulate_tracker_experiment(
            nominal,
            TrackerOptions {
                sim: SimOptions {
                    position_noise_mm: noise,
                    ..SimOptions::default()
                },
                target: MeasuredKind::Point,
                sessions: 2,
                tool: ToolChoice::Given(tool),
                ..TrackerOptions::default()
            },
            seed,
            0,
            0,
        )
        .expect("a tracker's truth");
        for (k, targets) in [&p.targets, &random].into_iter().enumerate() {
            let in_sessions: Vec<(Pose, String)> = targets
                .iter()
                .copied()
                .zip(p.sessions.iter().cloned())
                .collect();
            let data: Vec<_> = exp
                .measure_targets(&in_sessions, 1)
                .expect("measured")
                .into_iter()
                .map(|(m, _)| m)
                .collect();
            let id = identify(nominal, &data, &identify_options).expect("identified");
            let errs: Vec<f64> = exp
                .sessions()
                .iter()
                .flat_map(|s| exp.tracking_errors(&id.robot, &id.frames, s, &check, &still))
                .collect();
            let (w, r) = worst_and_rms(&errs);
            row[2 * k] = w;
            row[2 * k + 1] = r;
        }
        print_row(seed, &row);
        for k in 0..4 {
            sums[k] += row[k] / 10.0;
        }
    }
    print_mean(&sums);
}

fn print_row(seed: u64, row: &[f64; 4]) {
    println!(
        "{seed:>4}  {:>10.2} / {:<10.2}      {:>10.2} / {:<10.2}",
        row[0] * 1e3,
        row[1] * 1e3,
        row[2] * 1e3,
        row[3] * 1e3
    );
}

fn print_mean(sums: &[f64; 4]) {
    println!(
        "mean  {:>10.2} / {:<10.2}      {:>10.2} / {:<10.2}   worst ratio {:.2}× (planned {:.2}× of random)",
        sums[0] * 1e3,
        sums[1] * 1e3,
        sums[2] * 1e3,
        sums[3] * 1e3,
        sums[2] / sums[0],
        sums[0] / sums[2]
    );
}

fn main() {
    let nominal = hexcal::io::parse_robot(
        include_str!("../assets/robots/sspm.toml"),
        std::path::Path::new("sspm.toml"),
    )
    .expect("the SSPM robot")
    .robot;
    if std::env::args().nth(1).as_deref() == Some("points") {
        points(&nominal);
        return;
    }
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
        print_row(seed, &row);
        for k in 0..4 {
            sums[k] += row[k] / 10.0;
        }
    }
    print_mean(&sums);
}
