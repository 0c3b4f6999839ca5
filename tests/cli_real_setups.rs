//! `hexcal identify` on a real machine (issue 10), as a user runs it: the Jugglebot's
//! motion-capture data with the leg model chosen by `--model`, cross-validated, written as
//! JSON and as a robot file that loads back with its leg terms; and the new flags' bad
//! values refused with one message each, nothing written.

use std::path::PathBuf;

use serde_json::Value;

mod common;
use common::cli::{Sandbox, assert_one_error, assert_success, text};

fn jugglebot(file: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/jugglebot")
        .join(file)
        .display()
        .to_string()
}

#[test]
fn the_jugglebot_reaches_its_noise_with_leg_scales_on_held_out_poses() {
    let s = Sandbox::new();
    let (robot, data) = (jugglebot("robot.toml"), jugglebot("measurements.csv"));
    let out = s.run(&[
        "identify",
        "--robot",
        &robot,
        "--measurements",
        &data,
        "--cmm-noise",
        "0.3",
        "--model",
        "joints,scale,quadratic",
        "--cross-validate",
        "4",
        "--json",
        "r.json",
        "--out-robot",
        "cal.toml",
    ]);
    assert_success(&out);
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("model: joints, scale, quadratic"),
        "{stdout}"
    );
    assert!(stdout.contains("cross-validated"), "{stdout}");
    assert!(stdout.contains("%"), "the scales in %: {stdout}");

    let j: Value = serde_json::from_str(&s.read_string("r.json")).unwrap();
    assert_eq!(
        j["model"],
        serde_json::json!(["joints", "scale", "quadratic"])
    );
    let after = j["after"]["rms_position_mm"].as_f64().unwrap();
    let held_out = j["cross_validation"]["rms_position_mm"].as_f64().unwrap();
    assert_eq!(j["cross_validation"]["folds"], 4);
    // The paper's 42 leave about 1.8 mm; the motion capture's noise is about 0.3 mm per
    // axis, 0.5 mm in 3D.
    assert!(after < 0.7, "after {after} mm rms");
    assert!(held_out < 0.75, "cross-validated {held_out} mm rms");
    let scale = j["parameters"]["leg_scale"].as_array().unwrap();
    let sigma = j["std_dev"]["leg_scale"].as_array().unwrap();
    assert_eq!(scale.len(), 6);
    let s1 = scale[0].as_f64().unwrap();
    assert!((-0.1..-0.03).contains(&s1), "leg 1 is several % off: {s1}");
    assert!(s1.abs() > 10.0 * sigma[0].as_f64().unwrap());
    assert_eq!(
        j["parameters"]["leg_reference"].as_array().unwrap().len(),
        6
    );
    assert!(j["std_dev"].get("leg_reference").is_none());
    assert!(j["parameters"].get("base_frame").is_none());

    // The calibrated robot keeps its leg terms and gives the same errors read back.
    let back = hexcal::io::read_robot(&s.path("cal.toml")).unwrap().robot;
    assert!((back.leg_scale[0] - s1).abs() < 1e-15);
    let m = hexcal::io::read_measurements(std::path::Path::new(&data), &back)
        .unwrap()
        .measurements;
    let e = hexcal::calib::summarize(&hexcal::calib::pose_errors(&back, &m).unwrap());
    assert!((e.rms_position_mm - after).abs() < 1e-9, "{e:?} vs {after}");
}

#[test]
fn point_measurements_have_no_angles_and_need_the_fk_loop() {
    let s = Sandbox::new();
    // The Jugglebot's frames reduced to their origins: a marker at the platform origin.
    let csv = std::fs::read_to_string(jugglebot("measurements.csv")).unwrap();
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = ["pose", "l1", "l2", "l3", "l4", "l5", "l6", "x", "y", "z"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap())
        .collect();
    let mut points = String::from("pose,l1,l2,l3,l4,l5,l6,x,y,z\n");
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let row: Vec<&str> = keep.iter().map(|&i| f[i]).collect();
        points.push_str(&row.join(","));
        points.push('\n');
    }
    s.write("points.csv", &points);
    let robot = jugglebot("robot.toml");
    let out = s.run(&[
        "identify",
        "--robot",
        &robot,
        "--measurements",
        "points.csv",
        "--cmm-noise",
        "0.3",
        "--model",
        "joints,scale,base-frame",
        "--json",
        "p.json",
    ]);
    assert_success(&out);
    let j: Value = serde_json::from_str(&s.read_string("p.json")).unwrap();
    assert!(j["after"]["max_angle_rad"].is_null());
    assert!(j["per_pose"]["after"][0]["angle_rad"].is_null());
    assert!(
        j["parameters"]["base_frame"]["default"]
            .as_array()
            .unwrap()
            .len()
            == 6
    );
    let after = j["after"]["rms_position_mm"].as_f64().unwrap();
    assert!(after < 0.8, "points: {after} mm rms");
    assert!(!text(&out.stdout).contains("NaN"));

    let out = s.run(&[
        "identify",
        "--robot",
        &robot,
        "--measurements",
        "points.csv",
        "--method",
        "ik-residual",
        "--json",
        "ik.json",
    ]);
    assert_one_error(
        &out,
        &["loaded robot", "imported", "identification started"],
        &["ik-residual", "fk-loop"],
    );
    assert!(!s.exists("ik.json"));
}

#[test]
fn bad_model_parts_and_folds_are_refused() {
    let s = Sandbox::new();
    let (robot, data) = (jugglebot("robot.toml"), jugglebot("measurements.csv"));
    let run = |extra: &[&str]| {
        let mut args = vec![
            "identify",
            "--robot",
            &robot,
            "--measurements",
            &data,
            "--json",
            "x.json",
        ];
        args.extend_from_slice(extra);
        s.run(&args)
    };
    assert_one_error(
        &run(&["--model", "joints,wheels"]),
        &["loaded robot", "imported"],
        &["--model", "wheels"],
    );
    assert_one_error(
        &run(&["--model", "scale"]),
        &["loaded robot", "imported"],
        &["--model", "joints"],
    );
    assert_one_error(
        &run(&["--cross-validate", "1"]),
        &["loaded robot", "imported"],
        &["--cross-validate", "between 2 and 108"],
    );
    assert_one_error(
        &run(&["--angle-noise=-1"]),
        &["loaded robot", "imported"],
        &["--angle-noise"],
    );
    assert!(!s.exists("x.json"));
}
