//! The Measure tab against the simulated CMM (`hexcal::ippdme::server::spawn` over
//! `hexcal::sim::cmm_world::CmmWorld`, in-process on 127.0.0.1:0): its state driven
//! directly (connect, base, poses moved by a move command into the document's calibration
//! set, identification on them, abort and clear, a server error with its code, a refused
//! connection), then the panel through egui_kittest as a user drives it.
//!
//! The simulated CMM reads the robot's legs from a state file at every `PtMeas`, as
//! `hexcal simulate --serve-ippdme --robot-state FILE` does; the move command writes it.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use eframe::egui::{Key, accesskit::Role};
use egui_kittest::kittest::{By, Queryable};
use hexcal::cmm::probing::ProbeSetup;
use hexcal::ippdme::server::{MemoryLog, RunningServer, Server, spawn_server};
use hexcal::measure::Stage;
use hexcal::measurement::PoseId;
use hexcal::model::LEGS;
use hexcal::sim::cmm_world::{CmmWorld, Volume};
use hexcal::sim::{SimOptions, Simulator};
use hexcal::ui::request::Dialog;
use hexcal::ui::state::Workbench;
use hexcal::ui::state::measure::PoseResult;

use crate::common::proxy::{Fault, proxy};
use crate::common::ui::{CTRL, H, choose, click_tab, demo_app, harness};

/// A simulated CMM with the demo robot's truth (seed 3) on the default probe set-up; the
/// legs from `state` (home while it is missing). `delay` slows every `PtMeas`, so that an
/// abort lands in the middle of a pose.
struct Cmm {
    server: RunningServer<CmmWorld>,
    log: MemoryLog,
    state: PathBuf,
    _dir: tempfile::TempDir,
}

fn cmm(delay_ms: u64, volume: Option<Volume>) -> Cmm {
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("robot-state.csv");
    let wb = Workbench::demo();
    let robot = wb.robot().unwrap().clone();
    let sim = Simulator::new(&robot, SimOptions::default(), 3).unwrap();
    let file = state.clone();
    let legs = move || -> Result<Option<[f64; LEGS]>, String> {
        std::thread::sleep(Duration::from_millis(delay_ms));
        if !file.exists() {
            return Ok(None);
        }
        hexcal::io::live::read_robot_state(&file)
            .map(Some)
            .map_err(|e| e.to_string())
    };
    let mut world = CmmWorld::new(sim, &ProbeSetup::default(), legs, 3);
    if let Some(v) = volume {
        world = world.with_volume(v);
    }
    let log = MemoryLog::new();
    Cmm {
        server: spawn_server(Server::new(world).with_log(Box::new(log.clone()))).unwrap(),
        log,
        state,
        _dir: dir,
    }
}

impl Cmm {
    fn move_command(&self) -> String {
        format!(
            "echo {{l1}},{{l2}},{{l3}},{{l4}},{{l5}},{{l6}} > '{}'",
            self.state.display()
        )
    }
}

/// A plan of the demo's first `n` commanded legs, in a legs CSV beside the state file.
fn plan(cmm: &Cmm, n: usize) -> PathBuf {
    let wb = Workbench::demo();
    let rows: Vec<(PoseId, [f64; LEGS])> = wb.doc.calibration_fitted().unwrap().data[..n]
        .iter()
        .map(|m| (m.id.clone(), m.commanded_legs))
        .collect();
    let path = cmm.state.with_file_name("plan.csv");
    hexcal::io::write_legs(&path, &rows).unwrap();
    path
}

/// The id of pose `index` of the plans above (the demo's poses).
fn plan_id(index: usize) -> PoseId {
    Workbench::demo().doc.calibration_fitted().unwrap().data[index]
        .id
        .clone()
}

/// The demo workbench pointed at `cmm`, connected, with the plan of `n` poses.
fn connected(cmm: &Cmm, n: usize) -> Workbench {
    let mut wb = Workbench::demo();
    wb.measure.address = cmm.server.address();
    wb.measure.move_command = cmm.move_command();
    wb.load_measure_plan(&plan(cmm, n)).unwrap();
    wb.measure.connect(|| {}).unwrap();
    wb.wait_measure();
    assert!(wb.measure.connected(), "{:?}", wb.measure.failure);
    wb
}

