//! Identification of real set-ups (docs/FORMATS.md, "Identification of real set-ups"; docs/MODEL.md,
//! "Beyond the paper") against the tracker simulator's known truth: every part recovered
//! from noise-free data, for frames and points, one and two sessions; σ honest on noisy
//! data; gross errors flagged and, with `robust`, not pulling the fit; cross-validation
//! equal to a hold-out made by hand; the old CMM files giving their reference results; the
//! leg model inverted exactly; the analytic Jacobian of each new part checked through the
//! convergence it gives; and the "done when": the compensated true robot within
//! 1.1× of the noise floor, with the gross poses the ones listed as outliers.

use crate::common;

use std::path::Path;

use crate::common::fixtures::sspm;
use hexcal::calib::cross::{cross_validate, errors_after};
use hexcal::calib::setup::{Param, Unit, machine_size};
use hexcal::calib::{
    self, Identification, IdentifyOptions, Method, ModelParts, NoiseModel, PARAMETERS,
    pose_errors_in,
};
use hexcal::measurement::{MeasuredKind, Measurement, PoseId};
use hexcal::model::{LEGS, Pose, Robot};
use hexcal::sim::SimOptions;
use hexcal::sim::tracker::{
    ToolChoice, TrackerExperiment, TrackerOptions, simulate_tracker_experiment,
};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The tracker's noise in the noisy experiments (mm, per axis): a few µm, like the legs'
/// clearance, so that both noises matter.
const TRACKER_NOISE_MM: f64 = 0.002;

/// A tracker experiment with every part drawn: scale and quadratic errors, a random tool,
/// `sessions` placements of the instrument.
fn tracker_options(kind: MeasuredKind, sessions: usize, noise_free: bool) -> TrackerOptions {
    let sim = SimOptions {
        position_noise_mm: TRACKER_NOISE_MM,
        angle_noise_rad: TRACKER_NOISE_MM / 40.0,
        ..Default::default()
    };
    TrackerOptions {
        sim: if noise_free { sim.noise_free() } else { sim },
        target: kind,
        sessions,
        tool: ToolChoice::Random,
        scale_error: 5e-4,
        quadratic_error: 2e-5,
        ..Default::default()
    }
}

fn experiment(options: TrackerOptions, seed: u64, poses: usize) -> TrackerExperiment {
    simulate_tracker_experiment(&sspm(), options, seed, poses, 0).unwrap()
}

/// Identification options matching the simulator's noise, with every part on.
fn all_parts(method: Method) -> IdentifyOptions {
    IdentifyOptions {
        method,
        parts: ModelParts::ALL,
        noise: NoiseModel {
            leg_mm: 0.0091 / 12f64.sqrt(),
            position_noise_mm: TRACKER_NOISE_MM,
            angle_noise_rad: TRACKER_NOISE_MM / 40.0,
        },
        ..Default::default()
    }
}

/// `a − b` with angles wrapped into (−π, π].
fn difference(unit: Unit, a: f64, b: f64) -> f64 {
    let d = a - b;
    if unit == Unit::Rad {
        (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI
    } else {
        d
    }
}

/// The truth in the identification's layout: the true robot (its tool zero when it has
/// none) and the true frames.
fn truth_vector(id: &Identification, exp: &TrackerExperiment) -> DVector<f64> {
    id.layout.to_vector(&exp.simulator.truth, &exp.frames)
}

/// The scale on which each parameter matters (docs/FORMATS.md, "Noise decides"): a length
/// against the machine's size, an angle and a scale against 1, a quadratic term against one
/// over the half stroke.
fn own_scale(robot: &Robot, unit: Unit) -> f64 {
    match unit {
        Unit::Mm => machine_size(robot),
        Unit::Rad | Unit::Ratio => 1.0,
        Unit::PerMm => 2.0 / (robot.leg_max - robot.leg_min),
    }
}

fn part_name(p: &Param) -> &'static str {
    match p {
        Param::Joint(_) => "joints",
        Param::Scale(_) => "scale",
        Param::Quadratic(_) => "quadratic",
        Param::Frame(_, c) if *c < 3 => "frame position",
        Param::Frame(..) => "frame angle",
        Param::Tool(c) if *c < 3 => "tool position",
        Param::Tool(_) => "tool angle",
    }
}

#[test]
fn noise_free_data_recovers_every_part() {
    let nominal = sspm();
    for kind in [MeasuredKind::Frame, MeasuredKind::Point] {
        let methods: &[Method] = match kind {
            MeasuredKind::Frame => &[Method::FkLoop, Method::IkResidual],
            MeasuredKind::Point => &[Method::FkLoop],
        };
        for sessions in [1, 2] {
            // A point gives half a frame's rows and sees the platform's rotation only
            // through the tool's lever: three times the poses, so that at the a-priori noise
            // no direction is judged undetermined.
            let poses = if kind == MeasuredKind::Point { 120 } else { 40 };
            let exp = experiment(
                tracker_options(kind, sessions, true),
                40 + sessions as u64,
                poses,
            );
            for &method in methods {
                let id = calib::identify(
                    &nominal,
                    &exp.calibration_measurements(),
                    &all_parts(method),
                )
                .unwrap();
                let what = format!("{kind:?}, {sessions} session(s), {}", method.name());
                assert!(id.converged, "{what}: not converged");
                assert_eq!(id.rank, id.layout.len() - 12, "{what}: rank");
                assert_eq!(id.gauge, 12, "{what}");
                let truth = truth_vector(&id, &exp);
                let estimate = id.layout.to_vector(&id.robot, &id.frames);
                let mut worst = std::collections::BTreeMap::<&str, f64>::new();
                for (k, p) in id.layout.params().iter().enumerate() {
                    let unit = id.layout.unit(k);
                    let rel =
                        difference(unit, estimate[k], truth[k]).abs() / own_scale(&nominal, unit);
                    let w = worst.entry(part_name(p)).or_default();
                    *w = w.max(rel);
                }
                eprintln!("{what}: largest error per part relative to its scale {worst:?}");
                for (part, rel) in worst {
                    assert!(rel < 1e-6, "{what}: {part} off by {rel:.2e} of its scale");
                }
            }
        }
    }
}

