//! `hexcal identify` on a real machine (issue 10), as a user runs it: the Jugglebot's
//! motion-capture data with the leg model chosen by `--model`, cross-validated, written as
//! JSON and as a robot file that loads back with its leg terms; the new flags' bad values
//! refused with one message each, nothing written; and what the window says of the same
//! files said alike (issue 24): the model comparison's advice after a plain run its noise
//! cannot explain, and data of another robot refused before any fit.

use std::path::PathBuf;

use serde_json::Value;

use crate::common::cli::{Sandbox, assert_one_error, assert_success, text};
use crate::common::fixtures::jugglebot_arg as jugglebot;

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
    assert!(
        stdout
            .lines()
            .any(|l| l.starts_with("s1 ") && l.ends_with(" ppm")),
        "the scales in ppm: {stdout}"
    );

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

fn asset(rel: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join(rel)
        .display()
        .to_string()
}

/// The lines of `identify`'s summary without the model choice's block (the blank line, the
/// title, the table and the sentence), and the block.
fn without_choice(stdout: &str) -> (String, String) {
    let lines: Vec<&str> = stdout.lines().collect();
    let first = lines
        .iter()
        .position(|l| l.starts_with("model choice (--model auto"))
        .expect("the model choice's title");
    let last = first
        + lines[first..]
            .iter()
            .position(|l| l.starts_with("Chose "))
            .expect("the sentence on the choice");
    assert!(lines[first - 1].is_empty());
    let rest: Vec<&str> = lines[..first - 1]
        .iter()
        .chain(&lines[last + 1..])
        .copied()
        .collect();
    (rest.join("\n"), lines[first..=last].join("\n"))
}

/// `--model auto` (docs/FORMATS.md, "Model choice") on the real Jugglebot: the leg scale and the
/// quadratic term are chosen, and the run goes on exactly as `--model
/// joints,scale,quadratic --cross-validate 5`: the same held-out error, the same JSON but for
/// `model_selection`, the same summary but for the choice's table.
#[test]
fn model_auto_chooses_the_jugglebots_leg_terms() {
    let s = Sandbox::new();
    let (robot, data) = (jugglebot("robot.toml"), jugglebot("measurements.csv"));
    let run = |model: &[&str], json: &str| {
        let mut args = vec![
            "identify",
            "--robot",
            &robot,
            "--measurements",
            &data,
            "--cmm-noise",
            "0.3",
            "--json",
            json,
        ];
        args.extend_from_slice(model);
        let out = s.run(&args);
        assert_success(&out);
        let j: Value = serde_json::from_str(&s.read_string(json)).unwrap();
        (text(&out.stdout), j)
    };
    let (auto_out, mut auto) = run(&["--model", "auto"], "auto.json");
    let (given_out, given) = run(
        &["--model", "joints,scale,quadratic", "--cross-validate", "5"],
        "given.json",
    );
    let selection = auto
        .as_object_mut()
        .unwrap()
        .remove("model_selection")
        .expect("model_selection");
    assert_eq!(
        auto["cross_validation"], given["cross_validation"],
        "the held-out error is the one the chosen parts give"
    );
    assert_eq!(auto, given);
    assert!(given.get("model_selection").is_none());
    let (rest, block) = without_choice(&auto_out);
    assert_eq!(rest, given_out.trim_end_matches('\n'));
    assert!(!given_out.contains("model choice"));

    assert_eq!(selection["rule"], "cv-one-standard-error");
    assert_eq!(selection["folds"], 5);
    assert_eq!(
        selection["chosen"],
        serde_json::json!(["joints", "scale", "quadratic"])
    );
    let candidates = selection["candidates"].as_array().unwrap();
    let count: Vec<u64> = candidates
        .iter()
        .map(|c| c["parameters"].as_u64().unwrap())
        .collect();
    assert_eq!(count, [42, 48, 54]);
    let score = |c: &Value, key: &str| c[key].as_f64().unwrap();
    for c in candidates {
        assert!(score(c, "cv_rms_position_mm") > score(c, "fit_rms_position_mm"));
        assert!(score(c, "cv_standard_error_mm") > 0.0);
    }
    // The paper's 42 leave 1.9 mm on held-out poses, the leg terms the motion capture's noise.
    assert!(score(&candidates[0], "cv_rms_position_mm") > 1.5);
    let chosen = &candidates[2];
    assert!(score(chosen, "cv_rms_position_mm") < 0.75);
    assert!(
        score(&candidates[1], "cv_rms_position_mm")
            > score(chosen, "cv_rms_position_mm") + score(chosen, "cv_standard_error_mm")
    );
    assert!(block.contains("parameters"), "{block}");
    assert!(block.contains("(mm)"), "the unit is labelled: {block}");
    assert!(
        block.contains("Chose joints,scale,quadratic (54 parameters)"),
        "{block}"
    );
    assert_eq!(block.matches("Chose").count(), 1, "one sentence: {block}");

    // The report shows the same table and sentence.
    let out = s.run(&[
        "report",
        "--robot",
        &robot,
        "--measurements",
        &data,
        "--cmm-noise",
        "0.3",
        "--model",
        "auto",
        "--out",
        "r.html",
    ]);
    assert_success(&out);
    let html = s.read_string("r.html");
    let sentence = block.lines().last().unwrap();
    assert!(html.contains("<h3>Model choice</h3>"));
    assert!(html.contains(sentence), "{sentence}");
    assert!(html.contains("cross-validated rms ± standard error (mm)"));
}

