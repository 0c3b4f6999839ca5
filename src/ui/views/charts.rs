//! The bottom panel's charts, the series of the run's presentation: position error per
//! pose before, after and held out, the singular values and the cost per iteration. When the poses outnumber the pixels, each bar is the
//! worst of a run of consecutive poses, so 100,000 poses draw as a few hundred bars.

use eframe::egui;
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoints};

use crate::present::{Curve, SeriesKind};

use super::super::colors::{AFTER, BEFORE, HELD_OUT, OUTLIER};
use super::super::state::Document;
use super::super::state::shown::{Shown, ShownFigure, ShownSeries};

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

/// One series' bars, `offset` from each group's place, `width` wide, in the figure's unit
/// (on log₁₀ from its floor when the figure is logarithmic); a group holding a pose that
/// the series marks as an outlier takes the outlier colour.
fn bars(
    figure: &ShownFigure,
    series: &ShownSeries,
    max_bars: usize,
    (offset, width): (f64, f64),
) -> (Vec<Bar>, usize) {
    let floor = figure.log_floor;
    let groups = aggregate(&series.values, max_bars);
    let per = groups.first().map_or(1, |g| g.1 - g.0 + 1);
    let bars = groups
        .iter()
        .enumerate()
        .map(|(k, &(first, last, v))| {
            let name = if first == last {
                series.ids[first].clone()
            } else {
                format!("{} … {}", series.ids[first], series.ids[last])
            };
            let bar = if figure.log {
                // egui_plot has no logarithmic axis: the bar spans log₁₀ from the floor.
                Bar::new(k as f64 + offset, v.max(1e-300).log10() - floor).base_offset(floor)
            } else {
                Bar::new(k as f64 + offset, v)
            }
            .width(width)
            .name(name);
            // A group holding an outlier takes its colour: the bar to look at first.
            if series.outlier[first..=last].iter().any(|o| *o) {
                bar.fill(OUTLIER)
            } else {
                bar
            }
        })
        .collect();
    (bars, per)
}

fn colour(kind: SeriesKind) -> egui::Color32 {
    match kind {
        SeriesKind::Before => BEFORE,
        SeriesKind::After => AFTER,
        SeriesKind::HeldOut => HELD_OUT,
    }
}

/// The per-pose figure, the singular values and the cost, as the run's presentation gives
/// them (the report draws the same series); before identification, the nominal errors.
/// Drawn from `shown`, made again only when the document changes.
pub fn charts(ui: &mut egui::Ui, doc: &Document, shown: &mut Shown) {
    shown.refresh(doc);
    let Some(figure) = shown.figure() else {
        ui.label("Import measurements to see per-pose errors.");
        return;
    };
    let run = shown.run();
    let width = ui.available_width();
    // The panel takes its size from its content: hold the content at the panel's size and
    // the plots inside it, or the panel creeps a few pixels every frame.
    ui.set_min_height(ui.available_height());
    let label_h = ui.text_style_height(&egui::TextStyle::Body) + ui.spacing().item_spacing.y;
    let plot_h = (ui.available_height() - label_h - 6.0).max(80.0);
    ui.horizontal(|ui| {
        let w = if run.is_some() { width * 0.5 } else { width };
        ui.vertical(|ui| {
            ui.set_width(w - 8.0);
            // Each series' bars of a group need at least 3 px to read.
            let n = figure.series.len().max(1);
            let max_bars = ((w / (3.0 * n as f32)) as usize).max(10);
            // The series side by side in each group's 0.7 of the axis.
            let width = 0.7 / n as f64;
            let mut per = 1;
            let mut charts = Vec::new();
            for (i, s) in figure.series.iter().enumerate() {
                let offset = (i as f64 - (n as f64 - 1.0) / 2.0) * width;
                let (b, p) = bars(figure, s, max_bars, (offset, width * 0.95));
                per = p;
                charts.push(BarChart::new(s.kind.name(), b).color(colour(s.kind)));
            }
            // One line, cut to the chart's width: a label that wraps or widens the panel
            // changes the 3D view's size, and with it redraws everything, every frame.
            let unit = figure.unit.symbol;
            let mut title = if per > 1 {
                format!(
                    "{} ({unit}), each bar the worst of {per} poses",
                    figure.title
                )
            } else {
                format!("{} ({unit})", figure.title)
            };
            if figure.log {
                title.push_str(", log scale");
            }
            if figure.outliers {
                title.push_str("; outliers in magenta");
            }
            ui.add(egui::Label::new(title).truncate());
            let ids: Vec<String> = figure.axis_ids.iter().step_by(per).cloned().collect();
            let mut plot = Plot::new("per-pose")
                .height(plot_h)
                .legend(Legend::default())
                .allow_scroll(false)
                .y_axis_label(unit)
                .x_axis_formatter(id_axis(ids));
            if figure.log {
                plot = plot.y_axis_formatter(decade_axis);
            }
            plot.show(ui, |plot| {
                for c in charts {
                    plot.bar_chart(c);
                }
            });
        });
        let Some(r) = run else { return };
        let side = width * 0.25 - 8.0;
        for (id, curve, color) in [
            (
                "singular",
                &r.singular_values,
                egui::Color32::from_rgb(150, 200, 120),
            ),
            ("cost", &r.cost, egui::Color32::from_rgb(220, 120, 200)),
        ] {
            log_plot(ui, id, curve, color, (side, plot_h));
        }
    });
}

/// A titled line plot of a curve, on log₁₀ of its values when it spans decades (egui_plot
/// has no logarithmic axis).
fn log_plot(
    ui: &mut egui::Ui,
    id: &str,
    curve: &Curve,
    color: egui::Color32,
    (width, height): (f32, f32),
) {
    let points: PlotPoints = curve
        .points
        .iter()
        .map(|&(x, y)| [x, if curve.log { y.max(1e-300).log10() } else { y }])
        .collect();
    let title = if curve.log {
        format!("{} (log₁₀)", curve.title)
    } else {
        curve.title.to_string()
    };
    ui.vertical(|ui| {
        ui.set_width(width);
        // Cut to the width, as the per-pose title: a wrapped title would push the plot out.
        ui.add(egui::Label::new(title).truncate());
        Plot::new(id)
            .height(height)
            .allow_scroll(false)
            .x_axis_label(curve.x_label)
            .show(ui, |plot| {
                plot.line(Line::new(curve.y_label, points).color(color));
            });
    });
}

/// A y axis on log₁₀ of the values: each whole decade named by its value (`0.1`, `1`,
/// `10`), the marks between them blank.
pub(crate) fn decade_axis(mark: egui_plot::GridMark, _: &std::ops::RangeInclusive<f64>) -> String {
    let k = mark.value.round();
    if (mark.value - k).abs() > 1e-6 {
        return String::new();
    }
    crate::present::units::significant(10f64.powf(k), 1)
}

/// An x axis of bars at 0, 1, 2 …, each mark named by its pose id and the marks between
/// them left blank.
pub(crate) fn id_axis(
    ids: Vec<String>,
) -> impl Fn(egui_plot::GridMark, &std::ops::RangeInclusive<f64>) -> String {
    move |mark, _| {
        let i = mark.value.round();
        if (mark.value - i).abs() < 1e-6 && i >= 0.0 {
            ids.get(i as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    }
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
