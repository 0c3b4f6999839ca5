//! The Analysis tab driven through egui_kittest as a user drives it: the tab button, "Demo
//! run", the clearance table's DragValues, "Compute map", "Cancel map", "Plan poses" and the
//! Monte Carlo "Run", with the [`AnalysisState`] and the rendered labels checked against the
//! library's own `repeatability_by_pose`, `clearance_at` and friends computed directly.
//!
//! Maps, Monte Carlo draws and plans run on their own threads, and while one runs the window
//! looks at it once a second, so the harness is stepped (with short sleeps and a timeout)
//! instead of `run`.
//!
//! [`AnalysisState`]: hexcal::ui::state::analysis::AnalysisState
// The window and the renderer come with the `gui` feature.
#![cfg(feature = "gui")]

use std::path::Path;
use std::time::{Duration, Instant};

use eframe::egui::{self, Key, accesskit::Role};
use egui_kittest::kittest::{By, NodeT as _, Queryable};
use hexcal::analysis::clearance::{
    ClearanceAtPose, ClearanceMap, ClearanceModel, clearance_at, monte_carlo,
};
use hexcal::analysis::repeatability::repeatability_by_pose;
use hexcal::model::Robot;
use hexcal::ui::state::analysis::{AnalysisState, DEMO_POINTS, DEMO_POINTS_NAME, SliceKind};

use crate::common::ui::{H, click_tab, demo_app, harness};

/// How long a background job may take before a test gives up.
const TIMEOUT: Duration = Duration::from_secs(60);

fn analysis(h: &H) -> &AnalysisState {
    &h.state().wb.analysis
}

fn robot(h: &H) -> Robot {
    h.state().wb.robot().unwrap().clone()
}

/// Runs frames until the UI settles, or at most the harness's step budget while a job's
/// spinner keeps it repainting.
fn settle(h: &mut H) {
    let _ = h.run_ok();
}

/// The window with the demo robot, on the Analysis tab.
fn analysis_tab() -> H {
    let mut h = harness(demo_app());
    click_tab(&mut h, "Analysis");
    assert!(
        h.state().wb.analysis.visible,
        "the Analysis tab is on screen"
    );
    h
}

/// Scrolls the side panel until the first node matching `by` is in view.
fn scroll_into_view(h: &mut H, by: impl Fn() -> By<'static>) {
    h.get_all(by())
        .next()
        .expect("the widget exists")
        .scroll_to_me();
    settle(h);
}

/// Clicks the button `label` as a user does, scrolling it into view first.
fn click_button(h: &mut H, label: &'static str) {
    let by = move || By::new().role(Role::Button).label(label);
    assert!(
        h.query_all(by()).next().is_some(),
        "no button {label:?} on screen"
    );
    scroll_into_view(h, by);
    h.get_all(by()).next().unwrap().click();
    settle(h);
}

