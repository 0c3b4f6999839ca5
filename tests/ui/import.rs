//! The "Import CMM features" wizard driven through egui_kittest, step by step: it opens
//! from the Data tab, feature files and the plan are dropped on the window (file dialogs
//! cannot be driven headless; they call the same actions), roles are guessed, typed or
//! chosen per label family, a flagged pose is left out and ticked back in, and the frames
//! become the measurement set that identification runs on. The inputs come from
//! `hexcal simulate --features`, so the frames are checked against the simulated poses.
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use crate::common;
use std::path::Path;

use eframe::egui::{Key, accesskit::Role};
use egui_kittest::kittest::{By, NodeT as _, Queryable};
use hexcal::cmm::Role as FeatureRole;

use crate::common::ui::{
    CTRL, H, click, click_tab, demo_app, drop_file, error_texts, harness, wait_for_result,
};

/// A noise-free simulated experiment with its probed features (DMIS in inches with site
/// labels, the features CSV, the label map and the plan).
fn simulated(inch: bool) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temp dir");
    let robot = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots/sspm.toml");
    let mut cmd = common::cli::command();
    cmd.args(["simulate", "--features", "--noise-free", "--robot"])
        .arg(&robot)
        .arg("--out-dir")
        .arg(dir.path());
    if inch {
        cmd.arg("--inch");
    }
    let out = cmd.output().expect("hexcal runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    dir
}

/// Opens the wizard as a user does: the Data tab's button.
fn open_wizard(h: &mut H) {
    click_tab(h, "Data");
    click(h, "Import CMM features…");
    assert!(h.state().wb.import.is_some(), "the wizard is open");
}

fn wizard(h: &H) -> &hexcal::ui::state::import::ImportWizard {
    h.state().wb.import.as_ref().expect("the wizard is open")
}

/// The simulated poses by id: `pose,l1..l6,x,y,z,r11..r33` of measurements.csv.
fn simulated_positions(dir: &Path) -> Vec<(String, [f64; 3])> {
    let text = std::fs::read_to_string(dir.join("measurements.csv")).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (x, y, z) = (col("x"), col("y"), col("z"));
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let n = |i: usize| c[i].parse::<f64>().unwrap();
            (c[0].to_string(), [n(x), n(y), n(z)])
        })
        .collect()
}

