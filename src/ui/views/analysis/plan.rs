//! The Analysis tab's calibration planner: the instrument, sessions, model and noise, the
//! planned poses (drawn as ghost platforms) and their predicted σ against a random design.

use eframe::egui;
use egui_plot::{Bar, BarChart, Legend, Plot};

use crate::analysis::plan::{Instrument, Plan};
use crate::calib::{PARAMETERS, params};
use crate::model::Robot;
use crate::present::analyses;
use crate::ui::request::{Dialog, Request};
use crate::ui::state::analysis::AnalysisState;

use super::widgets::{progress_row, table_grid};

pub(super) fn section(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    requests: &mut Vec<Request>,
    wake: impl Fn() + Send + Sync + 'static,
) {
    ui.small("D-optimal choice of poses inside the stroke, by exchange from random candidates.");
    plan_setup(ui, a, robot);
    ui.horizontal(|ui| {
        let poses = ui.label("poses");
        ui.add(egui::DragValue::new(&mut a.plan_options.poses).range(7..=500))
            .labelled_by(poses.id);
        let cands = ui.label("candidates");
        ui.add(
            egui::DragValue::new(&mut a.plan_options.candidates)
                .range(100..=200_000)
                .speed(100),
        )
        .labelled_by(cands.id);
        let seed = ui.label("seed");
        ui.add(egui::DragValue::new(&mut a.plan_options.seed))
            .labelled_by(seed.id);
    });
    if a.plan_job.is_none() && ui.button("Plan poses").clicked() {
        a.start_plan(robot, wake);
    }
    if let Some(j) = &a.plan_job {
        let sweeps = j.done();
        if progress_row(
            ui,
            None,
            format!("{}: sweep {sweeps}", j.what),
            "Cancel planning",
        ) {
            j.cancel();
        }
    }
    let Some(p) = &a.plan else { return };
    if !p.setup.is_paper() {
        ui.small(analyses::plan_setup(p));
    }
    egui::Grid::new("plan-table")
        .striped(true)
        .num_columns(6)
        .show(ui, |ui| {
            let quality = analyses::plan_quality(p).short_names();
            let tips = [
                "The planned poses, or a random choice of as many",
                "log det of the information matrix (D-optimality; larger is better)",
                "Noise amplification index σ_min²/σ_max of the weighted Jacobian (larger is better)",
                "Largest predicted standard deviation of the 42 parameters",
                "Predicted 1σ position error of the identified model, worst over the check poses",
                "The same, rms over the check poses",
            ];
            for (c, tip) in quality.columns.iter().zip(tips) {
                ui.label(egui::RichText::new(c.heading()).strong())
                    .on_hover_text(tip);
            }
            ui.end_row();
            for r in &quality.rows {
                ui.label(r.label.as_str());
                for cell in &r.cells {
                    ui.monospace(cell.text());
                }
                ui.end_row();
            }
        });
    plan_parts_table(ui, p);
    ui.small(format!(
        "{} poses from {} candidates, {} exchanges; predicted errors are 1σ of the identified model's position{} over {} other poses",
        p.targets.len(),
        p.candidates,
        p.exchanges,
        if p.setup.instrument.has_own_frame() {
            " (of the target, in the instrument's frame)"
        } else {
            ""
        },
        a.plan_options.check_poses
    ));
    ui.label("Predicted σ per parameter (µm, log scale)");
    let bars = |q: &crate::analysis::plan::DesignQuality, off: f64| -> Vec<Bar> {
        (0..PARAMETERS)
            .map(|k| {
                Bar::new(k as f64 + off, (q.std_dev[k] * 1e3).max(1e-6).log10())
                    .width(0.4)
                    .name(params::parameter_name(k))
            })
            .collect()
    };
    Plot::new("plan-std")
        .height(120.0)
        .legend(Legend::default())
        .allow_scroll(false)
        .y_axis_label("log₁₀ µm")
        .show(ui, |pl| {
            pl.bar_chart(
                BarChart::new("planned", bars(&p.quality, -0.2))
                    .color(egui::Color32::from_rgb(70, 170, 220)),
            );
            pl.bar_chart(
                BarChart::new("random", bars(&p.random_quality, 0.2))
                    .color(egui::Color32::from_rgb(230, 140, 60)),
            );
        });
    ui.horizontal(|ui| {
        ui.checkbox(&mut a.show_plan, "Planned poses in 3D");
        if ui.button("Export targets…").clicked() {
            requests.push(Request::Dialog(Dialog::ExportPlanTargets));
        }
        if ui.button("Export legs…").clicked() {
            requests.push(Request::Dialog(Dialog::ExportPlanLegs));
        }
    });
}

