//! The Jog tab: drive the nominal or calibrated model by pose or by leg lengths, with the
//! legs against the stroke, the Jacobian's condition number and the forward kinematics'
//! iterations. In pose mode the fields are the pivot frame's pose, the steps go along and
//! about the base's or the platform's axes, and α, β, γ turn about the pivot. A view over
//! [`JogState`] and the two models.

use eframe::egui;

use crate::model::{Axes, LEGS, Robot};

use super::super::colors::{leg_color, linear_to_color32, stroke_fraction};
use super::super::command::Command;
use super::super::state::jog::{JOG_STEPS, JogMode, JogModel, JogState, default_pivot};

/// The tab over the jog state, with the nominal and (once identified) calibrated models.
pub fn jog(
    ui: &mut egui::Ui,
    jog: &mut JogState,
    nominal: Option<&Robot>,
    calibrated: Option<&Robot>,
) {
    let Some(nominal) = nominal else {
        ui.label("No robot is loaded.");
        let ctx = ui.ctx().clone();
        ui.label(format!(
            "{}, or {}.",
            Command::OpenRobot.named(&ctx),
            Command::OpenDemo.named(&ctx)
        ));
        return;
    };
    let models = Models {
        nominal,
        calibrated,
    };
    choices(ui, jog, &models);
    ui.separator();
    let (_, step_mm, step_deg) = JOG_STEPS[jog.step];
    match jog.mode {
        JogMode::Pose => {
            pose_grid(ui, jog, models.jogged(jog), step_mm, step_deg);
            pivot_row(ui, jog, nominal);
        }
        JogMode::Legs => {
            legs_grid(ui, jog, models.jogged(jog), step_mm);
            ui.small("Forward kinematics is warm-started from the current pose.");
        }
    }
    ui.horizontal(|ui| {
        if ui
            .button("Reset to home")
            .on_hover_text("Home: the robot file's start pose")
            .clicked()
        {
            jog.reset(models.jogged(jog));
        }
    });
    if let Some(msg) = &jog.message {
        ui.colored_label(egui::Color32::from_rgb(240, 120, 90), msg);
    }
    status(ui, jog, models.jogged(jog));
}

/// The nominal model, and the calibrated one once identified.
struct Models<'a> {
    nominal: &'a Robot,
    calibrated: Option<&'a Robot>,
}

impl<'a> Models<'a> {
    /// The model jogged now; the calibrated one only once there is one.
    fn jogged(&self, j: &JogState) -> &'a Robot {
        match (j.model, self.calibrated) {
            (JogModel::Calibrated, Some(c)) => c,
            _ => self.nominal,
        }
    }
}

/// Which model, what is commanded (pose or legs), the step, and in pose mode the axes.
fn choices(ui: &mut egui::Ui, jog: &mut JogState, models: &Models<'_>) {
    let calibrated = models.calibrated;
    let model = |j: &JogState| models.jogged(j);
    ui.horizontal(|ui| {
        ui.label("Model:");
        let has_cal = calibrated.is_some();
        let before = jog.model;
        ui.selectable_value(&mut jog.model, JogModel::Nominal, "Nominal");
        ui.add_enabled_ui(has_cal, |ui| {
            ui.selectable_value(&mut jog.model, JogModel::Calibrated, "Calibrated")
                .on_disabled_hover_text("Run identification first");
        });
        if jog.model != before {
            // Keep the commanded legs; the new model puts the platform elsewhere.
            let legs = jog.legs;
            let robot = model(jog);
            jog.jog_legs(robot, legs);
        }
    });
    if calibrated.is_some() {
        ui.small("The other model is drawn as a wireframe at the same commanded legs.");
    }
    ui.horizontal(|ui| {
        ui.label("Command:");
        ui.selectable_value(&mut jog.mode, JogMode::Pose, "Pose");
        ui.selectable_value(&mut jog.mode, JogMode::Legs, "Leg lengths");
    });
    ui.horizontal(|ui| {
        let label = ui.label("Step:");
        egui::ComboBox::from_id_salt("jog-step")
            .selected_text(JOG_STEPS[jog.step].0)
            .show_ui(ui, |ui| {
                for (i, (label, _, _)) in JOG_STEPS.iter().enumerate() {
                    ui.selectable_value(&mut jog.step, i, *label);
                }
            })
            .response
            .labelled_by(label.id);
    });
    if jog.mode == JogMode::Pose {
        ui.horizontal(|ui| {
            ui.label("Axes:");
            ui.selectable_value(&mut jog.axes, Axes::Base, "Base")
                .on_hover_text("− and + step along and about the base frame's axes");
            ui.selectable_value(&mut jog.axes, Axes::Platform, "Platform / tool")
                .on_hover_text(
                    "− and + step along and about the platform's own axes, at the pivot",
                );
        });
    }
}

