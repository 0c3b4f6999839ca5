//! `hexcal accuracy --measurements M.csv [--json OUT.json]` (docs/FORMATS.md, "Accuracy after
//! deployment") run against the real binary: ISO 9283 pose accuracy of a hand-made file of
//! two targets, one cycled three times (RP present) and one measured once (RP null), checked
//! against the numbers worked out here by hand; the same file as points (angles null); a
//! file without the commanded pose refused, naming the file and `cmd_x`, with nothing
//! written; and the report's Accuracy section from `hexcal report --accuracy`.

use serde_json::Value;

use crate::common;
use crate::common::cli::{Sandbox, assert_success, text};

const M: &str = "m.csv";
const JSON: &str = "accuracy.json";

/// Target 1 at (0, 0, 100), level, cycled three times (rows 1, 3, 4); target 2 at
/// (10, −5, 110, 0.01, −0.02, 0.03) measured once (row 2), between them. Legs are ignored.
const FRAMES: &str = "# deployed: two targets, the first cycled three times\n\
    pose,l1,l2,l3,l4,l5,l6,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z,alpha,beta,gamma\n\
    1,1,1,1,1,1,1,0,0,100,0,0,0,0.001,0,100,0.0001,0,0\n\
    2,1,1,1,1,1,1,10,-5,110,0.01,-0.02,0.03,10.003,-5.004,110,0.0105,-0.02,0.0298\n\
    3,1,1,1,1,1,1,0,0,100,0,0,0,0.001,0,100.001,0.0002,0,-0.0003\n\
    4,1,1,1,1,1,1,0,0,100,0,0,0,0.001,0,100.005,0.0003,0,0\n";

/// [`FRAMES`] without the measured angles: a point on the platform.
fn points() -> String {
    FRAMES
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                l.to_string()
            } else {
                let cells: Vec<&str> = l.split(',').collect();
                cells[..cells.len() - 3].join(",")
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {v}"))
}

fn close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() < 1e-9,
        "{what}: {got} against {want} by hand"
    );
}

/// `hexcal accuracy` on `contents`, writing the JSON: stdout and the document.
fn run_accuracy(contents: &str) -> (String, Value) {
    let s = Sandbox::new();
    s.write(M, contents);
    let out = s.run(&["accuracy", "--measurements", M, "--json", JSON]);
    assert_success(&out);
    let stderr = text(&out.stderr);
    assert!(
        stderr.contains("read 4 rows of 2 targets from m.csv"),
        "{stderr}"
    );
    assert!(stderr.contains("wrote accuracy.json"), "{stderr}");
    let doc: Value = serde_json::from_str(&s.read_string(JSON)).expect("JSON");
    s.assert_no_temporary_files();
    (text(&out.stdout), doc)
}

/// The two targets' position figures, the same for frames and points.
fn check_positions(doc: &Value) {
    let poses = doc["poses"].as_array().expect("poses: an array");
    assert_eq!(poses.len(), 2, "{doc}");
    for p in poses {
        for key in [
            "pose", "n", "ap_mm", "apx_mm", "apy_mm", "apz_mm", "apa_rad", "apb_rad", "apc_rad",
            "rp_mm",
        ] {
            assert!(p.get(key).is_some(), "key {key} missing in {p}");
        }
    }
    // Target 1: z = 100, 100.001, 100.005 at x = 0.001: barycentre (0.001, 0, 100.002),
    // AP = √(0.001² + 0.002²) = √5 µm. Distances from the barycentre 2, 1, 3 µm: l̄ = 2 µm,
    // S_l = √((0 + 1 + 1)/2) = 1 µm, RP = 2 + 3·1 = 5 µm.
    let one = &poses[0];
    assert_eq!(one["pose"], "1");
    assert_eq!(one["n"], 3);
    close(num(one, "ap_mm"), 5f64.sqrt() * 1e-3, "AP of 1");
    close(num(one, "apx_mm"), 0.001, "AP x of 1");
    close(num(one, "apy_mm"), 0.0, "AP y of 1");
    close(num(one, "apz_mm"), 0.002, "AP z of 1");
    close(num(one, "rp_mm"), 0.005, "RP of 1");
    // Target 2, once (named by its only row): (0.003, −0.004, 0) off, AP = 5 µm, no RP.
    let two = &poses[1];
    assert_eq!(two["pose"], "2");
    assert_eq!(two["n"], 1);
    close(num(two, "ap_mm"), 0.005, "AP of 2");
    close(num(two, "apx_mm"), 0.003, "AP x of 2");
    close(num(two, "apy_mm"), -0.004, "AP y of 2");
    close(num(two, "apz_mm"), 0.0, "AP z of 2");
    assert!(
        two["rp_mm"].is_null(),
        "RP of a target measured once: {two}"
    );
    // Mean (√5 + 5)/2 µm, worst 5 µm.
    close(
        num(doc, "mean_ap_mm"),
        (5f64.sqrt() + 5.0) / 2.0 * 1e-3,
        "mean AP",
    );
    close(num(doc, "worst_ap_mm"), 0.005, "worst AP");
}

