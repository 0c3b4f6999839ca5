//! The user's path through the window as a document, driven with egui_kittest: from the
//! demo, open another robot (the real Jugglebot, a hexapod four times the demo's size),
//! import its measurements, identify, save the calibrated robot and write the report; data
//! that does not fit is refused with the legs and distances and nothing is lost; File →
//! New, Close and Open demo; the recovery file offered back after a crash. File dialogs are
//! stood in for by [`HexcalApp::dialog_chosen`], the code a dialog's answer runs.
//!
//! [`HexcalApp::dialog_chosen`]: hexcal::ui::app::HexcalApp::dialog_chosen
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use eframe::egui::Key;
use egui_kittest::kittest::Queryable;
use hexcal::ui::request::Dialog;
use hexcal::ui::state::document::{DEMO_MEASUREMENTS_NAME, DEMO_ROBOT_NAME};

use crate::common::fixtures::jugglebot;
use crate::common::ui::{
    CTRL, choose, click, click_tab, demo_app, error_texts, harness, notes, wait_for_result,
    warning_texts,
};

#[test]
fn from_the_demo_a_user_calibrates_a_robot_of_another_size() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(demo_app());
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));

    // 1. Open the Jugglebot robot: accepted, though the demo's poses do not fit it.
    choose(&mut h, Dialog::OpenRobot, &jugglebot("robot.toml"));
    let wb = &h.state().wb;
    assert_eq!(wb.robot().unwrap().name, "jugglebot");
    let cal = wb
        .doc
        .calibration
        .as_ref()
        .expect("the demo's poses are kept");
    assert_eq!(cal.source, DEMO_MEASUREMENTS_NAME);
    let why = cal.misfit().expect("they are marked as not fitting");
    assert!(why.contains("robot 'jugglebot'"), "{why}");
    assert!(
        why.contains("Is this the robot they were measured on?"),
        "{why}"
    );
    // Told as a warning, not an error: nothing failed, nothing was lost.
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));
    let warnings = warning_texts(&h);
    assert!(
        warnings
            .iter()
            .any(|e| e.contains("does not fit this robot and is kept aside")),
        "{warnings:?}"
    );
    // Identify says what to do instead of failing in forward kinematics.
    click_tab(&mut h, "Identify");
    let blocked = h
        .state()
        .wb
        .doc
        .identification_inputs()
        .err()
        .unwrap()
        .to_string();
    assert!(
        blocked.contains("does not fit robot 'jugglebot'"),
        "{blocked}"
    );
    assert!(
        h.query_by_label_contains("Open the robot it was measured on")
            .is_some()
    );

    // 2. Import its own measurements: they fit.
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &jugglebot("measurements.csv"),
    );
    let wb = &h.state().wb;
    let cal = wb.doc.calibration.as_ref().unwrap();
    assert!(cal.source.ends_with("measurements.csv"), "{}", cal.source);
    assert_eq!(cal.fitted().expect("they fit").data.len(), 108);
    assert!(h.query_by_label("Identify Ctrl+R").is_some());

    // 3. Identify with the shortcut.
    h.key_press_modifiers(CTRL, Key::R);
    h.step();
    wait_for_result(&mut h);
    let run = h.state().wb.doc.result.clone().unwrap();
    assert!(run.robot_source.ends_with("robot.toml"));
    assert!(run.calibration.source.ends_with("measurements.csv"));
    assert!(
        run.validation.is_none(),
        "the demo's validation set does not fit and is left out"
    );
    let (before, after) = (
        run.calibration.summary_before(),
        run.calibration.summary_after(),
    );
    // Real data: about 50 mm before (the motion-capture frame is not the base frame) and
    // under 2 mm rms after, as `hexcal identify` gives.
    assert!(before.rms_position_mm > 40.0, "{before:?}");
    assert!(after.rms_position_mm < 2.0, "{after:?}");
    assert!(
        notes(&h)
            .iter()
            .any(|n| n.contains("validation set") && n.contains("identifying without it")),
        "{:?}",
        notes(&h)
    );
    assert!(
        h.query_by_label_contains("calibrated on measurements.csv (108 poses)")
            .is_some()
    );

    // 4. Save the calibrated robot and write the report.
    let saved = dir.path().join("jugglebot-calibrated.toml");
    choose(&mut h, Dialog::SaveCalibrated, &saved);
    let back = hexcal::io::read_robot(&saved).expect("the saved robot reads back");
    assert_eq!(back.robot.name, "jugglebot");
    assert_eq!(back.robot.base_joints, run.robot().base_joints);
    let report = dir.path().join("report.html");
    choose(&mut h, Dialog::WriteReport, &report);
    let page = std::fs::read_to_string(&report).unwrap();
    assert!(page.contains("jugglebot"));
    assert!(page.contains("measurements.csv"));
    // No error on the whole way.
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));
}

