//! The Identify tab: the method, the model parts (each with a line on what it is for),
//! robust weighting, cross-validation and the noise the weighting assumes; Identify with its
//! progress and Cancel; and the results: before / after / validation / cross-validated with
//! the source of each figure named beside it, a warning when the validation set gets worse,
//! rank and conditioning, the outliers, and the parameter tables with their σ and units.

use eframe::egui;

use crate::calib::setup::{PART_NAMES, Param, Unit};
use crate::calib::{CalibrationRun, Method, PARAMETERS, SessionFrames, params};

use super::super::colors::{CAUTION, OUTLIER, WARN};
use super::super::command::Command;
use super::super::format::{magnification, mrad_opt, um};
use super::super::request::Request;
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
            ui.spinner();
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
        "rank {}/{}, condition number {:.3e}, variance factor {:.3}",
        id.rank,
        id.singular_values.len(),
        id.condition_number,
        id.variance_factor
    ));
    if id.gauge > 0 {
        ui.small(format!(
            "{} rigid motions of the joints are absorbed by the frames and tool: kept at the nominal joints, not undetermined. \"before\" is the nominal model with only the instruments registered.",
            id.gauge
        ));
    }
    for c in &id.undetermined {
        ui.colored_label(CAUTION, format!("undetermined: {}", c.describe()));
    }
    model_hint(ui, wb, &mut *requests);
    outliers(ui, wb, &mut *requests);
    if let Some(r) = &wb.doc.result {
        for n in &r.notes {
            ui.small(n.as_str());
        }
    }
    let Some(r) = &wb.doc.result else { return };
    if let Some(choice) = &r.model_choice {
        ui.separator();
        model_choice(ui, choice);
    }
    ui.separator();
    if let Some(robot) = wb.robot() {
        // The parts a real machine needs come first: they are what the user chose to fit.
        extra_parameter_table(ui, robot, r);
        ui.label(egui::RichText::new("Parameters").strong());
        parameter_table(ui, robot, r);
    }
}