/// The tracker demo (its README): `--model auto --robust` keeps the two sessions' frames and
/// the tool, finds the leg scale and quadratic errors the truth has, and leaves the three
/// gross poses out of every candidate's figures.
#[test]
fn model_auto_keeps_the_trackers_frames_and_tool_and_finds_the_legs() {
    let s = Sandbox::new();
    let demo = |f: &str| asset(&format!("assets/datasets/tracker-demo/{f}"));
    let out = s.run(&[
        "identify",
        "--robot",
        &asset("assets/robots/sspm.toml"),
        "--measurements",
        &demo("measurements.csv"),
        "--validate",
        &demo("validation.csv"),
        "--model",
        "auto",
        "--robust",
        "--cmm-noise",
        "0.002",
        "--json",
        "t.json",
    ]);
    assert_success(&out);
    let j: Value = serde_json::from_str(&s.read_string("t.json")).unwrap();
    let selection = &j["model_selection"];
    assert_eq!(
        selection["chosen"],
        serde_json::json!(["joints", "scale", "quadratic", "base-frame", "tool"])
    );
    assert_eq!(j["model"], selection["chosen"]);
    assert_eq!(
        selection["excluded_poses"],
        serde_json::json!(["3", "50", "57"])
    );
    let candidates = selection["candidates"].as_array().unwrap();
    assert_eq!(candidates.len(), 12);
    for c in candidates {
        let frames = c["model"]
            .as_array()
            .unwrap()
            .contains(&Value::from("base-frame"));
        // Two tracker placements 2 m away: nothing but their frames can fit them.
        assert_eq!(c["cv_rms_position_mm"].is_null(), !frames, "{c}");
        if !frames {
            assert!(c["error"].as_str().unwrap().contains("base-frame"), "{c}");
        }
    }
    let truth = hexcal::io::read_robot(std::path::Path::new(&demo("truth.toml")))
        .unwrap()
        .robot;
    for (key, true_values) in [
        ("leg_scale", truth.leg_scale),
        ("leg_quadratic", truth.leg_quadratic),
    ] {
        for i in 0..6 {
            let v = j["parameters"][key][i].as_f64().unwrap();
            let sigma = j["std_dev"][key][i].as_f64().unwrap();
            assert!(
                (v - true_values[i]).abs() < 3.0 * sigma,
                "{key}[{i}]: {v} ± {sigma}, truth {}",
                true_values[i]
            );
        }
    }
    let validation = j["validation_after"]["rms_position_mm"].as_f64().unwrap();
    assert!(validation < 0.0095, "validation {validation} mm rms");
    let stdout = text(&out.stdout);
    assert!(stdout.contains("(µm)"), "{stdout}");
    assert!(
        stdout.contains("Chose joints,scale,quadratic,base-frame,tool (57 parameters)"),
        "{stdout}"
    );
}

#[test]
fn model_auto_on_too_few_poses_is_refused() {
    let s = Sandbox::new();
    let csv = std::fs::read_to_string(jugglebot("measurements.csv")).unwrap();
    let few: Vec<&str> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .take(9)
        .collect();
    s.write("few.csv", few.join("\n") + "\n");
    let out = s.run(&[
        "identify",
        "--robot",
        &jugglebot("robot.toml"),
        "--measurements",
        "few.csv",
        "--model",
        "auto",
        "--json",
        "x.json",
    ]);
    assert_one_error(
        &out,
        &[
            "loaded robot",
            "imported",
            "identification started",
            "choosing the model",
        ],
        &["few.csv", "5-fold", "6 of the 8 poses", "7"],
    );
    assert!(!s.exists("x.json"));
    let out = s.run(&[
        "identify",
        "--robot",
        &jugglebot("robot.toml"),
        "--measurements",
        "few.csv",
        "--model",
        "joints,auto",
    ]);
    assert_one_error(&out, &["loaded robot", "imported"], &["--model", "or auto"]);
}