/// The six leg lengths, each with − and + steps; a change moves the platform by forward
/// kinematics.
fn legs_grid(ui: &mut egui::Ui, jog: &mut JogState, robot: &Robot, step_mm: f64) {
    let mut legs = jog.legs;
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
        jog.jog_legs(robot, legs);
    }
}

/// The legs against the stroke, the Jacobian's condition number and the forward
/// kinematics' iterations at the jog pose.
fn status(ui: &mut egui::Ui, jog: &JogState, robot: &Robot) {
    ui.separator();
    ui.label(egui::RichText::new("Legs against the stroke").strong());
    let lengths = robot.inverse_kinematics(&jog.pose);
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
    let c = robot.condition_number(&jog.pose);
    ui.label(format!("Jacobian condition number: {c:.2}"));
    match jog.fk_iterations {
        Some(n) => ui.label(format!("Forward kinematics: {n} iterations")),
        None => ui.label("Forward kinematics: not needed (pose commanded)"),
    };
}

/// x, y, z and α, β, γ of the pivot frame (the pivot in the base frame, the platform's
/// angles), each with − and + steps along or about the chosen axes. A typed or dragged value
/// sets that coordinate of the pivot frame, so an angle turns about the pivot too.
fn pose_grid(ui: &mut egui::Ui, jog: &mut JogState, robot: &Robot, step_mm: f64, step_deg: f64) {
    let frame = jog.pivot_frame();
    let mut values = frame.to_array();
    // A step (coordinate, mm or rad) or new values of the pivot frame.
    let mut step = None;
    let mut typed = false;
    egui::Grid::new("jog-pose")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            for (k, name) in ["x", "y", "z", "α", "β", "γ"].iter().enumerate() {
                let angle = k >= 3;
                let (unit, size) = if angle {
                    ("°", step_deg)
                } else {
                    ("mm", step_mm)
                };
                // Steps in the panel's units, degrees for the angles; the core's in rad.
                let delta = if angle { size.to_radians() } else { size };
                let label = ui.label(format!("{name} ({unit})"));
                let mut shown = if angle {
                    values[k].to_degrees()
                } else {
                    values[k]
                };
                if ui
                    .small_button("−")
                    .on_hover_text(format!("−{size} {unit}"))
                    .clicked()
                {
                    step = Some((k, -delta));
                }
                let r = ui
                    .add(
                        egui::DragValue::new(&mut shown)
                            .speed(size.max(0.001))
                            .max_decimals(4)
                            .min_decimals(3),
                    )
                    .labelled_by(label.id);
                if r.changed() {
                    values[k] = if angle { shown.to_radians() } else { shown };
                    typed = true;
                }
                if ui
                    .small_button("+")
                    .on_hover_text(format!("+{size} {unit}"))
                    .clicked()
                {
                    step = Some((k, delta));
                }
                ui.end_row();
            }
        });
    if let Some((k, delta)) = step {
        jog.jog_step(robot, k, delta);
    } else if typed {
        jog.jog_pivot_frame_to(robot, crate::model::Pose::from_array(values));
    }
}

/// The pivot in the platform frame (mm), and a button that puts it back at the tool point
/// (or the platform origin). Moving the pivot moves nothing else.
fn pivot_row(ui: &mut egui::Ui, jog: &mut JogState, nominal: &Robot) {
    ui.horizontal(|ui| {
        ui.label("Pivot (platform frame, mm):");
        for (k, name) in ["x", "y", "z"].iter().enumerate() {
            let label = ui.label(format!("pivot {name}"));
            ui.add(
                egui::DragValue::new(&mut jog.pivot[k])
                    .speed(0.1)
                    .min_decimals(3)
                    .max_decimals(4),
            )
            .labelled_by(label.id);
        }
    });
    let (name, place) = match nominal.tool {
        Some(_) => ("Pivot at the tool", "the robot file's tool point"),
        None => (
            "Pivot at the platform origin",
            "the platform frame's origin",
        ),
    };
    if ui
        .button(name)
        .on_hover_text(format!("Put the pivot back at {place}"))
        .clicked()
    {
        jog.pivot = default_pivot(nominal);
    }
    ui.small(
        "x, y, z are the pivot's position in the base frame; α, β, γ turn the platform about it.",
    );
}