/// The model parts, robust weighting, cross-validation and noise: what `identify`'s flags
/// choose on the command line.
fn model_settings(ui: &mut egui::Ui, wb: &mut Workbench) {
    let running = wb.job.is_some();
    let s = &mut wb.settings;
    ui.add_enabled_ui(!running, |ui| {
        egui::CollapsingHeader::new("Model and noise")
            .default_open(!s.parts.is_joints_only() || s.robust || s.folds().is_some())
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
                    let mut on = s.folds >= 2;
                    if ui.checkbox(&mut on, "cross-validate").changed() {
                        s.folds = if on { 5 } else { 0 };
                    }
                    if on {
                        ui.add(
                            egui::DragValue::new(&mut s.folds)
                                .range(2..=50)
                                .suffix(" folds"),
                        );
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
                    let mut auto = s.angle_noise_mrad.is_none();
                    ui.label("angle σ");
                    if ui.checkbox(&mut auto, "auto").changed() {
                        s.angle_noise_mrad = if auto { None } else { Some(1.0) };
                    }
                    if let Some(a) = s.angle_noise_mrad.as_mut() {
                        ui.add(
                            egui::DragValue::new(a)
                                .range(1e-6..=1000.0)
                                .speed(0.01)
                                .max_decimals(4)
                                .suffix(" mrad"),
                        );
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

/// When the comparison run after a plain identification chose other parts: one line on it
/// and a button to identify with them.
fn model_hint(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    if wb.model_check.is_some() {
        ui.horizontal(|ui| {
            ui.spinner();
            ui.small("the residuals are beyond the noise model: comparing the model parts…");
        });
        return;
    }
    let Some(choice) = &wb.model_hint else { return };
    ui.colored_label(
        CAUTION,
        format!(
            "The held-out poses support other model parts. {}",
            choice.sentence()
        ),
    );
    if ui
        .button(format!(
            "Identify with {}",
            choice.candidates[choice.chosen].name()
        ))
        .clicked()
        && wb.take_model_hint()
    {
        requests.push(Request::Identify);
    }
}

/// How `--model auto` chose the parts: the sentence, the candidates' table with the chosen
/// row marked, and their cross-validated rms as bars (± one standard error).
fn model_choice(ui: &mut egui::Ui, choice: &crate::calib::ModelChoice) {
    ui.label(egui::RichText::new("Model choice").strong());
    ui.label(choice.sentence());
    let table = choice.table();
    egui::Grid::new("model-choice")
        .striped(true)
        .num_columns(table.head.len())
        .show(ui, |ui| {
            for h in &table.head {
                ui.strong(h.as_str());
            }
            ui.end_row();
            for (i, row) in table.rows.iter().enumerate() {
                for cell in row {
                    if i == table.chosen {
                        ui.label(egui::RichText::new(cell.as_str()).strong().color(CHOSEN));
                    } else {
                        ui.monospace(cell.as_str());
                    }
                }
                ui.end_row();
            }
        });
    let (scale, unit) = choice.display_unit();
    let bars: Vec<egui_plot::Bar> = choice
        .candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| {
            let s = c.scores()?;
            Some(
                egui_plot::Bar::new(i as f64, s.cv_rms_position_mm * scale)
                    .width(0.6)
                    .name(c.name())
                    .fill(if i == choice.chosen {
                        CHOSEN
                    } else {
                        egui::Color32::GRAY
                    }),
            )
        })
        .collect();
    // One short line per candidate: a plot line cannot be broken by NaN.
    let whiskers: Vec<[[f64; 2]; 2]> = choice
        .candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.scores().map(|s| (i, s)))
        .map(|(i, s)| {
            let (m, e) = (s.cv_rms_position_mm * scale, s.cv_standard_error_mm * scale);
            [[i as f64, m - e], [i as f64, m + e]]
        })
        .collect();
    let names: Vec<String> = choice.candidates.iter().map(|c| c.name()).collect();
    egui_plot::Plot::new("model-choice-bars")
        .height(140.0)
        .allow_scroll(false)
        .allow_drag(false)
        .allow_zoom(false)
        .y_axis_label(format!("cross-validated rms ({unit})"))
        .x_axis_formatter(move |m, _| {
            let i = m.value.round();
            if (m.value - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .show(ui, |p| {
            p.bar_chart(egui_plot::BarChart::new("cross-validated rms", bars));
            for w in whiskers {
                p.line(
                    egui_plot::Line::new("± one standard error", w.to_vec())
                        .color(egui::Color32::WHITE),
                );
            }
        });
}

/// The chosen candidate, in the table and the bars.
const CHOSEN: egui::Color32 = egui::Color32::from_rgb(110, 200, 120);

/// The poses the noise model cannot explain, and what to do about them.
fn outliers(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    let Some(r) = &wb.doc.result else { return };
    let id = &r.identification;
    if id.outliers.is_empty() {
        return;
    }
    let n = id.poses.max(1);
    if id.outliers.len() * 2 > n && id.variance_factor > 9.0 {
        // Most poses beyond 3σ: the noise model is too small, not the poses bad.
        let suggested = wb.settings.position_noise_mm * id.variance_factor.sqrt();
        ui.colored_label(
            CAUTION,
            format!(
                "{} of {} poses are beyond 3σ: the residuals are {:.1}× what the noise model explains. Is the instrument noise nearer {:.3} mm?",
                id.outliers.len(),
                n,
                id.variance_factor.sqrt(),
                suggested
            ),
        );
        if ui
            .button(format!("Use {suggested:.3} mm and identify again"))
            .clicked()
        {
            wb.settings.position_noise_mm = suggested;
            requests.push(Request::Identify);
        }
        return;
    }
    let names: Vec<String> = id
        .outliers
        .iter()
        .map(|o| {
            format!(
                "{} ({:.1}σ, weight {:.2})",
                o.id, o.standardized_residual, o.weight
            )
        })
        .collect();
    ui.colored_label(
        OUTLIER,
        format!(
            "outliers{}: {}",
            if r.options.robust {
                ", down-weighted"
            } else {
                " (turn on robust to down-weight them)"
            },
            names.join(", ")
        ),
    );
}

/// The parameters beyond the paper's 42: leg scale (ppm) and quadratic terms, each
/// session's frame and the tool, with their σ.
fn extra_parameter_table(ui: &mut egui::Ui, nominal: &crate::model::Robot, r: &CalibrationRun) {
    let id = &r.identification;
    let layout = &id.layout;
    if layout.len() <= PARAMETERS {
        return;
    }
    let old = layout.to_vector(nominal, &SessionFrames::none());
    let new = layout.to_vector(&id.robot, &id.frames);
    ui.label(egui::RichText::new("Legs, frames and tool").strong());
    egui::Grid::new("extra-param-table")
        .striped(true)
        .num_columns(4)
        .show(ui, |ui| {
            ui.strong("parameter");
            ui.strong("nominal");
            ui.strong("identified");
            ui.strong("σ");
            ui.end_row();
            for k in PARAMETERS..layout.len() {
                let (factor, unit, decimals) = match layout.unit(k) {
                    Unit::Mm => (1.0, "mm", 4),
                    Unit::Rad => (180.0 / std::f64::consts::PI, "°", 4),
                    Unit::Ratio => (1e6, "ppm", 0),
                    Unit::PerMm => (1e6, "ppm/mm", 3),
                };
                let value = |v: f64| format!("{:.*} {unit}", decimals, v * factor);
                ui.label(layout.name(k));
                if matches!(layout.params()[k], Param::Frame(..)) {
                    ui.label("–");
                } else {
                    ui.monospace(value(old[k]));
                }
                // A leg scale more than 3σ from nominal is a real conversion error.
                let off = (new[k] - old[k]).abs() > 3.0 * id.std_dev[k];
                let text = egui::RichText::new(value(new[k])).monospace();
                ui.label(if off && layout.unit(k) == Unit::Ratio {
                    text.color(CAUTION)
                } else {
                    text
                });
                ui.monospace(value(id.std_dev[k]));
                ui.end_row();
            }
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