/// `(estimate − truth) / σ` of each parameter, by part, over several noisy experiments.
fn normalised_errors(
    kind: MeasuredKind,
    method: Method,
    seeds: std::ops::Range<u64>,
    poses: usize,
) -> std::collections::BTreeMap<&'static str, Vec<f64>> {
    let nominal = sspm();
    let mut out = std::collections::BTreeMap::<&str, Vec<f64>>::new();
    let mut used = 0;
    for seed in seeds {
        let exp = experiment(tracker_options(kind, 2, false), seed, poses);
        if !away_from_gimbal_lock(&exp) {
            continue;
        }
        used += 1;
        let id = calib::identify(
            &nominal,
            &exp.calibration_measurements(),
            &all_parts(method),
        )
        .unwrap();
        assert_eq!(id.rank, id.layout.len() - 12, "seed {seed}: rank");
        assert!(
            (0.6..1.6).contains(&id.variance_factor),
            "seed {seed}: variance factor {:.2}: the noise model does not match the simulator",
            id.variance_factor
        );
        let truth = truth_vector(&id, &exp);
        let estimate = id.layout.to_vector(&id.robot, &id.frames);
        for (k, p) in id.layout.params().iter().enumerate() {
            let d = difference(id.layout.unit(k), estimate[k], truth[k]);
            out.entry(part_name(p)).or_default().push(d / id.std_dev[k]);
        }
    }
    assert!(used >= 5, "only {used} experiments away from gimbal lock");
    out
}

/// Whether every session's frame has |β| ≤ 60°: nearer ±90° its Euler angles lose a
/// direction and identify calls a well-measured rotation undetermined, the subject of
/// [`an_instrument_turned_a_quarter_turn_is_registered`]; about one random placement in
/// seven is that near.
fn away_from_gimbal_lock(exp: &TrackerExperiment) -> bool {
    exp.frames
        .frames
        .iter()
        .all(|(_, f)| f.angles.y.abs() <= 60f64.to_radians())
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|z| z * z).sum::<f64>() / v.len() as f64).sqrt()
}

fn assert_honest(what: &str, errors: &std::collections::BTreeMap<&'static str, Vec<f64>>) {
    let mut new_parts = Vec::new();
    for (part, z) in errors {
        let worst = z.iter().fold(0.0f64, |m, z| m.max(z.abs()));
        eprintln!(
            "{what}: {part}: rms of (estimate − truth)/σ {:.2} over {} values, worst {worst:.2}",
            rms(z),
            z.len()
        );
        assert!(
            worst < 5.0,
            "{what}: a {part} estimate lies {worst:.1}σ from the truth"
        );
        if *part != "joints" {
            new_parts.extend_from_slice(z);
        }
    }
    let r = rms(&new_parts);
    assert!(
        (0.6..1.6).contains(&r),
        "{what}: rms of the new parts' normalised errors {r:.2}"
    );
    let j = rms(&errors["joints"]);
    assert!(
        (0.6..1.6).contains(&j),
        "{what}: rms of the joints' normalised errors {j:.2}"
    );
}

#[test]
fn noisy_points_lie_within_their_predicted_standard_deviations() {
    let e = normalised_errors(MeasuredKind::Point, Method::FkLoop, 60..68, 200);
    assert_honest("points", &e);
}

#[test]
fn noisy_frames_lie_within_their_predicted_standard_deviations() {
    for method in [Method::FkLoop, Method::IkResidual] {
        let e = normalised_errors(MeasuredKind::Frame, method, 70..78, 60);
        assert_honest(&format!("frames, {}", method.name()), &e);
    }
}

/// The experiment seen by an instrument turned by `q` more: every measured target and each
/// session's true frame rotated by it about the instrument's origin.
fn turned(mut exp: TrackerExperiment, q: &nalgebra::Matrix3<f64>) -> TrackerExperiment {
    let turn = |p: &Pose| Pose::from_position_rotation(q * p.position, &(q * p.rotation()));
    for (m, _) in exp.calibration.iter_mut() {
        m.measured = match m.kind {
            MeasuredKind::Frame => turn(&m.measured),
            MeasuredKind::Point => {
                let p = q * m.measured.position;
                Pose::new(p.x, p.y, p.z, 0.0, 0.0, 0.0)
            }
        };
    }
    for (_, f) in exp.frames.frames.iter_mut() {
        *f = turn(f);
    }
    exp
}