fn measure_base(wb: &mut Workbench) {
    wb.start_measure_base(|| {}).unwrap();
    wb.wait_measure();
    assert!(wb.measure.record.base.is_some(), "{:?}", wb.measure.failure);
}

/// Moves the robot to the next pose with the move command, then measures it.
fn move_and_measure(wb: &mut Workbench) {
    wb.measure.run_move(|| {}).unwrap();
    wb.wait_measure();
    assert!(wb.measure.failure.is_none(), "{:?}", wb.measure.failure);
    wb.start_measure_pose(|| {}).unwrap();
    wb.wait_measure();
}

#[test]
fn a_live_run_connects_measures_the_base_and_poses_into_the_document_and_identifies() {
    let cmm = cmm(0, None);
    let mut wb = connected(&cmm, 8);
    let info = wb.measure.info.clone().unwrap();
    assert!(!info.dme_version.is_empty());
    assert!(info.tools.contains(&info.tool), "{info:?}");
    assert_eq!(wb.measure.tool.as_deref(), Some(info.tool.as_str()));
    assert!(
        !wb.measure.transcript.is_empty(),
        "the conversation is kept"
    );

    measure_base(&mut wb);
    let per_plate = {
        let s = ProbeSetup::default();
        s.points_per_plane + 2 * s.points_per_circle
    };
    assert_eq!(
        wb.measure.touched.len(),
        per_plate,
        "the base's points arrived"
    );
    assert!(wb.measure.touched.iter().all(|t| t.stage == Stage::Base));
    // In the base frame the base's plane points lie on its face, z = 0.
    let in_base = wb.measure.touched_in_base();
    assert!(in_base.iter().all(|(_, platform)| !platform));
    let prediction = wb.measure.prediction.clone().unwrap();
    assert!(prediction.name.contains("nominal"), "{}", prediction.name);

    let demo_set = wb.doc.calibration.as_ref().unwrap().source.clone();
    for k in 1..=8 {
        let id = wb.measure.next_pose().unwrap().id.clone();
        move_and_measure(&mut wb);
        let line = wb.measure.lines.last().unwrap();
        assert_eq!(line.id, id);
        let PoseResult::Measured(q) = &line.result else {
            panic!("pose {id}: {:?}", line.result);
        };
        assert!(q.contains("plane flatness"), "{q}");
        // The pose is in the document's calibration set the moment it is measured.
        let set = wb.doc.calibration.as_ref().unwrap();
        assert_ne!(set.source, demo_set);
        assert_eq!(set.source, wb.measure.set_name());
        assert_eq!(set.len(), k);
        assert!(wb.live_poses_in_document());
        // The base's points and this pose's platform points are drawn.
        let platform = wb.measure.touched_in_base().iter().filter(|p| p.1).count();
        assert_eq!(platform, per_plate);
        // The recovery file keeps what a crash would lose.
        let session = wb.session();
        let csv = session.measurements_csv.unwrap();
        assert!(
            csv.lines().any(|l| l.starts_with(&format!("{id},"))),
            "{csv}"
        );
    }
    assert!(wb.measure.next_pose().is_none(), "every pose is measured");
    // Measured within a millimetre of the nominal model's prediction (the truth is off by
    // the simulator's errors, a few tenths).
    let f = wb.doc.calibration_fitted().unwrap();
    assert!(
        f.before.iter().all(|e| e.position_mm < 1.0),
        "{:?}",
        f.before
    );

    // Identify works on the poses measured so far.
    wb.identify_blocking().unwrap();
    let run = wb.doc.result.as_ref().unwrap();
    assert_eq!(run.identification.poses, 8);
    assert_eq!(run.calibration.source, wb.measure.set_name());

    wb.measure.disconnect(|| {}).unwrap();
    wb.wait_measure();
    assert!(!wb.measure.connected());
    assert!(wb.measure.failure.is_none(), "{:?}", wb.measure.failure);
}

