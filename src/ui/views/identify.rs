//! The Identify tab: the method, Identify with its progress and Cancel, and the results:
//! before / after / validation with the source of each figure named beside it, a warning
//! when the validation set gets worse, rank and conditioning, and the parameter table.

use eframe::egui;

use crate::calib::{CalibrationRun, Method, PARAMETERS, params};

use super::super::colors::{CAUTION, WARN};
use super::super::format::{magnification, mrad_opt, um};
use super::super::request::Request;
use super::super::shortcuts as sc;
use super::super::state::Workbench;
use super::super::state::view::ErrorShow;

pub fn identify(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    ui.horizontal(|ui| {
        ui.label("Method:");
        let running = wb.job.is_some();
        ui.add_enabled_ui(!running, |ui| {
            ui.selectable_value(&mut wb.method, Method::FkLoop, "fk-loop")
                .on_hover_text(
                    "The paper's loop: forward kinematics from the recorded commanded legs",
                );
            ui.selectable_value(&mut wb.method, Method::IkResidual, "ik-residual")
                .on_hover_text("Inverse-kinematics residual at the measured poses");
        });
    });
    let blocker = wb.doc.identification_inputs().err();
    ui.horizontal(|ui| {
        let can_run = wb.job.is_none() && blocker.is_none();
        let mut button = ui
            .add_enabled(
                can_run,
                egui::Button::new("Identify")
                    .shortcut_text(ui.ctx().format_shortcut(&sc::IDENTIFY)),
            )
            .on_hover_text(format!(
                "Run identification ({})",
                ui.ctx().format_shortcut(&sc::IDENTIFY)
            ));
        if let Some(b) = &blocker {
            button = button.on_disabled_hover_text(b.to_string());
        }
        if button.clicked() {
            requests.push(Request::Identify);
        }
        if let Some(job) = &wb.job {
            ui.spinner();
            ui.label(format!(
                "{}, {:.1} s",
                job.status(),
                job.started.elapsed().as_secs_f64()
            ));
            if ui.button("Cancel").clicked() {
                requests.push(Request::CancelIdentify);
            }
        }
    });
    if let (Some(b), None) = (&blocker, &wb.job) {
        ui.colored_label(CAUTION, b.to_string());
    }
    ui.separator();
    error_display(ui, wb);
    let Some(r) = &wb.doc.result else {
        ui.label("No results yet.");
        return;
    };
    let id = &r.identification;
    ui.label(format!(
        "{} · {} poses · {} in {} iterations · {:.1} ms",
        id.method.name(),
        id.poses,
        if id.converged {
            "converged"
        } else {
            "not converged"
        },
        id.iterations,
        r.elapsed_ms
    ));
    results_table(ui, r);
    if let Some(w) = r.validation_warning() {
        ui.colored_label(WARN, w);
    }
    ui.label(format!(
        "rank {}/{PARAMETERS}, condition number {:.3e}, variance factor {:.3}",
        id.rank, id.condition_number, id.variance_factor
    ));
    for c in &id.undetermined {
        ui.colored_label(CAUTION, format!("undetermined: {}", c.describe()));
    }
    ui.separator();
    ui.label(egui::RichText::new("Parameters").strong());
    if let Some(robot) = wb.robot() {
        parameter_table(ui, robot, r);
    }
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

/// Before / after on the calibration set and the validation set, each with its source.
pub fn results_table(ui: &mut egui::Ui, r: &CalibrationRun) {
    egui::Grid::new("results")
        .striped(true)
        .num_columns(5)
        .show(ui, |ui| {
            ui.strong("");
            ui.strong("max pos (µm)");
            ui.strong("rms pos (µm)");
            ui.strong("max angle (mrad)");
            ui.strong("rms angle (mrad)");
            ui.end_row();
            for (name, s) in r.summary_rows() {
                ui.label(name);
                ui.monospace(um(s.max_position_mm));
                ui.monospace(um(s.rms_position_mm));
                ui.monospace(mrad_opt(s.max_angle_rad));
                ui.monospace(mrad_opt(s.rms_angle_rad));
                ui.end_row();
            }
        });
    // Whose figures these are: a validation set from another machine looks like a bad
    // calibration unless its source is in sight.
    ui.small(format!(
        "calibrated on {} ({} poses)",
        short_name(&r.calibration.source),
        r.calibration.before.len()
    ))
    .on_hover_text(r.calibration.source.as_str());
    if let Some(v) = &r.validation {
        ui.small(format!(
            "validated on {} ({} poses)",
            short_name(&v.source),
            v.before.len()
        ))
        .on_hover_text(v.source.as_str());
    }
    ui.small(format!("robot: {}", short_name(&r.robot_source)))
        .on_hover_text(r.robot_source.as_str());
}

/// The file name of a source, for a narrow column (the whole path is in the tooltip).
fn short_name(source: &str) -> &str {
    source
        .rsplit(['/', '\\'])
        .next()
        .filter(|s| !s.is_empty())
        .unwrap_or(source)
}

fn parameter_table(ui: &mut egui::Ui, nominal: &crate::model::Robot, r: &CalibrationRun) {
    let old = params::to_vector(nominal);
    let new = params::to_vector(r.robot());
    egui::ScrollArea::vertical()
        .id_salt("params")
        .max_height(320.0)
        .show(ui, |ui| {
            egui::Grid::new("param-table")
                .striped(true)
                .num_columns(5)
                .show(ui, |ui| {
                    ui.strong("parameter");
                    ui.strong("nominal (mm)");
                    ui.strong("identified (mm)");
                    ui.strong("change (µm)");
                    ui.strong("σ (µm)");
                    ui.end_row();
                    for k in 0..PARAMETERS {
                        ui.label(params::parameter_name(k));
                        ui.monospace(format!("{:.4}", old[k]));
                        ui.monospace(format!("{:.4}", new[k]));
                        ui.monospace(format!("{:+.2}", (new[k] - old[k]) * 1e3));
                        ui.monospace(format!("{:.2}", r.identification.std_dev[k] * 1e3));
                        ui.end_row();
                    }
                });
        });
}
