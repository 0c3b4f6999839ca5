//! The HTML report and the correction table from the command line, on the demo data: the
//! report is one self-contained page with every section, balanced markup and no missing
//! numbers; the table's corrections are the two models' commanded legs apart. On real data
//! (assets/datasets/jugglebot) with the identification options of `identify`, the report says
//! what the extra model parts came to; point measurements leave the angle cells blank.

use crate::common;
use crate::common::html::{cell, table_with};
use std::path::Path;

fn hexcal(args: &[&str]) -> std::process::Output {
    common::cli::command()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("hexcal runs")
}

fn ok(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn the_report_has_every_section_and_is_self_contained() {
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("report.html");
    let d = "assets/datasets/sspm-demo";
    ok(&hexcal(&[
        "report",
        "--robot",
        "assets/robots/sspm.toml",
        "--measurements",
        &format!("{d}/measurements.csv"),
        "--validate",
        &format!("{d}/validation.csv"),
        "--points",
        &format!("{d}/repeatability.csv"),
        "--plan",
        "--out",
        page.to_str().unwrap(),
    ]));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    for id in hexcal::report::SECTIONS {
        assert!(
            html.contains(&format!("id=\"{id}\"")),
            "section {id} is missing"
        );
    }
    for (open, close) in [("<svg", "</svg>"), ("<table", "</table>"), ("<tr", "</tr>")] {
        assert_eq!(
            html.matches(open).count(),
            html.matches(close).count(),
            "{open} and {close} do not balance"
        );
    }
    // Charts: two per-pose bar charts, singular values, cost, a histogram, the map, the plan.
    assert!(html.matches("<svg").count() >= 7);
    // Self-contained: nothing fetched from elsewhere, no script.
    for bad in ["<script", "src=\"http", "href=\"http", "<link"] {
        assert!(!html.contains(bad), "the page contains {bad}");
    }
    assert!(!html.contains("NaN") && !html.contains("inf mm"));
    // The headline numbers are the identification's (the demo: 347.78 → 7.00 µm).
    assert!(
        html.contains("347.78 µm") && html.contains("7.00 µm"),
        "headline"
    );
}

fn report(args: &[&str], page: &Path) -> String {
    let mut all = vec!["report"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", page.to_str().unwrap()]);
    ok(&hexcal(&all));
    std::fs::read_to_string(page).unwrap()
}

const JUGGLEBOT: [&str; 4] = [
    "--robot",
    "assets/datasets/jugglebot/robot.toml",
    "--measurements",
    "assets/datasets/jugglebot/measurements.csv",
];

/// Motion capture of a real hexapod whose leg 1 has the wrong conversion factor: the report
/// names the fitted parts, gives each leg's scale in ppm with σ and flags leg 1, and shows
/// the held-out errors beside the fitted ones.
#[test]
fn the_jugglebot_report_shows_the_leg_scales_and_the_held_out_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = JUGGLEBOT.to_vec();
    args.extend_from_slice(&[
        "--model",
        "joints,scale,quadratic",
        "--cmm-noise",
        "0.3",
        "--cross-validate",
        "4",
    ]);
    let html = report(&args, &dir.path().join("jugglebot.html"));
    assert!(html.contains(&format!("id=\"{}\"", hexcal::report::MODEL_SECTION)));
    for part in ["joints", "scale", "quadratic"] {
        assert!(
            html.contains(&format!("<tr><td>{part}</td>")),
            "the model section lists {part}"
        );
    }
    let legs = table_with(&html, "scale s (ppm)");
    assert_eq!(legs.len(), 7, "a header and six legs");
    let s1: f64 = cell(&legs, "1", "scale s (ppm)").parse().unwrap();
    assert!(
        (-100_000.0..-30_000.0).contains(&s1),
        "leg 1's scale is {s1} ppm"
    );
    let sigma1: f64 = cell(&legs, "1", "σ (ppm)").parse().unwrap();
    assert!(sigma1 > 0.0 && s1.abs() > 3.0 * sigma1);
    for leg in 2..=6 {
        let s: f64 = cell(&legs, &leg.to_string(), "scale s (ppm)")
            .parse()
            .unwrap();
        assert!(s.abs() < 30_000.0, "leg {leg}'s scale is {s} ppm");
    }
    assert!(html.contains("Scale beyond 3σ on leg"), "leg 1 is flagged");
    let q1: f64 = cell(&legs, "1", "quadratic q (ppm/mm)").parse().unwrap();
    assert!(q1.is_finite());

    // A metre-size robot missing by millimetres: its errors read in mm.
    let errors = table_with(&html, "rms position (mm)");
    let after: f64 = cell(&errors, "after", "rms position (mm)").parse().unwrap();
    let held: f64 = cell(
        &errors,
        "cross-validated, held out (4 folds)",
        "rms position (mm)",
    )
    .parse()
    .unwrap();
    // About 0.6 mm fitted and 0.67 mm held out (motion capture σ 0.3 mm).
    assert!((0.4..0.8).contains(&after), "after {after} mm");
    assert!(held > after && held < 1.5 * after, "held out {held} mm");
    assert!(html.contains("cross-validated (held out)"), "headline card");
    assert!(html.contains("Noise model (a priori"));
    assert!(!html.contains("NaN") && !html.contains("inf mm"));
    for (open, close) in [("<svg", "</svg>"), ("<table", "</table>"), ("<tr", "</tr>")] {
        assert_eq!(html.matches(open).count(), html.matches(close).count());
    }
}

/// With frames and a tool: the gauge, what "before" means, and the frame and tool in mm and
/// degrees.
#[test]
fn the_jugglebot_report_with_frames_states_the_gauge_and_the_registered_before() {
    let dir = tempfile::tempdir().unwrap();
    let mut args = JUGGLEBOT.to_vec();
    args.extend_from_slice(&[
        "--model",
        "joints,scale,base-frame,tool",
        "--cmm-noise",
        "0.3",
    ]);
    let html = report(&args, &dir.path().join("frames.html"));
    assert!(html.contains("Gauge: moving all the base and platform joints rigidly"));
    assert!(html.contains("with only the instruments registered"));
    let frames = table_with(&html, "z (mm)");
    // The motion-capture origin sits some 34 mm from the base frame along z.
    let z = cell(&frames, "frame 'default'", "z (mm)");
    let z: f64 = z.split(" ± ").next().unwrap().parse().unwrap();
    assert!((20.0..50.0).contains(&z), "frame z {z} mm");
    assert!(cell(&frames, "tool, identified", "γ (°)").contains(" ± "));
    assert!(!html.contains("NaN"));
}

/// A validation set from a session the calibration did not see: its frame is fitted alone,
/// and the report says so once (the run notes it for each model it evaluates).
#[test]
fn a_validation_session_not_calibrated_is_noted_once() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("assets/datasets/jugglebot/measurements.csv").unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = format!("{},session\n", lines.next().unwrap());
    let (mut cal, mut val) = (header.clone(), header);
    for (i, l) in lines.enumerate() {
        if i < 80 {
            cal.push_str(&format!("{l},a\n"));
        } else {
            val.push_str(&format!("{l},b\n"));
        }
    }
    let (c, v) = (dir.path().join("cal.csv"), dir.path().join("val.csv"));
    std::fs::write(&c, cal).unwrap();
    std::fs::write(&v, val).unwrap();
    let html = report(
        &[
            "--robot",
            JUGGLEBOT[1],
            "--measurements",
            c.to_str().unwrap(),
            "--validate",
            v.to_str().unwrap(),
            "--model",
            "joints,scale,base-frame",
            "--cmm-noise",
            "0.3",
        ],
        &dir.path().join("sessions.html"),
    );
    let note = "session 'b' was not in the calibration set, so its frame was fitted alone";
    assert_eq!(html.matches(note).count(), 1);
    let errors = table_with(&html, "rms position (mm)");
    assert!(!cell(&errors, "validation after", "rms position (mm)").is_empty());
}

