//! The Identify tab's results, laid out from the run's presentation (`present`), as the
//! command line's summary and the report lay out theirs: the status line, before / after /
//! validation / cross-validated with the source of each figure named beside it, a warning
//! when the validation set gets worse, rank and conditioning, the model, the gauge, what the
//! data could not determine, the model hint, the outliers, held-out errors, notes, the model
//! choice, and the parameter tables with their σ and units.

use eframe::egui;

use crate::calib::MODEL_CHECK_STARTED;
use crate::present::Table;

use super::super::super::colors::{CAUTION, OUTLIER, WARN};
use super::super::super::request::Request;
use super::super::super::state::Workbench;
use super::super::super::state::settings::IdentifySettings;
use super::super::super::state::shown::{ShownChoice, ShownRun};

/// The results of the last run, or a line saying there are none yet; drawn from what
/// `wb.shown` made when the run arrived.
pub fn results(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    wb.shown.refresh(&wb.doc);
    let Some(run) = wb.shown.run() else {
        ui.label("No results yet.");
        return;
    };
    summary(ui, run);
    model_hint(ui, wb, requests);
    // The details borrow what is shown while a button may change the settings.
    let (shown, settings) = (&wb.shown, &mut wb.settings);
    if let Some(run) = shown.run() {
        details(ui, run, settings, requests);
    }
}

/// How the fit went and what it says of the model, above the tables.
fn summary(ui: &mut egui::Ui, p: &ShownRun) {
    ui.label(p.status_line.as_str());
    errors_table(ui, p);
    if let Some(w) = &p.validation_warning {
        ui.colored_label(WARN, w);
    }
    ui.label(p.rank_line.as_str());
    if let Some(m) = &p.model_line {
        ui.small(m);
    }
    if let Some(g) = &p.gauge {
        ui.small(g);
    }
    if let Some(b) = p.registered_before {
        ui.small(b);
    }
    for line in &p.undetermined {
        ui.colored_label(CAUTION, line);
    }
}

/// The outliers, the held-out errors, the notes, the model choice and the parameters.
fn details(
    ui: &mut egui::Ui,
    p: &ShownRun,
    settings: &mut IdentifySettings,
    requests: &mut Vec<Request>,
) {
    outliers(ui, p, settings, requests);
    if let Some(cv) = &p.cross_validation_line {
        ui.label(cv);
    }
    for n in &p.notes {
        ui.small(n);
    }
    if let Some(choice) = &p.choice {
        ui.separator();
        model_choice(ui, choice);
    }
    ui.separator();
    // The parts a real machine needs come first: they are what the user chose to fit.
    if let Some(t) = &p.extra_parameters {
        ui.label(egui::RichText::new("Legs, frames and tool").strong());
        extra_parameter_table(ui, t);
    }
    ui.label(egui::RichText::new("Parameters").strong());
    egui::ScrollArea::vertical()
        .id_salt("params")
        .max_height(320.0)
        .show(ui, |ui| grid(ui, "param-table", &p.parameters, false));
}

/// A table in a striped grid: the headings with their units, the label and the cells.
/// `short` takes the columns' short names, for a table beside others in the side panel.
fn grid(ui: &mut egui::Ui, id: &str, t: &Table, short: bool) {
    egui::Grid::new(id)
        .striped(true)
        .num_columns(t.columns.len())
        .show(ui, |ui| {
            for c in &t.columns {
                ui.strong(if short {
                    c.short_heading()
                } else {
                    c.heading()
                });
            }
            ui.end_row();
            for r in &t.rows {
                let label = ui.label(r.label.as_str());
                if let Some(d) = &r.detail {
                    label.on_hover_text(d.as_str());
                }
                for c in &r.cells {
                    ui.monospace(c.text());
                }
                ui.end_row();
            }
        });
}

