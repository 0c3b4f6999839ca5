//! A real machine calibrated in the window (issue 10): the Jugglebot's motion-capture data
//! identified with the paper's model first, the window noticing that the noise model is far
//! too small and offering a better one, then the leg scale and quadratic parts and
//! cross-validation chosen in the Identify tab, as a user would, with the results table
//! showing the new parameters in ppm and the held-out accuracy; and one tracker run read
//! alike in the window, the command line's summary and the report. File dialogs are stood
//! in for by `HexcalApp::dialog_chosen`.
#![cfg(feature = "gui")]

use crate::common;
use std::path::Path;

use eframe::egui::Key;
use egui_kittest::kittest::Queryable;
use hexcal::present::{Number, Presentation};
use hexcal::ui::request::Dialog;

use crate::common::fixtures::jugglebot;
use crate::common::html::{cell, table_with};
use crate::common::ui::{
    CTRL, H, choose, click, click_tab, demo_app, error_texts, harness, wait_for_result,
};

fn identify(h: &mut H) {
    h.key_press_modifiers(CTRL, Key::R);
    h.step();
    wait_for_result(h);
}

/// The window with the Jugglebot's robot and data opened as a user opens them, on the
/// Identify tab.
fn jugglebot_on_the_identify_tab() -> H {
    let mut h = harness(demo_app());
    choose(&mut h, Dialog::OpenRobot, &jugglebot("robot.toml"));
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &jugglebot("measurements.csv"),
    );
    click_tab(&mut h, "Identify");
    h
}

#[test]
fn a_real_hexapod_is_calibrated_with_leg_scales_and_cross_validation() {
    let mut h = jugglebot_on_the_identify_tab();

    // 1. The paper's model with a CMM's noise: every pose is far beyond it, and the window
    // says the noise model is wrong rather than calling 108 poses bad.
    identify(&mut h);
    let run = h.state().wb.doc.result.clone().unwrap();
    assert_eq!(run.identification.outliers.len(), 108);
    assert!(
        h.query_by_label_contains("poses have residuals beyond 3 standard deviations")
            .is_some(),
        "no noise hint"
    );
    h.query_by_label_contains("and identify again")
        .expect("a button offers the noise the data shows")
        .click();
    h.step();
    wait_for_result(&mut h);
    let noise = h.state().wb.settings.position_noise_mm;
    assert!((0.05..0.5).contains(&noise), "suggested noise {noise} mm");
    let run = h.state().wb.doc.result.clone().unwrap();
    let joints_only = run.calibration.summary_after().rms_position_mm;
    assert!(joints_only > 1.2, "42 parameters: {joints_only} mm rms");

    // 2. Leg scale and quadratic terms, cross-validated in 4 folds, chosen in the tab.
    click(&mut h, "Model and noise");
    click(&mut h, "scale");
    click(&mut h, "quadratic");
    click(&mut h, "cross-validate");
    h.state_mut().wb.settings.folds = Some(4);
    let parts = h.state().wb.settings.parts;
    assert!(
        parts.scale && parts.quadratic && !parts.base_frame,
        "{parts:?}"
    );
    identify(&mut h);
    let run = h.state().wb.doc.result.clone().unwrap();
    let after = run.calibration.summary_after().rms_position_mm;
    let held_out = run
        .cross_validation
        .as_ref()
        .expect("cross-validated")
        .summary()
        .rms_position_mm;
    // Within the motion capture's noise (a few tenths of a mm per axis), on held-out poses
    // too, where the paper's model left well over a millimetre.
    assert!(after < 0.75, "after {after} mm rms");
    assert!(held_out < 0.8, "cross-validated {held_out} mm rms");
    assert!(held_out < 0.6 * joints_only);
    // The table shows what the new parts came to, with units.
    assert!(h.query_by_label("cross-validated").is_some());
    assert!(h.query_by_label("Legs, frames and tool").is_some());
    assert!(h.query_by_label("s1").is_some());
    assert!(h.query_all_by_label_contains(" ppm").next().is_some());
    let s1 = run.identification.robot.leg_scale[0];
    assert!((-0.10..-0.03).contains(&s1), "leg 1 scale {s1}");
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));

    // The report written from the window says what was fitted, as `hexcal report` does.
    let dir = tempfile::tempdir().unwrap();
    let report = dir.path().join("report.html");
    choose(&mut h, Dialog::WriteReport, &report);
    let page = std::fs::read_to_string(&report).unwrap();
    assert!(
        page.contains("<h2 id=\"model\">Model</h2>"),
        "no Model section"
    );
    assert!(page.contains("cross-validated"), "no held-out row");
    assert!(!page.contains("NaN"));

    // 3. The choices are kept in a session and come back with it.
    let session = h.state().wb.session();
    let settings = session.identify.expect("kept");
    assert!(settings.parts.scale && settings.folds == 4);
}

