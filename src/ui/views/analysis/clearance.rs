//! The Analysis tab's clearance at the jog pose: per-leg backlash and joint clearance, the
//! worst cases, the 64 corners, leg angles and a Monte Carlo draw.

use eframe::egui;
use egui_plot::{BarChart, Legend, Plot};

use crate::analysis::clearance::{ClearanceModel, PAPER_BACKLASH_MM, PAPER_JOINT_CLEARANCE_MM};
use crate::model::{LEGS, Pose, Robot};
use crate::present::{Table, analyses};
use crate::ui::state::analysis::AnalysisState;

use super::widgets::{histogram, progress_row};

/// The clearance model per leg and what it gives at the jog pose: the worst case per axis,
/// the 64 corners and a Monte Carlo draw.
pub(super) fn section(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    wake: impl Fn() + Send + Sync + 'static,
) {
    ui.small("δ = ΔB + 2ΔU per leg; the platform error is δX = inv(J) δl with δl in ±δ/2.");
    let at = a.clearance_at(robot, jog);
    // The legs' figures come from the table the command line and the report show; the two
    // inputs before them are the model's.
    let legs = at
        .as_ref()
        .ok()
        .map(|c| analyses::clearance_legs(c).short_names());
    legs_grid(ui, a, legs.as_ref());
    if ui
        .button("Paper's values")
        .on_hover_text(format!(
            "ΔB {} µm and ΔU {} µm (the upper end of {}–{} µm) on every leg",
            micrometres(PAPER_BACKLASH_MM),
            micrometres(PAPER_JOINT_CLEARANCE_MM.1),
            micrometres(PAPER_JOINT_CLEARANCE_MM.0),
            micrometres(PAPER_JOINT_CLEARANCE_MM.1)
        ))
        .clicked()
    {
        a.model = ClearanceModel::default();
    }
    let c = match at {
        Ok(c) => c,
        Err(e) => {
            ui.colored_label(egui::Color32::from_rgb(240, 120, 100), e.to_string());
            return;
        }
    };
    ui.label(c.axes_text());
    ui.label(c.corners_text());
    monte_carlo(ui, a, robot, jog, wake);
}

/// Per leg: the backlash and joint clearance to edit (µm), then the table's figures at the
/// jog pose (the model's δ alone where there is no J⁻¹).
fn legs_grid(ui: &mut egui::Ui, a: &mut AnalysisState, legs: Option<&Table>) {
    let headings = analyses::clearance_legs_headings();
    egui::Grid::new("clearance-legs")
        .striped(true)
        .num_columns(6)
        .show(ui, |ui| {
            for h in ["leg", "ΔB (µm)", "ΔU (µm)"]
                .into_iter()
                .map(String::from)
                .chain(headings)
            {
                ui.label(egui::RichText::new(h).strong());
            }
            ui.end_row();
            for i in 0..LEGS {
                let leg = ui.label((i + 1).to_string());
                let mut b = a.model.backlash_mm[i] * 1e3;
                if ui
                    .add(
                        egui::DragValue::new(&mut b)
                            .range(0.0..=1000.0)
                            .speed(0.05)
                            .max_decimals(3),
                    )
                    .labelled_by(leg.id)
                    .on_hover_text(format!("Ball-screw backlash of leg {} (µm)", i + 1))
                    .changed()
                {
                    a.model.backlash_mm[i] = b * 1e-3;
                }
                let mut u = a.model.joint_clearance_mm[i] * 1e3;
                if ui
                    .add(
                        egui::DragValue::new(&mut u)
                            .range(0.0..=1000.0)
                            .speed(0.05)
                            .max_decimals(3),
                    )
                    .labelled_by(leg.id)
                    .on_hover_text(format!("Clearance of one joint of leg {} (µm)", i + 1))
                    .changed()
                {
                    a.model.joint_clearance_mm[i] = u * 1e-3;
                }
                match legs.and_then(|t| t.rows.get(i)) {
                    Some(row) => {
                        for cell in &row.cells {
                            ui.monospace(cell.text());
                        }
                    }
                    // No J⁻¹ here: the model's δ still, the rest unknown.
                    None => {
                        ui.monospace(analyses::leg_clearance(a.model.leg_clearance()[i]).text());
                        ui.label("–");
                        ui.label("–");
                    }
                }
                ui.end_row();
            }
        });
}

/// The Monte Carlo draw: its size, its job, and its histograms per axis.
fn monte_carlo(
    ui: &mut egui::Ui,
    a: &mut AnalysisState,
    robot: &Robot,
    jog: &Pose,
    wake: impl Fn() + Send + Sync + 'static,
) {
    ui.horizontal(|ui| {
        let samples = ui.label("Monte Carlo samples");
        ui.add(
            egui::DragValue::new(&mut a.mc_samples)
                .range(1000..=5_000_000)
                .speed(1000),
        )
        .labelled_by(samples.id);
        if a.mc_job.is_none() && ui.button("Run").clicked() {
            a.start_monte_carlo(robot, *jog, wake);
        }
    });
    if let Some(j) = &a.mc_job
        && progress_row(ui, None, j.what.clone(), "Cancel Monte Carlo")
    {
        j.cancel();
    }
    if let Some((pose, mc)) = &a.monte_carlo {
        let here = (pose.to_vector() - jog.to_vector()).norm() < 1e-9;
        // The bounds to compare with are the worst case per axis just above.
        ui.label(if here {
            mc.text()
        } else {
            format!("{} (at an earlier jog pose)", mc.text())
        });
        let colors = [
            egui::Color32::from_rgba_unmultiplied(230, 90, 80, 160),
            egui::Color32::from_rgba_unmultiplied(100, 200, 100, 160),
            egui::Color32::from_rgba_unmultiplied(90, 140, 240, 160),
        ];
        Plot::new("mc-hist")
            .height(110.0)
            .legend(Legend::default())
            .allow_scroll(false)
            .x_axis_label("platform error (µm)")
            .show_y(false)
            .show(ui, |p| {
                for (k, name) in ["δx", "δy", "δz"].into_iter().enumerate() {
                    let bars = histogram(mc.samples.iter().map(|s| s[k] * 1e3), 41);
                    p.bar_chart(BarChart::new(name, bars).color(colors[k]));
                }
            });
    }
}

/// A paper figure in µm as the paper writes it (3, 3.45), free of binary fractions' tails.
fn micrometres(mm: f64) -> String {
    crate::present::units::significant(mm * 1e3, 3)
}
