//! The calibration given to LinuxCNC itself (Debian's `linuxcnc-uspace`, run headless by
//! `common::linuxcnc`): LinuxCNC's own hexapod sample imported and deployed back to its own
//! values, and a calibration with joint, offset, scale and quadratic errors deployed into
//! that sample and run: LinuxCNC's joints are the calibrated strut lengths, its motor
//! commands the readings `hexcal compensate` gives, and the true robot driven by them
//! reaches the targets as `compensate`'s legs make it.

use std::path::Path;

use hexcal::model::{LEGS, Pose, Robot};

use crate::common::cli::Sandbox;
use crate::common::linuxcnc::{self, LinuxCnc, SAMPLE};
use crate::common::skip::skip;

const INCH: f64 = 25.4;

fn ok(out: &std::process::Output, what: &str) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{what} failed: {stderr}");
    stderr
}

pub(super) fn available(what: &str) -> bool {
    match linuxcnc::missing() {
        None => true,
        Some(why) => {
            skip(what, &why);
            false
        }
    }
}

#[test]
fn linuxcncs_hexapod_sample_imports_and_deploys_back_to_its_own_values() {
    if !available("LinuxCNC's hexapod sample") {
        return;
    }
    let s = Sandbox::new();
    let ini = format!("{SAMPLE}/hexapod.ini");
    let out = s.run(&["import", "linuxcnc", "--ini", &ini, "--out", "r.toml"]);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && !s.exists("r.toml"), "{e}");
    assert!(
        e.contains("hexapod.ini:83") && e.contains("[JOINT_0]MIN_LIMIT") && e.contains("--stroke"),
        "the sample's ±1000 is no stroke: {e}"
    );
    ok(
        &s.run(&[
            "import", "linuxcnc", "--ini", &ini, "--out", "r.toml", "--stroke", "500:1000",
        ]),
        "import",
    );
    let robot = hexcal::io::read_robot(&s.path("r.toml")).unwrap().robot;
    // The sample's HOME strut lengths (29.7466 in, one rounded value for all six) are its
    // IK at [TRAJ]HOME to the 4 decimals of an inch it writes them with, and then some.
    for (i, l) in robot.inverse_kinematics(&robot.home).iter().enumerate() {
        assert!((l / INCH - 29.7466).abs() < 3e-4, "joint {i}: {}", l / INCH);
    }
    assert_eq!(robot.home.position.z, 20.0 * INCH);

    ok(
        &s.run(&[
            "deploy", "linuxcnc", "--robot", "r.toml", "--config", &ini, "--out", "dep",
        ]),
        "deploy",
    );
    for same in ["kinematics.hal", "hexapod_postgui.hal"] {
        assert_eq!(
            s.read(&format!("dep/{same}")),
            std::fs::read(format!("{SAMPLE}/{same}")).unwrap(),
            "{same} changed"
        );
    }
    let before = std::fs::read_to_string(&ini).unwrap();
    let after = s.read_string("dep/hexapod.ini");
    let owned = |l: &str| {
        ["MIN_LIMIT", "MAX_LIMIT", "COMP_FILE"]
            .iter()
            .any(|k| l.starts_with(k))
    };
    let kept = |t: &str| -> Vec<String> {
        t.lines()
            .filter(|l| !owned(l))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(
        kept(&before),
        kept(&after),
        "only the joints' limits and tables change"
    );
    assert_eq!(after.matches("COMP_FILE_TYPE = 1").count(), LEGS);
    // The stroke given is the limits, in the config's inches.
    assert!(
        after.contains(&format!("MIN_LIMIT = {}", 500.0 / INCH)),
        "{after}"
    );
}

/// `hexcal ARGS` in the sandbox, which must succeed.
pub(super) fn run(s: &Sandbox, args: &[&str]) -> String {
    ok(&s.run(args), &args.join(" "))
}

fn targets(home: &Pose) -> Vec<Pose> {
    crate::common::fixtures::about(
        home,
        &[
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [4.0, -3.0, 5.0, 0.02, -0.03, 0.05],
            [-6.0, 2.0, -4.0, -0.04, 0.01, -0.06],
            [2.0, 5.0, 8.0, 0.05, 0.04, 0.0],
            [-3.0, -5.0, -8.0, 0.0, -0.05, 0.08],
        ],
    )
}

fn legs_csv(path: &Path) -> Vec<[f64; LEGS]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').skip(1).map(|x| x.parse().unwrap()).collect();
            v.try_into().unwrap()
        })
        .collect()
}

fn fk(robot: &Robot, commanded: &[f64; LEGS], start: &Pose) -> Pose {
    let r = robot.forward_kinematics_from(
        &robot.geometric_from_commanded(commanded),
        start,
        &hexcal::model::FkOptions::default(),
    );
    assert!(r.converged);
    r.pose
}

