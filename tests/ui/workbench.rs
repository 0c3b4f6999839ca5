//! The workbench window driven through egui_kittest: widgets are found by their accessible
//! labels and clicked or typed into, keys are pressed, files are dropped on the window, and
//! the [`Workbench`] state and the rendered labels are checked afterwards.
//!
//! Every test builds the app with the built-in demo (the SSPM robot and its 13 simulated
//! poses), headless and without a GPU: the 3D view's paint callback is not rendered, which
//! these tests do not need. Identification runs on the app's background thread, so tests that
//! start it step the harness until the result arrives (with a timeout).
//!
//! [`Workbench`]: hexcal::ui::state::Workbench
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use eframe::egui::{self, Key, accesskit::Role};
use egui_kittest::kittest::Queryable;
use hexcal::calib::{self, Method};
use hexcal::model::Pose;
use hexcal::present::ErrorScale;
use hexcal::ui::format::position;
use hexcal::ui::state::document::{
    DEMO_MEASUREMENTS, DEMO_MEASUREMENTS_NAME, DEMO_ROBOT, DEMO_ROBOT_NAME,
};
use hexcal::ui::views::Tab;

use crate::common;
use crate::common::ui::{
    CTRL, H, click_tab, demo_app, drop_file, error_texts, harness, wait_for_result,
};

/// Clicks the `index`-th button labelled `label` (in tree order, i.e. top to bottom).
fn click_nth(h: &mut H, label: &str, index: usize) {
    let count = h.query_all_by_label(label).count();
    h.query_all_by_label(label)
        .nth(index)
        .unwrap_or_else(|| panic!("only {count} widgets labelled {label:?}, wanted #{index}"))
        .click();
    h.run();
}

/// The jog grid's rows, in order; each has a "−" button, a DragValue and a "+" button.
const X: usize = 0;
const Y: usize = 1;
const Z: usize = 2;

/// The demo measurement CSV with one cell replaced; returns the text and its 1-based line.
fn demo_csv_with(data_row: usize, column: &str, value: &str) -> (String, usize) {
    let lines: Vec<&str> = DEMO_MEASUREMENTS.lines().collect();
    let header = lines
        .iter()
        .position(|l| !l.starts_with('#'))
        .expect("a header line");
    let col = lines[header]
        .split(',')
        .position(|c| c == column)
        .unwrap_or_else(|| panic!("no column {column}"));
    let target = header + 1 + data_row;
    let out: Vec<String> = lines
        .iter()
        .enumerate()
        .map(|(i, l)| {
            if i == target {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells[col] = value;
                cells.join(",")
            } else {
                (*l).to_string()
            }
        })
        .collect();
    (out.join("\n") + "\n", target + 1)
}

fn assert_demo_measurements(h: &H) {
    let m = h
        .state()
        .wb
        .doc
        .calibration
        .as_ref()
        .expect("measurements are still loaded");
    assert_eq!(m.source, DEMO_MEASUREMENTS_NAME);
    assert_eq!(m.fitted().expect("they fit").data.len(), 13);
}

// ---- 1. jogging --------------------------------------------------------------------------