#[test]
fn an_instrument_turned_a_quarter_turn_is_registered() {
    // A tracker whose frame has β ≈ 90° (the base's vertical in the instrument's x-y plane,
    // as with a tracker laid on its side): a placement as good as any other. Its frame is
    // measured as well as at β = 0, but in Euler angles α and γ then turn about nearly the
    // same axis.
    let nominal = sspm();
    let mut failures = Vec::new();
    for (kind, poses) in [(MeasuredKind::Frame, 40), (MeasuredKind::Point, 120)] {
        let exp = experiment(tracker_options(kind, 1, true), 41, poses);
        let wanted = hexcal::model::pose::rotation_from_euler(&nalgebra::Vector3::new(
            0.3,
            88f64.to_radians(),
            -1.0,
        ));
        let q = wanted * exp.frames.frames[0].1.rotation().transpose();
        let exp = turned(exp, &q);
        let id = calib::identify(
            &nominal,
            &exp.calibration_measurements(),
            &all_parts(Method::FkLoop),
        )
        .unwrap();
        let what = format!("{kind:?}, instrument at β = 88°");
        for c in &id.undetermined {
            eprintln!(
                "{what}: called undetermined: {} (σ {:.3} mm)",
                c.describe(),
                c.std_mm
            );
        }
        let frame = id.frames.get(hexcal::measurement::DEFAULT_SESSION).unwrap();
        let truth = exp.frames.frames[0].1;
        let angle =
            hexcal::model::pose::rotation_angle_between(&frame.rotation(), &truth.rotation());
        let joints = (calib::params::to_vector(&id.robot)
            - calib::params::to_vector(&exp.simulator.truth))
        .amax();
        eprintln!("{what}: frame rotation off by {angle:.2e} rad, joints by {joints:.2e} mm");
        if id.rank != id.layout.len() - 12 {
            failures.push(format!(
                "{what}: {} directions left undetermined",
                id.layout.len() - 12 - id.rank
            ));
        }
        if angle >= 1e-6 {
            failures.push(format!("{what}: frame rotation off by {angle:.2e} rad"));
        }
        if joints >= 1e-6 * machine_size(&nominal) {
            failures.push(format!("{what}: joints off by {joints:.2e} mm"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Poses of the workspace beyond the calibration: fresh targets and one clearance
/// realisation each, drawn from the experiment's own machine.
fn fresh_targets(exp: &mut TrackerExperiment, n: usize) -> (Vec<Pose>, Vec<[f64; LEGS]>) {
    let targets = exp.simulator.sample_targets(n).unwrap();
    let draws = targets
        .iter()
        .map(|_| exp.simulator.draw_clearance())
        .collect();
    (targets, draws)
}

fn ids(outliers: &[calib::Outlier]) -> Vec<PoseId> {
    outliers.iter().map(|o| o.id.clone()).collect()
}

#[test]
fn gross_errors_are_flagged_and_do_not_pull_a_robust_fit() {
    let nominal = sspm();
    let options = TrackerOptions {
        gross: 3,
        gross_mm: 2.0,
        ..tracker_options(MeasuredKind::Point, 2, false)
    };
    let exp = experiment(options, 81, 150);
    assert!(away_from_gimbal_lock(&exp));
    let data = exp.calibration_measurements();
    let gross = exp.gross_ids();
    assert_eq!(gross.len(), 3);
    let clean: Vec<Measurement> = data
        .iter()
        .filter(|m| !gross.contains(&m.id))
        .cloned()
        .collect();
    let plain = all_parts(Method::FkLoop);
    let robust = IdentifyOptions {
        robust: true,
        ..plain
    };
    // The fit the gross poses should not change: without them.
    let reference = calib::identify(&nominal, &clean, &plain).unwrap();
    assert_eq!(reference.rank, reference.layout.len() - 12);
    assert!(reference.outliers.is_empty(), "{:?}", reference.outliers);

    let pulled = calib::identify(&nominal, &data, &plain).unwrap();
    let flagged = ids(&pulled.outliers);
    for g in &gross {
        assert!(
            flagged.contains(g),
            "gross pose {g} not flagged: {flagged:?}"
        );
    }
    let fit = calib::identify(&nominal, &data, &robust).unwrap();
    assert_eq!(
        ids(&fit.outliers),
        gross,
        "the robust fit lists {} outliers (rank {} of {}, variance factor {:.2})",
        fit.outliers.len(),
        fit.rank,
        reference.rank,
        fit.variance_factor
    );
    for o in &fit.outliers {
        assert!(o.weight < 0.05, "pose {} kept weight {}", o.id, o.weight);
    }
    assert_eq!(
        fit.rank, reference.rank,
        "the robust fit left directions undetermined"
    );

    // Parameter by parameter, in the reference's standard deviations.
    let shift = |id: &Identification| {
        let a = id.layout.to_vector(&id.robot, &id.frames);
        let b = reference
            .layout
            .to_vector(&reference.robot, &reference.frames);
        (0..a.len())
            .map(|k| difference(id.layout.unit(k), a[k], b[k]).abs() / reference.std_dev[k])
            .fold(0.0f64, f64::max)
    };
    let (robust_shift, plain_shift) = (shift(&fit), shift(&pulled));
    eprintln!(
        "largest parameter shift from the fit without the gross poses: robust {robust_shift:.2}σ, plain {plain_shift:.1}σ"
    );
    assert!(
        robust_shift < 1.0,
        "the robust fit moved {robust_shift:.2}σ"
    );
    // Its standard deviations are those of the clean fit: a down-weighted pose is not
    // noise the other poses have.
    let mut ratio: Vec<f64> = (0..fit.std_dev.len())
        .map(|k| fit.std_dev[k] / reference.std_dev[k])
        .collect();
    ratio.sort_by(f64::total_cmp);
    let median = ratio[ratio.len() / 2];
    eprintln!(
        "variance factor: robust {:.2}, without the gross poses {:.2}; median σ ratio {median:.2}",
        fit.variance_factor, reference.variance_factor
    );
    assert!(
        (0.8..1.25).contains(&median),
        "the robust σ are {median:.2}× the clean fit's"
    );
    assert!(
        plain_shift > 10.0,
        "the plain fit moved only {plain_shift:.2}σ"
    );
}

#[test]
fn cross_validation_is_a_hand_made_hold_out() {
    let nominal = sspm();
    let exp = experiment(tracker_options(MeasuredKind::Point, 2, false), 90, 120);
    assert!(away_from_gimbal_lock(&exp));
    let data = exp.calibration_measurements();
    let options = all_parts(Method::FkLoop);
    let k = 4;
    let cv = cross_validate(&nominal, &data, &options, k, &mut |_, _| true).unwrap();
    assert_eq!(cv.errors.len(), data.len());
    assert!(cv.notes.is_empty(), "{:?}", cv.notes);
    for fold in 0..k {
        let train: Vec<Measurement> = data
            .iter()
            .enumerate()
            .filter(|(i, _)| i % k != fold)
            .map(|(_, m)| m.clone())
            .collect();
        let rows: Vec<usize> = (0..data.len()).filter(|i| i % k == fold).collect();
        let test: Vec<Measurement> = rows.iter().map(|&i| data[i].clone()).collect();
        let id = calib::identify(&nominal, &train, &options).unwrap();
        let mine = pose_errors_in(&id.robot, &id.frames, &test).unwrap();
        let (theirs, _) = errors_after(&id, &test, &options, "fold").unwrap();
        for ((&i, e), t) in rows.iter().zip(&mine).zip(&theirs) {
            assert_eq!(cv.errors[i].id, data[i].id);
            assert_eq!(
                e.position_mm, cv.errors[i].position_mm,
                "pose {}",
                data[i].id
            );
            assert_eq!(t.position_mm, e.position_mm);
            assert!(e.angle_rad.is_none());
        }
    }
    // The held-out error is the honest one: larger than what the fit leaves on its own data.
    let whole = calib::identify(&nominal, &data, &options).unwrap();
    let inside = calib::summarize(&pose_errors_in(&whole.robot, &whole.frames, &data).unwrap());
    let held_out = cv.summary();
    eprintln!(
        "rms position: fitted {:.2} µm, cross-validated {:.2} µm",
        inside.rms_position_mm * 1e3,
        held_out.rms_position_mm * 1e3
    );
    assert!(held_out.rms_position_mm > inside.rms_position_mm);
    assert!(held_out.rms_angle_rad.is_none());
}

#[test]
fn compensate_inverts_the_full_leg_model() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let mut robot = sspm();
    let mut worst: f64 = 0.0;
    for _ in 0..200 {
        for i in 0..LEGS {
            robot.leg_offsets[i] = rng.random_range(-0.5..0.5);
            robot.leg_scale[i] = rng.random_range(-0.01..0.01);
            robot.leg_quadratic[i] = rng.random_range(-1e-3..1e-3);
        }
        robot.leg_reference = if rng.random_bool(0.5) {
            Some(std::array::from_fn(|_| rng.random_range(95.0..120.0)))
        } else {
            None
        };
        let c: [f64; LEGS] =
            std::array::from_fn(|_| rng.random_range(robot.leg_min..robot.leg_max));
        let back = robot.commanded_from_geometric(&robot.geometric_from_commanded(&c));
        let l = robot.geometric_from_commanded(&c);
        let again = robot.geometric_from_commanded(&robot.commanded_from_geometric(&l));
        for i in 0..LEGS {
            worst = worst
                .max((back[i] - c[i]).abs())
                .max((again[i] - l[i]).abs());
        }
    }
    assert!(worst <= 1e-12, "round trip off by {worst:.2e} mm");

    // And through the command line: the legs compensate writes give the real legs the
    // targets need.
    robot.leg_scale = [0.004, -0.003, 0.002, -0.001, 0.0005, 0.006];
    robot.leg_quadratic = [2e-4, -1e-4, 5e-5, -3e-4, 1e-4, 0.0];
    robot.leg_reference = Some([105.0, 106.0, 107.0, 108.0, 109.0, 110.0]);
    robot.leg_offsets = [0.1, -0.2, 0.05, 0.0, 0.3, -0.1];
    let sandbox = common::cli::Sandbox::new();
    hexcal::io::write_robot(&sandbox.path("cal.toml"), &robot, &Default::default(), "").unwrap();
    let targets: Vec<Pose> = (0..20)
        .map(|k| {
            let t = k as f64;
            Pose::new(
                8.0 * (0.3 * t).sin(),
                6.0 * (0.2 * t).cos(),
                100.0 + 0.5 * t,
                0.05 * (0.4 * t).sin(),
                -0.04,
                0.1 * (0.1 * t).cos(),
            )
        })
        .collect();
    let mut csv = String::from("pose,x,y,z,alpha,beta,gamma\n");
    for (k, t) in targets.iter().enumerate() {
        let a = t.to_array();
        csv.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            k + 1,
            a[0],
            a[1],
            a[2],
            a[3],
            a[4],
            a[5]
        ));
    }
    sandbox.write("targets.csv", csv);
    let out = sandbox.run(&[
        "compensate",
        "--robot",
        "cal.toml",
        "--targets",
        "targets.csv",
        "--out",
        "legs.csv",
    ]);
    assert!(out.status.success(), "{}", common::cli::text(&out.stderr));
    let legs = sandbox.read_string("legs.csv");
    let rows: Vec<Vec<f64>> = legs
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("pose"))
        .map(|l| l.split(',').skip(1).map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), targets.len());
    for (t, row) in targets.iter().zip(&rows) {
        let commanded: [f64; LEGS] = std::array::from_fn(|i| row[i]);
        let real = robot.geometric_from_commanded(&commanded);
        let wanted = robot.inverse_kinematics(t);
        for i in 0..LEGS {
            assert!(
                (real[i] - wanted[i]).abs() <= 1e-12,
                "leg {i}: {} vs {}",
                real[i],
                wanted[i]
            );
        }
    }
}