#[test]
fn a_tracker_experiment_is_registered_and_its_gross_poses_marked() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut h = harness(demo_app());
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &root.join("assets/datasets/tracker-demo/measurements.csv"),
    );
    click_tab(&mut h, "Identify");
    click(&mut h, "Model and noise");
    for part in ["scale", "quadratic", "base-frame", "tool", "robust"] {
        click(&mut h, part);
    }
    h.state_mut().wb.settings.position_noise_mm = 0.002;
    identify(&mut h);
    let wb = &h.state().wb;
    let run = wb.doc.result.clone().unwrap();
    let id = &run.identification;
    let outliers: Vec<String> = id.outliers.iter().map(|o| o.id.to_string()).collect();
    assert_eq!(outliers, ["3", "50", "57"], "the gross poses of its README");
    assert_eq!(id.frames.frames.len(), 2, "one frame per session");
    // "Before" is the nominal robot with the tracker registered: tens of µm, not metres.
    let before = run.calibration.summary_before().rms_position_mm;
    assert!(before < 0.05, "registered before: {before} mm rms");
    assert!(run.calibration.summary_before().max_angle_rad.is_none());
    // Drawn as points in the base frame, the gross ones marked.
    let overlay = wb.overlay();
    assert!(overlay.iter().all(|o| o.point));
    assert_eq!(overlay.iter().filter(|o| o.outlier).count(), 3);
    let far = overlay
        .iter()
        .map(|o| o.measured.position.norm())
        .fold(0.0, f64::max);
    assert!(
        far < 300.0,
        "a measured point {far} mm from the base: not carried into its frame"
    );
    assert!(h.query_by_label("frame[session-2].γ").is_some());
    // The pose table marks the gross pose in view.
    click_tab(&mut h, "Data");
    assert!(h.query_by_label("3 !").is_some(), "pose 3 not marked");
    assert!(h.query_by_label("4 !").is_none());
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));
}

/// Issue 16: a new user with the Jugglebot files reaches the motion capture's noise from the
/// window without knowing which parts to tick: a plain run leaves the comparison's hint with
/// a button, and "Choose from the data" ticks the parts, identifies, and shows the table
/// with the chosen row and the sentence.
#[test]
fn the_window_chooses_the_jugglebots_model_parts_from_the_data() {
    let mut h = jugglebot_on_the_identify_tab();

    // A plain run: the residuals are far beyond the noise model, so the comparison runs
    // behind the result (waited for with it) and says which parts explain them.
    identify(&mut h);
    let hint = h.state().wb.model_hint.clone().expect("a hint");
    let parts = hint.parts();
    assert!(
        parts.scale && parts.quadratic && !parts.base_frame,
        "{parts:?}"
    );
    assert!(h.query_by_label(&hint.hint()).is_some(), "{}", hint.hint());

    // Issue 24: the command line, after the same plain run, prints the same sentence and the
    // command that identifies with the same parts.
    let out = common::cli::command()
        .args(["identify", "--robot"])
        .arg(jugglebot("robot.toml"))
        .arg("--measurements")
        .arg(jugglebot("measurements.csv"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = stdout.lines().collect();
    let at = lines
        .iter()
        .position(|l| *l == hint.hint())
        .unwrap_or_else(|| panic!("the window's hint {:?} not in:\n{stdout}", hint.hint()));
    assert!(
        lines[at + 1].ends_with(" --model joints,scale,quadratic")
            && lines[at + 1].ends_with(&hint.model_flag()),
        "{}",
        lines[at + 1]
    );

    // "Choose from the data" does the comparison and the run in one job.
    h.get_by_label("Choose from the data").click();
    h.step();
    wait_for_result(&mut h);
    let wb = &h.state().wb;
    let run = wb.doc.result.clone().unwrap();
    let choice = run
        .model_choice
        .as_ref()
        .expect("the run carries its choice");
    assert_eq!(choice.parts(), parts);
    assert_eq!(wb.settings.parts, parts, "the chosen parts are ticked");
    assert!(wb.model_hint.is_none() && wb.model_check.is_none());
    // The run goes on with the chosen parts and the choice's folds: 0.6 mm held out, as
    // `--model joints,scale,quadratic --cross-validate 5` gives.
    let held_out = run
        .cross_validation
        .as_ref()
        .unwrap()
        .summary()
        .rms_position_mm;
    assert!((0.55..0.70).contains(&held_out), "{held_out} mm");
    let table = choice.table();
    assert!(h.query_by_label("Model choice").is_some());
    // The sentence in the tab and in the status bar.
    assert_eq!(h.query_all_by_label(&choice.sentence()).count(), 2);
    for row in &table.rows {
        assert!(
            h.query_all_by_label(&row[2]).next().is_some(),
            "the fit rms of {}",
            row[0]
        );
    }
    assert!(h.query_by_label("chosen (lowest)").is_some());
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));
}

