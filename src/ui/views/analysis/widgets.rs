//! What the Analysis tab's sections share: a job's row (its progress bar, or a spinner when it
//! has no fraction, and its cancel button), a table as a grid and the bars of a histogram.

use eframe::egui;
use egui_plot::Bar;

use crate::present::Table;

/// A table as a striped grid: the headings with their units, the label, then the cells as
/// numbers.
pub(super) fn table_grid(ui: &mut egui::Ui, id: &str, t: &Table) {
    egui::Grid::new(id)
        .striped(true)
        .num_columns(t.columns.len())
        .show(ui, |ui| {
            for c in &t.columns {
                ui.label(egui::RichText::new(c.heading()).strong());
            }
            ui.end_row();
            for r in &t.rows {
                ui.label(r.label.as_str());
                for cell in &r.cells {
                    ui.monospace(cell.text());
                }
                ui.end_row();
            }
        });
}

pub(super) fn progress_row(
    ui: &mut egui::Ui,
    fraction: Option<f32>,
    text: String,
    cancel_label: &str,
) -> bool {
    let mut cancel = false;
    ui.horizontal(|ui| {
        match fraction {
            Some(f) => {
                ui.add(egui::ProgressBar::new(f).desired_width(160.0).text(text));
            }
            None => {
                crate::ui::views::busy::spinner(ui);
                ui.label(text);
            }
        }
        cancel = ui.button(cancel_label).clicked();
    });
    cancel
}

/// Bars of a histogram of `values` over `bins` equal bins.
pub(super) fn histogram(values: impl Iterator<Item = f64> + Clone, bins: usize) -> Vec<Bar> {
    let (lo, hi) = values
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) || bins == 0 {
        return Vec::new();
    }
    let width = ((hi - lo) / bins as f64).max(1e-12);
    let mut counts = vec![0usize; bins];
    for v in values {
        let i = (((v - lo) / width) as usize).min(bins - 1);
        counts[i] += 1;
    }
    counts
        .iter()
        .enumerate()
        .map(|(i, c)| Bar::new(lo + (i as f64 + 0.5) * width, *c as f64).width(width))
        .collect()
}
