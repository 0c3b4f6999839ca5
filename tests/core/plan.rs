//! Calibration planning against the simulator: the poses `analysis::plan` chooses must
//! leave a smaller error after calibration than random choices of the same size from the
//! same box (a new draw per robot), on true robots the planner has never seen (several seeds), with the
//! paper's clearance and CMM noise on every measurement; the same for a laser tracker in two
//! sessions with its frames and the reflector identified. Then `hexcal plan` itself: the
//! paper's plan unchanged by flags that restate it, a tracker plan's sessions in the targets
//! CSV, and each new flag refused by name.

use std::sync::atomic::AtomicBool;

use hexcal::analysis::plan::{
    Instrument, PlanOptions, PlanSetup, candidates, instrument_noise, plan,
};
use hexcal::calib::identify::NoiseModel;
use hexcal::calib::{IdentifyOptions, ModelParts, compensation_errors, identify};
use hexcal::measurement::MeasuredKind;
use hexcal::model::{Pose, Robot, Tool};
use hexcal::sim::tracker::{
    ToolChoice, TrackerExperiment, TrackerOptions, simulate_tracker_experiment,
};
use hexcal::sim::{SimOptions, Simulator};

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

/// A tracker experiment's truth (points, `sessions` frames, the reflector at `tool`), with
/// the instrument noise `noise_mm` and, when `scale`, leg scale errors.
fn tracker_truth(
    nominal: &Robot,
    seed: u64,
    tool: Tool,
    noise_mm: f64,
    scale: bool,
) -> TrackerExperiment {
    let options = TrackerOptions {
        sim: SimOptions {
            position_noise_mm: noise_mm,
            ..SimOptions::default()
        },
        target: MeasuredKind::Point,
        sessions: 2,
        tool: ToolChoice::Given(tool),
        scale_error: if scale { 5e-4 } else { 0.0 },
        ..TrackerOptions::default()
    };
    simulate_tracker_experiment(nominal, options, seed, 0, 0).unwrap()
}

/// Measures `targets` (target k in `sessions[k]`) on `exp`'s machine, identifies `parts`
/// with the instrument's noise, and returns the worst position error of the reflector the
/// tracker sees at `check` (in both sessions) when the identified model places it.
fn calibrate_tracker(
    nominal: &Robot,
    exp: &mut TrackerExperiment,
    targets: &[Pose],
    sessions: &[String],
    parts: ModelParts,
    noise_mm: f64,
    check: &[Pose],
) -> f64 {
    let planned: Vec<(Pose, String)> = targets
        .iter()
        .copied()
        .zip(sessions.iter().cloned())
        .collect();
    let data: Vec<_> = exp
        .measure_targets(&planned, 1)
        .unwrap()
        .into_iter()
        .map(|(m, _)| m)
        .collect();
    let options = IdentifyOptions {
        parts,
        noise: NoiseModel {
            position_noise_mm: noise_mm,
            ..NoiseModel::default()
        },
        ..IdentifyOptions::default()
    };
    let id = identify(nominal, &data, &options).unwrap();
    // No clearance at the check poses: the error is the model's alone, as for the CMM.
    let still = vec![[0.0; 6]; check.len()];
    let mut worst = 0.0f64;
    for session in exp.sessions() {
        let e = exp.tracking_errors(&id.robot, &id.frames, &session, check, &still);
        assert!(e.iter().all(|v| v.is_finite()), "forward kinematics failed");
        worst = e.into_iter().fold(worst, f64::max);
    }
    worst
}