#[test]
fn jog_buttons_and_drag_value_move_the_pose() {
    let mut h = harness(demo_app());
    let home = h.state().wb.jog.pose;
    assert_eq!(h.state().wb.jog.step, 3, "the default step is 1 mm");
    // Six rows, each with one "−" and one "+".
    assert_eq!(h.query_all_by_label("+").count(), 6);
    assert_eq!(h.query_all_by_label("−").count(), 6);

    click_nth(&mut h, "+", X);
    let p = h.state().wb.jog.pose;
    assert!(
        (p.position.x - (home.position.x + 1.0)).abs() < 1e-12,
        "x after +: {}",
        p.position.x
    );
    assert_eq!(p.position.y, home.position.y);
    assert_eq!(p.position.z, home.position.z);
    assert_eq!(p.angles, home.angles);
    // The DragValue shows the new value and the legs follow the pose.
    let x_field = h.get_all_by_role(Role::SpinButton).next().unwrap().value();
    assert_eq!(x_field.as_deref(), Some("1.000"));
    let robot = h.state().wb.robot().unwrap();
    assert_eq!(h.state().wb.jog.legs, robot.commanded_legs(&p));

    click_nth(&mut h, "−", Y);
    let p = h.state().wb.jog.pose;
    assert!(
        (p.position.y - (home.position.y - 1.0)).abs() < 1e-12,
        "y after −: {}",
        p.position.y
    );

    // An assistive-technology "set value" on the x DragValue.
    h.get_all_by_role(Role::SpinButton)
        .nth(X)
        .unwrap()
        .set_value_accesskit(12.5);
    h.run();
    assert_eq!(h.state().wb.jog.pose.position.x, 12.5);

    // Typing: clicking the DragValue turns it into a text field with its text selected.
    h.get_all_by_role(Role::SpinButton).nth(Z).unwrap().click();
    h.run();
    let field = h.get_all_by_role(Role::SpinButton).nth(Z).unwrap();
    assert!(
        field.is_focused(),
        "a click puts the DragValue in text-edit mode"
    );
    field.type_text("104.25");
    h.run();
    h.key_press(Key::Enter);
    h.run();
    assert_eq!(h.state().wb.jog.pose.position.z, 104.25);

    // Dragging the y DragValue to the right increases y by speed (1 mm/point) × distance.
    let y_before = h.state().wb.jog.pose.position.y;
    let rect = h.get_all_by_role(Role::SpinButton).nth(Y).unwrap().rect();
    let start = rect.center();
    h.hover_at(start);
    h.drag_at(start);
    for dx in [2.0, 4.0, 6.0, 8.0, 10.0] {
        h.hover_at(start + egui::vec2(dx, 0.0));
    }
    h.drop_at(start + egui::vec2(10.0, 0.0));
    h.run();
    let y_after = h.state().wb.jog.pose.position.y;
    assert!(
        y_after > y_before + 1.0 && y_after <= y_before + 10.0 + 1e-9,
        "drag of 10 points moved y from {y_before} to {y_after}"
    );
}

#[test]
fn jog_refuses_a_move_out_of_the_stroke() {
    let mut h = harness(demo_app());
    // Step 5 mm through the "Step:" combo box.
    h.get_by_role(Role::ComboBox).click();
    h.run();
    h.get_by_label("5 mm / 5°").click();
    h.run();
    assert_eq!(
        h.state().wb.jog.step,
        4,
        "the combo box selects the 5 mm step"
    );

    // The last z, in 5 mm steps from home, with every leg inside the stroke.
    let robot = h.state().wb.robot().unwrap().clone();
    let mut last_valid: Pose = robot.home;
    let mut valid_steps = 0;
    loop {
        let mut next = last_valid;
        next.position.z += 5.0;
        if !robot
            .legs_outside_stroke(&robot.inverse_kinematics(&next))
            .is_empty()
        {
            break;
        }
        last_valid = next;
        valid_steps += 1;
    }
    assert!(
        (1..8).contains(&valid_steps),
        "{valid_steps} valid 5 mm steps up from home"
    );

    for _ in 0..valid_steps + 3 {
        click_nth(&mut h, "+", Z);
    }
    let wb = &h.state().wb;
    assert_eq!(
        wb.jog.pose, last_valid,
        "the pose stops at the last valid z"
    );
    let msg = wb.jog.message.clone().expect("a refusal message");
    assert!(msg.starts_with("Refused"), "{msg}");
    assert!(msg.contains("outside the stroke"), "{msg}");
    // The message is on screen.
    let shown = h.get_by_label_contains("Refused").value();
    assert_eq!(shown.as_deref(), Some(msg.as_str()));

    // A valid move clears it.
    click_nth(&mut h, "−", Z);
    assert!(h.state().wb.jog.message.is_none());
    assert!(h.query_by_label_contains("Refused").is_none());
    assert!((h.state().wb.jog.pose.position.z - (last_valid.position.z - 5.0)).abs() < 1e-9);
}

// ---- 2. bad files ------------------------------------------------------------------------