#[test]
fn accuracy_of_two_targets_by_hand() {
    let (stdout, doc) = run_accuracy(FRAMES);
    check_positions(&doc);
    let poses = doc["poses"].as_array().expect("poses");
    // Target 1: α 0.1, 0.2, 0.3 mrad, mean 0.2; β 0; γ 0, −0.3, 0, mean −0.1 mrad.
    close(num(&poses[0], "apa_rad"), 0.0002, "AP a of 1");
    close(num(&poses[0], "apb_rad"), 0.0, "AP b of 1");
    close(num(&poses[0], "apc_rad"), -0.0001, "AP c of 1");
    // Target 2: α 10.5 against 10 mrad, γ 29.8 against 30.
    close(num(&poses[1], "apa_rad"), 0.0005, "AP a of 2");
    close(num(&poses[1], "apb_rad"), 0.0, "AP b of 2");
    close(num(&poses[1], "apc_rad"), -0.0002, "AP c of 2");
    // The summary: µm and mrad with their units under the names, mean and worst.
    for want in [
        "(µm)",
        "(mrad)",
        "2.236",
        "-0.100",
        "5.000",
        "mean AP 3.618 µm, worst AP 5.000 µm at pose 2 (2 targets, 4 rows)",
    ] {
        assert!(stdout.contains(want), "{want:?} missing:\n{stdout}");
    }
}

#[test]
fn accuracy_of_points_has_null_angles() {
    let (stdout, doc) = run_accuracy(&points());
    check_positions(&doc);
    for p in doc["poses"].as_array().expect("poses") {
        for key in ["apa_rad", "apb_rad", "apc_rad"] {
            assert!(p[key].is_null(), "{key} of a point: {p}");
        }
    }
    assert!(
        !stdout.contains("-0.100"),
        "a point has no angles:\n{stdout}"
    );
}

#[test]
fn a_file_without_the_commanded_pose_is_refused_and_nothing_written() {
    // A measurement CSV of commanded legs (the calibration's kind): no target to compare with.
    let legs_only = "# legs only\n\
                     pose,l1,l2,l3,l4,l5,l6,x,y,z\n\
                     1,110,110,110,110,110,110,0,0,100\n";
    for previous in [None, Some("{\"good\": true}\n")] {
        let s = Sandbox::new();
        s.write(M, legs_only);
        if let Some(p) = previous {
            s.write(JSON, p);
        }
        let out = s.run(&["accuracy", "--measurements", M, "--json", JSON]);
        let error = common::cli::assert_one_error(&out, &[], &["m.csv:2:", "cmd_x", "cmd_gamma"]);
        assert!(error.starts_with("error: m.csv"), "{error}");
        assert!(text(&out.stdout).is_empty(), "stdout on a failure");
        match previous {
            None => assert!(!s.exists(JSON), "accuracy.json was written"),
            Some(p) => assert_eq!(s.read_string(JSON), p, "accuracy.json was changed"),
        }
        s.assert_no_temporary_files();
    }
    // One of the six missing: still refused, the missing one named.
    let s = Sandbox::new();
    s.write(M, FRAMES.replace("cmd_beta", "cmd_b"));
    let out = s.run(&["accuracy", "--measurements", M]);
    common::cli::assert_one_error(&out, &[], &["m.csv:2:", "cmd_x", "(cmd_beta)"]);
}

#[test]
fn a_bad_cell_is_refused_at_its_line_and_column() {
    let s = Sandbox::new();
    s.write(M, FRAMES.replace("100.001", "abc"));
    let out = s.run(&["accuracy", "--measurements", M, "--json", JSON]);
    common::cli::assert_one_error(&out, &[], &["m.csv:5:", "column 'z'", "abc"]);
    assert!(!s.exists(JSON));
}

#[test]
fn the_report_has_an_accuracy_section() {
    let s = Sandbox::new();
    s.write(M, FRAMES);
    let root = env!("CARGO_MANIFEST_DIR");
    let robot = format!("{root}/assets/robots/sspm.toml");
    let measurements = format!("{root}/assets/datasets/sspm-demo/measurements.csv");
    let out = s.run(&[
        "report",
        "--robot",
        &robot,
        "--measurements",
        &measurements,
        "--accuracy",
        M,
        "--out",
        "r.html",
    ]);
    assert_success(&out);
    let html = s.read_string("r.html");
    assert!(html.contains("id=\"accuracy\""), "no Accuracy section");
    assert!(html.contains("2 targets measured in 4 rows of m.csv"));
    assert!(html.contains("mean AP 3.618 µm, worst AP 5.000 µm at pose 2"));
}