#[test]
fn dmis_in_inches_with_site_labels_becomes_the_measurement_set_and_identifies() {
    let sim = simulated(true);
    let mut h = harness(demo_app());
    open_wizard(&mut h);
    // Step 4 says what is missing before anything is there.
    assert!(
        h.get_by_label("Use as measurements")
            .accesskit_node()
            .is_disabled()
    );
    assert!(wizard(&h).used_rows().is_err());

    // 1. The file, format found from the content.
    drop_file(&mut h, &sim.path().join("features.dmo"));
    let w = wizard(&h);
    assert_eq!(w.files.len(), 1);
    assert_eq!(w.files[0].format, hexcal::io::features::FeatureFormat::Dmis);
    assert_eq!(w.features.len(), 6 + 13 * 6);
    // 2. The site labels are not the role names: the roles were guessed from them.
    assert!(w.map_origin.contains("guessed"), "{}", w.map_origin);
    assert_eq!(
        w.map.patterns[&FeatureRole::PlatformCenter],
        "PL{pose}_MITTE"
    );
    assert_eq!(w.unmatched, 0);
    h.get_by_label("Label families (6)");
    // The frames are previewed before a plan is chosen.
    let Some(Ok(p)) = &w.preview else {
        panic!("frames: {:?}", w.preview)
    };
    assert_eq!(p.poses.len(), 13);
    assert!(w.used_rows().unwrap_err().to_string().contains("plan"));

    // 3. The plan.
    drop_file(&mut h, &sim.path().join("plan.csv"));
    let w = wizard(&h);
    assert!(w.plan.is_some(), "{:?}", error_texts(&h));
    assert_eq!(w.plan_error, None);
    let rows = w.used_rows().expect("ready");
    assert_eq!(rows.len(), 13);
    // Noise-free features in inches give the simulated poses to well below a nanometre.
    let want = simulated_positions(sim.path());
    for ((id, _, pose), (wid, p)) in rows.iter().zip(&want) {
        assert_eq!(id.to_string(), *wid);
        for (k, want) in p.iter().enumerate() {
            assert!(
                (pose.position[k] - want).abs() < 1e-6,
                "pose {id} axis {k}: {} against {want}",
                pose.position[k]
            );
        }
    }
    h.get_by_label("13 poses go into the measurement set");

    // 4. Use them: the wizard closes, the data is the frames, identification runs on them.
    click(&mut h, "Use as measurements");
    assert!(h.state().wb.import.is_none());
    let m = h.state().wb.doc.calibration_fitted().unwrap();
    assert_eq!(m.data.len(), 13);
    let source = &h.state().wb.doc.calibration.as_ref().unwrap().source;
    assert!(source.contains("features.dmo"), "{source}");
    h.key_press_modifiers(CTRL, Key::R);
    h.step();
    wait_for_result(&mut h);
    let r = h.state().wb.doc.result.as_ref().unwrap();
    let worst =
        |e: &[hexcal::calib::PoseError]| e.iter().map(|e| e.position_mm).fold(0.0f64, f64::max);
    assert!(
        worst(&r.calibration.before) > 0.1,
        "the nominal model is off by {} mm",
        worst(&r.calibration.before)
    );
    assert!(
        worst(&r.calibration.after) < 1e-6,
        "noise-free frames identify exactly, left {} mm",
        worst(&r.calibration.after)
    );
}

#[test]
fn roles_are_typed_or_chosen_per_label_family_and_saved_as_a_map() {
    let sim = simulated(false);
    let mut h = harness(demo_app());
    open_wizard(&mut h);
    drop_file(&mut h, &sim.path().join("features.dmo"));
    drop_file(&mut h, &sim.path().join("plan.csv"));
    assert!(wizard(&h).used_rows().is_ok());

    // Typing a wrong pattern: no feature is a platform marker, and step 4 says which role.
    let field = h.get(By::new().role(Role::TextInput).label("platform_marker"));
    field.click();
    h.run();
    h.key_press_modifiers(CTRL, Key::A);
    h.get(By::new().role(Role::TextInput).label("platform_marker"))
        .type_text("PL{pose}_MARKER");
    h.run();
    let w = wizard(&h);
    assert_eq!(
        w.map.patterns[&FeatureRole::PlatformMarker],
        "PL{pose}_MARKER"
    );
    assert_eq!(w.map_origin, "edited");
    assert_eq!(w.unmatched, 13, "the 13 marker holes match nothing now");
    let e = w.used_rows().unwrap_err().to_string();
    assert!(e.contains("platform_marker"), "{e}");
    h.get_by_label("13 features match no role (they are ignored)");

    // Choosing the role for the family of labels PL#_MARKE puts the right pattern back.
    click(&mut h, "Label families (6)");
    h.get(By::new().role(Role::ComboBox).label("PL#_MARKE"))
        .click();
    h.run();
    h.get(By::new().role(Role::Button).label("platform_marker"))
        .click();
    h.run();
    let w = wizard(&h);
    assert_eq!(
        w.map.patterns[&FeatureRole::PlatformMarker],
        "PL{pose}_MARKE"
    );
    assert_eq!(w.unmatched, 0);
    assert!(w.used_rows().is_ok());

    // Saved and read back, the map is the same, and equals the simulator's own.
    let out = tempfile::tempdir().unwrap();
    let path = out.path().join("labels.toml");
    h.state_mut()
        .wb
        .import
        .as_mut()
        .unwrap()
        .save_map(&path)
        .unwrap();
    let saved = hexcal::io::features::read_label_map(&path).unwrap();
    assert_eq!(saved, wizard(&h).map);
    let theirs = hexcal::io::features::read_label_map(&sim.path().join("labels.toml")).unwrap();
    assert_eq!(saved, theirs);
    // A map dropped on the window while the wizard is open is a label map,
    // named, as every dropped file is, from where the window started.
    drop_file(&mut h, &path);
    assert_eq!(
        wizard(&h).map_origin,
        hexcal::ui::state::paths::from_start(&path)
            .display()
            .to_string()
    );
}