#[test]
fn a_bad_measurement_file_is_reported_and_the_old_data_kept() {
    let dir = tempfile::tempdir().unwrap();
    let (text, line) = demo_csv_with(1, "x", "NaN");
    // Named as the window names a file, from where the tests started.
    let path = hexcal::ui::state::paths::from_start(&dir.path().join("bad.csv"));
    std::fs::write(&path, text).unwrap();

    let mut h = harness(demo_app());
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));

    // The direct action returns the error and changes nothing.
    let err = h
        .state_mut()
        .wb
        .import_measurements(&path)
        .unwrap_err()
        .to_string();
    let expected_prefix = format!("{}:{line}: column 'x'", path.display());
    assert!(
        err.starts_with(&expected_prefix),
        "{err}\n(expected it to start with {expected_prefix})"
    );
    assert!(err.contains("NaN"), "{err}");
    assert_demo_measurements(&h);

    // Dropping the file on the window shows the same message as an error notification.
    drop_file(&mut h, &path);
    let errors = error_texts(&h);
    assert_eq!(errors, vec![err.clone()]);
    let shown = h.get_by_label(&err);
    assert_eq!(shown.value().as_deref(), Some(err.as_str()));
    assert_demo_measurements(&h);
    assert_eq!(
        h.state().wb.doc.calibration_fitted().unwrap().before.len(),
        13
    );

    // The Data tab still lists the demo poses.
    click_tab(&mut h, "Data");
    assert!(
        h.query_by_label(&format!(
            "calibration: 13 poses from {DEMO_MEASUREMENTS_NAME}"
        ))
        .is_some()
    );
    assert!(h.query_by_label("Poses (13)").is_some());
    assert!(
        h.query_by_label("1").is_some(),
        "the first row is on screen"
    );
}

#[test]
fn a_bad_robot_file_is_reported_and_the_old_robot_kept() {
    let dir = tempfile::tempdir().unwrap();
    // Five base joints instead of six: drop the second row of base_joints.
    let lines: Vec<&str> = DEMO_ROBOT.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with("base_joints"))
        .unwrap();
    let text: Vec<&str> = lines
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != start + 2)
        .map(|(_, l)| *l)
        .collect();
    let path = dir.path().join("five-legs.toml");
    std::fs::write(&path, text.join("\n") + "\n").unwrap();

    let mut h = harness(demo_app());
    let before = h.state().wb.robot().unwrap().clone();
    drop_file(&mut h, &path);

    let errors = error_texts(&h);
    assert_eq!(errors.len(), 1, "{errors:?}");
    let err = &errors[0];
    // Dropped with its absolute path, named from where the window started.
    let shown = hexcal::ui::state::paths::from_start(&path);
    assert!(shown.is_relative(), "{}", shown.display());
    assert!(err.starts_with(&format!("{}:", shown.display())), "{err}");
    assert!(err.contains("base_joints"), "{err}");
    assert!(err.contains("expected 6 joints"), "{err}");
    assert!(err.contains("found 5"), "{err}");
    assert!(h.query_by_label(err).is_some(), "the error is shown");

    let wb = &h.state().wb;
    assert_eq!(wb.doc.robot.as_ref().unwrap().source, DEMO_ROBOT_NAME);
    assert_eq!(wb.robot().unwrap().base_joints, before.base_joints);
    assert_eq!(wb.robot().unwrap().platform_joints, before.platform_joints);
    assert_demo_measurements(&h);

    click_tab(&mut h, "Data");
    assert!(
        h.query_by_label(&format!("'sspm' from {DEMO_ROBOT_NAME}"))
            .is_some()
    );
}

// ---- 3. identification -------------------------------------------------------------------