/// Largest error of the frames and the tool against the truth, each on its own scale.
fn registration_error(id: &Identification, exp: &TrackerExperiment, robot: &Robot) -> f64 {
    let reg = id.registered.as_ref().unwrap();
    let a = id.layout.to_vector(&reg.robot, &reg.frames);
    let b = truth_vector(id, exp);
    id.layout
        .params()
        .iter()
        .enumerate()
        .filter(|(_, p)| matches!(p, Param::Frame(..) | Param::Tool(_)))
        .map(|(k, _)| {
            let unit = id.layout.unit(k);
            difference(unit, a[k], b[k]).abs() / own_scale(robot, unit)
        })
        .fold(0.0, f64::max)
}

/// `robot` with the parts named moved a little off: each joint coordinate by up to `h` mm,
/// each scale by up to `h` / the half stroke, each quadratic term by up to `h` / the half
/// stroke², the tool by up to `h` mm and `h` / the machine size rad.
fn nudged(robot: &Robot, part: &str, h: f64, rng: &mut ChaCha8Rng) -> Robot {
    let mut out = robot.clone();
    let half = 0.5 * (robot.leg_max - robot.leg_min);
    let mut r = || rng.random_range(-h..h);
    match part {
        "joints" => {
            for i in 0..LEGS {
                out.leg_offsets[i] += r();
                for k in 0..3 {
                    out.base_joints[i][k] += r();
                    out.platform_joints[i][k] += r();
                }
            }
        }
        "scale" => out.leg_scale.iter_mut().for_each(|s| *s += r() / half),
        "quadratic" => out
            .leg_quadratic
            .iter_mut()
            .for_each(|q| *q += r() / (half * half)),
        "tool" => {
            let size = machine_size(robot);
            let mut v = out.tool.unwrap().to_vec();
            for (k, x) in v.iter_mut().enumerate() {
                *x += if k < 3 { r() } else { r() / size };
            }
            out.tool = Some(hexcal::calib::setup::tool_from_vec(&v));
        }
        _ => unreachable!(),
    }
    out
}