#[test]
fn an_abort_stops_a_pose_and_clearing_the_errors_lets_the_run_go_on() {
    // 30 ms per PtMeas: a pose takes a third of a second, time to abort in the middle.
    let cmm = cmm(30, None);
    let mut wb = connected(&cmm, 2);
    measure_base(&mut wb);
    wb.measure.run_move(|| {}).unwrap();
    wb.wait_measure();
    let id = wb.measure.next_pose().unwrap().id.clone();
    wb.start_measure_pose(|| {}).unwrap();
    // Abort once the first platform points have arrived (over the channel, as the 3D view
    // gets them).
    let deadline = Instant::now() + Duration::from_secs(20);
    while wb
        .measure
        .touched
        .iter()
        .filter(|t| t.stage != Stage::Base)
        .count()
        < 2
    {
        assert!(Instant::now() < deadline, "no platform point arrived");
        assert!(wb.measure.busy(), "the pose ended before the abort");
        wb.poll_measure(|| {});
        std::thread::sleep(Duration::from_millis(5));
    }
    let note = wb.measure.abort().unwrap();
    assert!(note.contains("AbortE"), "{note}");
    wb.wait_measure();
    let f = wb.measure.failure.clone().unwrap();
    assert!(f.aborted, "{f:?}");
    assert!(f.usable && f.needs_clear(), "{f:?}");
    assert!(wb.measure.connected());
    assert!(
        wb.measure.record.poses.is_empty(),
        "nothing half-measured is kept"
    );
    assert_eq!(
        wb.measure.next_pose().unwrap().id,
        id,
        "the pose is still next"
    );
    // The server refuses everything until its errors are cleared: so does the panel.
    let refused = wb.start_measure_pose(|| {}).unwrap_err();
    assert!(
        refused.to_string().contains("clear the errors"),
        "{refused}"
    );

    wb.measure.clear_errors(|| {}).unwrap();
    wb.wait_measure();
    assert!(wb.measure.failure.is_none(), "{:?}", wb.measure.failure);
    wb.start_measure_pose(|| {}).unwrap();
    wb.wait_measure();
    assert!(
        matches!(
            wb.measure.lines.last().map(|l| &l.result),
            Some(PoseResult::Measured(_))
        ),
        "{:?}",
        wb.measure.lines
    );
    assert_eq!(wb.doc.calibration.as_ref().unwrap().len(), 1);
}

#[test]
fn a_server_error_is_shown_with_its_code_and_cleared() {
    // A machine too small for the platform: the base is in it, the platform's probing
    // points (about 100 mm toward −y, the robot lies on its side) are not.
    let setup = ProbeSetup::default();
    let base_y = setup.base_pose.position.y;
    let mut volume = Volume::default();
    volume.min.y = base_y - 50.0;
    let cmm = cmm(0, Some(volume));
    let mut wb = connected(&cmm, 1);
    measure_base(&mut wb);
    move_and_measure(&mut wb);
    let f = wb.measure.failure.clone().unwrap();
    let e = f.server.clone().unwrap_or_else(|| panic!("{f:?}"));
    assert_eq!(e.code, 1008, "{f:?}");
    assert!(f.text.contains("pose 1"), "names the pose: {}", f.text);
    assert!(f.needs_clear() && wb.measure.needs_clear());
    assert!(wb.measure.record.poses.is_empty());
    wb.measure.clear_errors(|| {}).unwrap();
    wb.wait_measure();
    assert!(wb.measure.failure.is_none());
    assert!(wb.measure.connected());
}