#[test]
fn identify_button_produces_the_results_table() {
    let mut h = harness(demo_app());
    click_tab(&mut h, "Identify");
    assert_eq!(h.state().tab(), Tab::Identify);
    assert!(h.query_by_label("No results yet.").is_some());
    assert!(h.query_by_label("max pos (µm)").is_none());

    // The run button carries its shortcut; the tab button and the menu are plain "Identify".
    h.get_by_label("Identify Ctrl+R").click();
    h.step();
    assert!(
        h.state().wb.job.is_some() || h.state().wb.doc.result.is_some(),
        "clicking Identify starts identification"
    );
    wait_for_result(&mut h);

    let r = h.state().wb.doc.result.as_ref().unwrap();
    let before = calib::summarize(&r.calibration.before);
    let after = calib::summarize(&r.calibration.after);
    assert!(
        after.max_position_mm < 0.0121,
        "after max {} mm",
        after.max_position_mm
    );
    assert!(before.max_position_mm > 10.0 * after.max_position_mm);
    let scale = ErrorScale::of(before.max_position_mm);
    let (before_max, after_max) = (
        position(&scale, before.max_position_mm),
        position(&scale, after.max_position_mm),
    );

    assert!(h.query_by_label("No results yet.").is_none());
    h.get_by_label("max pos (µm)");
    h.get_by_role_and_label(Role::Label, "before");
    h.get_by_role_and_label(Role::Label, "after");
    // The grid's numbers are the summaries of the result.
    assert!(
        h.query_by_label(&before_max).is_some(),
        "before max {before_max} shown"
    );
    assert!(
        h.query_by_label(&after_max).is_some(),
        "after max {after_max} shown"
    );
    h.get_by_label("Parameters");
    h.get_by_label("δl1");
    h.get_by_label("δl6");

    let notes: Vec<_> = h
        .state()
        .wb
        .notes
        .items
        .iter()
        .map(|n| n.text.clone())
        .collect();
    let done = notes
        .iter()
        .find(|t| t.starts_with("Identification of ") && t.contains(" finished in "))
        .unwrap_or_else(|| panic!("no 'Identification finished' notification in {notes:?}"));
    assert!(
        done.contains(&format!(
            "after {} worst",
            scale.position(after.max_position_mm).with_unit()
        )),
        "{done}"
    );
    assert!(
        h.query_by_label(done).is_some(),
        "the notification is shown"
    );
}

// ---- 4. pose table -----------------------------------------------------------------------

#[test]
fn selecting_a_pose_drives_the_robot_to_it() {
    let mut h = harness(demo_app());
    click_tab(&mut h, "Data");
    let home = h.state().wb.jog.pose;
    assert_eq!(h.state().wb.view.selected, None);

    for (id, j) in [("3", 2usize), ("12", 11)] {
        let row = h.get_by_role_and_label(Role::Button, id);
        row.scroll_to_me();
        h.run();
        h.get_by_role_and_label(Role::Button, id).click();
        h.run();

        let wb = &h.state().wb;
        assert_eq!(wb.view.selected, Some(j), "row {id}");
        let meas = &wb.doc.calibration_fitted().unwrap().data[j];
        assert_eq!(meas.id.to_string(), id);
        let pose = wb.jog.pose;
        assert_ne!(pose, home);
        let dp = (pose.position - meas.measured.position).norm();
        let da = (pose.angles - meas.measured.angles).abs().max();
        assert!(dp < 0.5, "pose {id}: jogged {dp} mm from the measured pose");
        assert!(
            da < 0.01,
            "pose {id}: jogged {da} rad from the measured angles"
        );
        // The nominal model at the commanded legs, found by forward kinematics.
        assert_eq!(wb.jog.legs, meas.commanded_legs);
        assert!(wb.jog.fk_iterations.is_some());
        assert!(wb.jog.message.is_none(), "{:?}", wb.jog.message);
        h.get_by_label(&format!("Pose {id}"));
    }
}

// ---- 5. keyboard -------------------------------------------------------------------------

#[test]
fn ctrl_r_starts_identification() {
    let mut h = harness(demo_app());
    assert_eq!(h.state().tab(), Tab::Jog);
    assert!(h.state().wb.job.is_none() && h.state().wb.doc.result.is_none());
    h.key_press_modifiers(CTRL, Key::R);
    h.step();
    assert!(
        h.state().wb.job.is_some() || h.state().wb.doc.result.is_some(),
        "Ctrl+R starts identification from any tab"
    );
    wait_for_result(&mut h);
    let r = h.state().wb.doc.result.as_ref().unwrap();
    assert!(calib::summarize(&r.calibration.after).max_position_mm < 0.0121);
}

#[test]
fn home_key_resets_the_jog() {
    let mut h = harness(demo_app());
    let home = h.state().wb.robot().unwrap().home;
    let home_legs = h.state().wb.jog.legs;
    click_nth(&mut h, "+", X);
    click_nth(&mut h, "+", Z);
    click_nth(&mut h, "−", 3);
    assert_ne!(h.state().wb.jog.pose, home);

    h.key_press(Key::Home);
    h.run();
    assert_eq!(h.state().wb.jog.pose, home);
    assert_eq!(h.state().wb.jog.legs, home_legs);
    assert_eq!(
        h.get_all_by_role(Role::SpinButton)
            .nth(Z)
            .unwrap()
            .value()
            .as_deref(),
        Some(format!("{:.3}", home.position.z).as_str())
    );
}