/// Issue 24: a plain `identify` on the Jugglebot files with the CMM's default noise leaves a
/// variance factor of about 97,911; as the window does after the same run, the command line
/// then compares the model parts and ends the summary with the comparison's sentence and the
/// command that identifies with the chosen parts. `report` prints the same advice.
#[test]
fn a_plain_run_the_noise_cannot_explain_ends_with_the_model_comparisons_advice() {
    use hexcal::calib::{CalibrationRun, IdentifySettings, NamedData};

    let s = Sandbox::new();
    let (robot, data) = (jugglebot("robot.toml"), jugglebot("measurements.csv"));
    let out = s.run(&["identify", "--robot", &robot, "--measurements", &data]);
    assert_success(&out);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));

    // The same run and comparison through the library, as the window makes them.
    let nominal = hexcal::io::read_robot(std::path::Path::new(&robot))
        .unwrap()
        .robot;
    let poses = hexcal::io::read_measurements(std::path::Path::new(&data), &nominal)
        .unwrap()
        .measurements;
    let run = CalibrationRun::run(
        &nominal,
        &robot,
        NamedData {
            source: &data,
            measurements: &poses,
        },
        None,
        &IdentifySettings::DEFAULT
            .options_for(&nominal, poses.len(), &data)
            .unwrap(),
        &mut |_, _| true,
    )
    .unwrap();
    assert!(run.identification.variance_factor > 90_000.0);
    let check = run.model_check().expect("a plain run beyond its noise");
    let choice = check
        .run(&nominal, &poses, &mut |_, _| true)
        .unwrap()
        .expect("other parts");
    assert_eq!(choice.model_flag(), "--model joints,scale,quadratic");

    let hint = choice.hint();
    assert!(
        hint.starts_with("The held-out poses support other model parts. Chose joints,scale,quadratic (54 parameters)"),
        "{hint}"
    );
    let lines: Vec<&str> = stdout.lines().collect();
    let at = lines
        .iter()
        .position(|l| *l == hint)
        .unwrap_or_else(|| panic!("no hint in:\n{stdout}"));
    assert_eq!(
        lines[at + 1],
        format!(
            "to identify with them: hexcal identify --robot {robot} --measurements {data} --model joints,scale,quadratic"
        )
    );
    // It follows the noise's own sentence, and the summary ends with it.
    assert!(stdout.contains("is the instrument's noise nearer 0.1877 mm?"));
    assert_eq!(at + 2, lines.len(), "{stdout}");
    assert!(
        stderr.contains("comparing the model parts (variance factor 97910.7): 3 candidates")
            && stderr.contains("model parts compared in"),
        "progress on stderr: {stderr}"
    );

    // `report` runs the same comparison; a --model given is replaced in the command.
    let out = s.run(&[
        "report",
        "--robot",
        &robot,
        "--measurements",
        &data,
        "--model",
        "joints",
        "--out",
        "r.html",
    ]);
    assert_success(&out);
    let stdout = text(&out.stdout);
    assert_eq!(
        stdout,
        format!(
            "{hint}\nto identify with them: hexcal report --robot {robot} --measurements {data} --model joints,scale,quadratic --out r.html\n"
        )
    );

    // A run the noise explains has no comparison behind it.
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
    ]);
    assert_success(&out);
    assert!(!text(&out.stdout).contains("held-out poses support"));
    assert!(!text(&out.stderr).contains("comparing the model parts"));
}

/// Issue 24: data measured on another robot get the window's sentence (legs outside the
/// stroke, by how much, "is this the robot they were measured on?") before any
/// identification, from `identify` and `report` alike, for the validation set too.
#[test]
fn data_of_another_robot_are_refused_before_any_identification() {
    let s = Sandbox::new();
    let (sspm, data) = (
        asset("assets/robots/sspm.toml"),
        jugglebot("measurements.csv"),
    );
    let needles = [
        data.as_str(),
        "108 of 108 poses command legs outside the stroke of robot 'sspm' (85–130 mm joint to joint)",
        "beyond the stroke",
        "Is this the robot they were measured on?",
    ];
    let out = s.run(&[
        "identify",
        "--robot",
        &sspm,
        "--measurements",
        &data,
        "--json",
        "r.json",
    ]);
    let error = assert_one_error(&out, &["loaded robot", "warning:", "imported"], &needles);
    assert!(!error.contains("forward kinematics"), "{error}");
    assert!(!s.exists("r.json"));

    let out = s.run(&[
        "report",
        "--robot",
        &sspm,
        "--measurements",
        &data,
        "--out",
        "r.html",
    ]);
    assert_one_error(&out, &["loaded robot", "warning:", "imported"], &needles);
    assert!(!s.exists("r.html"));

    // The calibration set fits; the validation set does not.
    let out = s.run(&[
        "identify",
        "--robot",
        &sspm,
        "--measurements",
        &asset("assets/datasets/sspm-demo/measurements.csv"),
        "--validate",
        &data,
    ]);
    assert_one_error(
        &out,
        &["loaded robot", "warning:", "imported"],
        &[data.as_str(), "Is this the robot they were measured on?"],
    );
}