/// Before / after on the calibration set and the validation set, each with its source.
fn errors_table(ui: &mut egui::Ui, p: &ShownRun) {
    grid(ui, "results", &p.errors, true);
    // Whose figures these are: a validation set from another machine looks like a bad
    // calibration unless its source is in sight.
    for s in &p.sources {
        ui.small(s.sentence.as_str())
            .on_hover_text(s.source.as_str());
    }
}

/// When the comparison run after a plain identification chose other parts: one line on it
/// and a button to identify with them.
fn model_hint(ui: &mut egui::Ui, wb: &mut Workbench, requests: &mut Vec<Request>) {
    if wb.model_check.is_some() {
        ui.horizontal(|ui| {
            crate::ui::views::busy::spinner(ui);
            ui.small(format!("{MODEL_CHECK_STARTED}…"));
        });
        return;
    }
    let Some(choice) = &wb.model_hint else { return };
    ui.colored_label(CAUTION, choice.hint());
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

/// The poses the noise model cannot explain, and what to do about them: with most of them
/// beyond it, the noise the residuals show and a button to identify with it; else the worst
/// of them.
fn outliers(
    ui: &mut egui::Ui,
    p: &ShownRun,
    settings: &mut IdentifySettings,
    requests: &mut Vec<Request>,
) {
    let Some(line) = &p.outliers_line else {
        return;
    };
    if p.noise_too_small {
        ui.colored_label(CAUTION, line);
        let suggested = &p.suggested_noise;
        if ui
            .button(format!("Use {} and identify again", suggested.with_unit()))
            .clicked()
        {
            settings.position_noise_mm = suggested.value;
            requests.push(Request::Identify);
        }
        return;
    }
    ui.colored_label(OUTLIER, line);
    if let Some(t) = &p.worst_outliers {
        grid(ui, "outliers", t, true);
    }
}

/// How `--model auto` chose the parts: the sentence, the candidates' table with the chosen
/// row marked, and their cross-validated rms as bars (± one standard error).
fn model_choice(ui: &mut egui::Ui, choice: &ShownChoice) {
    ui.label(egui::RichText::new("Model choice").strong());
    ui.label(choice.sentence.as_str());
    let table = &choice.table;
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
    let bars: Vec<egui_plot::Bar> = choice
        .scores
        .iter()
        .map(|s| {
            egui_plot::Bar::new(s.index as f64, s.rms)
                .width(0.6)
                .name(s.name.as_str())
                .fill(if s.index == choice.chosen {
                    CHOSEN
                } else {
                    egui::Color32::GRAY
                })
        })
        .collect();
    // One short line per candidate: a plot line cannot be broken by NaN.
    let whiskers: Vec<[[f64; 2]; 2]> = choice
        .scores
        .iter()
        .map(|s| {
            let (i, m, e) = (s.index as f64, s.rms, s.standard_error);
            [[i, m - e], [i, m + e]]
        })
        .collect();
    let names = choice.names.clone();
    egui_plot::Plot::new("model-choice-bars")
        .height(140.0)
        .allow_scroll(false)
        .allow_drag(false)
        .allow_zoom(false)
        .y_axis_label(format!("cross-validated rms ({})", choice.unit))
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

/// The parameters beyond the paper's 42, each cell with its unit (their units differ by
/// row); a leg scale the data put beyond 3σ of nominal in the caution colour.
fn extra_parameter_table(ui: &mut egui::Ui, t: &Table) {
    egui::Grid::new("extra-param-table")
        .striped(true)
        .num_columns(t.columns.len())
        .show(ui, |ui| {
            for c in &t.columns {
                ui.strong(c.heading());
            }
            ui.end_row();
            for r in &t.rows {
                ui.label(r.label.as_str());
                for (k, c) in r.cells.iter().enumerate() {
                    let text = egui::RichText::new(c.with_unit()).monospace();
                    // The identified value is what is off.
                    ui.label(if r.flagged && k == 1 {
                        text.color(CAUTION)
                    } else {
                        text
                    });
                }
                ui.end_row();
            }
        });
}
