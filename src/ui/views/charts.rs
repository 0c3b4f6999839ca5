//! The bottom panel's charts: position error per pose before and after, the singular
//! values and the cost per iteration. When the poses outnumber the pixels, each bar is the
//! worst of a run of consecutive poses, so 100,000 poses draw as a few hundred bars.

use eframe::egui;
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints};

use crate::calib::PoseError;

use super::super::colors::{AFTER, BEFORE, OUTLIER};
use super::super::state::Document;

/// The per-pose values grouped into at most `max_bars` bars, each the largest of its
/// group: (first index, last index, value).
pub fn aggregate(values: &[f64], max_bars: usize) -> Vec<(usize, usize, f64)> {
    let n = values.len();
    if n == 0 {
        return Vec::new();
    }
    let per = n.div_ceil(max_bars.max(1));
    values
        .chunks(per)
        .enumerate()
        .map(|(k, c)| {
            let first = k * per;
            (
                first,
                first + c.len() - 1,
                c.iter().copied().fold(0.0, f64::max),
            )
        })
        .collect()
}

fn bars(
    errors: &[PoseError],
    max_bars: usize,
    offset: f64,
    outlier: &dyn Fn(&PoseError) -> bool,
) -> (Vec<Bar>, usize) {
    let values: Vec<f64> = errors.iter().map(|e| e.position_mm * 1e3).collect();
    let groups = aggregate(&values, max_bars);
    let per = groups.first().map_or(1, |g| g.1 - g.0 + 1);
    let bars = groups
        .iter()
        .enumerate()
        .map(|(k, &(first, last, v))| {
            let name = if first == last {
                errors[first].id.to_string()
            } else {
                format!("{} … {}", errors[first].id, errors[last].id)
            };
            let bar = Bar::new(k as f64 + offset, v).width(0.34).name(name);
            // A group holding an outlier takes its colour: the bar to look at first.
            if errors[first..=last].iter().any(outlier) {
                bar.fill(OUTLIER)
            } else {
                bar
            }
        })
        .collect();
    (bars, per)
}

pub fn charts(ui: &mut egui::Ui, doc: &Document) {
    let Some(f) = doc.calibration_fitted() else {
        ui.label("Import measurements to see per-pose errors.");
        return;
    };
    let result = doc.result.as_ref();
    let width = ui.available_width();
    // The panel takes its size from its content: hold the content at the panel's size and
    // the plots inside it, or the panel creeps a few pixels every frame.
    ui.set_min_height(ui.available_height());
    let label_h = ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y;
    let plot_h = (ui.available_height() - label_h - 6.0).max(80.0);
    ui.horizontal(|ui| {
        let w = if result.is_some() { width * 0.5 } else { width };
        ui.vertical(|ui| {
            ui.set_width(w - 8.0);
            // Two bars a group need at least 6 px to read.
            let max_bars = ((w / 6.0) as usize).max(10);
            let before = result.map_or(&f.before, |r| &r.calibration.before);
            let outlier = |e: &PoseError| {
                result.is_some_and(|r| r.identification.outliers.iter().any(|o| o.id == e.id))
            };
            let (before_bars, per) = bars(before, max_bars, -0.18, &|_| false);
            let after_bars = result
                .map(|r| bars(&r.calibration.after, max_bars, 0.18, &outlier).0)
                .unwrap_or_default();
            let any_outlier = result.is_some_and(|r| !r.identification.outliers.is_empty());
            // One line, cut to the chart's width: a label that wraps or widens the panel
            // changes the 3D view's size, and with it redraws everything, every frame.
            let mut title = if per > 1 {
                format!("Position error per pose (µm), each bar the worst of {per} poses")
            } else {
                "Position error per pose (µm)".to_string()
            };
            if any_outlier {
                title.push_str("; outliers in magenta");
            }
            ui.add(egui::Label::new(title).truncate());
            let ids: Vec<String> = before
                .iter()
                .step_by(per)
                .map(|e| e.id.to_string())
                .collect();
            Plot::new("per-pose")
                .height(plot_h)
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
                    plot.bar_chart(BarChart::new("before", before_bars).color(BEFORE));
                    if !after_bars.is_empty() {
                        plot.bar_chart(BarChart::new("after", after_bars).color(AFTER));
                    }
                });
        });
        let Some(r) = result else { return };
        let id = &r.identification;
        let side = width * 0.25 - 8.0;
        let singular = id
            .singular_values
            .iter()
            .enumerate()
            .map(|(k, s)| [k as f64 + 1.0, s.max(1e-300).log10()]);
        let cost = id
            .cost_history
            .iter()
            .enumerate()
            .map(|(k, c)| [k as f64, c.max(1e-300).log10()]);
        log_plot(
            ui,
            ("Singular values (log₁₀)", "singular", "index", "σ"),
            singular.collect(),
            egui::Color32::from_rgb(150, 200, 120),
            (side, plot_h),
        );
        log_plot(
            ui,
            ("Cost per iteration (log₁₀)", "cost", "iteration", "cost"),
            cost.collect(),
            egui::Color32::from_rgb(220, 120, 200),
            (side, plot_h),
        );
    });
}

/// A titled line plot of already-logarithmic values: (title, id, x label, line name).
fn log_plot(
    ui: &mut egui::Ui,
    (title, id, x_label, name): (&str, &str, &str, &str),
    points: PlotPoints,
    color: egui::Color32,
    (width, height): (f32, f32),
) {
    ui.vertical(|ui| {
        ui.set_width(width);
        ui.label(title);
        Plot::new(id)
            .height(height)
            .allow_scroll(false)
            .x_axis_label(x_label)
            .show(ui, |plot| {
                plot.line(Line::new(name, points).color(color));
            });
    });
}

#[cfg(test)]
mod tests {
    use super::aggregate;

    #[test]
    fn aggregation_keeps_the_worst_of_each_group() {
        let v: Vec<f64> = (0..1000).map(|i| (i % 97) as f64).collect();
        let g = aggregate(&v, 100);
        assert_eq!(g.len(), 100);
        assert_eq!(g[0], (0, 9, 9.0));
        let worst = v.iter().copied().fold(0.0, f64::max);
        assert_eq!(g.iter().map(|x| x.2).fold(0.0, f64::max), worst);
        assert_eq!(aggregate(&v[..5], 100).len(), 5);
        assert!(aggregate(&[], 10).is_empty());
    }
}