/// A DragValue, found as a user finds it: by its accessible name (the `n`-th of that name),
/// or as the one right of a text label on its row.
#[derive(Clone, Copy)]
enum Field {
    Named(&'static str, usize),
    After(&'static str),
}

fn text_label(label: &'static str) -> By<'static> {
    By::new()
        .label(label)
        .predicate(|n| n.role() != Role::SpinButton)
}

fn find(h: &H, field: Field) -> egui_kittest::Node<'_> {
    match field {
        Field::Named(name, n) => h
            .get_all(By::new().role(Role::SpinButton).label(name))
            .nth(n)
            .unwrap_or_else(|| panic!("no DragValue #{n} named {name:?}")),
        Field::After(label) => {
            // Named by its label once it is tied to it (`labelled_by`).
            if let Some(named) = h
                .query_all(By::new().role(Role::SpinButton).label(label))
                .next()
            {
                return named;
            }
            let row = h
                .get_all(text_label(label))
                .next()
                .unwrap_or_else(|| panic!("no label {label:?}"))
                .rect();
            h.get_all_by_role(Role::SpinButton)
                .filter(|n| {
                    let r = n.rect();
                    r.left() >= row.right() - 0.5
                        && (r.center().y - row.center().y).abs() < row.height()
                })
                .min_by(|a, b| a.rect().left().total_cmp(&b.rect().left()))
                .unwrap_or_else(|| panic!("no DragValue right of the label {label:?}"))
        }
    }
}

/// Types `text` into a DragValue as a user does: a click turns it into a text field with its
/// text selected, the typed text replaces it, Enter commits.
fn type_into(h: &mut H, field: Field, text: &str) {
    match field {
        Field::Named(name, _) => {
            scroll_into_view(h, move || By::new().role(Role::SpinButton).label(name));
        }
        Field::After(label) => scroll_into_view(h, move || text_label(label)),
    }
    find(h, field).click();
    settle(h);
    let node = find(h, field);
    assert!(
        node.is_focused(),
        "a click puts the DragValue in text-edit mode"
    );
    node.type_text(text);
    settle(h);
    h.key_press(Key::Enter);
    settle(h);
}

/// Types `text` into the DragValue of the label `label`.
fn type_after(h: &mut H, label: &'static str, text: &str) {
    type_into(h, Field::After(label), text);
}

/// Steps the harness until `done`, failing when `running` says no job is left and `done` is
/// still false, or after the timeout. Returns the texts of every notification seen meanwhile
/// (notifications expire in the harness's time, which runs on with every step).
fn wait_for(
    h: &mut H,
    what: &str,
    done: impl Fn(&AnalysisState) -> bool,
    running: impl Fn(&AnalysisState) -> bool,
) -> Vec<String> {
    let deadline = Instant::now() + TIMEOUT;
    let mut seen: Vec<String> = Vec::new();
    loop {
        for n in &h.state().wb.notes.items {
            if !seen.contains(&n.text) {
                seen.push(n.text.clone());
            }
        }
        let a = analysis(h);
        if done(a) {
            break;
        }
        assert!(
            running(a),
            "{what}: no job is running and it is not done; notifications: {seen:?}"
        );
        assert!(
            Instant::now() < deadline,
            "{what} did not finish within {TIMEOUT:?}"
        );
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    // One frame more for the finished job's notification and its results on screen.
    h.step();
    for n in &h.state().wb.notes.items {
        if !seen.contains(&n.text) {
            seen.push(n.text.clone());
        }
    }
    seen
}

/// The clearance the tab shows: the library's, at the jog pose.
fn clearance_shown(h: &H, model: &ClearanceModel) -> ClearanceAtPose {
    let wb = &h.state().wb;
    clearance_at(wb.robot().unwrap(), &wb.jog.pose, model).expect("the jog pose is regular")
}

fn worst_case_text(c: &ClearanceAtPose) -> String {
    format!(
        "worst |δp| over the 64 corners: {:.3} µm",
        c.worst_case_position_mm * 1e3
    )
}

fn axes_text(c: &ClearanceAtPose) -> String {
    c.axes_text()
}

fn has_label(h: &H, text: &str) -> bool {
    h.query_all_by_label(text).next().is_some()
}

fn has_label_containing(h: &H, text: &str) -> bool {
    h.query_all_by_label_contains(text).next().is_some()
}

// ---- 1. repeatability ----------------------------------------------------------------------

#[test]
fn demo_run_shows_the_repeatability_of_three_poses() {
    let mut h = analysis_tab();
    assert!(analysis(&h).repeatability.is_none());
    h.get_by_label("No points yet: import a points CSV or load the demo run.");

    click_button(&mut h, "Demo run");
    h.run();
    let set = analysis(&h)
        .repeatability
        .as_ref()
        .expect("the demo run is loaded");
    assert_eq!(set.name, DEMO_POINTS_NAME);

    // The library computes the same from the same file.
    let rows = hexcal::io::parse_points(DEMO_POINTS, Path::new(DEMO_POINTS_NAME)).unwrap();
    let grouped: Vec<_> = rows.iter().map(|r| (r.pose.clone(), r.point)).collect();
    let want = repeatability_by_pose(&grouped).unwrap();
    assert_eq!(want.len(), 3);
    assert_eq!(set.results.len(), 3, "three poses");
    for (got, want) in set.results.iter().zip(&want) {
        assert_eq!(got.n, 475, "475 cycles at pose {:?}", got.pose);
        assert_eq!(got.pose, want.pose);
        assert_eq!(got.n, want.n);
        assert_eq!(got.rp_mm, want.rp_mm);
        assert_eq!(got.axis_mm, want.axis_mm);
        assert_eq!(got.barycentre, want.barycentre);
    }

    // The table: RP and the 3σ per axis in µm, one row per pose.
    h.get_by_label("RP (µm)");
    h.get_by_label(&format!("from {DEMO_POINTS_NAME}"));
    for r in &want {
        let pose = r
            .pose
            .as_ref()
            .expect("the demo names its poses")
            .to_string();
        assert!(has_label(&h, &pose), "a row for pose {pose}");
        let rp = format!("{:.3}", r.rp_mm * 1e3);
        assert!(has_label(&h, &rp), "RP {rp} µm of pose {pose} is shown");
        for k in 0..3 {
            let s = format!("{:.3}", r.axis_mm[k] * 1e3);
            assert!(has_label(&h, &s), "3σ {s} µm of pose {pose} is shown");
        }
        // Sub-millimetre: µm values, not mm (the demo's RP is a few µm).
        assert!(r.rp_mm > 1e-4 && r.rp_mm < 0.1, "RP {} mm", r.rp_mm);
    }

    // Selecting a row compares that pose's RP with the legs' clearance.
    let ratio_text = |r: &hexcal::analysis::repeatability::Repeatability| {
        // The figures to the table's digits: RP to 0.001 µm, δ as the clearance table's.
        format!(
            "RP {:.3} µm against the mean leg clearance δ 9.900 µm",
            r.rp_mm * 1e3
        )
    };
    assert_eq!(analysis(&h).selected, 0);
    assert!(has_label_containing(&h, &ratio_text(&want[0])));
    let second = want[1].pose.as_ref().unwrap().to_string();
    h.get(By::new().role(Role::Button).label(&second)).click();
    h.run();
    assert_eq!(analysis(&h).selected, 1);
    assert!(
        has_label_containing(&h, &ratio_text(&want[1])),
        "the ratio line follows the selected pose"
    );
}

// ---- 2. clearance at the jog pose ------------------------------------------------------------

#[test]
fn clearance_at_the_jog_pose_follows_the_edited_backlash() {
    let mut h = analysis_tab();
    let paper = ClearanceModel::default();
    assert_eq!(analysis(&h).model, paper);
    let c = clearance_shown(&h, &paper);
    assert!(has_label_containing(&h, &worst_case_text(&c)), "{c:?}");
    assert!(has_label_containing(&h, &axes_text(&c)));
    assert_eq!(
        analysis(&h)
            .clearance_at(&robot(&h), &h.state().wb.jog.pose)
            .ok(),
        Some(c.clone())
    );
    // δ = ΔB + 2ΔU = 3 + 2·3.45 = 9.9 µm on every leg.
    assert_eq!(h.query_all_by_label("9.900").count(), 6);

    // Leg 1's ΔB to 10 µm: the first of the two DragValues named by the leg's number.
    let leg1_backlash = Field::Named("1", 0);
    let shown = find(&h, leg1_backlash)
        .value()
        .expect("a DragValue shows its value");
    assert_eq!(shown.parse::<f64>(), Ok(3.0), "ΔB of leg 1 shows 3 µm");
    type_into(&mut h, leg1_backlash, "10");
    h.run();
    let model = analysis(&h).model;
    assert!(
        (model.backlash_mm[0] - 0.010).abs() < 1e-15,
        "ΔB of leg 1: {} mm",
        model.backlash_mm[0]
    );
    assert_eq!(model.backlash_mm[1..], paper.backlash_mm[1..]);
    assert_eq!(model.joint_clearance_mm, paper.joint_clearance_mm);
    // δ of leg 1 = 10 + 2·3.45 µm; the others stay.
    assert!(has_label(&h, "16.900"), "δ of leg 1 is 16.9 µm");
    assert_eq!(h.query_all_by_label("9.900").count(), 5);
    let edited = clearance_shown(&h, &model);
    assert!(edited.worst_case_position_mm > c.worst_case_position_mm);
    assert!(has_label_containing(&h, &worst_case_text(&edited)));
    assert!(has_label_containing(&h, &axes_text(&edited)));

    // "Paper's values" puts the paper's model back.
    click_button(&mut h, "Paper's values");
    h.run();
    assert_eq!(analysis(&h).model, paper);
    assert!(!has_label(&h, "16.900"));
    assert_eq!(h.query_all_by_label("9.900").count(), 6);
    assert!(has_label_containing(&h, &worst_case_text(&c)));
}

// ---- 3. worst-case map ---------------------------------------------------------------------

#[test]
fn map_centre_is_the_clearance_at_home_and_a_large_map_cancels() {
    let mut h = analysis_tab();
    let robot = robot(&h);
    assert_eq!(
        h.state().wb.jog.pose,
        robot.home,
        "the jog starts at home, the map's centre"
    );
    type_after(&mut h, "cells", "21");
    assert_eq!(analysis(&h).map_n, 21);
    click_button(&mut h, "Compute map");
    let notes = wait_for(
        &mut h,
        "the 21×21 map",
        |a| a.map.is_some(),
        |a| a.map_job.is_some(),
    );
    h.run();
    assert!(
        notes
            .iter()
            .any(|n| n.starts_with("worst-case map finished")),
        "{notes:?}"
    );
    let map = analysis(&h).map.clone().expect("a map");
    assert_eq!(map.n, 21);
    assert_eq!(map.values.len(), 21 * 21);
    let home = clearance_at(&robot, &robot.home, &ClearanceModel::default()).unwrap();
    let centre = map.values[10 * 21 + 10];
    assert!(
        (centre - home.worst_case_position_mm).abs() < 1e-12,
        "centre {centre} mm against {} mm at home",
        home.worst_case_position_mm
    );
    // Its colour scale and axes are on screen.
    let (lo, hi) = map.value_range().expect("finite cells");
    assert!(lo <= centre && centre <= hi);
    assert!(has_label(&h, &format!("{:.3} µm", lo * 1e3)));
    assert!(has_label_containing(&h, "cells out of the stroke"));

    // A click on a cell jogs there: row 10 (y of home), column 15 (x right of home).
    let (row, col) = (10, 15);
    let target = ClearanceMap::pose_at(&robot.home, map.slice, map.n, row, col);
    assert!(map.values[row * map.n + col].is_finite());
    h.get(By::new().role(Role::Image)).scroll_to_me();
    settle(&mut h);
    let rect = h.get(By::new().role(Role::Image)).rect();
    let cell = rect.width() / map.n as f32;
    let at = egui::pos2(
        rect.left() + (col as f32 + 0.5) * cell,
        rect.bottom() - (row as f32 + 0.5) * cell,
    );
    h.hover_at(at);
    h.run();
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run();
    let jog = h.state().wb.jog.pose;
    assert!(
        (jog.to_vector() - target.to_vector()).norm() < 1e-9,
        "the jog went to {jog:?}, not the cell's pose {target:?}"
    );
    assert!(jog.position.x > robot.home.position.x);
    // The clearance section follows the jog pose.
    let there = clearance_shown(&h, &ClearanceModel::default());
    assert!((there.worst_case_position_mm - map.values[row * map.n + col]).abs() < 1e-12);
    assert!(has_label_containing(&h, &worst_case_text(&there)));

    // A 1000×1000 map, cancelled right after it starts: no result, the old map stays.
    type_after(&mut h, "cells", "1000");
    assert_eq!(analysis(&h).map_n, 1000);
    click_button(&mut h, "Compute map");
    assert!(analysis(&h).map_job.is_some(), "the map is being computed");
    click_button(&mut h, "Cancel map");
    let notes = wait_for(
        &mut h,
        "cancelling the 1000×1000 map",
        |a| a.map_job.is_none(),
        |_| true,
    );
    h.run();
    assert!(analysis(&h).map_job.is_none());
    assert!(
        notes.iter().any(|n| n.contains("cancelled")),
        "a notification says the map was cancelled: {notes:?}"
    );
    assert_eq!(
        analysis(&h).map.as_ref().map(|m| m.n),
        Some(21),
        "the finished map stays"
    );
    // The button is back and works again.
    h.get(By::new().role(Role::Button).label("Compute map"));
}

// ---- 4. calibration plan -------------------------------------------------------------------

/// While the planner works the window draws no frame of its own accord: on a software
/// renderer each frame takes a core from the plan (egui's spinner asked for every frame,
/// and the window's plan took twice `hexcal plan`'s time).
#[test]
fn the_window_does_not_draw_every_frame_while_it_plans() {
    let mut h = analysis_tab();
    // Enough candidates that the plan is still running after the frames below.
    type_after(&mut h, "candidates", "10000");
    let by = || By::new().role(Role::Button).label("Plan poses");
    scroll_into_view(&mut h, by);
    h.get_all(by()).next().unwrap().click();
    // The click's frame, and the few egui asks for to lay out and style the new widgets;
    // then the window is still, though the plan runs on.
    for _ in 0..10 {
        h.step();
        if !h.ctx.requested_repaint_last_pass() {
            break;
        }
    }
    assert!(analysis(&h).plan_job.is_some(), "the plan is still running");
    assert!(
        !h.ctx.requested_repaint_last_pass(),
        "a frame was asked for at once while planning: {:?}",
        h.ctx.repaint_causes()
    );
    analysis(&h).plan_job.as_ref().unwrap().cancel();
}

#[test]
fn plan_poses_gives_13_targets_inside_the_stroke_and_exports_them() {
    let mut h = analysis_tab();
    let robot = robot(&h);
    type_after(&mut h, "candidates", "500");
    assert_eq!(analysis(&h).plan_options.candidates, 500);
    click_button(&mut h, "Plan poses");
    let notes = wait_for(
        &mut h,
        "planning",
        |a| a.plan.is_some(),
        |a| a.plan_job.is_some(),
    );
    h.run();
    assert!(
        notes.iter().any(|n| n.starts_with("planning finished")),
        "{notes:?}"
    );
    let plan = analysis(&h).plan.clone().expect("a plan");
    assert_eq!(plan.targets.len(), 13);
    for (i, t) in plan.targets.iter().enumerate() {
        let legs = robot.commanded_legs(t);
        assert!(
            robot.legs_outside_stroke(&legs).is_empty(),
            "target {} commands legs {legs:?} outside the stroke",
            i + 1
        );
    }
    assert!(
        plan.quality.log_det > plan.random_quality.log_det,
        "planned log det {} against random {}",
        plan.quality.log_det,
        plan.random_quality.log_det
    );
    // The comparison table.
    for name in ["planned", "random"] {
        assert!(has_label(&h, name), "a row {name:?}");
    }
    // To the digits of the command line and the report (present::analyses::plan_quality).
    assert!(has_label(&h, &format!("{:.2}", plan.quality.log_det)));
    assert!(has_label(
        &h,
        &format!("{:.2}", plan.random_quality.log_det)
    ));

    // What "Export targets…" and "Export legs…" write, read back.
    let dir = tempfile::tempdir().unwrap();
    let targets_csv = dir.path().join("targets.csv");
    let legs_csv = dir.path().join("legs.csv");
    let a = analysis(&h);
    a.export_plan_targets(&targets_csv).unwrap();
    a.export_plan_legs(&robot, &legs_csv).unwrap();
    let targets = hexcal::io::read_targets(&targets_csv).unwrap();
    let legs = hexcal::io::read_legs(&legs_csv).unwrap();
    assert_eq!(targets.len(), 13);
    assert_eq!(legs.len(), 13);
    for (i, ((tid, t), (lid, l))) in targets.iter().zip(&legs).enumerate() {
        assert_eq!(tid.to_string(), (i + 1).to_string());
        assert_eq!(lid, tid);
        let want = plan.targets[i].to_array();
        for (k, (got, want)) in t.to_array().iter().zip(want).enumerate() {
            assert!((got - want).abs() < 1e-9, "target {} value {k}", i + 1);
        }
        let want = robot.commanded_legs(&plan.targets[i]);
        for k in 0..6 {
            assert!(
                (l[k] - want[k]).abs() < 1e-9,
                "target {} leg {}",
                i + 1,
                k + 1
            );
        }
    }
}

/// The window's planner runs `hexcal plan`'s code for the same options and seed: the
/// Analysis tab's state as the window starts it (its defaults, 1,000 candidates and seed 7
/// typed in), planned on its helper thread, writes the very targets file the command line
/// writes for `--candidates 1000 --seed 7`, byte for byte (issue 24, item 5).
#[test]
fn the_windows_planner_gives_the_plan_of_hexcal_plan() {
    use crate::common::cli::{Sandbox, assert_success};
    use crate::common::fixtures::sspm_path;

    let s = Sandbox::new();
    let robot_file = sspm_path().display().to_string();
    let out = s.run(&[
        "plan",
        "--robot",
        &robot_file,
        "--candidates",
        "1000",
        "--seed",
        "7",
        "--out",
        "cli.csv",
    ]);
    assert_success(&out);

    let robot = crate::common::fixtures::sspm();
    let mut a = AnalysisState::new(Some(&robot));
    a.plan_options.candidates = 1000;
    a.plan_options.seed = 7;
    a.start_plan(&robot, || {});
    let plan = a
        .plan_job
        .take()
        .expect("a plan job")
        .wait()
        .expect("plans");
    a.plan = Some(plan);
    a.export_plan_targets(&s.path("window.csv")).unwrap();
    assert_eq!(
        s.read_string("window.csv"),
        s.read_string("cli.csv"),
        "the window's targets are the command line's"
    );
}

/// A robot whose tool is a frame (`tool = [x, y, z, α, β, γ]`), planned for motion capture:
/// the window plans the frame as `hexcal plan` does, not only its point, and says so in the
/// command line's sentence.
#[test]
fn the_windows_planner_plans_a_frame_tool_as_hexcal_plan_does() {
    use crate::common::cli::{Sandbox, assert_success};
    use hexcal::analysis::plan::Instrument;
    use hexcal::model::Tool;

    let s = Sandbox::new();
    let text = std::fs::read_to_string(crate::common::fixtures::sspm_path()).unwrap();
    s.write(
        "framed.toml",
        format!("{text}\ntool = [12.0, -8.0, 20.0, 0.5, -0.3, 0.9]\n"),
    );
    let robot = hexcal::io::read_robot(&s.path("framed.toml"))
        .unwrap()
        .robot;
    assert!(
        matches!(robot.tool, Some(Tool::Frame(_))),
        "{:?}",
        robot.tool
    );
    let out = s.run(&[
        "plan",
        "--robot",
        "framed.toml",
        "--instrument",
        "frames",
        "--candidates",
        "600",
        "--out",
        "cli.csv",
    ]);
    assert_success(&out);

    let plan_in_window = |a: &mut AnalysisState, robot: &hexcal::model::Robot| {
        a.plan_options.candidates = 600;
        a.start_plan(robot, || {});
        a.plan = Some(
            a.plan_job
                .take()
                .expect("a plan job")
                .wait()
                .expect("plans"),
        );
        a.export_plan_targets(&s.path("window.csv")).unwrap();
        s.read_string("window.csv")
    };
    let mut a = AnalysisState::new(Some(&robot));
    a.set_plan_instrument(Instrument::Frames, Some(&robot));
    assert_eq!(
        a.plan_run_options(&robot).setup.tool,
        robot.tool,
        "the window starts from the robot file's tool frame"
    );
    assert_eq!(
        plan_in_window(&mut a, &robot),
        s.read_string("cli.csv"),
        "the window's targets are the command line's"
    );
    // The frame reaches the plan's set-up, which the window and `hexcal plan` say in one
    // sentence. (Its angles do not change the design: a fixed turn of the measured frame
    // turns every pose's orientation rows alike, and the noise is the same about each
    // axis, so the information is the same.)
    let shown = hexcal::present::analyses::plan_setup(a.plan.as_ref().unwrap());
    assert!(
        shown.ends_with("target at 12,-8,20,0.5,-0.3,0.9 (mm, rad)"),
        "{shown}"
    );
    assert!(
        crate::common::cli::text(&out.stdout).contains(&shown),
        "the command line says {shown:?}"
    );
}

/// The planner's choices beyond the paper's CMM, made as a user makes them: a tracker's
/// points in two sessions, leg scales added to the default parts, the reflector's place and
/// the tracker's noise; the plan is the library's for that set-up, its sessions alternate,
/// and the results name the instrument and show the other parts' σ with their units.
#[test]
fn the_planner_plans_for_a_tracker_in_two_sessions() {
    use hexcal::analysis::plan::{Instrument, PlanOptions, PlanSetup, instrument_noise, plan};
    use hexcal::model::Tool;
    let mut h = analysis_tab();
    let robot = robot(&h);
    let combo = || By::new().role(Role::ComboBox).label("instrument");
    scroll_into_view(&mut h, combo);
    h.get(combo()).click();
    settle(&mut h);
    h.get(By::new().role(Role::Button).label("points (laser tracker)"))
        .click();
    settle(&mut h);
    let setup = analysis(&h).plan_options.setup;
    assert_eq!(setup.instrument, Instrument::Points);
    assert!(setup.parts.base_frame && setup.parts.tool && !setup.parts.scale);
    assert_eq!(
        analysis(&h).plan_noise_mm,
        0.005,
        "the tracker's default noise"
    );
    type_after(&mut h, "sessions", "2");
    let scale = || By::new().role(Role::CheckBox).label("scale");
    scroll_into_view(&mut h, scale);
    h.get(scale()).click();
    settle(&mut h);
    // The tool's y and z are the only "y" and "z" fields on the tab.
    for (axis, v) in [("tool x", "30"), ("y", "-20"), ("z", "15")] {
        type_after(&mut h, axis, v);
    }
    type_after(&mut h, "noise σ", "4");
    type_after(&mut h, "poses", "20");
    type_after(&mut h, "candidates", "300");
    let a = analysis(&h);
    assert_eq!(a.plan_tool_mm, [30.0, -20.0, 15.0]);
    assert!((a.plan_noise_mm - 0.004).abs() < 1e-15);
    let run = a.plan_run_options(&robot);
    let want_setup = PlanSetup {
        instrument: Instrument::Points,
        sessions: 2,
        parts: hexcal::calib::ModelParts {
            scale: true,
            base_frame: true,
            tool: true,
            ..Default::default()
        },
        tool: Some(Tool::Point(nalgebra::Vector3::new(30.0, -20.0, 15.0))),
    };
    assert_eq!(run.setup, want_setup);
    assert_eq!(
        run.noise,
        instrument_noise(Instrument::Points, a.plan_noise_mm, &robot)
    );

    click_button(&mut h, "Plan poses");
    wait_for(
        &mut h,
        "planning",
        |a| a.plan.is_some(),
        |a| a.plan_job.is_some(),
    );
    h.run();
    let p = analysis(&h).plan.clone().expect("a plan");
    let direct = plan(
        &robot,
        &PlanOptions {
            poses: 20,
            candidates: 300,
            ..run
        },
        &std::sync::atomic::AtomicBool::new(false),
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(
        p.targets, direct.targets,
        "the library's plan for the set-up"
    );
    for (k, s) in p.sessions.iter().enumerate() {
        assert_eq!(s, &format!("session-{}", k % 2 + 1));
    }
    assert!(has_label_containing(
        &h,
        "instrument points, 2 sessions in turn, model joints,scale,base-frame,tool: 63 parameters, 12 of them in the gauge; noise σ 4 µm per axis; target at 30,-20,15 (mm)"
    ));
    for row in [
        "leg scale (ppm)",
        "session frames, position (µm)",
        "session frames, rotation (µrad)",
        "tool, position (µm)",
    ] {
        assert!(has_label(&h, row), "a row {row:?}");
    }
    let ppm = hexcal::analysis::plan::part_groups(&p.layout)[0].max(&p.quality);
    assert!(
        has_label(&h, &format!("{ppm:.3}")),
        "the scales' σ {ppm:.3} ppm"
    );

    // Exported as `hexcal plan` writes it: each target's session last.
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("targets.csv");
    analysis(&h).export_plan_targets(&csv).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("pose,x,y,z,alpha,beta,gamma,session"));
    assert!(lines.next().is_some_and(|l| l.ends_with(",session-1")));
    assert!(lines.next().is_some_and(|l| l.ends_with(",session-2")));
    assert_eq!(hexcal::io::read_targets(&csv).unwrap().len(), 20);

    // Back to the CMM: the paper's set-up again, sessions and the frame off.
    h.get(combo()).click();
    settle(&mut h);
    h.get(By::new().role(Role::Button).label("CMM (base frame)"))
        .click();
    settle(&mut h);
    let a = analysis(&h);
    assert_eq!(a.plan_options.setup, PlanSetup::default());
    assert_eq!(a.plan_noise_mm, 0.0006);
    assert!(a.plan_run_options(&robot).setup.is_paper());
}

// ---- 5. Monte Carlo ------------------------------------------------------------------------

#[test]
fn monte_carlo_stays_inside_the_worst_case_bounds() {
    let mut h = analysis_tab();
    type_after(&mut h, "Monte Carlo samples", "20000");
    assert_eq!(analysis(&h).mc_samples, 20_000);
    click_button(&mut h, "Run");
    wait_for(
        &mut h,
        "the Monte Carlo draw",
        |a| a.monte_carlo.is_some(),
        |a| a.mc_job.is_some(),
    );
    h.run();
    let c = clearance_shown(&h, &ClearanceModel::default());
    let (pose, mc) = analysis(&h).monte_carlo.clone().expect("a draw");
    assert_eq!(pose, h.state().wb.jog.pose);
    assert_eq!(mc.samples.len(), 20_000);
    assert_eq!(
        mc,
        monte_carlo(&c, 20_000, 1),
        "the draw of `hexcal clearance`, seed 1"
    );
    for k in 0..3 {
        assert!(
            mc.max_axis_mm[k] <= c.worst_case_axis_mm[k],
            "axis {k}: largest {} mm beyond the bound {} mm",
            mc.max_axis_mm[k],
            c.worst_case_axis_mm[k]
        );
        assert!(mc.max_axis_mm[k] > 0.0);
    }
    assert!(has_label_containing(&h, "20000 samples: largest x"));
}

// ---- 6. accessibility ----------------------------------------------------------------------

/// Fills every section of the tab: the demo run, a small map, a small plan and a short
/// Monte Carlo draw.
fn fill_every_section(h: &mut H) {
    click_button(h, "Demo run");
    type_after(h, "cells", "10");
    click_button(h, "Compute map");
    wait_for(h, "the map", |a| a.map.is_some(), |a| a.map_job.is_some());
    type_after(h, "candidates", "200");
    click_button(h, "Plan poses");
    wait_for(
        h,
        "planning",
        |a| a.plan.is_some(),
        |a| a.plan_job.is_some(),
    );
    type_after(h, "Monte Carlo samples", "1000");
    click_button(h, "Run");
    wait_for(
        h,
        "the Monte Carlo draw",
        |a| a.monte_carlo.is_some(),
        |a| a.mc_job.is_some(),
    );
    h.run();
    let a = analysis(h);
    assert!(a.repeatability.is_some() && a.map.is_some());
    assert!(a.plan.is_some() && a.monte_carlo.is_some());
}

/// The unnamed input widgets, each with the text label left of it on its row (what a
/// sighted user reads as its name), to say which widget lacks a name.
fn unnamed_with_row_labels(h: &H) -> Vec<String> {
    let labels: Vec<(egui::Rect, String)> = h
        .root()
        .children_recursive()
        .filter(|n| n.accesskit_node().role() == Role::Label)
        .filter_map(|n| Some((n.rect(), n.accesskit_node().value()?)))
        .collect();
    h.root()
        .children_recursive()
        .filter(|n| {
            let a = n.accesskit_node();
            egui::accessibility::is_input(a.role())
                && !a.is_hidden()
                && !a.data().is_read_only()
                && a.label().is_none_or(|l| l.trim().is_empty())
        })
        .map(|n| {
            let r = n.rect();
            let left = labels
                .iter()
                .filter(|(l, _)| {
                    l.right() <= r.left() + 0.5
                        && (l.center().y - r.center().y).abs() < r.height() / 2.0
                })
                .max_by(|a, b| a.0.right().total_cmp(&b.0.right()))
                .map_or("(no label on its row)".to_string(), |(_, t)| {
                    format!("after {t:?}")
                });
            format!(
                "{:?} showing {:?} {left}",
                n.accesskit_node().role(),
                n.accesskit_node().value().unwrap_or_default()
            )
        })
        .collect()
}

/// Every widget of the Analysis tab with every section filled, for both kinds of map slice,
/// is reachable by name.
#[test]
fn every_analysis_widget_has_an_accessible_name() {
    let mut h = analysis_tab();
    fill_every_section(&mut h);
    let mut unnamed = h.unnamed_widgets();
    let mut described = unnamed_with_row_labels(&h);
    click_button(&mut h, "α–β tilt");
    h.run();
    assert_eq!(analysis(&h).slice_kind, SliceKind::Tilt);
    for w in h.unnamed_widgets() {
        unnamed.push(format!("tilt slice: {w}"));
    }
    for w in unnamed_with_row_labels(&h) {
        described.push(format!("tilt slice: {w}"));
    }
    assert!(
        unnamed.is_empty(),
        "widgets without an accessible name:\n{}\nthat is:\n{}",
        unnamed.join("\n"),
        described.join("\n")
    );
}

// ---- 7. fonts ------------------------------------------------------------------------------

/// The tab draws with the fonts the app ships (egui's bundled ones): the shared harness
/// panics on a character none of them has, as a user would see a box in its place.
#[test]
fn analysis_tab_draws_every_character() {
    let mut h = harness(demo_app());
    click_tab(&mut h, "Analysis");
    fill_every_section(&mut h);
}

/// A session keeps the Analysis tab's repeatability run and clearance model; a session
/// whose clearance is negative is refused and changes nothing.
#[test]
fn a_session_keeps_the_repeatability_run_and_the_clearance_model() {
    use hexcal::ui::state::Workbench;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("analysis.hexcal.json");
    let mut wb = Workbench::demo();
    wb.analysis
        .load_points_text(DEMO_POINTS, DEMO_POINTS_NAME.into())
        .unwrap();
    wb.analysis.model.backlash_mm[2] = 0.0071;
    wb.save_session(&path).unwrap();

    let mut other = Workbench::demo();
    assert!(other.analysis.repeatability.is_none());
    other.load_session(&path).unwrap();
    let r = other
        .analysis
        .repeatability
        .as_ref()
        .expect("the run is back");
    assert_eq!(r.name, DEMO_POINTS_NAME);
    assert_eq!(r.results.len(), 3);
    assert_eq!(
        r.results[0].rp_mm,
        wb.analysis.repeatability.as_ref().unwrap().results[0].rp_mm
    );
    assert_eq!(other.analysis.model, wb.analysis.model);

    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replacen("0.0071", "-0.0071", 1);
    assert_ne!(bad, text);
    let bad_path = dir.path().join("bad.hexcal.json");
    std::fs::write(&bad_path, bad).unwrap();
    let mut third = Workbench::demo();
    let e = third.load_session(&bad_path).unwrap_err().to_string();
    assert!(e.contains("backlash of leg 3"), "{e}");
    assert!(third.analysis.repeatability.is_none(), "nothing changed");
}

/// One description, three front ends: the demo's repeatability run and the clearance at
/// home, through `hexcal repeatability` and `hexcal clearance` (stdout), `hexcal report`
/// (its tables) and the Analysis tab (its labels). Every figure a front end shows is the
/// same text under the same heading.
#[test]
fn the_analyses_read_the_same_in_the_summary_the_report_and_the_window() {
    use crate::common::cli::{Sandbox, assert_success, text};
    use crate::common::fixtures::{path, sspm_path};
    use crate::common::html::{cell, table_with};

    let points = path("assets/datasets/sspm-demo/repeatability.csv");
    let (points, robot) = (
        points.display().to_string(),
        sspm_path().display().to_string(),
    );
    let s = Sandbox::new();
    let out = s.run(&["repeatability", "--points", &points]);
    assert_success(&out);
    let summary = text(&out.stdout);
    let out = s.run(&["clearance", "--robot", &robot]);
    assert_success(&out);
    let clearance = text(&out.stdout);
    let measurements = path("assets/datasets/sspm-demo/measurements.csv");
    let out = s.run(&[
        "report",
        "--robot",
        &robot,
        "--measurements",
        &measurements.display().to_string(),
        "--points",
        &points,
        "--out",
        "report.html",
    ]);
    assert_success(&out);
    let html = s.read_string("report.html");

    let mut h = analysis_tab();
    click_button(&mut h, "Demo run");
    h.run();

    // Repeatability: each pose's RP and 3σ per axis.
    let rep = table_with(&html, "RP (µm)");
    for (heading, column) in [
        ("RP (µm)", 2),
        ("3σ x (µm)", 3),
        ("3σ y (µm)", 4),
        ("3σ z (µm)", 5),
    ] {
        h.get_by_label(heading);
        for pose in ["1", "2", "3"] {
            let in_report = cell(&rep, pose, heading);
            let line = summary
                .lines()
                .find(|l| l.split_whitespace().next() == Some(pose))
                .unwrap_or_else(|| panic!("no pose {pose} in the summary:\n{summary}"));
            let in_summary = line.split_whitespace().nth(column).unwrap();
            assert_eq!(in_summary, in_report, "pose {pose}, {heading}");
            assert!(
                h.query_by_label(in_report).is_some(),
                "the window shows no {in_report} ({heading}, pose {pose})"
            );
        }
    }

    // Clearance at home (the jog pose of a fresh window): each leg's δ, φ and δ·|sin φ|.
    let legs = table_with(&html, "φ (°)");
    for (heading, column) in [("δ (µm)", 1), ("φ (°)", 2), ("δ·|sin φ| (µm)", 3)] {
        h.get_by_label(heading);
        assert!(
            clearance.contains(heading.split(' ').next().unwrap()),
            "{clearance}"
        );
        for leg in 1..=6 {
            let leg = leg.to_string();
            let in_report = cell(&legs, &leg, heading);
            let line = clearance
                .lines()
                .find(|l| l.split_whitespace().next() == Some(leg.as_str()))
                .unwrap_or_else(|| panic!("no leg {leg} in:\n{clearance}"));
            let in_summary = line.split_whitespace().nth(column).unwrap();
            assert_eq!(in_summary, in_report, "leg {leg}, {heading}");
            assert!(
                h.query_all_by_label(in_report).next().is_some(),
                "the window shows no {in_report} ({heading}, leg {leg})"
            );
        }
    }
    assert!(
        clearance.contains("φ (°)"),
        "the summary's angle unit:\n{clearance}"
    );
}