#[test]
fn a_planned_tracker_set_beats_a_random_one_on_the_simulator() {
    // A laser tracker seeing one reflector on the platform, moved once (two sessions), its
    // frames and the reflector's place identified with the joints (the default model for
    // points); the plan is made for exactly that, and both sets are measured on the same
    // true robots and judged on the same other poses.
    let nominal = sspm();
    let noise = 0.005;
    let tool = Tool::Point(nalgebra::Vector3::new(30.0, -20.0, 15.0));
    let poses = 20;
    let setup = PlanSetup {
        sessions: 2,
        tool: Some(tool),
        ..PlanSetup::for_instrument(Instrument::Points)
    };
    let options = PlanOptions {
        poses,
        candidates: 3000,
        check_poses: 50,
        noise: instrument_noise(Instrument::Points, noise, &nominal),
        setup,
        ..PlanOptions::default()
    };
    let p = plan(&nominal, &options, &AtomicBool::new(false), &|_, _| {}).unwrap();
    let check = candidates(&nominal, &options.region, 100, 77).unwrap();
    let (mut planned, mut random) = (Vec::new(), Vec::new());
    for seed in 11..16 {
        let mut exp = tracker_truth(&nominal, seed, tool, noise, false);
        planned.push(calibrate_tracker(
            &nominal,
            &mut exp,
            &p.targets,
            &p.sessions,
            setup.parts,
            noise,
            &check,
        ));
        let draw = candidates(&nominal, &options.region, poses, 1000 + seed).unwrap();
        random.push(calibrate_tracker(
            &nominal,
            &mut exp,
            &draw,
            &p.sessions,
            setup.parts,
            noise,
            &check,
        ));
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let ratio = mean(&planned) / mean(&random);
    eprintln!(
        "tracker, {poses} points in 2 sessions: worst compensated error planned {:.2} µm, random {:.2} µm, ratio {ratio:.2}",
        mean(&planned) * 1e3,
        mean(&random) * 1e3
    );
    assert!(
        ratio <= 0.7,
        "worst compensated error, planned {planned:?} mm against random {random:?} mm: {ratio:.2}× of random"
    );
    assert!(p.quality.worst_position_mm < p.random_quality.worst_position_mm);
}

// ---- the command line ----------------------------------------------------------------------

use crate::common::cli::{Sandbox, assert_one_error, assert_success, text};
use crate::common::fixtures::sspm;

const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/robots/sspm.toml");
const INFORMATIONAL: [&str; 3] = ["loaded robot ", "sweep ", "planned "];

fn plan_cli(s: &Sandbox, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "plan", "--robot", ROBOT, "--out", "t.csv", "--json", "p.json",
    ];
    args.extend(extra);
    s.run(&args)
}

#[test]
fn the_cmm_default_is_the_papers_plan_whatever_flags_restate_it() {
    // The paper's set-up said out loud plans what no flag plans, byte for byte, and that is
    // the library's paper plan.
    let s = Sandbox::new();
    let bare = plan_cli(&s, &["--candidates", "400"]);
    assert_success(&bare);
    let (csv, json) = (s.read("t.csv"), s.read("p.json"));
    let said = plan_cli(
        &s,
        &[
            "--candidates",
            "400",
            "--instrument",
            "cmm",
            "--model",
            "joints",
            "--noise",
            "0.0006",
        ],
    );
    assert_success(&said);
    assert_eq!(bare.stdout, said.stdout);
    assert_eq!(s.read("t.csv"), csv);
    assert_eq!(s.read("p.json"), json);
    let stdout = text(&bare.stdout);
    assert_eq!(stdout.lines().count(), 3, "the table alone:\n{stdout}");
    assert!(stdout.starts_with("design "), "{stdout}");
    let csv = String::from_utf8(csv).unwrap();
    assert!(csv.starts_with("pose,x,y,z,alpha,beta,gamma\n"), "{csv}");
    let options = PlanOptions {
        candidates: 400,
        ..PlanOptions::default()
    };
    let p = plan(&sspm(), &options, &AtomicBool::new(false), &|_, _| {}).unwrap();
    let read = hexcal::io::read_targets(&s.path("t.csv")).unwrap();
    assert_eq!(read.iter().map(|(_, t)| *t).collect::<Vec<_>>(), p.targets);
    assert!(!text(&json).contains("\"setup\""));
}