/// Issue 17: one run, three front ends. The tracker demo with leg scales, frames and tool,
/// identified in the window, by `hexcal identify` and by `hexcal report` with the same
/// options: leg 1's scale in ppm, the rms after in µm and the gauge read as the run's
/// presentation makes them in each (the report's legs table gives the scale to its σ's
/// precision, and the report explains the gauge at length from the same figures).
#[test]
fn the_window_the_summary_and_the_report_show_one_run_alike() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let data = root.join("assets/datasets/tracker-demo");
    let mut h = harness(demo_app());
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &data.join("measurements.csv"),
    );
    choose(
        &mut h,
        Dialog::ImportValidation,
        &data.join("validation.csv"),
    );
    click_tab(&mut h, "Identify");
    click(&mut h, "Model and noise");
    for part in ["scale", "quadratic", "base-frame", "tool", "robust"] {
        click(&mut h, part);
    }
    h.state_mut().wb.settings.position_noise_mm = 0.002;
    identify(&mut h);
    let run = h.state().wb.doc.result.clone().unwrap();
    let nominal = h.state().wb.robot().unwrap().clone();
    let p = Presentation::new(&run, &nominal);
    let number = |n: Option<&Number>| *n.expect("a number");
    let s1 = number(
        p.extra_parameters()
            .expect("leg scales")
            .cell("s1", "identified")
            .and_then(|c| c.number()),
    );
    assert_eq!(s1.unit.symbol, "ppm");
    let after = number(
        p.errors()
            .cell("after", "rms position")
            .and_then(|c| c.number()),
    );
    assert_eq!(after.unit.symbol, "µm");
    let gauge = p.gauge().expect("frames and a tool make a gauge");
    assert_eq!(gauge.directions, 12);

    // The window.
    let shown = |text: &str| h.query_all_by_label(text).next().is_some();
    assert!(shown(&s1.with_unit()), "{} in the window", s1.with_unit());
    assert!(shown("rms pos (µm)") && shown(&after.text()), "rms after");
    assert!(shown(&gauge.sentence()), "the gauge in the window");
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));

    // The command line's summary, and the report, with the same options.
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("tracker.html");
    let args = |command: &str| -> Vec<String> {
        [
            command,
            "--robot",
            "assets/robots/sspm.toml",
            "--measurements",
            "assets/datasets/tracker-demo/measurements.csv",
            "--validate",
            "assets/datasets/tracker-demo/validation.csv",
            "--model",
            "joints,scale,quadratic,base-frame,tool",
            "--robust",
            "--cmm-noise",
            "0.002",
        ]
        .map(String::from)
        .to_vec()
    };
    let hexcal = |args: &[String]| {
        let out = common::cli::command()
            .current_dir(root)
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let stdout = hexcal(&args("identify"));
    let line = |first: &str| -> Vec<&str> {
        stdout
            .lines()
            .map(|l| l.split_whitespace().collect::<Vec<_>>())
            .find(|w| w.first() == Some(&first))
            .unwrap_or_else(|| panic!("no line '{first}' in {stdout}"))
    };
    // s1, nominal, identified, σ, unit.
    let s1_line = line("s1");
    assert_eq!(s1_line[2], s1.text(), "s1 in the summary");
    assert_eq!(s1_line[4], "ppm");
    // The error table: the names, then the units, then before and after.
    assert_eq!(line("(µm)"), ["(µm)", "(µm)", "(mrad)", "(mrad)"]);
    assert_eq!(line("after")[2], after.text(), "rms after in the summary");
    assert!(
        stdout.contains(&format!("\ngauge: {}\n", gauge.sentence())),
        "the gauge in the summary"
    );

    let mut report = args("report");
    report.extend(["--out".into(), page.display().to_string()]);
    hexcal(&report);
    let html = std::fs::read_to_string(&page).unwrap();
    let errors = table_with(&html, "rms position (µm)");
    assert_eq!(cell(&errors, "after", "rms position (µm)"), after.text());
    let legs = table_with(&html, "scale s (ppm)");
    let scale: f64 = cell(&legs, "1", "scale s (ppm)").parse().unwrap();
    // To σ's two digits: σ is about 1500 ppm, so whole ppm.
    assert!(
        (scale - s1.shown()).abs() <= 0.5,
        "{scale} ppm against {}",
        s1.shown()
    );
    assert!(
        html.contains(&gauge.explanation()),
        "the gauge in the report"
    );
}

