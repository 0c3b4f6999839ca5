//! The HTML report and the correction table from the command line, on the demo data: the
//! report is one self-contained page with every section, balanced markup and no missing
//! numbers; the table's corrections are the two models' commanded legs apart.

use std::path::Path;
use std::process::Command;

fn hexcal(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hexcal"))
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
    assert!(!html.contains("NaN") && !html.contains("inf µm"));
    // The headline numbers are the identification's (the demo: 347.78 → 7.00 µm).
    assert!(
        html.contains("347.78 µm") && html.contains("7.00 µm"),
        "headline"
    );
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