#[test]
fn measurements_that_do_not_fit_are_refused_with_the_legs_and_nothing_is_lost() {
    let mut h = harness(demo_app());
    h.key_press_modifiers(CTRL, Key::R);
    h.step();
    wait_for_result(&mut h);
    let before = h.state().wb.doc.result.clone().unwrap();
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &jugglebot("measurements.csv"),
    );
    let errors = error_texts(&h);
    assert_eq!(errors.len(), 1, "{errors:?}");
    let e = &errors[0];
    assert!(e.contains("measurements.csv"), "{e}");
    assert!(
        e.contains("poses command legs outside the stroke of robot 'sspm'"),
        "{e}"
    );
    assert!(e.contains("mm beyond the stroke"), "{e}");
    assert!(
        e.contains("Is this the robot they were measured on?"),
        "{e}"
    );
    assert!(e.contains("Nothing loaded was changed."), "{e}");
    // Shown, in the status bar under the view.
    assert!(h.query_by_label(e).is_some());
    let wb = &h.state().wb;
    let cal = wb.doc.calibration.as_ref().unwrap();
    assert_eq!(cal.source, DEMO_MEASUREMENTS_NAME);
    assert_eq!(cal.len(), 13);
    let kept = wb.doc.result.as_ref().expect("the result is kept");
    assert_eq!(
        kept.calibration.summary_after(),
        before.calibration.summary_after()
    );
}

#[test]
fn new_close_and_open_demo() {
    let mut h = harness(demo_app());
    click_tab(&mut h, "Data");
    // Close the validation set, then the calibration set (the Data tab's buttons).
    h.query_all_by_label("Close").next().unwrap().click();
    h.run();
    assert!(
        h.state().wb.doc.calibration.is_none(),
        "the first Close is the calibration set's"
    );
    assert!(h.state().wb.doc.validation.is_some());
    h.query_all_by_label("Close").next().unwrap().click();
    h.run();
    assert!(h.state().wb.doc.validation.is_none());
    assert!(h.query_by_label("calibration: none").is_some());
    click_tab(&mut h, "Identify");
    assert!(
        h.query_by_label_contains("import measurements first")
            .is_some(),
        "Identify says what it needs"
    );

    // Open demo brings everything back.
    click_tab(&mut h, "Data");
    click(&mut h, "Open demo");
    let wb = &h.state().wb;
    assert_eq!(wb.doc.calibration.as_ref().unwrap().len(), 13);
    assert_eq!(wb.doc.validation.as_ref().unwrap().len(), 20);

    // New (Ctrl+N): the demo robot and no data.
    h.key_press_modifiers(CTRL, Key::N);
    h.run();
    let wb = &h.state().wb;
    assert_eq!(wb.doc.robot.as_ref().unwrap().source, DEMO_ROBOT_NAME);
    assert!(wb.doc.calibration.is_none() && wb.doc.validation.is_none());

    // New with no robot, from the File menu: every panel says what to open.
    click(&mut h, "File");
    click(&mut h, "New (no robot)");
    assert!(h.state().wb.robot().is_none());
    click_tab(&mut h, "Jog");
    assert!(h.query_by_label("No robot is loaded.").is_some());
    assert!(
        h.query_by_label("No robot loaded: File > Open robot… (Ctrl+O) or File > Open demo")
            .is_none(),
        "the 3D view's text is painted, not a widget"
    );
    // Measurements without a robot are refused with the way out.
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &jugglebot("measurements.csv"),
    );
    let errors = error_texts(&h);
    assert!(
        errors
            .iter()
            .any(|e| e.contains("open the robot these poses were measured on first")),
        "{errors:?}"
    );
    // Then the robot, then the measurements: no error on the way.
    choose(&mut h, Dialog::OpenRobot, &jugglebot("robot.toml"));
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &jugglebot("measurements.csv"),
    );
    assert_eq!(h.state().wb.doc.calibration.as_ref().unwrap().len(), 108);
    assert!(h.state().wb.doc.identification_inputs().is_ok());
}