#[test]
fn the_analytic_jacobian_of_each_part_gives_newton_convergence() {
    // No public function returns the Jacobian of the extended layout, so it is checked by
    // what it is for: from near the truth on noise-free data, one Gauss–Newton step with the
    // exact Jacobian leaves an error of the order of the square of the one it started with,
    // while a column wrong by 1 % would leave 1 % of it.
    let nominal = sspm();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for (kind, method, poses) in [
        (MeasuredKind::Frame, Method::FkLoop, 40),
        (MeasuredKind::Frame, Method::IkResidual, 40),
        (MeasuredKind::Point, Method::FkLoop, 120),
    ] {
        let exp = experiment(tracker_options(kind, 2, true), 95, poses);
        assert!(away_from_gimbal_lock(&exp));
        let data = exp.calibration_measurements();
        let truth = &exp.simulator.truth;
        let what = format!("{kind:?}, {}", method.name());

        // The frames and the tool: the registration step, from the frames fitted to the
        // positions (Kabsch) with a tool 10 µm off, for 0, 1 and 2 steps.
        let start = nudged(truth, "tool", 0.01, &mut rng);
        let errors: Vec<f64> = (0..3)
            .map(|steps| {
                let options = IdentifyOptions {
                    max_iterations: steps,
                    ..all_parts(method)
                };
                let id = calib::identify(&start, &data, &options).unwrap();
                registration_error(&id, &exp, &nominal)
            })
            .collect();
        eprintln!("{what}: frames and tool, error after 0, 1, 2 steps {errors:?}");
        assert!(errors[0] > 1e-6, "{what}: the start is not off");
        assert!(errors[1] < 1e-3 * errors[0], "{what}: one step {errors:?}");
        assert!(
            errors[2] < 1e-3 * errors[1] || errors[2] < 1e-10,
            "{what}: two steps {errors:?}"
        );

        // The joints, scales and quadratic terms: the first step of the main fit (frames and
        // tool registered to the start first, and moving with them in the step). A tool off
        // alone is all taken up by that registration, so it has no case here.
        for part in ["joints", "scale", "quadratic"] {
            let start = nudged(truth, part, 1e-3, &mut rng);
            let id = calib::identify(&start, &data, &all_parts(method)).unwrap();
            let c = &id.cost_history;
            let ratio = c[1] / c[0];
            eprintln!(
                "{what}: {part}: cost {:.3e} → {:.3e} in one step (ratio {ratio:.1e})",
                c[0], c[1]
            );
            assert!(c[0] > 1e-6, "{what}: {part}: the start is not off");
            assert!(
                ratio < 1e-6,
                "{what}: {part}: one step kept {ratio:.1e} of the cost"
            );
        }
    }
}

/// Whether two JSON documents hold the same keys, texts and numbers (to 1e-12 relative).
fn same_json(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Result<(), String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() <= 1e-12 * x.abs().max(y.abs()) {
                Ok(())
            } else {
                Err(format!("{at}: {x} vs reference {y}"))
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                return Err(format!("{at}: {} values vs reference {}", x.len(), y.len()));
            }
            for (k, (x, y)) in x.iter().zip(y).enumerate() {
                same_json(x, y, &format!("{at}[{k}]"))?;
            }
            Ok(())
        }
        (Value::Object(x), Value::Object(y)) => {
            let kx: Vec<&String> = x.keys().collect();
            let ky: Vec<&String> = y.keys().collect();
            if kx != ky {
                return Err(format!("{at}: keys {kx:?} vs reference {ky:?}"));
            }
            for (k, v) in x {
                same_json(v, &y[k], &format!("{at}.{k}"))?;
            }
            Ok(())
        }
        _ if a == b => Ok(()),
        _ => Err(format!("{at}: {a} vs reference {b}")),
    }
}