#[test]
fn a_window_restored_after_a_crash_goes_on_with_the_poses_it_had() {
    let cmm = cmm(0, None);
    let mut wb = connected(&cmm, 4);
    measure_base(&mut wb);
    move_and_measure(&mut wb);
    move_and_measure(&mut wb);
    let first_two = wb.doc.calibration_fitted().unwrap().data.clone();
    // The crash: only the recovery file's session is left.
    let session = wb.session();
    drop(wb);
    let mut wb = Workbench::demo();
    wb.apply_session(session, std::path::Path::new("recovery.toml"))
        .unwrap();
    let source = wb.live_set_to_continue().unwrap().to_string();
    assert!(source.ends_with("2 poses"), "{source}");
    wb.measure.move_command = cmm.move_command();
    wb.load_measure_plan(&plan(&cmm, 4)).unwrap();
    wb.continue_live_set().unwrap();
    assert!(wb.live_set_to_continue().is_none());
    assert_eq!(wb.measure.address, cmm.server.address());
    assert_eq!(wb.measure.next_pose().unwrap().id, plan_id(2));
    wb.measure.connect(|| {}).unwrap();
    wb.wait_measure();
    measure_base(&mut wb);
    move_and_measure(&mut wb);
    move_and_measure(&mut wb);
    assert!(wb.measure.next_pose().is_none(), "every pose is measured");
    let all = &wb.doc.calibration_fitted().unwrap().data;
    assert_eq!(all.len(), 4);
    // The poses from before the crash are kept (through the CSV once more: to the last
    // digit but one).
    for (a, b) in all[..2].iter().zip(&first_two) {
        assert_eq!((&a.id, a.commanded_legs), (&b.id, b.commanded_legs));
        assert!((a.measured.position - b.measured.position).norm() < 1e-12);
        assert!((a.measured.angles - b.measured.angles).norm() < 1e-12);
    }
    assert!(wb.live_poses_in_document());
}

#[test]
fn measure_the_rest_moves_and_measures_every_pose_left() {
    let cmm = cmm(0, None);
    let mut wb = connected(&cmm, 5);
    measure_base(&mut wb);
    move_and_measure(&mut wb);
    assert_eq!(wb.measure.poses_to_do(), 4);
    wb.measure.measure_rest(|| {}).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while wb.measure.busy() {
        assert!(Instant::now() < deadline, "the rest did not finish");
        wb.wait_measure();
    }
    assert!(!wb.measure.measuring_rest);
    assert_eq!(wb.measure.poses_to_do(), 0);
    assert!(wb.measure.failure.is_none(), "{:?}", wb.measure.failure);
    assert_eq!(wb.doc.calibration_fitted().unwrap().data.len(), 5);
    assert!(wb.live_poses_in_document());
    // Nothing left: it does not start again.
    assert!(wb.measure.measure_rest(|| {}).is_err());
}

#[test]
fn closing_the_window_ends_the_session() {
    let cmm = cmm(0, None);
    let mut wb = connected(&cmm, 1);
    measure_base(&mut wb);
    wb.measure.end_on_exit();
    assert!(!wb.measure.connected());
    let last = cmm.log.lines();
    assert!(
        last.iter()
            .any(|l| l.starts_with("received: ") && l.ends_with("EndSession()")),
        "{last:#?}"
    );
}

#[test]
fn a_refused_connection_says_so_and_leaves_no_session() {
    // A port nobody listens on: bound, then freed.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let mut wb = Workbench::demo();
    wb.measure.address = format!("127.0.0.1:{port}");
    wb.measure.timeout_s = 5.0;
    wb.measure.connect(|| {}).unwrap();
    wb.wait_measure();
    assert!(!wb.measure.connected());
    let f = wb.measure.failure.clone().unwrap();
    assert!(f.text.contains("connection refused"), "{}", f.text);
    assert!(!f.usable && !f.needs_clear());
    assert!(
        wb.notes
            .items
            .iter()
            .any(|n| n.error && n.text.contains("refused")),
        "the status bar says it"
    );
}

// ---- the panel --------------------------------------------------------------------------

/// Steps the window until the Measure tab's step is done (its job polled by the app).
fn wait_idle(h: &mut H) {
    let deadline = Instant::now() + Duration::from_secs(30);
    while h.state().wb.measure.busy() {
        assert!(
            Instant::now() < deadline,
            "the measurement step did not finish"
        );
        h.step();
        std::thread::sleep(Duration::from_millis(5));
    }
    let _ = h.run_ok();
}

