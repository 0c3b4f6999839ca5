//! The clearance analysis and pose planning of `hexcal::analysis` on the SSPM robot
//! (`assets/robots/sspm.toml`), with the paper's clearance (`ClearanceModel::default()`).
//!
//! - `analysis_pose/clearance_at_home`: `clearance_at` at home (J⁻¹, the per-axis bounds,
//!   the 64 corners, the leg angles) for one pose.
//! - `analysis_pose/monte_carlo_100k`: `monte_carlo` with 100,000 samples at home.
//! - `analysis_map/height_200x200`: `clearance_map` on a 200 × 200 grid of
//!   `Slice::Height { z_mm: home z, half_mm: 40.0 }`, `MapValue::WorstPosition`, rows on all
//!   cores (rayon; set `RAYON_NUM_THREADS=1` for the single-thread figure).
//! - `analysis_map/tilt_200x200`: the same on `Slice::Tilt { half_rad: 0.35 }`.
//! - `analysis_plan/plan_default`: `plan` with `PlanOptions::default()` (13 poses from
//!   10,000 candidates).
//!
//! Before timing, one run of each map and of the plan prints (stderr) what it computed, so
//! the timed work is known to be the real thing (cells out of the stroke, exchanges).
//!
//! Run with `cargo bench --bench analysis` (a few minutes).

use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::time::Duration;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use hexcal::analysis::clearance::{
    ClearanceModel, MapValue, Slice, clearance_at, clearance_map, monte_carlo,
};
use hexcal::analysis::plan::{PlanOptions, plan};
use hexcal::model::Robot;

/// Grid size of the maps (cells per side).
const MAP_N: usize = 200;
/// Monte Carlo samples.
const SAMPLES: usize = 100_000;
const SEED: u64 = 2013;

fn robot() -> Robot {
    hexcal::io::parse_robot(
        include_str!("../assets/robots/sspm.toml"),
        Path::new("assets/robots/sspm.toml"),
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .robot
}

fn height_slice(robot: &Robot) -> Slice {
    Slice::Height {
        z_mm: robot.home.position.z,
        half_mm: 40.0,
    }
}

const TILT_SLICE: Slice = Slice::Tilt { half_rad: 0.35 };

fn map(
    robot: &Robot,
    model: &ClearanceModel,
    slice: Slice,
) -> hexcal::analysis::clearance::ClearanceMap {
    let progress = AtomicUsize::new(0);
    let cancel = AtomicBool::new(false);
    clearance_map(
        robot,
        model,
        slice,
        MapValue::WorstPosition,
        MAP_N,
        &progress,
        &cancel,
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// Non-timing check: what the timed calls compute.
fn report(robot: &Robot, model: &ClearanceModel) {
    let threads = rayon::current_num_threads();
    for (name, slice) in [("height", height_slice(robot)), ("tilt", TILT_SLICE)] {
        let m = map(robot, model, slice);
        let (lo, hi) = m.value_range().unwrap_or((f64::NAN, f64::NAN));
        eprintln!(
            "analysis check: {name} map {MAP_N}×{MAP_N} on {threads} thread(s): {} unreachable, \
             {} singular, worst position {:.2}–{:.2} µm",
            m.unreachable,
            m.singular,
            lo * 1e3,
            hi * 1e3
        );
    }
    let cancel = AtomicBool::new(false);
    let p =
        plan(robot, &PlanOptions::default(), &cancel, &|_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    eprintln!(
        "analysis check: plan: {} poses from {} usable candidates, {} sweeps, {} exchanges, \
         log det {:.2} (random {:.2})",
        p.targets.len(),
        p.candidates,
        p.history.len() - 1,
        p.exchanges,
        p.quality.log_det,
        p.random_quality.log_det
    );
}

fn bench_analysis(c: &mut Criterion) {
    let robot = robot();
    let model = ClearanceModel::default();
    let home = robot.home;
    report(&robot, &model);

    let mut group = c.benchmark_group("analysis_pose");
    group.bench_function("clearance_at_home", |b| {
        b.iter(|| clearance_at(&robot, black_box(&home), &model).expect("not singular"))
    });
    let at = clearance_at(&robot, &home, &model).expect("not singular");
    group.sample_size(20);
    group.bench_function("monte_carlo_100k", |b| {
        b.iter(|| monte_carlo(black_box(&at), SAMPLES, SEED))
    });
    group.finish();

    let mut group = c.benchmark_group("analysis_map");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    group.bench_function("height_200x200", |b| {
        b.iter(|| map(&robot, &model, black_box(height_slice(&robot))))
    });
    group.bench_function("tilt_200x200", |b| {
        b.iter(|| map(&robot, &model, black_box(TILT_SLICE)))
    });
    group.finish();

    // Half a second to a second per call: flat sampling (ten samples of equal size).
    let mut group = c.benchmark_group("analysis_plan");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.measurement_time(Duration::from_secs(12));
    let options = PlanOptions::default();
    let cancel = AtomicBool::new(false);
    group.bench_function("plan_default", |b| {
        b.iter(|| plan(&robot, black_box(&options), &cancel, &|_, _| {}).expect("plans"))
    });
    group.finish();
}

criterion_group!(benches, bench_analysis);
criterion_main!(benches);