#[test]
fn a_tracker_plan_writes_its_sessions_in_turn() {
    let s = Sandbox::new();
    let out = plan_cli(
        &s,
        &[
            "--instrument",
            "points",
            "--sessions",
            "2",
            "--tool",
            "30,-20,15",
            "--poses",
            "16",
            "--candidates",
            "400",
        ],
    );
    assert_success(&out);
    let stdout = text(&out.stdout);
    for want in [
        "instrument points, 2 sessions in turn, model joints,base-frame,tool: 57 parameters, 12 of them in the gauge; noise σ 5 µm per axis; target at 30,-20,15 (mm)",
        "session frames, position (µm)",
        "session frames, rotation (µrad)",
        "tool, position (µm)",
        "in the session's frame",
    ] {
        assert!(stdout.contains(want), "{want:?} missing:\n{stdout}");
    }
    let csv = s.read_string("t.csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("pose,x,y,z,alpha,beta,gamma,session"));
    for (k, line) in lines.enumerate() {
        let want = format!(",session-{}", k % 2 + 1);
        assert!(line.ends_with(&want), "row {}: {line}", k + 1);
    }
    // Readers of targets take the file as it is.
    assert_eq!(
        hexcal::io::read_targets(&s.path("t.csv")).unwrap().len(),
        16
    );
    let doc: serde_json::Value = serde_json::from_str(&s.read_string("p.json")).unwrap();
    assert_eq!(doc["setup"]["instrument"], "points");
    assert_eq!(doc["setup"]["gauge"], 12);
    assert_eq!(doc["setup"]["part_names"].as_array().unwrap().len(), 15);
    assert_eq!(doc["sessions"][1], "session-2");
    assert_eq!(
        doc["planned"]["parts_std_dev"].as_array().unwrap().len(),
        15
    );
}

#[test]
fn plan_flags_are_checked_each_by_name() {
    let s = Sandbox::new();
    let points = ["--instrument", "points"];
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (
            vec!["--sessions", "2"],
            vec!["--sessions", "CMM", "points or frames"],
        ),
        (
            vec!["--instrument", "points", "--sessions", "0"],
            vec!["--sessions", "at least 1"],
        ),
        (vec!["--model", "joints,wheels"], vec!["--model", "wheels"]),
        (vec!["--model", "scale"], vec!["--model", "joints"]),
        (
            vec!["--model", "joints,base-frame"],
            vec!["--model", "base-frame", "points or frames"],
        ),
        (
            [&points[..], &["--tool", "1,2"]].concat(),
            vec!["--tool", "2 numbers", "x,y,z"],
        ),
        (
            [&points[..], &["--tool", "1,x,3"]].concat(),
            vec!["--tool", "value 2", "'x'"],
        ),
        (
            [&points[..], &["--tool", "1,2,3,0,0,0"]].concat(),
            vec!["--tool", "--instrument frames"],
        ),
        (vec!["--noise", "0"], vec!["--noise", "positive"]),
        (
            [&points[..], &["--noise", "-0.001"]].concat(),
            vec!["--noise", "positive"],
        ),
        (
            [&points[..], &["--sessions", "2", "--poses", "14"]].concat(),
            vec!["14 poses", "45 parameters", "plan at least 15"],
        ),
        // Points without the tool fitted: no design determines the platform joints turned
        // about the target (every design's information matrix is singular; its log det was
        // -inf and its σ 10⁸ µm).
        (
            [
                &points[..],
                &["--model", "joints,scale", "--tool", "30,-20,15"],
            ]
            .concat(),
            vec![
                "point instrument",
                "turned about the target",
                "model joints,scale,tool",
            ],
        ),
    ];
    for (flags, needles) in cases {
        let out = plan_cli(&s, &flags);
        assert_one_error(&out, &INFORMATIONAL, &needles);
        assert!(
            !s.exists("t.csv") && !s.exists("p.json"),
            "{flags:?} wrote a file"
        );
    }
    // clap's own refusal of an unknown instrument names the flag and the choices.
    let out = plan_cli(&s, &["--instrument", "laser"]);
    assert!(!out.status.success());
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("--instrument") && stderr.contains("expected cmm, points or frames"),
        "{stderr}"
    );
    assert!(!s.exists("t.csv"));
}
