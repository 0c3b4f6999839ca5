//! Cost of identifying the 42 parameters (`hexcal::calib::identify`) on the SSPM robot.
//!
//! - `identify_demo_13_poses/{fk-loop,ik-residual}`: the 13-pose demo dataset
//!   (`assets/datasets/sspm-demo/measurements.csv`) with each residual formulation; one
//!   iteration is one complete identification (`benches/scipy_compare.py` solves the same
//!   fk-loop problem with scipy for comparison).
//! - `identify_fk_loop_scaling/{300,1000,3000}`: fk-loop on simulated experiments
//!   (`simulate_experiment(.., SimOptions::default(), seed, n, 0)`). One iteration is one
//!   complete identification of `n` poses; the throughput line (poses/s) shows whether the
//!   cost grows linearly with the pose count.
//!
//! - `identify_tracker_all_parts/1000`: 1,000 tracker poses (`sim::tracker`: a point target
//!   with a tool, two sessions, leg scale and quadratic errors, 2 µm tracker noise) identified
//!   with every part of the model (`ModelParts::ALL`, fk-loop): the cost of a real set-up
//!   next to the 1,000-pose fk-loop one above.
//!
//! - `choose_model_tracker/1000`: `--model auto` on the same 1,000 tracker points
//!   (`calib::choose_model`): all 12 candidates, each fitted to all points and in 5 folds,
//!   side by side on rayon's threads. The 6 without `base-frame` are refused before any fit
//!   (the nominal robot misses the trackers' points by 2 m), so 36 identifications are timed.
//!
//! Before timing, each problem is solved once and its iteration count and final error are
//! printed (stderr), so a change in the number of solver steps is not mistaken for a change
//! in the cost per step.
//!
//! Run with `cargo bench --bench identification`.

use std::path::Path;
use std::time::Duration;

