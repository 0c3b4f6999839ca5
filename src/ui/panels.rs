//! The side panel's tabs (Jog, Data, Identify) and the results charts. Each reads and
//! changes the [`Workbench`]; file dialogs and long work are requested through
//! [`Request`]s that the app carries out, so panels never block.

use eframe::egui;
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints};

use crate::calib::{self, Method, PARAMETERS, params};
use crate::model::{LEGS, Pose};

use super::scene::{ErrorShow, leg_color, stroke_fraction};
use super::viewport::{format_magnification, linear_to_color32};
use super::workbench::{JOG_STEPS, JogMode, JogModel, Workbench};

/// Something a panel asks the app to do.
#[derive(Debug, Clone, PartialEq)]
pub enum Request {
    OpenRobot,
    ImportMeasurements,
    ImportValidation,
    SaveCalibrated,
    ExportJson,
    ExportLegs,
    SaveScreenshot,
    SaveSession,
    OpenSession,
    OpenRecent(std::path::PathBuf),
    Identify,
    CancelIdentify,
    /// Open the CMM features import wizard.
    ImportFeatures,
    AddFeatureFiles,
    OpenLabelMap,
    SaveLabelMap,
    OpenPlan,
    SaveFramesCsv,
    ImportPoints,
    ExportPlanTargets,
    ExportPlanLegs,
    WriteReport,
    ExportTable,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum Tab {
    #[default]
    Jog,
    Data,
    Identify,
    Analysis,
}

pub fn um(mm: f64) -> String {
    format!("{:.2}", mm * 1e3)
}

pub fn mrad(rad: f64) -> String {
    format!("{:.4}", rad * 1e3)
}

// ---- Jog -----------------------------------------------------------------------------

pub fn jog(ui: &mut egui::Ui, wb: &mut Workbench) {
    ui.horizontal(|ui| {
        ui.label("Model:");
        let has_cal = wb.calibrated().is_some();
        let before = wb.jog.model;
        ui.selectable_value(&mut wb.jog.model, JogModel::Nominal, "Nominal");
        ui.add_enabled_ui(has_cal, |ui| {
            ui.selectable_value(&mut wb.jog.model, JogModel::Calibrated, "Calibrated")
                .on_disabled_hover_text("Run identification first");
        });
        if wb.jog.model != before {
            // Keep the commanded legs; the new model puts the platform elsewhere.
            let legs = wb.jog.legs;
            wb.jog_legs(legs);
        }
    });
    if wb.calibrated().is_some() {
        ui.small("The other model is drawn as a wireframe at the same commanded legs.");
    }
    ui.horizontal(|ui| {
        ui.label("Command:");
        ui.selectable_value(&mut wb.jog.mode, JogMode::Pose, "Pose");
        ui.selectable_value(&mut wb.jog.mode, JogMode::Legs, "Leg lengths");
    });
    ui.horizontal(|ui| {
        let label = ui.label("Step:");
        egui::ComboBox::from_id_salt("jog-step")
            .selected_text(JOG_STEPS[wb.jog.step].0)
            .show_ui(ui, |ui| {
                for (i, (label, _, _)) in JOG_STEPS.iter().enumerate() {
                    ui.selectable_value(&mut wb.jog.step, i, *label);
                }
            })
            .response
            .labelled_by(label.id);
    });
    ui.separator();
    let (_, step_mm, step_deg) = JOG_STEPS[wb.jog.step];
    match wb.jog.mode {
        JogMode::Pose => {
            let mut values = wb.jog.pose.to_array();
            let mut changed = false;
            egui::Grid::new("jog-pose")
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    for (k, name) in ["x", "y", "z", "α", "β", "γ"].iter().enumerate() {
                        let angle = k >= 3;
                        let (unit, step) = if angle {
                            ("°", step_deg)
                        } else {
                            ("mm", step_mm)
                        };
                        let label = ui.label(format!("{name} ({unit})"));
                        let mut shown = if angle {
                            values[k].to_degrees()
                        } else {
                            values[k]
                        };
                        if ui
                            .small_button("−")
                            .on_hover_text(format!("−{step} {unit}"))
                            .clicked()
                        {
                            shown -= step;
                            changed = true;
                        }
                        let r = ui
                            .add(
                                egui::DragValue::new(&mut shown)
                                    .speed(step.max(0.001))
                                    .max_decimals(4)
                                    .min_decimals(3),
                            )
                            .labelled_by(label.id);
                        changed |= r.changed();
                        if ui
                            .small_button("+")
                            .on_hover_text(format!("+{step} {unit}"))
                            .clicked()
                        {
                            shown += step;
                            changed = true;
                        }
                        values[k] = if angle { shown.to_radians() } else { shown };
                        ui.end_row();
                    }
                });
            if changed {
                wb.jog_to(Pose::from_array(values));
            }
        }
        JogMode::Legs => {
            let mut legs = wb.jog.legs;
            let mut changed = false;
            egui::Grid::new("jog-legs")
                .num_columns(4)
                .striped(true)
                .show(ui, |ui| {
                    for (i, l) in legs.iter_mut().enumerate() {
                        let label = ui.label(format!("l{} (mm)", i + 1));
                        if ui.small_button("−").clicked() {
                            *l -= step_mm;
                            changed = true;
                        }
                        changed |= ui
                            .add(
                                egui::DragValue::new(l)
                                    .speed(step_mm.max(0.001))
                                    .min_decimals(3),
                            )
                            .labelled_by(label.id)
                            .changed();
                        if ui.small_button("+").clicked() {
                            *l += step_mm;
                            changed = true;
                        }
                        ui.end_row();
                    }
                });
            if changed {
                wb.jog_legs(legs);
            }
            ui.small("Forward kinematics is warm-started from the current pose.");
        }
    }
    ui.horizontal(|ui| {
        if ui
            .button("Reset to home")
            .on_hover_text("Home: the robot file's start pose")
            .clicked()
        {
            wb.reset_jog();
        }
    });
    if let Some(msg) = &wb.jog.message {
        ui.colored_label(egui::Color32::from_rgb(240, 120, 90), msg);
    }
    ui.separator();
    ui.label(egui::RichText::new("Legs against the stroke").strong());
    let robot = wb.jog_robot();
    let lengths = robot.inverse_kinematics(&wb.jog.pose);
    for (i, &len) in lengths.iter().enumerate().take(LEGS) {
        let f = stroke_fraction(robot, len);
        ui.horizontal(|ui| {
            ui.label(format!("l{}", i + 1));
            let (rect, _) = ui.allocate_exact_size(egui::vec2(150.0, 12.0), egui::Sense::hover());
            let p = ui.painter();
            p.rect_filled(rect, 2.0, egui::Color32::from_gray(55));
            let fill = egui::Rect::from_min_size(
                rect.min,
                egui::vec2(rect.width() * f.clamp(0.0, 1.0) as f32, rect.height()),
            );
            p.rect_filled(fill, 2.0, linear_to_color32(leg_color(f)));
            ui.monospace(format!("{len:8.3} mm  {:5.1} %", f * 100.0));
        });
    }
    ui.small(format!(
        "stroke {}–{} mm joint to joint",
        robot.leg_min, robot.leg_max
    ));
    let c = robot.condition_number(&wb.jog.pose);
    ui.label(format!("Jacobian condition number: {c:.2}"));
    match wb.jog.fk_iterations {
        Some(n) => ui.label(format!("Forward kinematics: {n} iterations")),
        None => ui.label("Forward kinematics: not needed (pose commanded)"),
    };
}