/// The features CSV with one platform plane point of `pose` moved by `dy` mm in y (the
/// simulator lays the robot on its side, so machine y is across the platform plane).
fn with_moved_point(csv: &str, pose: &str, dy: f64) -> String {
    let mut lines: Vec<String> = csv.lines().map(str::to_string).collect();
    let header = lines.iter().position(|l| !l.starts_with('#')).unwrap();
    let cols: Vec<String> = lines[header].split(',').map(str::to_string).collect();
    let col = |n: &str| cols.iter().position(|c| c == n).unwrap();
    let (pc, rc, yc) = (col("pose"), col("feature"), col("y"));
    let row = lines
        .iter()
        .position(|l| {
            let c: Vec<&str> = l.split(',').collect();
            c.len() > rc && c[pc] == pose && c[rc] == "platform_plane"
        })
        .expect("a platform plane point of the pose");
    let mut c: Vec<String> = lines[row].split(',').map(str::to_string).collect();
    let y: f64 = c[yc].parse().unwrap();
    c[yc] = format!("{}", y + dy);
    lines[row] = c.join(",");
    lines.join("\n") + "\n"
}

#[test]
fn a_flagged_pose_is_left_out_until_it_is_ticked() {
    let sim = simulated(false);
    let csv = std::fs::read_to_string(sim.path().join("features.csv")).unwrap();
    let bad = sim.path().join("features-bad.csv");
    std::fs::write(&bad, with_moved_point(&csv, "4", 0.2)).unwrap();
    let mut h = harness(demo_app());
    open_wizard(&mut h);
    drop_file(&mut h, &bad);
    drop_file(&mut h, &sim.path().join("plan.csv"));
    let w = wizard(&h);
    let Some(Ok(p)) = &w.preview else {
        panic!("{:?}", w.preview)
    };
    let j = p
        .checks
        .iter()
        .position(|c| c.pose.to_string() == "4")
        .unwrap();
    assert!(
        p.checks[j].flags.iter().any(|f| f.contains("flatness")),
        "{:?}",
        p.checks[j].flags
    );
    assert!(!w.is_used(j));
    assert_eq!(w.used_rows().unwrap().len(), 12);
    h.get_by_label("1 poses fail the checks and are left out unless ticked");
    let (text, n) = w.measurement_csv().unwrap();
    assert_eq!(n, 12);
    assert!(text.contains("Left out: poses 4"), "{text}");

    // Ticking it puts it back.
    h.get_by_label("Use pose 4 in the measurement set").click();
    h.run();
    assert!(wizard(&h).is_used(j));
    assert_eq!(wizard(&h).used_rows().unwrap().len(), 13);
    // Selecting it shows why it was flagged.
    h.get_by_label("4 !").click();
    h.run();
    assert_eq!(wizard(&h).selected, Some(j));
}