fn click_button(h: &mut H, label: &str) {
    let by = || By::new().role(Role::Button).label(label);
    h.get(by()).scroll_to_me();
    let _ = h.run_ok();
    h.get(by()).click();
    let _ = h.run_ok();
}

fn type_in(h: &mut H, label: &str, text: &str) {
    let by = || By::new().role(Role::TextInput).label(label);
    h.get(by()).click();
    let _ = h.run_ok();
    h.key_press_modifiers(CTRL, Key::A);
    h.get(by()).type_text(text);
    let _ = h.run_ok();
}

#[test]
fn the_measure_panel_connects_measures_the_base_and_a_pose_and_shows_its_quality() {
    let cmm = cmm(0, None);
    let plan = plan(&cmm, 2);
    let mut h = harness(demo_app());
    click_tab(&mut h, "Measure");
    assert!(
        h.state().wb.measure.visible,
        "the 3D view shows the tab's points"
    );

    type_in(&mut h, "Server:", &cmm.server.address());
    assert_eq!(h.state().wb.measure.address, cmm.server.address());
    click_button(&mut h, "Connect");
    wait_idle(&mut h);
    let info = h.state().wb.measure.info.clone().expect("connected");
    h.get_by_label(&format!(
        "I++ DME {}, {}",
        info.dme_version, info.machine_class
    ));
    h.get_by_label(&format!("The server lists {}.", info.tools.join(", ")));
    h.get_by_label("Disconnect");

    choose(&mut h, Dialog::MeasurePlan, &plan);
    h.get_by_label_contains("Plan: 2 poses from");
    type_in(&mut h, "Move command:", &cmm.move_command());

    click_button(&mut h, "Measure base");
    wait_idle(&mut h);
    h.get_by_label_contains("Base measured: plane flatness");
    h.get_by_label("Next: pose 1 (1 of 2)");

    click_button(&mut h, "Run the move command");
    wait_idle(&mut h);
    click_button(&mut h, "The robot is there: measure");
    wait_idle(&mut h);
    let wb = &h.state().wb;
    let Some(PoseResult::Measured(quality)) = wb.measure.lines.first().map(|l| l.result.clone())
    else {
        panic!("pose 1 not measured: {:?}", wb.measure.failure);
    };
    assert!(quality.contains("plane flatness"), "{quality}");
    assert_eq!(wb.doc.calibration.as_ref().unwrap().len(), 1);
    h.get_by_label(&quality);
    h.get_by_label("pose 1");
    h.get_by_label("Next: pose 2 (2 of 2)");
    h.get_by_label("(the calibration set)");
    // Connected, with a plan and a pose done, every input has its name (the probe's
    // combo box, the pose chooser).
    let unnamed = h.unnamed_widgets();
    assert!(unnamed.is_empty(), "{unnamed:#?}");
    // The status bar said so too.
    assert!(
        h.state()
            .wb
            .notes
            .items
            .iter()
            .any(|n| n.text.starts_with("Pose 1: plane flatness")),
        "{:?}",
        h.state().wb.notes.items
    );
}

