//! The Measure tab: a calibration measured live on a CMM over I++ DME. Connect (host:port;
//! then the server's DME version, machine class and tools), the probe, the probe set-up and
//! the plan (a file, or the Analysis planner's poses), "Measure base", then pose by pose: the
//! next pose's id and commanded legs (its ghost in the 3D view), "Run the move command" when
//! one is given and "The robot is there: measure", each pose's quality line as it completes
//! and the left-out ones with their reason. Abort works at any time; a server error shows
//! its code and text with "Clear errors". A small view over [`MeasureState`] through the
//! workbench, which puts the measured poses into the document.
//!
//! [`MeasureState`]: super::super::state::measure::MeasureState

use eframe::egui;

use super::super::colors::{CAUTION, GOOD, WARN};
use super::super::command::Command;
use super::super::request::{Dialog, Request};
use super::super::state::measure::{PlannedPose, PoseResult};
use super::super::state::{Workbench, WorkbenchError};
use crate::ippdme::PORT;

/// The tab. Failures of what the user asks (a step refused) go to the status bar.
pub fn panel(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    let ctx = ui.ctx().clone();
    let wake = move || ctx.request_repaint();
    let mut refused: Option<WorkbenchError> = None;
    let mut act = |r: Result<(), WorkbenchError>| {
        if let Err(e) = r {
            refused = Some(e);
        }
    };
    connection(ui, wb, &wake, &mut act);
    ui.separator();
    inputs(ui, wb, requests, &mut act);
    ui.separator();
    steps(ui, wb, &wake, &mut act);
    failure(ui, wb, &wake, &mut act);
    ui.separator();
    results(ui, wb, &mut act);
    if let Some(e) = refused {
        wb.notes.report(&e);
    }
}