// ---- 6. sessions -------------------------------------------------------------------------

#[test]
fn session_round_trip_restores_data_and_results() {
    let dir = tempfile::tempdir().unwrap();
    // A 10-pose subset, so the restored data is distinguishable from the demo's 13 poses.
    let lines: Vec<&str> = DEMO_MEASUREMENTS.lines().collect();
    let header = lines.iter().position(|l| !l.starts_with('#')).unwrap();
    let subset = lines[..header + 1 + 10].join("\n") + "\n";
    let csv = dir.path().join("subset.csv");
    std::fs::write(&csv, subset).unwrap();
    let session = dir.path().join("work.hexcal.json");

    let mut first = demo_app();
    first.wb.import_measurements(&csv).unwrap();
    first.wb.settings.method = Method::IkResidual;
    first.wb.identify_blocking().unwrap();
    let saved_after = calib::summarize(&first.wb.doc.result.as_ref().unwrap().calibration.after);
    let saved_params = first
        .wb
        .doc
        .result
        .as_ref()
        .unwrap()
        .identification
        .robot
        .clone();
    let saved_undetermined = first
        .wb
        .doc
        .result
        .as_ref()
        .unwrap()
        .identification
        .undetermined
        .len();
    first.wb.save_session(&session).unwrap();
    drop(first);
    // The session holds the data itself, not only the path.
    std::fs::remove_file(&csv).unwrap();

    // A fresh window; the session is dropped on it (load_session, then identification).
    let mut h = harness(demo_app());
    assert_demo_measurements(&h);
    drop_file(&mut h, &session);
    // Ten poses leave a combination undetermined: that warning is all, and no error.
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));
    let errors = common::ui::warning_texts(&h);
    assert!(
        errors
            .iter()
            .all(|e| e.starts_with("The data cannot determine")),
        "{errors:?}"
    );
    let wb = &h.state().wb;
    let m = wb.doc.calibration.as_ref().expect("measurements restored");
    assert_eq!(m.source, csv.display().to_string());
    assert_eq!(m.len(), 10);
    assert_eq!(wb.settings.method, Method::IkResidual);
    let r = wb
        .doc
        .result
        .as_ref()
        .expect("identification re-run on load");
    let after = calib::summarize(&r.calibration.after);
    assert!(
        (after.max_position_mm - saved_after.max_position_mm).abs() < 1e-12,
        "after max {} vs saved {}",
        after.max_position_mm,
        saved_after.max_position_mm
    );
    assert!((after.rms_position_mm - saved_after.rms_position_mm).abs() < 1e-12);
    assert_eq!(r.identification.robot.leg_offsets, saved_params.leg_offsets);
    assert_eq!(r.identification.undetermined.len(), saved_undetermined);
    assert_eq!(errors.len(), saved_undetermined);

    // The restored results are what the Identify tab shows.
    click_tab(&mut h, "Identify");
    h.get_by_label("max pos (µm)");
    let scale = h.state().wb.doc.error_scale();
    assert!(
        h.query_by_label(&position(&scale, after.max_position_mm))
            .is_some()
    );
    assert!(
        h.query_by_label_contains("ik-residual · 10 poses")
            .is_some()
    );

    // Loading through the Workbench API directly gives the same.
    let mut again = demo_app();
    again.wb.load_session(&session).unwrap();
    let a2 = calib::summarize(&again.wb.doc.result.as_ref().unwrap().calibration.after);
    assert!((a2.max_position_mm - saved_after.max_position_mm).abs() < 1e-12);
}

// ---- accessibility -----------------------------------------------------------------------

/// Every input widget must be reachable by name (screen readers, `get_by_label`).
#[test]
fn every_input_widget_has_an_accessible_name() {
    let mut h = harness(demo_app());
    h.state_mut().wb.identify_blocking().unwrap();
    let mut unnamed = Vec::new();
    for tab in [Tab::Jog, Tab::Data, Tab::Identify, Tab::Measure] {
        h.state_mut().set_tab(tab);
        h.run();
        for w in h.unnamed_widgets() {
            unnamed.push(format!("{tab:?}: {w}"));
        }
    }
    assert!(
        unnamed.is_empty(),
        "widgets without an accessible name:\n{}",
        unnamed.join("\n")
    );
}