#[test]
fn old_cmm_files_give_their_reference_results() {
    // References written by the binary of a3472c6, whose numbers are those of a22c91f's
    // (before the parts of real set-ups existed).
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fixtures = root.join("tests/fixtures/real_setups");
    let robot = root.join("assets/robots/sspm.toml");
    let demo = root.join("assets/datasets/sspm-demo");
    let cases: [(&str, &str, std::path::PathBuf, Option<std::path::PathBuf>); 3] = [
        (
            "sspm-demo-fk-loop",
            "fk-loop",
            demo.join("measurements.csv"),
            Some(demo.join("validation.csv")),
        ),
        (
            "sspm-demo-ik-residual",
            "ik-residual",
            demo.join("measurements.csv"),
            Some(demo.join("validation.csv")),
        ),
        (
            "sspm-40-fk-loop",
            "fk-loop",
            root.join("assets/datasets/sspm-40/measurements.csv"),
            None,
        ),
    ];
    let sandbox = common::cli::Sandbox::new();
    for (name, method, measurements, validation) in cases {
        let (json, cal) = (sandbox.path("out.json"), sandbox.path("cal.toml"));
        let mut args: Vec<String> = vec![
            "identify".into(),
            "--robot".into(),
            robot.display().to_string(),
            "--measurements".into(),
            measurements.display().to_string(),
            "--method".into(),
            method.into(),
            "--json".into(),
            json.display().to_string(),
            "--out-robot".into(),
            cal.display().to_string(),
        ];
        if let Some(v) = validation {
            args.extend(["--validate".into(), v.display().to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = sandbox.run(&args);
        assert!(
            out.status.success(),
            "{name}: {}",
            common::cli::text(&out.stderr)
        );
        let read = |p: &Path| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
        };
        let reference = read(&fixtures.join(format!("{name}.json")));
        same_json(&read(&json), &reference, name).unwrap_or_else(|e| panic!("{e}"));
        let now = hexcal::io::read_robot(&cal).unwrap().robot;
        let then = hexcal::io::read_robot(&fixtures.join(format!("{name}.toml")))
            .unwrap()
            .robot;
        let (a, b) = (
            calib::params::to_vector(&now),
            calib::params::to_vector(&then),
        );
        for k in 0..PARAMETERS {
            assert!(
                (a[k] - b[k]).abs() <= 1e-12 * b[k].abs().max(1.0),
                "{name}: {} is {} in the calibrated robot file, {} in the reference",
                calib::params::parameter_name(k),
                a[k],
                b[k]
            );
        }
        assert_eq!(
            (now.leg_scale, now.leg_quadratic, now.tool),
            ([0.0; LEGS], [0.0; LEGS], None)
        );
        assert!(!std::fs::read_to_string(&cal).unwrap().contains("leg_scale"));
    }
}

#[test]
fn compensation_with_every_part_reaches_the_noise_floor() {
    // The "done when": on a tracker experiment with every part on (points, two
    // sessions, a tool, scale and quadratic leg errors, three gross poses), the legs the
    // identified model commands put the true robot within 1.1× of where the legs the true
    // model would command put it. Both are driven through the same clearance draws, so the
    // floor is the clearance itself; the identified model may only add its own error.
    //
    // Where it is judged matters: a tracker realises its own frame, not the base frame. A
    // small tilt of the legs' offsets moves the platform by nearly the same rigid motion at
    // every pose of a small workspace, and a session frame moved the other way hides it; so
    // the base frame itself is known only to ~0.1 mm here (the joints' σ say so) while what
    // the tracker sees is known to µm. The reflector is therefore placed where the tracker
    // should see it (both sessions), and the error in the base frame, at the platform
    // origin, is printed alongside.
    let nominal = sspm();
    let options = TrackerOptions {
        gross: 3,
        ..tracker_options(MeasuredKind::Point, 2, false)
    };
    let mut exp = experiment(options, 7, 400);
    assert!(away_from_gimbal_lock(&exp));
    let data = exp.calibration_measurements();
    let id = calib::identify(
        &nominal,
        &data,
        &IdentifyOptions {
            robust: true,
            ..all_parts(Method::FkLoop)
        },
    )
    .unwrap();
    assert_eq!(ids(&id.outliers), exp.gross_ids(), "{:?}", id.outliers);

    let (targets, draws) = fresh_targets(&mut exp, 300);
    let truth = exp.simulator.truth.clone();
    for session in exp.sessions() {
        let (floor, reached, uncalibrated) = (
            rms(&exp.tracking_errors(&truth, &exp.frames, &session, &targets, &draws)),
            rms(&exp.tracking_errors(&id.robot, &id.frames, &session, &targets, &draws)),
            rms(&exp.tracking_errors(
                &id.registered.as_ref().unwrap().robot,
                &id.registered.as_ref().unwrap().frames,
                &session,
                &targets,
                &draws,
            )),
        );
        let origin = nalgebra::Vector3::zeros();
        let base = |model: &Robot| {
            rms(&exp
                .simulator
                .compensation_errors(model, &targets, &draws, &origin))
        };
        eprintln!(
            "{session}: rms error of the reflector at 300 new targets, in the tracker's frame: nominal joints and legs {:.2} µm, identified {:.3} µm, true model {:.3} µm (ratio {:.3}); of the platform origin in the base frame: identified {:.1} µm, true model {:.2} µm",
            uncalibrated * 1e3,
            reached * 1e3,
            floor * 1e3,
            reached / floor,
            base(&id.robot) * 1e3,
            base(&truth) * 1e3,
        );
        assert!(reached.is_finite() && floor > 0.0);
        assert!(
            reached <= 1.1 * floor,
            "{session}: identified {reached:.2e} mm vs floor {floor:.2e} mm"
        );
        assert!(uncalibrated > 5.0 * floor);
    }
}

#[test]
fn simulate_writes_a_tracker_experiment_and_keeps_the_cmm_one() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let robot = root.join("assets/robots/sspm.toml");
    let robot = robot.to_str().unwrap();
    let sandbox = common::cli::Sandbox::new();

    // Without the tracker options: the shipped CMM demo, byte for byte (run where it was
    // made, as its header names the robot file as typed).
    let cmm = sandbox.path("cmm");
    let out = common::cli::hexcal(
        root,
        &[
            "simulate",
            "--robot",
            "assets/robots/sspm.toml",
            "--seed",
            "1",
            "--out-dir",
            cmm.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", common::cli::text(&out.stderr));
    for f in ["measurements.csv", "validation.csv", "truth.toml"] {
        assert!(
            sandbox.read_string(&format!("cmm/{f}"))
                == std::fs::read_to_string(root.join("assets/datasets/sspm-demo").join(f)).unwrap(),
            "{f} changed"
        );
    }
    assert!(!sandbox.exists("cmm/gross.csv"));

    // The shipped tracker demo is what its README's command makes.
    let demo = sandbox.path("demo");
    let out = common::cli::hexcal(
        root,
        &[
            "simulate",
            "--robot",
            "assets/robots/sspm.toml",
            "--seed",
            "3",
            "--poses",
            "100",
            "--validation-poses",
            "40",
            "--tracker",
            "--sessions",
            "2",
            "--tool",
            "random",
            "--scale-error",
            "500ppm",
            "--quadratic-error",
            "2e-5",
            "--gross",
            "3",
            "--gross-size",
            "0.1",
            "--position-noise",
            "0.002",
            "--out-dir",
            demo.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", common::cli::text(&out.stderr));
    for f in [
        "measurements.csv",
        "validation.csv",
        "truth.toml",
        "gross.csv",
    ] {
        assert!(
            sandbox.read_string(&format!("demo/{f}"))
                == std::fs::read_to_string(root.join("assets/datasets/tracker-demo").join(f))
                    .unwrap(),
            "tracker-demo/{f} is not what its README's command makes"
        );
    }

    let out = sandbox.run(&[
        "simulate",
        "--robot",
        robot,
        "--seed",
        "3",
        "--poses",
        "60",
        "--validation-poses",
        "10",
        "--tracker",
        "--sessions",
        "2",
        "--tool",
        "random",
        "--scale-error",
        "500ppm",
        "--quadratic-error",
        "2e-5",
        "--gross",
        "3",
        "--gross-size",
        "1.5",
        "--position-noise",
        "0.002",
        "--out-dir",
        "t",
    ]);
    assert!(out.status.success(), "{}", common::cli::text(&out.stderr));
    let nominal = sspm();
    let data = hexcal::io::read_measurements(&sandbox.path("t/measurements.csv"), &nominal)
        .unwrap()
        .measurements;
    assert_eq!(data.len(), 60);
    assert!(data.iter().all(|m| m.kind == MeasuredKind::Point));
    assert_eq!(
        hexcal::measurement::sessions(&data),
        ["session-1", "session-2"]
    );
    let header = sandbox.read_string("t/measurements.csv");
    assert!(
        header
            .lines()
            .any(|l| l.starts_with("pose,") && !l.contains("r11") && l.ends_with(",session"))
    );

    // The truth holds everything needed to judge: it equals the library's experiment.
    let doc = hexcal::io::read_robot(&sandbox.path("t/truth.toml")).unwrap();
    let exp = simulate_tracker_experiment(
        &nominal,
        TrackerOptions {
            sim: SimOptions {
                position_noise_mm: 0.002,
                ..Default::default()
            },
            target: MeasuredKind::Point,
            sessions: 2,
            tool: ToolChoice::Random,
            scale_error: 5e-4,
            quadratic_error: 2e-5,
            gross: 3,
            gross_mm: 1.5,
            ..Default::default()
        },
        3,
        60,
        10,
    )
    .unwrap();
    let truth = &exp.simulator.truth;
    assert_eq!(doc.robot.leg_scale, truth.leg_scale);
    assert_eq!(doc.robot.leg_quadratic, truth.leg_quadratic);
    assert_eq!(doc.robot.tool, truth.tool);
    assert_eq!(
        calib::params::to_vector(&doc.robot),
        calib::params::to_vector(truth)
    );
    assert!(truth.leg_scale.iter().all(|s| *s != 0.0) && truth.tool.is_some());
    let frames = doc.extra["simulated_meas_from_base"].as_table().unwrap();
    for (name, f) in &exp.frames.frames {
        let v: Vec<f64> = frames[name]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect();
        assert_eq!(v, f.to_array());
    }
    let gross: Vec<i64> = doc.extra["simulated_gross_poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_integer().unwrap())
        .collect();
    assert_eq!(
        gross.iter().map(|&g| PoseId::Number(g)).collect::<Vec<_>>(),
        exp.gross_ids()
    );
    let listed = sandbox.read_string("t/gross.csv");
    let rows: Vec<&str> = listed
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("pose"))
        .collect();
    assert_eq!(rows.len(), 3);
    for (row, g) in rows.iter().zip(&exp.gross) {
        assert!(row.starts_with(&format!("{},{},", g.id, g.session)));
        assert!((g.offset.norm() - 1.5).abs() < 1e-12);
    }
    // And the measurements are the library's, gross errors included.
    for (m, (e, _)) in data.iter().zip(&exp.calibration) {
        assert_eq!(m.commanded_legs, e.commanded_legs);
        assert_eq!(m.measured.position, e.measured.position);
        assert_eq!(m.session, e.session);
    }

    // Bad tracker options are refused with one error and nothing written.
    for (args, needle) in [
        (vec!["--tracker", "--tool", "1,2,3,0,0,0"], "--tool"),
        (vec!["--tracker", "--tool", "1,2"], "--tool"),
        (vec!["--scale-error", "lots"], "--scale-error"),
        (vec!["--gross", "99"], "gross"),
        (vec!["--tracker", "--features"], "--features"),
    ] {
        let mut all = vec![
            "simulate",
            "--robot",
            robot,
            "--poses",
            "20",
            "--out-dir",
            "bad",
        ];
        all.extend(args);
        let out = sandbox.run(&all);
        assert!(!out.status.success(), "{all:?} succeeded");
        let stderr = common::cli::text(&out.stderr);
        assert!(stderr.contains(needle), "{all:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(
            !sandbox.exists("bad/measurements.csv"),
            "{all:?} wrote a file"
        );
    }
}

/// `--model auto` (docs/FORMATS.md, "Model choice") on a CMM's frames of a machine whose only
/// errors are the paper's (joints and leg offsets, no leg scale): the leg terms fit noise,
/// which the folds see, so the paper's 42 are kept, and the run that goes on with them is
/// the plain run, its validation and its held-out figures the same numbers.
#[test]
fn model_auto_keeps_the_papers_model_when_the_legs_are_ideal() {
    let nominal = sspm();
    let exp =
        hexcal::sim::simulate_experiment(&nominal, SimOptions::default(), 21, 60, 30).unwrap();
    assert!(exp.simulator.truth.leg_scale.iter().all(|s| *s == 0.0));
    let (cal, val) = (
        exp.calibration_measurements(),
        exp.validation_measurements(),
    );
    let options = IdentifyOptions::default();
    let mut reports = Vec::new();
    let choice = calib::choose_model(&nominal, &cal, &options, 5, &mut |done, total| {
        reports.push((done, total));
        true
    })
    .unwrap();
    assert_eq!(reports.first(), Some(&(0, 18)));
    assert_eq!(reports.last(), Some(&(18, 18)));
    for c in &choice.candidates {
        let s = c.scores().unwrap();
        eprintln!(
            "{:<24} {} parameters: fit {:.3} µm, cross-validated {:.3} ± {:.3} µm",
            c.name(),
            c.parameters,
            s.fit_rms_position_mm * 1e3,
            s.cv_rms_position_mm * 1e3,
            s.cv_standard_error_mm * 1e3
        );
        assert_eq!(s.fold_rms_position_mm.len(), 5);
    }
    let names: Vec<String> = choice.candidates.iter().map(|c| c.name()).collect();
    assert_eq!(names, ["joints", "joints,scale", "joints,scale,quadratic"]);
    assert_eq!(choice.parts(), ModelParts::default());
    assert!(choice.excluded.is_empty());
    let sentence = choice.sentence();
    assert!(
        sentence.starts_with("Chose joints (42 parameters)"),
        "{sentence}"
    );
    assert!(sentence.contains(" µm"), "{sentence}");

    let named = |source, measurements| calib::NamedData {
        source,
        measurements,
    };
    let auto = calib::CalibrationRun::run_with_choice(
        &nominal,
        "sspm.toml",
        named("cal", &cal),
        Some(named("val", &val)),
        &options,
        choice,
        &mut |_, _| true,
    )
    .unwrap();
    let plain = calib::CalibrationRun::run(
        &nominal,
        "sspm.toml",
        named("cal", &cal),
        Some(named("val", &val)),
        &IdentifyOptions {
            folds: Some(5),
            ..options
        },
        &mut |_, _| true,
    )
    .unwrap();
    let validation = |r: &calib::CalibrationRun| {
        r.validation
            .as_ref()
            .unwrap()
            .summary_after()
            .rms_position_mm
    };
    eprintln!(
        "validation after: auto {:.3} µm, plain {:.3} µm",
        validation(&auto) * 1e3,
        validation(&plain) * 1e3
    );
    assert!(validation(&auto) <= validation(&plain));
    assert_eq!(auto.cross_validation, plain.cross_validation);
    assert_eq!(auto.summary_rows(), plain.summary_rows());
    assert_eq!(auto.options.parts, ModelParts::default());
    assert!(auto.model_choice.is_some() && plain.model_choice.is_none());
}

/// Cancelling the model choice is its own error, whichever fit is running.
#[test]
fn model_auto_can_be_cancelled() {
    let nominal = sspm();
    let exp = hexcal::sim::simulate_experiment(&nominal, SimOptions::default(), 4, 20, 0).unwrap();
    let data = exp.calibration_measurements();
    for stop in [0, 1, 7] {
        let mut seen = 0;
        let r = calib::choose_model(
            &nominal,
            &data,
            &IdentifyOptions::default(),
            4,
            &mut |done, _| {
                seen = done;
                done < stop
            },
        );
        assert!(matches!(r, Err(calib::CalibError::Cancelled)), "{r:?}");
        assert_eq!(seen, stop);
    }
}
