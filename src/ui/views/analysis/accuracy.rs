//! The Analysis tab's accuracy section (ISO 9283 pose accuracy): a measurement of commanded
//! targets, as `hexcal measure` writes for a plan of target poses after deploying a
//! calibration; its table and summary as `hexcal accuracy` prints them, and AP per target as
//! bars, beside an earlier measurement of the same targets (before deploying) when one is
//! loaded to compare with.

use eframe::egui;
use egui_plot::{Bar, BarChart, Legend, Plot};

use crate::analysis::accuracy::Accuracy;
use crate::present::analyses;
use crate::ui::colors::CAUTION;
use crate::ui::request::{Dialog, Request};
use crate::ui::state::analysis::AnalysisState;

use super::widgets::table_grid;
use crate::present::LOG_BELOW;
use crate::ui::views::charts::{decade_axis, id_axis};

const NOW: egui::Color32 = egui::Color32::from_rgb(110, 200, 120);
const EARLIER: egui::Color32 = egui::Color32::from_rgb(150, 150, 160);

pub(super) fn section(ui: &mut egui::Ui, a: &mut AnalysisState, requests: &mut Vec<Request>) {
    ui.horizontal(|ui| {
        if ui
            .button("Import measurement…")
            .on_hover_text(
                "A measurement CSV of commanded targets (cmd_x … cmd_gamma), as Measure writes for a plan of target poses",
            )
            .clicked()
        {
            requests.push(Request::Dialog(Dialog::ImportAccuracy));
        }
        if a.accuracy.is_some()
            && ui
                .button("Compare with earlier…")
                .on_hover_text("The same targets measured before (before deploying the calibration)")
                .clicked()
        {
            requests.push(Request::Dialog(Dialog::ImportAccuracyEarlier));
        }
    });
    let Some(set) = &a.accuracy else {
        ui.label("No accuracy measurement yet: measure a plan of target poses, then import it.");
        return;
    };
    ui.small(format!("from {}", set.name));
    for w in &set.warnings {
        ui.colored_label(CAUTION, w);
    }
    ui.label(analyses::accuracy_summary(&set.result));
    let earlier = a.accuracy_earlier.as_ref();
    if let Some(e) = earlier {
        ui.label(
            egui::RichText::new(format!(
                "earlier ({}): {}",
                e.name,
                analyses::accuracy_summary(&e.result)
            ))
            .color(EARLIER),
        );
    }
    let table = analyses::accuracy(&set.result).only(&analyses::ACCURACY_FIGURES);
    table_grid(ui, "accuracy-table", &table);
    ap_chart(ui, &set.result, earlier.map(|e| &e.result));
}

/// AP per target, in the unit of the larger of the two measurements; an earlier measurement's
/// bar stands beside the target it shares (the same commanded pose). On a log axis when one
/// measurement is below a tenth of the other (before and after deploying), as the per-pose
/// charts are, so that both read.
fn ap_chart(ui: &mut egui::Ui, now: &Accuracy, earlier: Option<&Accuracy>) {
    let (unit, _) = earlier
        .map(analyses::accuracy_length)
        .into_iter()
        .chain([analyses::accuracy_length(now)])
        .min_by(|x, y| x.0.scale.total_cmp(&y.0.scale))
        .unwrap_or(analyses::accuracy_length(now));
    let worst = |a: &Accuracy| a.worst_ap_mm * unit.scale;
    let log = earlier.is_some_and(|e| {
        let (a, b) = (worst(e), worst(now));
        a.min(b) > 0.0 && a.min(b) < LOG_BELOW * a.max(b)
    });
    let floor = [Some(now), earlier]
        .into_iter()
        .flatten()
        .flat_map(|a| a.poses.iter().map(|p| p.ap_mm * unit.scale))
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min)
        .log10()
        .floor();
    let height = |v: f64| {
        if log {
            (v.max(1e-300).log10() - floor, floor)
        } else {
            (v, 0.0)
        }
    };
    let bars = |acc: &Accuracy, shift: f64| -> Vec<Bar> {
        now.poses
            .iter()
            .enumerate()
            .filter_map(|(i, target)| {
                acc.poses
                    .iter()
                    .find(|p| p.commanded == target.commanded)
                    .map(|p| {
                        let (h, base) = height(p.ap_mm * unit.scale);
                        Bar::new(i as f64 + shift, h)
                            .base_offset(base)
                            .width(0.4)
                            .name(target.pose.to_string())
                    })
            })
            .collect()
    };
    let names: Vec<String> = now.poses.iter().map(|p| p.pose.to_string()).collect();
    ui.small(format!(
        "AP per target ({}{})",
        unit.symbol,
        if log { ", log scale" } else { "" }
    ));
    let mut plot = Plot::new("accuracy-ap")
        .height(140.0)
        .allow_scroll(false)
        .allow_drag(false)
        .legend(Legend::default())
        .y_axis_label(unit.symbol)
        .x_axis_formatter(id_axis(names));
    if log {
        plot = plot.y_axis_formatter(decade_axis);
    }
    plot.show(ui, |p| {
        if let Some(e) = earlier {
            p.bar_chart(BarChart::new("earlier", bars(e, -0.2)).color(EARLIER));
            p.bar_chart(BarChart::new("now", bars(now, 0.2)).color(NOW));
        } else {
            p.bar_chart(BarChart::new("AP", bars(now, 0.0)).color(NOW));
        }
    });
}
