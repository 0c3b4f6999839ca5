//! The calibration given to controllers, as a user runs it: `compensate --poses` and `table
//! --poses` for controllers that take poses (the poses, commanded through the nominal
//! kinematics, give the legs `compensate` gives), and `deploy linuxcnc` / `import linuxcnc`
//! refusing configs and robots they cannot take with one message naming file, line and key,
//! nothing written. LinuxCNC itself runs the deployments in `tests/live/linuxcnc.rs`.

use hexcal::model::{LEGS, Pose, Robot};

use crate::common::cli::Sandbox;
use crate::common::fixtures;

fn ok(s: &Sandbox, args: &[&str]) -> String {
    let out = s.run(args);
    let e = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?}: {e}");
    e
}

fn refused(s: &Sandbox, args: &[&str]) -> String {
    let out = s.run(args);
    let e = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} was accepted: {e}");
    assert!(!e.contains("panicked"), "{e}");
    let last = e.lines().last().unwrap_or_default().to_string();
    assert!(last.starts_with("error: "), "{e}");
    last
}

/// A calibrated robot that names the nominal one, as `identify --out-robot` writes it.
fn calibrated(s: &Sandbox) -> Robot {
    let doc = fixtures::sspm_document();
    let mut cal = doc.robot.clone();
    cal.leg_offsets = [0.02, -0.01, 0.03, 0.0, -0.02, 0.015];
    cal.leg_scale = [3e-4, -1e-4, 0.0, 2e-4, 1e-4, -2e-4];
    cal.leg_quadratic = [1e-6, 0.0, -2e-6, 0.0, 1e-6, 0.0];
    cal.base_joints[3].y += 0.07;
    s.write(
        "nominal.toml",
        std::fs::read(fixtures::sspm_path()).unwrap(),
    );
    let extra =
        hexcal::io::naming_nominal(&doc.extra, &s.path("nominal.toml"), &s.path("cal.toml"));
    hexcal::io::write_robot(&s.path("cal.toml"), &cal, &extra, "test").unwrap();
    cal
}

fn targets(s: &Sandbox, home: &Pose) -> Vec<Pose> {
    let poses = fixtures::about(
        home,
        &[
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [5.0, -4.0, 6.0, 0.03, -0.02, 0.06],
            [-7.0, 3.0, -5.0, -0.05, 0.04, -0.03],
        ],
    );
    fixtures::write_targets(&s.path("targets.csv"), "t", &poses);
    poses
}