#[test]
fn a_bad_file_is_reported_and_the_wizard_keeps_what_it_had() {
    let sim = simulated(false);
    let mut h = harness(demo_app());
    open_wizard(&mut h);
    drop_file(&mut h, &sim.path().join("features.dmo"));
    let bad = sim.path().join("bad.dmo");
    std::fs::write(
        &bad,
        "UNITS/CM, ANGDEC\nFA(A) = FEAT/POINT, CART, 1, 2, 3\n",
    )
    .unwrap();
    drop_file(&mut h, &bad);
    let e = error_texts(&h);
    assert!(
        e.iter()
            .any(|t| t.contains("bad.dmo:1") && t.contains("CM")),
        "{e:?}"
    );
    let w = wizard(&h);
    assert_eq!(w.files.len(), 1, "the bad file is not added");
    assert!(matches!(w.preview, Some(Ok(_))));

    // A plan that names a pose the features do not have: listed, and nothing to use.
    let plan = std::fs::read_to_string(sim.path().join("plan.csv")).unwrap();
    let last = plan.lines().last().unwrap().to_string();
    let extra = last.replacen("13,", "99,", 1);
    let bad_plan = sim.path().join("plan-extra.csv");
    std::fs::write(&bad_plan, format!("{plan}{extra}\n")).unwrap();
    drop_file(&mut h, &bad_plan);
    let w = wizard(&h);
    let e = w
        .plan_error
        .as_ref()
        .map(ToString::to_string)
        .unwrap_or_default();
    assert!(e.contains("99") && e.contains("without features"), "{e}");
    assert!(w.used_rows().is_err());

    // Cancel leaves the loaded measurements as they were.
    let before = h
        .state()
        .wb
        .doc
        .calibration
        .as_ref()
        .unwrap()
        .source
        .clone();
    click(&mut h, "Cancel");
    assert!(h.state().wb.import.is_none());
    assert_eq!(
        h.state().wb.doc.calibration.as_ref().unwrap().source,
        before
    );
}

#[test]
fn every_wizard_widget_has_an_accessible_name() {
    let sim = simulated(false);
    let mut h = harness(demo_app());
    open_wizard(&mut h);
    drop_file(&mut h, &sim.path().join("features.dmo"));
    drop_file(&mut h, &sim.path().join("plan.csv"));
    h.state_mut().wb.import.as_mut().unwrap().show_features = true;
    h.run();
    click(&mut h, "Label families (6)");
    let unnamed = h.unnamed_widgets();
    assert!(
        unnamed.is_empty(),
        "widgets without an accessible name:\n{}",
        unnamed.join("\n")
    );
}

#[test]
fn a_qif_export_dropped_on_the_window_goes_the_way_of_a_dmis_one() {
    let sim = simulated(true);
    let mut h = harness(demo_app());
    // Dropped on the window with no wizard open: the wizard opens with it.
    drop_file(&mut h, &sim.path().join("features.qif"));
    let w = wizard(&h);
    assert_eq!(w.files.len(), 1);
    assert_eq!(w.files[0].format, hexcal::io::features::FeatureFormat::Qif);
    assert_eq!(w.features.len(), 6 + 13 * 6);
    assert!(w.map_origin.contains("guessed"), "{}", w.map_origin);
    assert_eq!(
        w.map.patterns[&FeatureRole::PlatformCenter],
        "PL{pose}_MITTE"
    );
    h.get_by_label("QIF");
    drop_file(&mut h, &sim.path().join("plan.csv"));
    let rows = wizard(&h).used_rows().expect("ready");
    let want = simulated_positions(sim.path());
    for ((id, _, pose), (wid, p)) in rows.iter().zip(&want) {
        assert_eq!(id.to_string(), *wid);
        for (k, want) in p.iter().enumerate() {
            assert!((pose.position[k] - want).abs() < 1e-6, "pose {id} axis {k}");
        }
    }
    click(&mut h, "Use as measurements");
    let source = &h.state().wb.doc.calibration.as_ref().unwrap().source;
    assert!(source.contains("features.qif"), "{source}");
    assert!(error_texts(&h).is_empty(), "{:?}", error_texts(&h));
}