fn connection(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    wake: &(impl Fn() + Clone + Send + Sync + 'static),
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    let m = &mut wb.measure;
    let (connected, busy) = (m.connected(), m.busy());
    ui.horizontal(|ui| {
        let label = ui.label("Server:");
        ui.add_enabled(
            !connected && !busy,
            egui::TextEdit::singleline(&mut m.address).desired_width(150.0),
        )
        .labelled_by(label.id)
        .on_hover_text(format!(
            "host:port of the CMM's I++ DME server; `hexcal simulate --robot R.toml --serve-ippdme {PORT} --robot-state STATE.txt --out-dir DIR` serves a simulated CMM"
        ));
        if !connected {
            if ui.add_enabled(!busy, egui::Button::new("Connect")).clicked() {
                act(m.connect(wake.clone()));
            }
        } else if ui
            .add_enabled(!busy, egui::Button::new("Disconnect"))
            .on_hover_text("End the session (EndSession); what is measured stays")
            .clicked()
        {
            act(m.disconnect(wake.clone()));
        }
    });
    let Some(info) = m.info.clone() else {
        ui.weak("Not connected.");
        return;
    };
    ui.label(format!(
        "I++ DME {}, {}",
        info.dme_version, info.machine_class
    ));
    ui.horizontal(|ui| {
        let label = ui.label("Probe:");
        let mut chosen = info.tool.clone();
        ui.add_enabled_ui(!busy, |ui| {
            egui::ComboBox::from_id_salt("measure-tool")
                .selected_text(&chosen)
                .show_ui(ui, |ui| {
                    for t in &info.tools {
                        ui.selectable_value(&mut chosen, t.clone(), t);
                    }
                })
                .response
                .labelled_by(label.id)
                .on_hover_text("Another probe: the session is opened again with it, the base kept");
        });
        if chosen != info.tool {
            act(m.change_tool(chosen, wake.clone()));
        }
    });
    ui.small(format!("The server lists {}.", info.tools.join(", ")));
}

fn inputs(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    requests: &mut Vec<Request>,
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    let busy = wb.measure.busy();
    ui.horizontal(|ui| {
        ui.label(format!("Probe set-up: {}", wb.measure.setup_source));
        if ui.add_enabled(!busy, egui::Button::new("Open…")).clicked() {
            requests.push(Request::Dialog(Dialog::OpenProbeSetup));
        }
        if ui
            .add_enabled(!busy, egui::Button::new("Defaults"))
            .clicked()
        {
            act(wb.measure.default_setup());
        }
    });
    let plan = match &wb.measure.plan_source {
        Some(s) => format!("Plan: {} poses from {s}", wb.measure.plan.len()),
        None => "Plan: none yet".into(),
    };
    ui.label(plan);
    ui.horizontal(|ui| {
        if ui
            .add_enabled(!busy, egui::Button::new("Plan from file…"))
            .clicked()
        {
            requests.push(Request::Dialog(Dialog::MeasurePlan));
        }
        let planned = wb.analysis.plan.is_some();
        if ui
            .add_enabled(
                !busy && planned,
                egui::Button::new("Use the Analysis planner's poses"),
            )
            .on_disabled_hover_text("Plan the poses in the Analysis tab first")
            .clicked()
        {
            act(wb.measure_plan_from_planner());
        }
    });
    ui.horizontal(|ui| {
        let label = ui.label("Move command:");
        ui.add(
            egui::TextEdit::singleline(&mut wb.measure.move_command)
                .hint_text("none: move the robot yourself")
                .desired_width(f32::INFINITY),
        )
        .labelled_by(label.id)
        .on_hover_text(
            "Run through sh -c before a pose, {pose} and {l1} … {l6} (mm) filled in as one quoted word each and in HEXCAL_POSE, HEXCAL_L1 …, e.g. echo {l1},{l2},{l3},{l4},{l5},{l6} > state.csv",
        );
    });
    if let Some(Err(e)) = wb.measure.move_template() {
        ui.colored_label(ui.visuals().error_fg_color, e.to_string());
    }
    let model = match &wb.measure.prediction {
        Some(p) => format!("Predicting with {}.", p.name),
        None => match wb.live_model() {
            Some(p) => format!("Will predict with {}.", p.name),
            None => "Open a robot: it predicts where the platform is.".into(),
        },
    };
    ui.small(model);
}

fn steps(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    wake: &(impl Fn() + Clone + Send + Sync + 'static),
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    let m = &wb.measure;
    let can_probe = m.connected() && !m.busy() && !m.needs_clear();
    base_step(ui, wb, can_probe, wake, act);
    let next = next_pose(ui, wb);
    pose_actions(ui, wb, can_probe, next.is_some(), wake, act);
    progress(ui, wb);
}

/// Measure base, and what the base's measurement found.
fn base_step(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    can_probe: bool,
    wake: &(impl Fn() + Clone + Send + Sync + 'static),
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    let m = &wb.measure;
    let base_line = m
        .record
        .base
        .as_ref()
        .map(|b| format!("Base measured: {}", b.describe()));
    ui.horizontal(|ui| {
        if ui
            .add_enabled(can_probe, egui::Button::new("Measure base"))
            .on_hover_text("Probe the base plate where the probe set-up puts it")
            .clicked()
        {
            act(wb.start_measure_base(wake.clone()));
        }
        match &base_line {
            Some(l) => ui.colored_label(GOOD, l),
            None => ui.weak("Base not measured"),
        };
    });
}

/// The next pose of the plan, its commanded legs, and the choice of another; the pose.
fn next_pose(ui: &mut egui::Ui, wb: &mut Workbench) -> Option<PlannedPose> {
    let m = &wb.measure;
    let next = m.next_pose().cloned();
    let (n, k) = (m.plan.len(), m.next);
    match &next {
        Some(p) => {
            ui.strong(format!("Next: pose {} ({} of {n})", p.id, k + 1));
            ui.label("Commanded legs (mm):");
            // One column per leg: a line of six lengths wraps in the side panel.
            egui::Grid::new("measure-next-legs").show(ui, |ui| {
                for i in 1..=p.legs.len() {
                    ui.weak(format!("l{i}"));
                }
                ui.end_row();
                for l in p.legs {
                    ui.label(format!("{l:.3}"));
                }
                ui.end_row();
            });
        }
        None if n > 0 => {
            ui.label("Every pose of the plan is measured.");
        }
        None => {
            ui.weak("Choose a plan to measure.");
        }
    }
    if n > 0 {
        let mut chosen = k;
        let selected = next
            .as_ref()
            .map_or("none".into(), |p| format!("pose {}", p.id));
        ui.horizontal(|ui| {
            let label = ui.label("Pose to measure:");
            egui::ComboBox::from_id_salt("measure-next")
                .selected_text(selected)
                .show_ui(ui, |ui| {
                    for (i, p) in wb.measure.plan.iter().enumerate() {
                        let done = wb.measure.record.is_done(&p.id);
                        let text =
                            format!("pose {}{}", p.id, if done { " (measured)" } else { "" });
                        ui.selectable_value(&mut chosen, i, text);
                    }
                })
                .response
                .labelled_by(label.id)
                .on_hover_text("Another pose of the plan, e.g. one left out, to measure again");
        });
        if chosen != k {
            wb.measure.choose_next(chosen);
        }
    }
    next
}

/// Run the move command, measure the pose the robot is at, or measure the rest.
fn pose_actions(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    can_probe: bool,
    has_next: bool,
    wake: &(impl Fn() + Clone + Send + Sync + 'static),
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    let has_move = wb.measure.next_move_line().is_some();
    let has_base = wb.measure.record.base.is_some();
    ui.horizontal(|ui| {
        let idle = !wb.measure.busy();
        if has_move
            && ui
                .add_enabled(idle && has_next, egui::Button::new("Run the move command"))
                .on_hover_text(match wb.measure.next_move_line() {
                    Some(Ok(line)) => line,
                    Some(Err(e)) => e.to_string(),
                    None => String::new(),
                })
                .clicked()
        {
            act(wb.measure.run_move(wake.clone()));
        }
        if ui
            .add_enabled(
                can_probe && has_base && has_next,
                egui::Button::new("The robot is there: measure"),
            )
            .on_disabled_hover_text("Connect, measure the base and choose a plan first")
            .clicked()
        {
            act(wb.start_measure_pose(wake.clone()));
        }
    });
    if has_move {
        let left = wb.measure.poses_to_do();
        if ui
            .add_enabled(
                can_probe && has_base && left > 0,
                egui::Button::new(format!("Measure the rest ({left} pose{})", plural(left))),
            )
            .on_hover_text("Move and measure each pose still to do, one after the other, until the plan is done, a pose fails or Abort is pressed")
            .on_disabled_hover_text("Connect, measure the base and choose a plan first")
            .clicked()
        {
            act(wb.measure.measure_rest(wake.clone()));
        }
    }
}

/// The running step's progress, and Abort.
fn progress(ui: &mut egui::Ui, wb: &mut Workbench) {
    if let Some((fraction, text)) = wb.measure.progress() {
        ui.horizontal(|ui| {
            match fraction {
                Some(f) => ui.add(egui::ProgressBar::new(f).desired_width(200.0).text(text)),
                None => {
                    crate::ui::views::busy::spinner(ui);
                    ui.label(text)
                }
            };
            if ui
                .button("Abort")
                .on_hover_text("Stop now: AbortE() to the server while it probes")
                .clicked()
                && let Some(note) = wb.measure.abort()
            {
                wb.notes.info(note);
            }
        });
    }
}

fn failure(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    wake: &(impl Fn() + Clone + Send + Sync + 'static),
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    let Some(f) = wb.measure.failure.clone() else {
        return;
    };
    ui.separator();
    // A stop the CMM made on its own (an emergency stop) is not a warning.
    let color = if f.stopped {
        ui.visuals().error_fg_color
    } else {
        WARN
    };
    if f.stopped {
        ui.colored_label(
            color,
            egui::RichText::new("The CMM stopped the run: nothing of this pose was written")
                .strong(),
        );
    }
    if let Some(e) = &f.server {
        ui.colored_label(
            color,
            format!(
                "Server error {:04} (severity {}): {}",
                e.code, e.severity, e.text
            ),
        );
    }
    ui.add(egui::Label::new(egui::RichText::new(&f.text).color(color)).wrap());
    if wb.measure.connected() {
        if f.usable
            && ui
                .add_enabled(!wb.measure.busy(), egui::Button::new("Clear errors"))
                .on_hover_text("ClearAllErrors(): the session goes on, the base kept")
                .clicked()
        {
            act(wb.measure.clear_errors(wake.clone()));
        }
    } else {
        ui.label("The session is closed: connect again to go on (the base is kept).");
    }
}

fn results(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    act: &mut impl FnMut(Result<(), WorkbenchError>),
) {
    if let Some(source) = wb.live_set_to_continue().map(str::to_string) {
        ui.horizontal_wrapped(|ui| {
            ui.label(format!("The calibration set is '{source}'."));
            if ui
                .button("Go on with it")
                .on_hover_text(
                    "Its poses count as measured and the next pose is the first it lacks; measure the base again first",
                )
                .clicked()
            {
                act(wb.continue_live_set());
            }
        });
    }
    let m = &wb.measure;
    let measured = m.record.poses.len();
    ui.horizontal(|ui| {
        ui.label(format!("{measured} pose{} measured", plural(measured)));
        if measured > 0 {
            if wb.live_poses_in_document() {
                ui.weak("(the calibration set)");
            } else if ui
                .button("Make them the calibration set")
                .on_hover_text("They replace the calibration set; identification uses them")
                .clicked()
            {
                act(wb.put_live_poses());
            }
        }
    });
    if measured > 0
        && wb.live_targets_measured()
        && ui
            .button("Their accuracy")
            .on_hover_text(
                "ISO 9283 pose accuracy of the targets measured, in the Analysis tab (as hexcal accuracy)",
            )
            .clicked()
    {
        act(wb.put_live_accuracy());
    }
    if (1..crate::calib::MIN_POSES).contains(&measured) {
        ui.weak(format!(
            "Identify runs on them from {} poses on.",
            crate::calib::MIN_POSES
        ));
    } else if measured > 0 && wb.live_poses_in_document() {
        ui.weak(format!(
            "{} runs on the poses measured so far.",
            Command::Identify.button_named(ui.ctx())
        ));
    }
    egui::Grid::new("measure-results")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            for l in &wb.measure.lines {
                ui.label(format!("pose {}", l.id));
                match &l.result {
                    PoseResult::Measured(q) => ui.add(egui::Label::new(q).wrap()),
                    PoseResult::LeftOut(why) => {
                        ui.add(egui::Label::new(egui::RichText::new(why).color(CAUTION)).wrap())
                    }
                };
                ui.end_row();
            }
        });
    if !wb.measure.transcript.is_empty() {
        egui::CollapsingHeader::new("Conversation with the server")
            .id_salt("measure-transcript")
            .show(ui, |ui| {
                for l in &wb.measure.transcript {
                    ui.monospace(l);
                }
            });
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}