#[test]
fn a_recovery_file_is_written_as_the_document_changes_and_offered_back() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("recovery.hexcal.json");
    let mut app = demo_app();
    app.enable_recovery(dir.path());
    assert!(app.recovery_offer.is_none());
    let mut h = harness(app);
    h.run();
    assert!(file.exists(), "written at the first frame");
    choose(&mut h, Dialog::OpenRobot, &jugglebot("robot.toml"));
    choose(
        &mut h,
        Dialog::ImportMeasurements,
        &jugglebot("measurements.csv"),
    );
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("jugglebot"), "the file follows the document");
    // The window is dropped without a clean exit, as in a crash.
    drop(h);

    let mut again = demo_app();
    again.enable_recovery(dir.path());
    let offer = again.recovery_offer.clone().expect("offered back");
    assert!(
        offer.describe().contains("robot.toml"),
        "{}",
        offer.describe()
    );
    let mut h = harness(again);
    assert!(h.query_by_label("Restore the last session?").is_some());
    // Nothing is written over it while the question is open.
    assert!(
        std::fs::read_to_string(&file)
            .unwrap()
            .contains("jugglebot")
    );
    click(&mut h, "Restore");
    let wb = &h.state().wb;
    assert_eq!(wb.robot().unwrap().name, "jugglebot");
    assert_eq!(wb.doc.calibration.as_ref().unwrap().len(), 108);
    assert!(h.state().recovery_offer.is_none());

    // Discarding removes it.
    let mut third = demo_app();
    third.enable_recovery(dir.path());
    let mut h = harness(third);
    click(&mut h, "Discard");
    assert!(
        !file.exists()
            || !std::fs::read_to_string(&file)
                .unwrap()
                .contains("jugglebot")
    );
    assert_eq!(h.state().wb.robot().unwrap().name, "sspm");
}

/// A session whose sets do not fit its robot loads with them kept aside (as after a robot
/// change), and a broken robot in it is refused with nothing changed.
#[test]
fn a_session_with_data_kept_aside_loads_as_it_was_saved() {
    use hexcal::ui::state::Workbench;
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("aside.hexcal.json");
    let mut wb = Workbench::demo();
    wb.open_robot(&jugglebot("robot.toml")).unwrap();
    wb.save_session(&session).unwrap();

    let mut other = Workbench::demo();
    other.load_session(&session).unwrap();
    assert_eq!(other.robot().unwrap().name, "jugglebot");
    let cal = other.doc.calibration.as_ref().unwrap();
    assert_eq!(cal.source, DEMO_MEASUREMENTS_NAME);
    assert!(cal.misfit().unwrap().contains("robot 'jugglebot'"));
    assert!(
        other
            .notes
            .items
            .iter()
            .any(|n| n.warning && n.text.contains("kept aside")),
        "{:?}",
        other.notes.items
    );

    let text = std::fs::read_to_string(&session).unwrap();
    let broken = dir.path().join("broken.hexcal.json");
    std::fs::write(&broken, text.replacen("base_joints", "base_jointz", 1)).unwrap();
    let mut third = Workbench::demo();
    assert!(third.load_session(&broken).is_err());
    assert_eq!(third.robot().unwrap().name, "sspm", "nothing changed");
    assert_eq!(third.doc.calibration.as_ref().unwrap().len(), 13);
}