// ---- Data ----------------------------------------------------------------------------

fn shortcut_button(
    ui: &mut egui::Ui,
    label: &str,
    shortcut: Option<&egui::KeyboardShortcut>,
) -> egui::Response {
    let mut b = egui::Button::new(label);
    if let Some(s) = shortcut {
        b = b.shortcut_text(ui.ctx().format_shortcut(s));
    }
    let r = ui.add(b);
    match shortcut {
        Some(s) => r.on_hover_text(ui.ctx().format_shortcut(s)),
        None => r,
    }
}

pub fn data(
    ui: &mut egui::Ui,
    wb: &mut Workbench,
    recent: &[std::path::PathBuf],
    requests: &mut Vec<Request>,
) {
    use super::app::shortcuts as sc;
    ui.label(egui::RichText::new("Robot").strong());
    ui.label(format!(
        "'{}' from {}",
        wb.nominal.robot.name, wb.robot_name
    ));
    if shortcut_button(ui, "Open robot…", Some(&sc::OPEN_ROBOT)).clicked() {
        requests.push(Request::OpenRobot);
    }
    ui.separator();
    ui.label(egui::RichText::new("Measurements").strong());
    match &wb.measurements {
        Some(m) => {
            ui.label(format!("{} poses from {}", m.data.len(), m.name));
            for w in &m.warnings {
                ui.colored_label(egui::Color32::from_rgb(240, 170, 60), w);
            }
        }
        None => {
            ui.label("none: import a measurement CSV");
        }
    }
    ui.horizontal(|ui| {
        if shortcut_button(ui, "Import measurements…", Some(&sc::IMPORT)).clicked() {
            requests.push(Request::ImportMeasurements);
        }
        if ui
            .button("Import CMM features…")
            .on_hover_text(
                "Build the frames from probed features (DMIS, CALYPSO, features CSV) and a plan",
            )
            .clicked()
        {
            requests.push(Request::ImportFeatures);
        }
    });
    match &wb.validation {
        Some(v) => ui.label(format!(
            "validation: {} poses from {}",
            v.data.len(),
            v.name
        )),
        None => ui.label("validation: none"),
    };
    if ui
        .button("Import validation set…")
        .on_hover_text("Poses evaluated before and after calibration but not used to identify")
        .clicked()
    {
        requests.push(Request::ImportValidation);
    }
    ui.small("or drop a .toml robot or .csv measurement file on the window");
    ui.separator();
    ui.label(egui::RichText::new("Export").strong());
    let has = wb.result.is_some();
    ui.add_enabled_ui(has, |ui| {
        if ui
            .button("Save calibrated robot…")
            .on_disabled_hover_text("Run identification first")
            .clicked()
        {
            requests.push(Request::SaveCalibrated);
        }
        if ui
            .button("Export correction table…")
            .on_hover_text("Commanded legs of the calibrated model over home ±15 mm (5 mm grid), for controllers without the model")
            .on_disabled_hover_text("Run identification first")
            .clicked()
        {
            requests.push(Request::ExportTable);
        }
        if ui
            .button("Export results JSON…")
            .on_disabled_hover_text("Run identification first")
            .clicked()
        {
            requests.push(Request::ExportJson);
        }
    });
    if ui
        .button("Write report…")
        .on_hover_text(
            "A self-contained HTML report: errors, parameters, and the Analysis tab's results",
        )
        .clicked()
    {
        requests.push(Request::WriteReport);
    }
    if ui
        .button("Export legs for targets…")
        .on_hover_text("Pick a targets CSV, then where to write the commanded legs (calibrated model if identified)")
        .clicked()
    {
        requests.push(Request::ExportLegs);
    }
    if shortcut_button(ui, "Save screenshot…", Some(&sc::SCREENSHOT)).clicked() {
        requests.push(Request::SaveScreenshot);
    }
    ui.horizontal(|ui| {
        if shortcut_button(ui, "Save session…", Some(&sc::SAVE_SESSION)).clicked() {
            requests.push(Request::SaveSession);
        }
        if ui.button("Open session…").clicked() {
            requests.push(Request::OpenSession);
        }
    });
    if !recent.is_empty() {
        ui.separator();
        ui.label(egui::RichText::new("Recent files").strong());
        for p in recent {
            let name = p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            if ui
                .link(name)
                .on_hover_text(p.display().to_string())
                .clicked()
            {
                requests.push(Request::OpenRecent(p.clone()));
            }
        }
    }
    ui.separator();
    pose_table(ui, wb);
}