/// The wizard is the workbench's state: driven here with no window at all, through the
/// actions the panel's buttons, the file dialogs and a dropped file call.
#[test]
fn the_wizard_runs_on_the_workbench_without_a_window() {
    use hexcal::ui::request::NewDocument;
    use hexcal::ui::state::Workbench;

    let sim = simulated(false);
    let mut wb = Workbench::demo();
    let demo_source = wb.doc.calibration.as_ref().unwrap().source.clone();
    assert!(wb.wizard().is_err(), "no wizard until it is opened");

    // A bad file is reported and left out; the good one opens the wizard.
    let bad = sim.path().join("bad.dmo");
    std::fs::write(
        &bad,
        "UNITS/CM, ANGDEC\nFA(A) = FEAT/POINT, CART, 1, 2, 3\n",
    )
    .unwrap();
    let read = wb.add_feature_files(&[sim.path().join("features.dmo"), bad]);
    assert_eq!(read, 1);
    assert!(
        wb.notes
            .items
            .iter()
            .any(|n| n.error && n.text.contains("bad.dmo:1")),
        "{:?}",
        wb.notes.items
    );
    assert_eq!(wb.import.as_ref().unwrap().files.len(), 1);

    // Without a plan there is nothing to use: the wizard and the demo's set both stay.
    assert!(wb.use_imported_frames().is_err());
    assert!(wb.import.is_some());
    assert_eq!(wb.doc.calibration.as_ref().unwrap().source, demo_source);

    wb.wizard()
        .unwrap()
        .load_plan(&sim.path().join("plan.csv"))
        .unwrap();
    // The frames written as a CSV are the set the wizard makes.
    let out = tempfile::tempdir().unwrap();
    let csv = out.path().join("frames.csv");
    wb.save_frames_csv(&csv).unwrap();
    let mut from_csv = Workbench::demo();
    from_csv.import_measurements(&csv).unwrap();

    wb.use_imported_frames().unwrap();
    assert!(wb.import.is_none(), "using the frames closes the wizard");
    let set = wb.doc.calibration.as_ref().unwrap();
    assert!(set.source.contains("features.dmo"), "{}", set.source);
    let ids = |wb: &Workbench| -> Vec<String> {
        let f = wb.doc.calibration_fitted().unwrap();
        f.data.iter().map(|m| m.id.to_string()).collect()
    };
    assert_eq!(ids(&wb).len(), 13);
    assert_eq!(ids(&wb), ids(&from_csv));
    wb.identify_blocking().unwrap();
    let r = wb.doc.result.as_ref().unwrap();
    let worst = r
        .calibration
        .after
        .iter()
        .map(|e| e.position_mm)
        .fold(0.0f64, f64::max);
    assert!(
        worst < 1e-6,
        "noise-free frames identify exactly, left {worst} mm"
    );

    // A new document closes a wizard left open.
    wb.open_import();
    wb.new_document(NewDocument::DemoRobot);
    assert!(wb.import.is_none());
}

/// The wizard's per-pose checks read as `hexcal frames` prints them: the same text in every
/// figure of the first poses (the digits are one description, `present::analyses`).
#[test]
fn the_wizards_checks_read_as_hexcal_frames_prints_them() {
    let sim = simulated(false);
    let out = common::cli::command()
        .arg("frames")
        .arg("--features")
        .arg(sim.path().join("features.csv"))
        .arg("--plan")
        .arg(sim.path().join("plan.csv"))
        .arg("--out")
        .arg(sim.path().join("m.csv"))
        .output()
        .expect("hexcal runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).unwrap();

    let mut h = harness(demo_app());
    open_wizard(&mut h);
    drop_file(&mut h, &sim.path().join("features.csv"));
    drop_file(&mut h, &sim.path().join("plan.csv"));
    assert!(wizard(&h).plan.is_some(), "{:?}", error_texts(&h));
    h.run();
    for line in table.lines().skip(1).take(3) {
        let cells: Vec<&str> = line.split_whitespace().collect();
        // pose, flatness, centre off, marker off, marker Δ (µm)
        for figure in &cells[1..5] {
            assert!(
                h.query_all_by_label(figure).next().is_some(),
                "the wizard shows no {figure} (pose {}; hexcal frames: {line})",
                cells[0]
            );
        }
    }
}