#[test]
fn linuxcnc_runs_a_deployed_calibration_as_hexcal_compensates() {
    if !available("a deployed calibration in LinuxCNC") {
        return;
    }
    let s = Sandbox::new();
    let nominal = crate::common::fixtures::sspm_path();
    let nominal_arg = nominal.to_string_lossy().into_owned();
    // A true robot with joint, offset, scale and quadratic leg errors, calibrated.
    run(
        &s,
        &[
            "simulate",
            "--robot",
            &nominal_arg,
            "--tracker",
            "--sessions",
            "0",
            "--scale-error",
            "400ppm",
            "--quadratic-error",
            "3e-6",
            "--noise-free",
            "--poses",
            "60",
            "--seed",
            "3",
            "--out-dir",
            "sim",
        ],
    );
    run(
        &s,
        &[
            "identify",
            "--robot",
            &nominal_arg,
            "--measurements",
            "sim/measurements.csv",
            "--model",
            "joints,scale,quadratic",
            "--out-robot",
            "cal.toml",
        ],
    );
    let cal = hexcal::io::read_robot(&s.path("cal.toml")).unwrap().robot;
    let truth = hexcal::io::read_robot(&s.path("sim/truth.toml"))
        .unwrap()
        .robot;
    let sspm = hexcal::io::read_robot(&nominal).unwrap().robot;
    // The home switches where the nominal robot's legs are at home.
    let h = sspm.commanded_legs(&cal.home);
    let home_legs = h.map(|x| x.to_string()).join(",");

    let machine = linuxcnc::headless_sample(&s.path("machine"));
    let stderr = run(
        &s,
        &[
            "deploy",
            "linuxcnc",
            "--robot",
            "cal.toml",
            "--config",
            &machine.to_string_lossy(),
            "--units",
            "inch",
            "--home-legs",
            &home_legs,
            "--out",
            "deployed",
        ],
    );
    assert!(stderr.contains("deployed to LinuxCNC (inch)"), "{stderr}");
    // What a user copies beside a config by hand: its G-code subroutines.
    linuxcnc::copy_dir(
        &s.path("machine/remap_subs"),
        &s.path("deployed/remap_subs"),
    );

    let poses = targets(&cal.home);
    crate::common::fixtures::write_targets(&s.path("targets.csv"), "", &poses);
    run(
        &s,
        &[
            "compensate",
            "--robot",
            "cal.toml",
            "--targets",
            "targets.csv",
            "--out",
            "legs.csv",
        ],
    );
    let compensated = legs_csv(&s.path("legs.csv"));

    let lcnc = match LinuxCnc::start(&s.path("deployed/hexapod.ini"), &s.path("."), &[]) {
        Ok(l) => l,
        Err(e) => panic!("LinuxCNC did not come up: {e}"),
    };
    let (mut worst_joint, mut worst_motor, mut sum_sq) = (0.0_f64, 0.0_f64, 0.0);
    for (p, c) in poses.iter().zip(&compensated) {
        let a = p.to_array();
        let line = format!(
            "G21 G90 G0 X{} Y{} Z{} A{} B{} C{}",
            a[0],
            a[1],
            a[2],
            a[3].to_degrees(),
            a[4].to_degrees(),
            a[5].to_degrees()
        );
        let j = lcnc
            .mdi(&line)
            .unwrap_or_else(|e| panic!("{e}\n{}", lcnc.log_text()));
        let struts = cal.inverse_kinematics(p);
        let mut readings = [0.0; LEGS];
        for i in 0..LEGS {
            worst_joint = worst_joint.max((j.pos_cmd[i] * INCH - struts[i]).abs());
            readings[i] = (j.motor_pos_cmd[i] - j.home_motor_pos_cmd[i]) * INCH + h[i];
            worst_motor = worst_motor.max((readings[i] - c[i]).abs());
        }
        let reached = fk(&truth, &readings, p);
        let compensate_reaches = fk(&truth, c, p);
        sum_sq += (reached.position - compensate_reaches.position).norm_squared();
    }
    let rms = (sum_sq / poses.len() as f64).sqrt();
    eprintln!(
        "LinuxCNC vs hexcal over {} targets: joints {worst_joint:.2e} mm, motor readings {worst_motor:.2e} mm, true robot {rms:.2e} mm rms",
        poses.len()
    );
    assert!(
        worst_joint < 1e-6,
        "joints {worst_joint} mm from the calibrated strut lengths"
    );
    assert!(
        worst_motor < 5e-4,
        "motor commands {worst_motor} mm from compensate's readings"
    );
    assert!(
        rms < 5e-4,
        "the true robot {rms} mm rms from where compensate puts it"
    );
}