/// The measured poses with their errors; clicking a row selects the pose.
fn pose_table(ui: &mut egui::Ui, wb: &mut Workbench) {
    let Some(m) = &wb.measurements else { return };
    ui.label(egui::RichText::new("Poses").strong());
    let after = wb.result.as_ref().map(|r| r.after.clone());
    let mut clicked = None;
    egui::ScrollArea::vertical()
        .id_salt("poses")
        .max_height(220.0)
        .show(ui, |ui| {
            egui::Grid::new("pose-table")
                .striped(true)
                .num_columns(3)
                .show(ui, |ui| {
                    ui.strong("pose");
                    ui.strong("before (µm)");
                    ui.strong("after (µm)");
                    ui.end_row();
                    for (j, e) in m.before.iter().enumerate() {
                        let selected = wb.selected == Some(j);
                        if ui.selectable_label(selected, e.id.to_string()).clicked() {
                            clicked = Some(j);
                        }
                        ui.monospace(um(e.position_mm));
                        match after.as_ref().and_then(|a| a.get(j)) {
                            Some(a) => ui.monospace(um(a.position_mm)),
                            None => ui.monospace("–"),
                        };
                        ui.end_row();
                    }
                });
        });
    if let Some(j) = clicked {
        wb.select_pose(Some(j));
    }
    selected_pose(ui, wb);
}