#[test]
fn an_emergency_stop_in_a_pose_is_shown_in_red_and_clear_errors_lets_the_run_go_on() {
    let cmm = cmm(0, None);
    let per_plate = {
        let s = ProbeSetup::default();
        s.points_per_plane + 2 * s.points_per_circle
    };
    // The stop comes after the first touch of pose 1 is acknowledged.
    let hostile = proxy(
        &cmm.server.address(),
        Fault::EmergencyStop,
        &[per_plate + 1],
    );
    let plan = plan(&cmm, 2);
    let mut h = harness(demo_app());
    click_tab(&mut h, "Measure");
    type_in(&mut h, "Server:", &hostile.address);
    click_button(&mut h, "Connect");
    wait_idle(&mut h);
    choose(&mut h, Dialog::MeasurePlan, &plan);
    type_in(&mut h, "Move command:", &cmm.move_command());
    click_button(&mut h, "Measure base");
    wait_idle(&mut h);
    click_button(&mut h, "Run the move command");
    wait_idle(&mut h);
    click_button(&mut h, "The robot is there: measure");
    wait_idle(&mut h);
    let f = h
        .state()
        .wb
        .measure
        .failure
        .clone()
        .expect("the stop is a failure");
    assert!(f.stopped, "{f:?}");
    assert_eq!(f.server.as_ref().map(|e| e.code), Some(500), "{f:?}");
    assert!(
        f.text.contains("pose 1") && f.text.contains("Emergency Stop"),
        "{}",
        f.text
    );
    assert!(
        h.state().wb.measure.record.poses.is_empty(),
        "nothing of the pose is kept"
    );
    h.get_by_label("The CMM stopped the run: nothing of this pose was written");
    h.get_by_label_contains("Server error 0500 (severity 3): Emergency Stop");
    click_button(&mut h, "Clear errors");
    wait_idle(&mut h);
    assert!(h.state().wb.measure.failure.is_none());
    // The session goes on: the same pose measured, the base kept.
    click_button(&mut h, "The robot is there: measure");
    wait_idle(&mut h);
    let wb = &h.state().wb;
    assert!(
        matches!(
            wb.measure.lines.last().map(|l| &l.result),
            Some(PoseResult::Measured(_))
        ),
        "{:?}",
        wb.measure.failure
    );
    assert_eq!(wb.measure.record.poses.len(), 1);
}

/// A plan of target poses (a targets CSV as `hexcal plan` writes) measured live: each pose
/// lands where the nominal model's legs put the true robot, and "Their accuracy" gives the
/// Analysis tab the distance of each from its target.
#[test]
fn a_plan_of_target_poses_measured_live_gives_their_accuracy() {
    let cmm = cmm(0, None);
    let home = Workbench::demo().robot().unwrap().home.to_array();
    let mut t = String::from("pose,x,y,z,alpha,beta,gamma\n");
    for (k, d) in [[0.0, 0.0, 0.0], [4.0, -3.0, 5.0], [-5.0, 2.0, -4.0]]
        .iter()
        .enumerate()
    {
        t.push_str(&format!(
            "T{k},{},{},{},{},{},{}\n",
            home[0] + d[0],
            home[1] + d[1],
            home[2] + d[2],
            home[3] + 0.01 * d[0],
            home[4],
            home[5] - 0.01 * d[2]
        ));
    }
    let plan = cmm.state.with_file_name("targets.csv");
    std::fs::write(&plan, t).unwrap();
    let mut wb = Workbench::demo();
    wb.measure.address = cmm.server.address();
    wb.measure.move_command = cmm.move_command();
    wb.load_measure_plan(&plan).unwrap();
    wb.measure.connect(|| {}).unwrap();
    wb.wait_measure();
    measure_base(&mut wb);
    assert!(!wb.live_targets_measured(), "nothing measured yet");
    wb.measure.measure_rest(|| {}).unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while wb.measure.busy() {
        assert!(Instant::now() < deadline, "the plan did not finish");
        wb.wait_measure();
    }
    assert!(wb.measure.failure.is_none(), "{:?}", wb.measure.failure);
    assert!(wb.live_targets_measured());
    wb.put_live_accuracy().unwrap();
    let a = &wb.analysis.accuracy.as_ref().unwrap().result;
    assert_eq!(a.poses.len(), 3);
    for (p, r) in a.poses.iter().zip(&wb.measure.record.poses) {
        let target = r.target.unwrap();
        assert_eq!(p.commanded, target);
        let off = (r.measured.position - target.position).norm();
        assert!((p.ap_mm - off).abs() < 1e-9, "{} against {off}", p.ap_mm);
        // The nominal model's error on the simulated robot: tenths of a millimetre.
        assert!((0.01..2.0).contains(&p.ap_mm), "{}", p.ap_mm);
    }
    let last = wb.notes.items.last().unwrap().text.clone();
    assert!(
        last.starts_with("Accuracy of") && last.contains("mean AP"),
        "{last}"
    );
}