use criterion::{
    BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use hexcal::calib::{
    IdentifyOptions, Method, ModelParts, NoiseModel, choose_model, identify, pose_errors,
    pose_errors_in, summarize,
};
use hexcal::measurement::Measurement;
use hexcal::model::Robot;
use hexcal::sim::tracker::{ToolChoice, TrackerOptions, simulate_tracker_experiment};
use hexcal::sim::{SimOptions, simulate_experiment};

/// Seed of the simulated experiments.
const SEED: u64 = 7;
/// Pose counts of the scaling benchmark.
const SIZES: [usize; 3] = [300, 1000, 3000];

fn asset(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn options(method: Method) -> IdentifyOptions {
    IdentifyOptions {
        method,
        ..Default::default()
    }
}

/// Solves once outside the timing and reports what the solver did.
fn report(label: &str, robot: &Robot, data: &[Measurement], method: Method) {
    let id = identify(robot, data, &options(method)).unwrap_or_else(|e| panic!("{label}: {e}"));
    let after = pose_errors(&id.robot, data)
        .map(|e| summarize(&e).max_position_mm * 1000.0)
        .unwrap_or(f64::NAN);
    eprintln!(
        "identification check: {label} {}: {} poses, converged {}, {} iterations, rank {}, max position error after {after:.2} µm",
        method.name(),
        data.len(),
        id.converged,
        id.iterations,
        id.rank,
    );
}

fn bench_demo(c: &mut Criterion) {
    let robot = hexcal::io::read_robot(&asset("assets/robots/sspm.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
        .robot;
    let data =
        hexcal::io::read_measurements(&asset("assets/datasets/sspm-demo/measurements.csv"), &robot)
            .unwrap_or_else(|e| panic!("{e}"))
            .measurements;

    let mut group = c.benchmark_group(format!("identify_demo_{}_poses", data.len()));
    for method in [Method::FkLoop, Method::IkResidual] {
        report("demo", &robot, &data, method);
        group.bench_function(method.name(), |b| {
            b.iter(|| identify(&robot, &data, &options(method)).expect("identification"))
        });
    }
    group.finish();
}

fn bench_scaling(c: &mut Criterion) {
    let robot = hexcal::io::read_robot(&asset("assets/robots/sspm.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
        .robot;

    let mut group = c.benchmark_group("identify_fk_loop_scaling");
    // Each iteration is a whole identification (up to a few hundred ms at 3000 poses):
    // few samples, flat sampling, short warm-up, so the suite runs in minutes on 2 cores.
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    for n in SIZES {
        let data = simulate_experiment(&robot, SimOptions::default(), SEED, n, 0)
            .unwrap_or_else(|e| panic!("{e}"))
            .calibration_measurements();
        report("simulated", &robot, &data, Method::FkLoop);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::from_parameter(n), &data, |b, data| {
            b.iter(|| identify(&robot, data, &options(Method::FkLoop)).expect("identification"))
        });
    }
    group.finish();
}

/// The tracker's noise (mm per axis) in the simulated experiment and in the noise model.
const TRACKER_NOISE_MM: f64 = 0.002;

/// `n` points of the tracker experiment (two sessions, a random tool, leg scale and
/// quadratic errors, 2 µm noise) and the options identifying every part with that noise.
fn tracker_problem(robot: &Robot, n: usize) -> (Vec<Measurement>, IdentifyOptions) {
    let tracker = TrackerOptions {
        sim: SimOptions {
            position_noise_mm: TRACKER_NOISE_MM,
            ..Default::default()
        },
        sessions: 2,
        tool: ToolChoice::Random,
        scale_error: 5e-4,
        quadratic_error: 2e-5,
        ..Default::default()
    };
    let data = simulate_tracker_experiment(robot, tracker, SEED, n, 0)
        .unwrap_or_else(|e| panic!("{e}"))
        .calibration_measurements();
    let options = IdentifyOptions {
        parts: ModelParts::ALL,
        noise: NoiseModel {
            position_noise_mm: TRACKER_NOISE_MM,
            ..Default::default()
        },
        ..Default::default()
    };
    (data, options)
}

fn bench_tracker(c: &mut Criterion) {
    let robot = hexcal::io::read_robot(&asset("assets/robots/sspm.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
        .robot;
    let n = 1000;
    let (data, options) = tracker_problem(&robot, n);
    let id = identify(&robot, &data, &options).unwrap_or_else(|e| panic!("tracker: {e}"));
    let after = pose_errors_in(&id.robot, &id.frames, &data)
        .map(|e| summarize(&e).rms_position_mm * 1000.0)
        .unwrap_or(f64::NAN);
    eprintln!(
        "identification check: tracker fk-loop, all parts: {} poses, converged {}, {} iterations, rank {}/{} (gauge {}), rms position error after {after:.2} µm",
        data.len(),
        id.converged,
        id.iterations,
        id.rank,
        id.layout.len(),
        id.gauge,
    );

    let mut group = c.benchmark_group("identify_tracker_all_parts");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    group.throughput(Throughput::Elements(n as u64));
    group.bench_with_input(BenchmarkId::from_parameter(n), &data, |b, data| {
        b.iter(|| identify(&robot, data, &options).expect("identification"))
    });
    group.finish();
}

fn bench_choice(c: &mut Criterion) {
    let robot = hexcal::io::read_robot(&asset("assets/robots/sspm.toml"))
        .unwrap_or_else(|e| panic!("{e}"))
        .robot;
    let n = 1000;
    let (data, options) = tracker_problem(&robot, n);
    let folds = hexcal::calib::choice::DEFAULT_FOLDS;
    let started = std::time::Instant::now();
    let choice = choose_model(&robot, &data, &options, folds, &mut |_, _| true)
        .unwrap_or_else(|e| panic!("model choice: {e}"));
    eprintln!(
        "model choice check: {} points, {} candidates × (1 + {folds}) fits in {:.2} s, chose {} ({} parameters)",
        data.len(),
        choice.candidates.len(),
        started.elapsed().as_secs_f64(),
        choice.candidates[choice.chosen].name(),
        choice.candidates[choice.chosen].parameters,
    );
    for k in &choice.candidates {
        match k.scores() {
            Some(s) => eprintln!(
                "  {:<40} {:>3} parameters  fit {:.2} µm  cross-validated {:.2} ± {:.2} µm",
                k.name(),
                k.parameters,
                s.fit_rms_position_mm * 1e3,
                s.cv_rms_position_mm * 1e3,
                s.cv_standard_error_mm * 1e3
            ),
            None => eprintln!(
                "  {:<40} {:>3} parameters  not fittable",
                k.name(),
                k.parameters
            ),
        }
    }

    let mut group = c.benchmark_group("choose_model_tracker");
    group
        .sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    group.throughput(Throughput::Elements(n as u64));
    group.bench_with_input(BenchmarkId::from_parameter(n), &data, |b, data| {
        b.iter(|| {
            choose_model(&robot, data, &options, folds, &mut |_, _| true).expect("model choice")
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_demo,
    bench_scaling,
    bench_tracker,
    bench_choice
);
criterion_main!(benches);