fn selected_pose(ui: &mut egui::Ui, wb: &Workbench) {
    let (Some(j), Some(m)) = (wb.selected, &wb.measurements) else {
        return;
    };
    let Some(meas) = m.data.get(j) else { return };
    ui.separator();
    ui.label(egui::RichText::new(format!("Pose {}", meas.id)).strong());
    let legs: Vec<String> = meas
        .commanded_legs
        .iter()
        .map(|l| format!("{l:.4}"))
        .collect();
    ui.label(format!("commanded legs (mm): {}", legs.join(", ")));
    let p = meas.measured;
    ui.label(format!("measured: {}", p.describe(4)));
    if let Some(e) = m.before.get(j) {
        ui.label(format!(
            "before: {} µm, {} mrad",
            um(e.position_mm),
            mrad(e.angle_rad)
        ));
    }
    if let Some(e) = wb.result.as_ref().and_then(|r| r.after.get(j)) {
        ui.label(format!(
            "after: {} µm, {} mrad",
            um(e.position_mm),
            mrad(e.angle_rad)
        ));
    }
}

// ---- Identify ------------------------------------------------------------------------

pub fn identify(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    use super::app::shortcuts as sc;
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
    ui.horizontal(|ui| {
        let can_run = wb.job.is_none() && wb.measurements.is_some();
        if ui
            .add_enabled(
                can_run,
                egui::Button::new("Identify")
                    .shortcut_text(ui.ctx().format_shortcut(&sc::IDENTIFY)),
            )
            .on_hover_text(format!(
                "Run identification ({})",
                ui.ctx().format_shortcut(&sc::IDENTIFY)
            ))
            .clicked()
        {
            requests.push(Request::Identify);
        }
        if let Some(job) = &wb.job {
            ui.spinner();
            ui.label(format!(
                "iteration {}, cost {:.4e}, {:.1} s",
                job.iteration,
                job.cost,
                job.started.elapsed().as_secs_f64()
            ));
            if ui.button("Cancel").clicked() {
                requests.push(Request::CancelIdentify);
            }
        }
    });
    ui.separator();
    error_display(ui, wb);
    let Some(r) = &wb.result else {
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
    results_table(ui, r, wb.validation.as_ref());
    ui.label(format!(
        "rank {}/{PARAMETERS}, condition number {:.3e}, variance factor {:.3}",
        id.rank, id.condition_number, id.variance_factor
    ));
    for c in &id.undetermined {
        ui.colored_label(
            egui::Color32::from_rgb(240, 170, 60),
            format!("undetermined: {}", c.describe()),
        );
    }
    ui.separator();
    ui.label(egui::RichText::new("Parameters").strong());
    parameter_table(ui, wb);
}

fn error_display(ui: &mut egui::Ui, wb: &mut Workbench) {
    ui.horizontal(|ui| {
        ui.label("Error vectors:");
        ui.selectable_value(&mut wb.show, ErrorShow::Before, "before");
        ui.selectable_value(&mut wb.show, ErrorShow::After, "after");
        ui.selectable_value(&mut wb.show, ErrorShow::Both, "both");
    });
    ui.horizontal(|ui| {
        let label = ui.label("Magnification ×");
        ui.add(
            egui::Slider::new(&mut wb.magnification, 1.0..=10_000.0)
                .logarithmic(true)
                .custom_formatter(|v, _| format_magnification(v as f32)),
        )
        .labelled_by(label.id);
    });
}

pub fn results_table(
    ui: &mut egui::Ui,
    r: &super::workbench::IdentifyResult,
    validation: Option<&super::workbench::MeasurementSet>,
) {
    let b = calib::summarize(&r.before);
    let a = calib::summarize(&r.after);
    let mut rows = vec![("before", b), ("after", a)];
    if let (Some(v), Some(va)) = (validation, &r.validation_after) {
        rows.push(("validation before", calib::summarize(&v.before)));
        rows.push(("validation after", calib::summarize(va)));
    }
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
            for (name, s) in rows {
                ui.label(name);
                ui.monospace(um(s.max_position_mm));
                ui.monospace(um(s.rms_position_mm));
                ui.monospace(mrad(s.max_angle_rad));
                ui.monospace(mrad(s.rms_angle_rad));
                ui.end_row();
            }
        });
}

