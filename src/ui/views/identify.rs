//! The Identify tab: the method, the model parts (each with a line on what it is for),
//! robust weighting, cross-validation and the noise the weighting assumes; Identify with its
//! progress and Cancel; the error vectors' display; and the results (`results`), laid out
//! from the run's presentation as the summary and the report lay out theirs.

mod results;

use eframe::egui;

use crate::calib::Method;
use crate::calib::setup::PART_NAMES;

use super::super::colors::CAUTION;
use super::super::command::Command;
use super::super::format::magnification;
use super::super::request::Request;
use super::super::state::Workbench;
use super::super::state::view::ErrorShow;

pub fn identify(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    ui.horizontal(|ui| {
        ui.label("Method:");
        let running = wb.job.is_some();
        ui.add_enabled_ui(!running, |ui| {
            ui.selectable_value(&mut wb.settings.method, Method::FkLoop, "fk-loop")
                .on_hover_text(
                    "The paper's loop: forward kinematics from the recorded commanded legs",
                );
            ui.selectable_value(&mut wb.settings.method, Method::IkResidual, "ik-residual")
                .on_hover_text("Inverse-kinematics residual at the measured poses");
        });
    });
    model_settings(ui, wb);
    let blocker = wb.doc.identification_inputs().err();
    ui.horizontal(|ui| {
        let can_run = wb.job.is_none() && blocker.is_none();
        let mut button = Command::Identify.ui_enabled(ui, can_run);
        if let Some(b) = &blocker {
            button = button.on_disabled_hover_text(b.to_string());
        }
        if button.clicked() {
            requests.push(Command::Identify.request());
        }
        let mut choose = ui
            .add_enabled(can_run, egui::Button::new("Choose from the data"))
            .on_hover_text(
                "Compare the model parts the data could use by cross-validation, tick the ones the held-out poses support (the fewest within one standard error of the best), and identify with them",
            );
        if let Some(b) = &blocker {
            choose = choose.on_disabled_hover_text(b.to_string());
        }
        if choose.clicked() {
            requests.push(Request::ChooseModel);
        }
        if let Some(job) = &wb.job {
            crate::ui::views::busy::spinner(ui);
            ui.label(format!(
                "{}, {:.1} s",
                job.status(),
                job.started.elapsed().as_secs_f64()
            ));
            if Command::CancelIdentify.ui(ui).clicked() {
                requests.push(Command::CancelIdentify.request());
            }
        }
    });
    if let (Some(b), None) = (&blocker, &wb.job) {
        ui.colored_label(CAUTION, b.to_string());
    }
    ui.separator();
    error_display(ui, wb);
    results::results(ui, wb, requests);
}

/// The model parts, robust weighting, cross-validation and noise: what `identify`'s flags
/// choose on the command line.
fn model_settings(ui: &mut egui::Ui, wb: &mut Workbench) {
    let running = wb.job.is_some();
    let s = &mut wb.settings;
    ui.add_enabled_ui(!running, |ui| {
        egui::CollapsingHeader::new("Model and noise")
            .default_open(!s.parts.is_joints_only() || s.robust || s.folds.is_some())
            .show(ui, |ui| {
                let flags = [
                    None,
                    Some(&mut s.parts.scale),
                    Some(&mut s.parts.quadratic),
                    Some(&mut s.parts.base_frame),
                    Some(&mut s.parts.tool),
                ];
                for (flag, (name, what)) in flags.into_iter().zip(PART_NAMES) {
                    ui.horizontal(|ui| {
                        match flag {
                            Some(f) => ui.checkbox(f, name),
                            None => ui.add_enabled(false, egui::Checkbox::new(&mut true, name)),
                        };
                        ui.small(what);
                    });
                }
                ui.horizontal(|ui| {
                    ui.checkbox(&mut s.robust, "robust");
                    ui.small("down-weight poses the noise cannot explain (Huber, k = 2)");
                });
                ui.horizontal(|ui| {
                    let mut on = s.folds.is_some();
                    if ui.checkbox(&mut on, "cross-validate").changed() {
                        s.folds = on.then_some(5);
                    }
                    if let Some(k) = s.folds.as_mut() {
                        ui.add(egui::DragValue::new(k).range(2..=50).suffix(" folds"));
                    }
                    ui.small("the accuracy on poses held out of the fit");
                });
                ui.horizontal(|ui| {
                    ui.label("instrument noise σ");
                    ui.add(
                        egui::DragValue::new(&mut s.position_noise_mm)
                            .range(1e-6..=100.0)
                            .speed(0.0001)
                            .max_decimals(4)
                            .suffix(" mm"),
                    );
                    let mut auto = s.angle_noise_rad.is_none();
                    ui.label("angle σ");
                    if ui.checkbox(&mut auto, "auto").changed() {
                        s.angle_noise_rad = if auto { None } else { Some(1e-3) };
                    }
                    if let Some(a) = s.angle_noise_rad.as_mut() {
                        // Shown in mrad; kept in rad, as `--angle-noise` takes it.
                        let mut mrad = *a * 1e3;
                        let edit = egui::DragValue::new(&mut mrad)
                            .range(1e-6..=1000.0)
                            .speed(0.01)
                            .max_decimals(4)
                            .suffix(" mrad");
                        if ui.add(edit).changed() {
                            *a = mrad * 1e-3;
                        }
                    }
                    ui.label("leg clearance");
                    ui.add(
                        egui::DragValue::new(&mut s.leg_clearance_mm)
                            .range(1e-6..=100.0)
                            .speed(0.0001)
                            .max_decimals(4)
                            .suffix(" mm"),
                    );
                });
            });
    });
}

fn error_display(ui: &mut egui::Ui, wb: &mut Workbench) {
    ui.horizontal(|ui| {
        ui.label("Error vectors:");
        ui.selectable_value(&mut wb.view.show, ErrorShow::Before, "before");
        ui.selectable_value(&mut wb.view.show, ErrorShow::After, "after");
        ui.selectable_value(&mut wb.view.show, ErrorShow::Both, "both");
    });
    ui.horizontal(|ui| {
        let label = ui.label("Magnification ×");
        ui.add(
            egui::Slider::new(&mut wb.view.magnification, 1.0..=10_000.0)
                .logarithmic(true)
                .custom_formatter(|v, _| magnification(v as f32)),
        )
        .labelled_by(label.id);
    });
}
