//! The Analysis tab's repeatability section (ISO 9283): the points file, its figures and the
//! per-axis histograms of the deviations from the barycentre.

use eframe::egui;
use egui_plot::{BarChart, Plot};

use crate::analysis::repeatability::shrink_ratio;
use crate::model::LEGS;
use crate::present::analyses;
use crate::ui::request::{Dialog, Request};
use crate::ui::state::analysis::{AnalysisState, DEMO_POINTS, DEMO_POINTS_NAME};

use super::widgets::histogram;

pub(super) fn section(ui: &mut egui::Ui, a: &mut AnalysisState, requests: &mut Vec<Request>) {
    ui.horizontal(|ui| {
        if ui
            .button("Import points…")
            .on_hover_text("Points CSV: cycle,x,y,z (mm), optional pose")
            .clicked()
        {
            requests.push(Request::Dialog(Dialog::ImportPoints));
        }
        if ui
            .button("Demo run")
            .on_hover_text("475 simulated cycles at three poses, from the clearance model")
            .clicked()
            && let Err(e) = a.load_points_text(DEMO_POINTS, DEMO_POINTS_NAME.into())
        {
            eprintln!("error: {e}");
        }
    });
    let Some(set) = &a.repeatability else {
        ui.label("No points yet: import a points CSV or load the demo run.");
        return;
    };
    ui.small(format!("from {}", set.name));
    let mut select = None;
    let table = analyses::repeatability(&set.results).only(&["n", "RP", "3σ x", "3σ y", "3σ z"]);
    egui::Grid::new("rep-table")
        .striped(true)
        .num_columns(table.columns.len())
        .show(ui, |ui| {
            for c in &table.columns {
                ui.label(egui::RichText::new(c.heading()).strong());
            }
            ui.end_row();
            for (j, r) in table.rows.iter().enumerate() {
                if ui
                    .selectable_label(a.selected == j, r.label.as_str())
                    .clicked()
                {
                    select = Some(j);
                }
                for (k, cell) in r.cells.iter().enumerate() {
                    // The count reads as a label, the figures as numbers.
                    if k == 0 {
                        ui.label(cell.text());
                    } else {
                        ui.monospace(cell.text());
                    }
                }
                ui.end_row();
            }
        });
    if let Some(j) = select {
        a.selected = j;
    }
    let Some(r) = set.results.get(a.selected) else {
        return;
    };
    let delta = a.model.leg_clearance();
    if let Some(ratio) = shrink_ratio(r.rp_mm, &delta) {
        // The figures as the tables above show them.
        ui.label(format!(
            "RP {} against the mean leg clearance δ {}: ratio {:.2} ({})",
            analyses::repeatability_figure(r.rp_mm).with_unit(),
            analyses::leg_clearance(delta.iter().sum::<f64>() / LEGS as f64).with_unit(),
            ratio,
            if ratio < 1.0 {
                "the structure shrinks the legs' error"
            } else {
                "larger than one leg's band"
            }
        ));
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut a.show_cloud, "Cloud in 3D");
        ui.label("×");
        ui.add(
            egui::DragValue::new(&mut a.cloud_magnification)
                .range(1.0..=100_000.0)
                .speed(10.0),
        )
        .on_hover_text("Magnification of the deviations from the barycentre");
    });
    // Per-axis histograms of the deviations (µm).
    let w = (ui.available_width() / 3.0 - 6.0).max(60.0);
    ui.horizontal(|ui| {
        for (k, (axis, color)) in [
            ("x", egui::Color32::from_rgb(230, 90, 80)),
            ("y", egui::Color32::from_rgb(100, 200, 100)),
            ("z", egui::Color32::from_rgb(90, 140, 240)),
        ]
        .into_iter()
        .enumerate()
        {
            ui.vertical(|ui| {
                ui.set_width(w);
                ui.small(format!("δ{axis} (µm)"));
                let bars = histogram(r.deviations.iter().map(|d| d[k] * 1e3), 21);
                Plot::new(("rep-hist", k))
                    .height(90.0)
                    .allow_scroll(false)
                    .allow_drag(false)
                    .show_y(false)
                    .show(ui, |p| p.bar_chart(BarChart::new(axis, bars).color(color)));
            });
        }
    });
}