fn parameter_table(ui: &mut egui::Ui, wb: &Workbench) {
    let Some(r) = &wb.result else { return };
    let old = params::to_vector(&wb.nominal.robot);
    let new = params::to_vector(&r.identification.robot);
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

// ---- Charts (bottom panel) -------------------------------------------------------------

pub fn charts(ui: &mut egui::Ui, wb: &mut Workbench) {
    let Some(m) = &wb.measurements else {
        ui.label("Import measurements to see per-pose errors.");
        return;
    };
    let after = wb.result.as_ref().map(|r| &r.after);
    let width = ui.available_width();
    let h = ui.available_height().max(120.0);
    ui.horizontal(|ui| {
        let w = if wb.result.is_some() {
            width * 0.5
        } else {
            width
        };
        ui.vertical(|ui| {
            ui.set_width(w - 8.0);
            ui.label("Position error per pose (µm)");
            let before_bars: Vec<Bar> = m
                .before
                .iter()
                .enumerate()
                .map(|(j, e)| {
                    Bar::new(j as f64 - 0.18, e.position_mm * 1e3)
                        .width(0.34)
                        .name(e.id.to_string())
                })
                .collect();
            let after_bars: Vec<Bar> = after
                .map(|a| {
                    a.iter()
                        .enumerate()
                        .map(|(j, e)| {
                            Bar::new(j as f64 + 0.18, e.position_mm * 1e3)
                                .width(0.34)
                                .name(e.id.to_string())
                        })
                        .collect()
                })
                .unwrap_or_default();
            let ids: Vec<String> = m.before.iter().map(|e| e.id.to_string()).collect();
            Plot::new("per-pose")
                .height(h - 24.0)
                .legend(Legend::default())
                .allow_scroll(false)
                .y_axis_label("µm")
                .x_axis_formatter(move |mark, _| {
                    let i = mark.value.round();
                    if (mark.value - i).abs() < 1e-6 && i >= 0.0 {
                        ids.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .show(ui, |plot| {
                    plot.bar_chart(
                        BarChart::new("before", before_bars)
                            .color(egui::Color32::from_rgb(230, 140, 60)),
                    );
                    if !after_bars.is_empty() {
                        plot.bar_chart(
                            BarChart::new("after", after_bars)
                                .color(egui::Color32::from_rgb(70, 170, 220)),
                        );
                    }
                });
        });
        let Some(r) = &wb.result else { return };
        let id = &r.identification;
        ui.vertical(|ui| {
            ui.set_width(width * 0.25 - 8.0);
            ui.label("Singular values (log₁₀)");
            let pts: PlotPoints = id
                .singular_values
                .iter()
                .enumerate()
                .map(|(k, s)| [k as f64 + 1.0, s.max(1e-300).log10()])
                .collect();
            Plot::new("singular")
                .height(h - 24.0)
                .allow_scroll(false)
                .x_axis_label("index")
                .show(ui, |plot| {
                    plot.line(Line::new("σ", pts).color(egui::Color32::from_rgb(150, 200, 120)));
                });
        });
        ui.vertical(|ui| {
            ui.set_width(width * 0.25 - 8.0);
            ui.label("Cost per iteration (log₁₀)");
            let pts: PlotPoints = id
                .cost_history
                .iter()
                .enumerate()
                .map(|(k, c)| [k as f64, c.max(1e-300).log10()])
                .collect();
            Plot::new("cost")
                .height(h - 24.0)
                .allow_scroll(false)
                .x_axis_label("iteration")
                .show(ui, |plot| {
                    plot.line(Line::new("cost", pts).color(egui::Color32::from_rgb(220, 120, 200)));
                });
        });
    });
}
