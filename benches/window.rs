//! The window's own paths, timed as the window runs them (feature `gui`), beside the
//! command line's, on the SSPM robot (`assets/robots/sspm.toml`):
//!
//! - `window_plan/window_default`: the Analysis tab's planner with its defaults (13 poses
//!   from 10,000 candidates): `AnalysisState::start_plan` on a helper thread, the result
//!   waited for, as the window polls it. No window is drawn: what the window adds on top
//!   (its frames while the job runs) is measured under Xvfb (README, Performance).
//! - `window_plan/cli_default`: `hexcal plan`'s call, `plan` with the options the command
//!   line builds from its defaults (`instrument_noise` for the CMM's 0.6 µm).
//!
//! Before timing, one run of each prints (stderr) what it planned, and the two plans are
//! checked to be the same, so the timed work is the same work.
//!
//! Run with `cargo bench --bench window` (about a minute).

use std::hint::black_box;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use hexcal::analysis::plan::{Instrument, Plan, PlanOptions, instrument_noise, plan};
use hexcal::model::Robot;
use hexcal::ui::state::analysis::AnalysisState;

fn robot() -> Robot {
    hexcal::io::parse_robot(
        include_str!("../assets/robots/sspm.toml"),
        Path::new("assets/robots/sspm.toml"),
    )
    .unwrap_or_else(|e| panic!("{e}"))
    .robot
}

/// The window's planner: the Analysis tab's state as it starts, its job waited for.
fn window_plan(robot: &Robot) -> Plan {
    let mut a = AnalysisState::new(Some(robot));
    a.start_plan(robot, || {});
    a.plan_job
        .take()
        .expect("a plan job")
        .wait()
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `hexcal plan --robot sspm.toml`'s options.
fn cli_options(robot: &Robot) -> PlanOptions {
    PlanOptions {
        noise: instrument_noise(Instrument::Cmm, Instrument::Cmm.default_noise_mm(), robot),
        ..PlanOptions::default()
    }
}

fn cli_plan(robot: &Robot, options: &PlanOptions) -> Plan {
    plan(robot, options, &AtomicBool::new(false), &|_, _| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn bench_window(c: &mut Criterion) {
    let robot = robot();
    let options = cli_options(&robot);
    let t = std::time::Instant::now();
    let w = window_plan(&robot);
    let tw = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let p = cli_plan(&robot, &options);
    let tc = t.elapsed().as_secs_f64();
    eprintln!(
        "window check: the window planned {} poses from {} candidates in {tw:.2} s, the command \
         line's call in {tc:.2} s; {} sweeps, {} exchanges, log det {:.2}",
        w.targets.len(),
        w.candidates,
        w.history.len() - 1,
        w.exchanges,
        w.quality.log_det
    );
    assert_eq!(
        w.targets, p.targets,
        "the window's plan is the command line's"
    );

    let mut group = c.benchmark_group("window_plan");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.measurement_time(Duration::from_secs(12));
    group.bench_function("window_default", |b| {
        b.iter(|| window_plan(black_box(&robot)))
    });
    group.bench_function("cli_default", |b| {
        b.iter(|| cli_plan(&robot, black_box(&options)))
    });
    group.finish();
}

criterion_group!(benches, bench_window);
criterion_main!(benches);