fn rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .skip(1)
        .map(|l| l.split(',').skip(1).map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn compensated_poses_make_the_nominal_controller_command_compensates_legs() {
    let s = Sandbox::new();
    let cal = calibrated(&s);
    let nominal = fixtures::sspm();
    targets(&s, &cal.home);
    ok(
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
    // --controller defaults to the robot cal.toml was calibrated from.
    ok(
        &s,
        &[
            "compensate",
            "--robot",
            "cal.toml",
            "--targets",
            "targets.csv",
            "--poses",
            "--out",
            "p.csv",
        ],
    );
    let legs = rows(&s.read_string("legs.csv"));
    let poses = rows(&s.read_string("p.csv"));
    assert!(
        s.read_string("p.csv")
            .starts_with("pose,x,y,z,alpha,beta,gamma\nt0,")
    );
    let mut worst = 0.0_f64;
    for (l, p) in legs.iter().zip(&poses) {
        let commanded = nominal.commanded_legs(&Pose::from_array(p[..6].try_into().unwrap()));
        for i in 0..LEGS {
            worst = worst.max((commanded[i] - l[i]).abs());
        }
    }
    eprintln!("compensated poses through the nominal IK: {worst:.1e} mm from compensate's legs");
    assert!(
        worst < 1e-8,
        "the controller commands {worst} mm off compensate's legs"
    );

    // table --poses gives the same pose for the same target.
    let h = cal.home.to_array();
    let (x, y, z) = (
        format!("{}", h[0] + 5.0),
        format!("{}", h[1] - 4.0),
        format!("{}", h[2] + 6.0),
    );
    let (al, be, ga) = (
        format!("{}", h[3] + 0.03),
        format!("{}", h[4] - 0.02),
        format!("{}", h[5] + 0.06),
    );
    ok(
        &s,
        &[
            "table",
            "--nominal",
            "nominal.toml",
            "--calibrated",
            "cal.toml",
            "--poses",
            "--x",
            &x,
            "--y",
            &y,
            "--z",
            &z,
            "--alpha",
            &al,
            "--beta",
            &be,
            "--gamma",
            &ga,
            "--out",
            "t.csv",
        ],
    );
    let table = s.read_string("t.csv");
    assert!(
        table.contains(
            "pose,x,y,z,alpha,beta,gamma,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma\n"
        )
    );
    let row = &rows(&table)[0];
    for k in 0..6 {
        assert!(
            (row[6 + k] - poses[1][k]).abs() < 1e-9,
            "{row:?} vs {:?}",
            poses[1]
        );
    }
}

#[test]
fn a_robot_without_its_controller_or_home_is_refused_saying_what_to_give() {
    let s = Sandbox::new();
    let r = fixtures::sspm();
    hexcal::io::write_robot(
        &s.path("bare.toml"),
        &r,
        &toml::Table::new(),
        "no nominal named",
    )
    .unwrap();
    targets(&s, &r.home);
    let e = refused(
        &s,
        &[
            "compensate",
            "--robot",
            "bare.toml",
            "--targets",
            "targets.csv",
            "--poses",
            "--out",
            "p.csv",
        ],
    );
    assert!(e.contains("bare.toml") && e.contains("--controller"), "{e}");
    let e = refused(
        &s,
        &["deploy", "linuxcnc", "--robot", "bare.toml", "--out", "dep"],
    );
    assert!(e.contains("bare.toml") && e.contains("--home-legs"), "{e}");
    let e = refused(
        &s,
        &[
            "deploy",
            "linuxcnc",
            "--robot",
            "bare.toml",
            "--out",
            "dep",
            "--home-legs",
            "1,2,3",
        ],
    );
    assert!(e.contains("--home-legs") && e.contains("6"), "{e}");
    let e = refused(
        &s,
        &[
            "deploy",
            "linuxcnc",
            "--robot",
            "bare.toml",
            "--out",
            "dep",
            "--units",
            "furlong",
        ],
    );
    assert!(e.contains("--units") && e.contains("furlong"), "{e}");
    assert!(!s.exists("p.csv") && !s.exists("dep"));
}

/// A LinuxCNC config of the SSPM robot in mm, `hal` holding its setp lines.
fn config(s: &Sandbox, ini_extra: &str, drop_pin: Option<&str>) {
    let r = fixtures::sspm();
    let mut hal = String::from("loadrt genhexkins\n");
    for (group, joints) in [("base", &r.base_joints), ("platform", &r.platform_joints)] {
        for (n, j) in joints.iter().enumerate() {
            for (axis, v) in ["x", "y", "z"].iter().zip(j.iter()) {
                let pin = format!("genhexkins.{group}.{n}.{axis}");
                if drop_pin != Some(pin.as_str()) {
                    hal.push_str(&format!("setp {pin} {v}\n"));
                }
            }
        }
    }
    s.write("k.hal", hal);
    s.write(
        "m.ini",
        format!("[KINS]\nKINEMATICS = genhexkins\n[TRAJ]\nLINEAR_UNITS = mm\nHOME = 0 0 100 0 0 0\n[HAL]\nHALFILE = k.hal\n{ini_extra}"),
    );
}

#[test]
fn bad_linuxcnc_configs_are_refused_naming_file_line_and_key_and_nothing_is_written() {
    let import = ["import", "linuxcnc", "--ini", "m.ini", "--out", "r.toml"];
    // (INI lines added, the setp left out, the flags, the words of the refusal)
    type Case<'a> = (&'a str, Option<&'a str>, &'a [&'a str], &'a [&'a str]);
    let cases: &[Case] = &[
        (
            "",
            Some("genhexkins.platform.2.y"),
            &["--stroke", "85:130"],
            &["m.ini", "genhexkins.platform.2.y", "1 of the 36"],
        ),
        ("", None, &[], &["m.ini", "[JOINT_0]MIN_LIMIT", "--stroke"]),
        (
            "[JOINT_0]\nMIN_LIMIT = -1000\nMAX_LIMIT = 1000\n",
            None,
            &[],
            &["m.ini:9", "[JOINT_0]MIN_LIMIT", "no stroke"],
        ),
        (
            "[JOINT_0]\nMIN_LIMIT = 85\nMAX_LIMIT = 80\n",
            None,
            &[],
            &["m.ini:10", "[JOINT_0]MAX_LIMIT"],
        ),
        ("", None, &["--stroke", "130:85"], &["--stroke"]),
    ];
    for (extra, drop, flags, words) in cases {
        let s = Sandbox::new();
        config(&s, extra, *drop);
        let args: Vec<&str> = import.iter().chain(flags.iter()).copied().collect();
        let e = refused(&s, &args);
        for w in *words {
            assert!(e.contains(w), "{extra:?} {drop:?}: '{e}' lacks '{w}'");
        }
        assert!(!s.exists("r.toml"));
    }
    // An unknown unit, named with its line.
    let s = Sandbox::new();
    config(&s, "", None);
    s.write("m.ini", s.read_string("m.ini").replace("= mm", "= cubits"));
    let e = refused(
        &s,
        &[
            "import", "linuxcnc", "--ini", "m.ini", "--out", "r.toml", "--stroke", "85:130",
        ],
    );
    assert!(
        e.contains("m.ini:4") && e.contains("[TRAJ]LINEAR_UNITS") && e.contains("cubits"),
        "{e}"
    );
    // A good one imports, and deploys back to a copy whose setp lines did not change.
    let s = Sandbox::new();
    config(&s, "", None);
    ok(
        &s,
        &[
            "import", "linuxcnc", "--ini", "m.ini", "--out", "r.toml", "--stroke", "85:130",
        ],
    );
    let back = hexcal::io::read_robot(&s.path("r.toml")).unwrap().robot;
    assert_eq!(back.base_joints, fixtures::sspm().base_joints);
    let h = back
        .commanded_legs(&back.home)
        .map(|x| x.to_string())
        .join(",");
    let deploy = |out: &'static str| {
        [
            "deploy",
            "linuxcnc",
            "--robot",
            "r.toml",
            "--config",
            "m.ini",
            "--home-legs",
            h.as_str(),
            "--out",
            out,
        ]
    };
    ok(&s, &deploy("dep"));
    assert_eq!(s.read("dep/k.hal"), s.read("k.hal"));
    // The folder the copy would overwrite is refused when a config file has a name of ours.
    s.write("genhexkins.hal", s.read("k.hal"));
    s.write(
        "m.ini",
        s.read_string("m.ini")
            .replace("HALFILE = k.hal", "HALFILE = genhexkins.hal"),
    );
    let e = refused(&s, &deploy("dep2"));
    assert!(e.contains("genhexkins.hal") && e.contains("rename"), "{e}");
    assert!(!s.exists("dep2"));
}