/// Issue 24: a metre-size robot's figures at its scale. The Jugglebot identified with the
/// paper's model in the window, by `hexcal identify` and by `hexcal report`: errors in mm to
/// 0.01, δl1's change and σ in mm with σ to two significant digits, the same text in each;
/// the per-pose chart on a log axis, where every "after" bar of the report's SVG stands at
/// least a few pixels tall. The demo's figures stay in µm.
#[test]
fn the_jugglebot_reads_in_millimetres_to_its_sigmas_digits_in_every_front_end() {
    let mut h = jugglebot_on_the_identify_tab();
    identify(&mut h);
    let run = h.state().wb.doc.result.clone().unwrap();
    let nominal = h.state().wb.robot().unwrap().clone();
    let p = Presentation::new(&run, &nominal);
    let number = |t: &hexcal::present::Table, row: &str, column: &str| {
        *t.cell(row, column)
            .and_then(|c| c.number())
            .unwrap_or_else(|| panic!("no {column} of {row}"))
    };
    let before = number(&p.errors(), "before", "max position");
    assert_eq!(before.unit.symbol, "mm");
    assert_eq!(before.text(), "52.93");
    let change = number(&p.parameters(), "δl1", "change");
    let sigma = number(&p.parameters(), "δl1", "σ");
    assert_eq!(
        (change.text(), sigma.text()),
        ("-34.7".into(), "3.4".into())
    );
    assert!(p.calibration_figure().log, "52.9 mm before, 3.8 mm after");

    // The window.
    let shown = |text: &str| h.query_all_by_label(text).next().is_some();
    assert!(
        shown("max pos (mm)") && shown("52.93"),
        "before in the window"
    );

    // The summary and the report.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let page = dir.path().join("j.html");
    let run_hexcal = |args: &[&str]| {
        let out = common::cli::command()
            .current_dir(root)
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let files = [
        "--robot",
        "assets/datasets/jugglebot/robot.toml",
        "--measurements",
        "assets/datasets/jugglebot/measurements.csv",
    ];
    let stdout = run_hexcal(&[&["identify"][..], &files].concat());
    let line = |first: &str| -> Vec<String> {
        stdout
            .lines()
            .map(|l| l.split_whitespace().map(str::to_string).collect::<Vec<_>>())
            .find(|w| w.first().map(String::as_str) == Some(first))
            .unwrap_or_else(|| panic!("no line '{first}' in {stdout}"))
    };
    assert_eq!(line("(mm)"), ["(mm)", "(mm)", "(mrad)", "(mrad)"]);
    assert_eq!(line("before")[1], before.text());
    assert_eq!(line("δl1")[3..5], [change.text(), sigma.text()]);
    let page_arg = page.display().to_string();
    run_hexcal(&[&["report"][..], &files, &["--out", &page_arg]].concat());
    let html = std::fs::read_to_string(&page).unwrap();
    let errors = table_with(&html, "max position (mm)");
    assert_eq!(cell(&errors, "before", "max position (mm)"), before.text());
    let params = table_with(&html, "σ (mm)");
    assert_eq!(cell(&params, "δl1", "σ (mm)"), sigma.text());
    // The per-pose chart: the "after" bars (the second colour of the first chart) tall
    // enough to see beside before bars 14× higher.
    let chart = &html[html.find("Position error per calibration pose").unwrap()..];
    let chart = &chart[..chart.find("</svg>").unwrap()];
    // The legend names the colour: `<rect … fill="C"/><text …>after</text>`.
    let legend = &chart[..chart.find(">after</text>").expect("an after legend")];
    let fill = &legend[legend.rfind("fill=\"").unwrap() + 6..];
    let after_colour = &fill[..fill.find('"').unwrap()];
    let heights: Vec<f64> = chart
        .split("<rect ")
        .filter(|r| r.contains(&format!("fill=\"{after_colour}\"><title>")))
        .filter_map(|r| {
            let h = r.split("height=\"").nth(1)?;
            h[..h.find('"')?].parse().ok()
        })
        .collect();
    assert_eq!(heights.len(), 108, "one after bar a pose");
    let lowest = heights.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(lowest >= 3.0, "the lowest after bar is {lowest} px");

    // The demo stays in µm, its figures as they were.
    let demo = run_hexcal(&[
        "identify",
        "--robot",
        "assets/robots/sspm.toml",
        "--measurements",
        "assets/datasets/sspm-demo/measurements.csv",
    ]);
    assert!(
        demo.contains("before                          347.78          274.04          4.0797"),
        "{demo}"
    );
}