/// The paper's model and options give the paper's report: no model section, and the
/// identification options at their defaults change nothing.
#[test]
fn the_default_report_has_no_model_section_and_explicit_defaults_change_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = "assets/datasets/sspm-demo";
    let (m, v) = (
        format!("{d}/measurements.csv"),
        format!("{d}/validation.csv"),
    );
    let base = [
        "--robot",
        "assets/robots/sspm.toml",
        "--measurements",
        &m,
        "--validate",
        &v,
    ];
    let plain = report(&base, &dir.path().join("plain.html"));
    assert!(!plain.contains("id=\"model\""));
    assert!(!plain.contains("cross-validated"));
    let mut explicit = base.to_vec();
    explicit.extend_from_slice(&[
        "--model",
        "joints",
        "--method",
        "fk-loop",
        "--weighting",
        "covariance",
        "--cmm-noise",
        "0.0006",
        "--leg-clearance",
        "0.0091",
    ]);
    assert_eq!(plain, report(&explicit, &dir.path().join("explicit.html")));
    // An option identify refuses, the report refuses alike.
    let mut bad = base.to_vec();
    bad.extend_from_slice(&["--cross-validate", "1", "--out", "never.html"]);
    let mut all = vec!["report"];
    all.extend_from_slice(&bad);
    let out = hexcal(&all);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--cross-validate: expected between 2"));
}