/// What the plan is for: the instrument, its sessions, the parts identified, the target's
/// place and the instrument's noise (`hexcal plan`'s --instrument … --noise), in rows short
/// enough for the side panel.
fn plan_setup(ui: &mut egui::Ui, a: &mut AnalysisState, robot: &Robot) {
    let busy = a.plan_job.is_some();
    ui.add_enabled_ui(!busy, |ui| {
        ui.horizontal(|ui| {
            let label = ui.label("instrument");
            let mut instrument = a.plan_options.setup.instrument;
            egui::ComboBox::from_id_salt("plan-instrument")
                .selected_text(instrument_name(instrument))
                .show_ui(ui, |ui| {
                    for i in Instrument::ALL {
                        ui.selectable_value(&mut instrument, i, instrument_name(i))
                            .on_hover_text(i.describe());
                    }
                })
                .response
                .labelled_by(label.id)
                .on_hover_text(instrument.describe());
            a.set_plan_instrument(instrument, Some(robot));
        });
        // Switching to the CMM resets sessions and base-frame (`set_plan_instrument`), so
        // the disabled controls never hide a choice.
        let own_frame = a.plan_options.setup.instrument.has_own_frame();
        ui.horizontal(|ui| {
            let label = ui.label("sessions");
            ui.add_enabled(
                own_frame,
                egui::DragValue::new(&mut a.plan_options.setup.sessions).range(1..=20),
            )
            .labelled_by(label.id)
            .on_hover_text("Placements of the instrument, each with its own frame; the poses go to them in turn")
            .on_disabled_hover_text("A CMM measures in the base frame: one session");
            let l = ui.label("noise σ");
            let mut um = a.plan_noise_mm * 1e3;
            if ui
                .add(
                    egui::DragValue::new(&mut um)
                        .range(0.01..=1000.0)
                        .speed(0.05)
                        .suffix(" µm"),
                )
                .labelled_by(l.id)
                .on_hover_text("The instrument's standard deviation per axis")
                .changed()
            {
                a.plan_noise_mm = um / 1e3;
            }
        });
        let parts = &mut a.plan_options.setup.parts;
        ui.horizontal(|ui| {
            ui.label("model:");
            ui.add_enabled(false, egui::Checkbox::new(&mut true, "joints"));
            ui.checkbox(&mut parts.scale, "scale");
            ui.checkbox(&mut parts.quadratic, "quadratic");
            ui.add_enabled(own_frame, egui::Checkbox::new(&mut parts.base_frame, "base-frame"))
                .on_disabled_hover_text("A CMM measures in the base frame: no frame to identify");
            ui.checkbox(&mut parts.tool, "tool");
        });
        ui.horizontal(|ui| {
            for (k, axis) in ["tool x", "y", "z"].into_iter().enumerate() {
                let l = ui.label(axis);
                ui.add(
                    egui::DragValue::new(&mut a.plan_tool_mm[k])
                        .speed(0.5)
                        .suffix(" mm"),
                )
                .labelled_by(l.id)
                .on_hover_text("Where the measured target sits on the platform (platform frame)");
            }
        });
        tool_frame(ui, a);
    });
}

/// The measured frame's angles, for motion capture (or a robot file whose tool is a frame):
/// a frame on the platform is planned as one, not only its point.
fn tool_frame(ui: &mut egui::Ui, a: &mut AnalysisState) {
    let frames = a.plan_options.setup.instrument == Instrument::Frames;
    if !frames && a.plan_tool_angles_rad.is_none() {
        return;
    }
    ui.horizontal(|ui| {
        let mut is_frame = a.plan_tool_angles_rad.is_some();
        if ui
            .checkbox(&mut is_frame, "tool frame")
            .on_hover_text("The measured target is a frame on the platform, turned by α, β, γ")
            .changed()
        {
            a.plan_tool_angles_rad = is_frame.then_some([0.0; 3]);
        }
        let Some(angles) = a.plan_tool_angles_rad.as_mut() else {
            return;
        };
        for (angle, name) in angles.iter_mut().zip(["α", "β", "γ"]) {
            let l = ui.label(name);
            let mut deg = angle.to_degrees();
            if ui
                .add(egui::DragValue::new(&mut deg).speed(0.5).suffix("°"))
                .labelled_by(l.id)
                .on_hover_text("The frame's angle on the platform (the robot file's, in rad)")
                .changed()
            {
                *angle = deg.to_radians();
            }
        }
    });
}

/// The instrument as the chooser names it.
fn instrument_name(i: Instrument) -> &'static str {
    match i {
        Instrument::Cmm => "CMM (base frame)",
        Instrument::Points => "points (laser tracker)",
        Instrument::Frames => "frames (motion capture)",
    }
}

/// The largest σ of the parts beyond the joints, each group in its unit.
fn plan_parts_table(ui: &mut egui::Ui, p: &Plan) {
    let Some(parts) = analyses::plan_parts(p) else {
        return;
    };
    table_grid(ui, "plan-parts", &parts);
}