/// Point measurements (a reflector: x, y, z only): every angle cell is blank, never 0 or NaN,
/// in the error table (held-out row included) and for the point tool.
#[test]
fn a_point_measurement_report_leaves_the_angles_blank() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("assets/datasets/jugglebot/measurements.csv").unwrap();
    let mut columns: Option<Vec<usize>> = None;
    let mut points = String::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let cells: Vec<&str> = line.split(',').collect();
        let keep = columns.get_or_insert_with(|| {
            ["pose", "l1", "l2", "l3", "l4", "l5", "l6", "x", "y", "z"]
                .iter()
                .map(|n| cells.iter().position(|c| c == n).unwrap())
                .collect()
        });
        let row: Vec<&str> = keep.iter().map(|&k| cells[k]).collect();
        points.push_str(&row.join(","));
        points.push('\n');
    }
    let csv = dir.path().join("points.csv");
    std::fs::write(&csv, points).unwrap();
    for (name, model) in [
        ("joints", "joints"),
        ("tool", "joints,scale,base-frame,tool"),
    ] {
        let html = report(
            &[
                "--robot",
                "assets/datasets/jugglebot/robot.toml",
                "--measurements",
                csv.to_str().unwrap(),
                "--model",
                model,
                "--cmm-noise",
                "0.3",
                "--cross-validate",
                "3",
            ],
            &dir.path().join(format!("{name}.html")),
        );
        assert!(!html.contains("NaN"), "{name}: NaN in the page");
        let errors = table_with(&html, "rms position (mm)");
        assert_eq!(errors.len(), 4, "{name}: before, after, cross-validated");
        for row in &errors[1..] {
            assert!(!row[1].is_empty() && row[1].parse::<f64>().is_ok());
            for column in ["max angle (mrad)", "rms angle (mrad)"] {
                assert_eq!(cell(&errors, &row[0], column), "", "{name}: {}", row[0]);
            }
        }
        assert!(
            !html.contains("orientation σ"),
            "{name}: no angle noise for points"
        );
        if name == "tool" {
            let frames = table_with(&html, "z (mm)");
            let tool = "tool (a point), identified";
            assert!(cell(&frames, tool, "z (mm)").contains(" ± "));
            for column in ["α (°)", "β (°)", "γ (°)"] {
                assert_eq!(cell(&frames, tool, column), "");
            }
        }
    }
}

#[test]
fn the_correction_table_is_the_difference_of_the_two_models() {
    let dir = tempfile::tempdir().unwrap();
    let cal = dir.path().join("cal.toml");
    let table = dir.path().join("table.csv");
    ok(&hexcal(&[
        "identify",
        "--robot",
        "assets/robots/sspm.toml",
        "--measurements",
        "assets/datasets/sspm-demo/measurements.csv",
        "--out-robot",
        cal.to_str().unwrap(),
    ]));
    ok(&hexcal(&[
        "table",
        "--nominal",
        "assets/robots/sspm.toml",
        "--calibrated",
        cal.to_str().unwrap(),
        "--x",
        "-10:10:10",
        "--y",
        "0",
        "--z",
        "95:105:5",
        "--out",
        table.to_str().unwrap(),
    ]));
    let nominal = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))
        .unwrap()
        .robot;
    let calibrated = hexcal::io::read_robot(&cal).unwrap().robot;
    let text = std::fs::read_to_string(&table).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("pose"))
        .map(|l| l.split(',').skip(1).map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 9, "3 x × 1 y × 3 z");
    for r in &rows {
        let target = hexcal::model::Pose::from_array(std::array::from_fn(|k| r[k]));
        let legs = calibrated.commanded_legs(&target);
        let nominal_legs = nominal.commanded_legs(&target);
        for i in 0..6 {
            assert!((r[6 + i] - legs[i]).abs() < 1e-9);
            assert!((r[12 + i] - (legs[i] - nominal_legs[i])).abs() < 1e-9);
        }
    }
    let bad = hexcal(&[
        "table",
        "--nominal",
        "assets/robots/sspm.toml",
        "--calibrated",
        cal.to_str().unwrap(),
        "--x",
        "10:-10:1",
        "--out",
        table.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--x: MIN must not exceed MAX"));
}

/// The window's Write report… on the demo, after identification and with the Analysis tab's
/// demo repeatability run, a map and a plan: every section, with the tab's numbers.
#[cfg(feature = "gui")]
#[test]
fn the_window_report_carries_the_analysis_tab() {
    use hexcal::ui::state::Workbench;
    use hexcal::ui::state::analysis::{DEMO_POINTS, DEMO_POINTS_NAME};
    let mut wb = Workbench::demo();
    wb.identify_blocking().unwrap();
    wb.analysis
        .load_points_text(DEMO_POINTS, DEMO_POINTS_NAME.into())
        .unwrap();
    wb.analysis.map_n = 20;
    let robot = wb.robot().unwrap().clone();
    wb.analysis.start_map(&robot, || {});
    wb.analysis.plan_options.candidates = 400;
    wb.analysis.start_plan(&robot, || {});
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while wb.analysis.busy() {
        for (text, error) in wb.analysis.poll() {
            assert!(!error, "{text}");
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the jobs took over 60 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(wb.analysis.map.is_some() && wb.analysis.plan.is_some());
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("window.html");
    wb.write_report(&page).unwrap();
    let html = std::fs::read_to_string(&page).unwrap();
    for id in hexcal::report::SECTIONS {
        assert!(
            html.contains(&format!("id=\"{id}\"")),
            "section {id} is missing"
        );
    }
    let rp = wb.analysis.repeatability.as_ref().unwrap().results[0].rp_mm;
    assert!(html.contains(&format!("{:.3}", rp * 1e3)), "RP of pose 1");
    assert!(html.contains("Worst-case platform position error"));
}
