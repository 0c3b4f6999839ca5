//! The run as the window shows it: the Identify tab's tables and sentences and the charts'
//! series, made from the run's [`Presentation`] once when the document changes (a run
//! arrives or goes, a validation set is added, the robot changes; [`Document::generation`]
//! counts each) and drawn from every frame after. Making them is what cost a frame 8–11 ms
//! once a run was on screen (docs/PERFORMANCE.md); laying out what is made here costs the
//! views no formatting. No egui: what is kept is text, tables and numbers.

use crate::calib::PoseError;
use crate::calib::choice::ChoiceTable;
use crate::present::{
    Curve, ErrorScale, Number, PoseFigure, Presentation, SeriesKind, Table, Unit,
};

use super::document::Document;

/// Where one set of figures comes from: the sentence with the file's short name, and the
/// whole source for the tooltip.
#[derive(Debug, Clone, PartialEq)]
pub struct ShownSource {
    pub sentence: String,
    pub source: String,
}

/// One candidate's cross-validated rms and its standard error, in the choice's unit.
#[derive(Debug, Clone, PartialEq)]
pub struct ShownScore {
    pub index: usize,
    pub name: String,
    pub rms: f64,
    pub standard_error: f64,
}

/// How `--model auto` chose the parts.
#[derive(Debug, Clone, PartialEq)]
pub struct ShownChoice {
    pub sentence: String,
    pub table: ChoiceTable,
    pub unit: &'static str,
    /// Every candidate's name, in order (the bars' axis).
    pub names: Vec<String>,
    /// The candidates that have scores.
    pub scores: Vec<ShownScore>,
    pub chosen: usize,
}

/// Everything the Identify tab shows of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct ShownRun {
    pub status_line: String,
    pub errors: Table,
    pub sources: Vec<ShownSource>,
    pub validation_warning: Option<String>,
    pub rank_line: String,
    pub model_line: Option<String>,
    pub gauge: Option<String>,
    pub registered_before: Option<&'static str>,
    pub undetermined: Vec<String>,
    pub outliers_line: Option<String>,
    pub noise_too_small: bool,
    pub suggested_noise: Number,
    /// The worst outliers, when there are outliers and the noise model is not the cause.
    pub worst_outliers: Option<Table>,
    pub cross_validation_line: Option<String>,
    pub notes: Vec<String>,
    pub choice: Option<ShownChoice>,
    pub extra_parameters: Option<Table>,
    pub parameters: Table,
    pub singular_values: Curve,
    pub cost: Curve,
}

/// One series of the per-pose chart: a value per pose in the figure's unit, each pose's
/// name, and whether the pose is one of the run's outliers (marked on the after series).
#[derive(Debug, Clone, PartialEq)]
pub struct ShownSeries {
    pub kind: SeriesKind,
    pub values: Vec<f64>,
    pub ids: Vec<String>,
    pub outlier: Vec<bool>,
}

/// The per-pose chart: before identification the nominal errors, after it the run's
/// calibration figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ShownFigure {
    pub title: &'static str,
    pub unit: Unit,
    pub log: bool,
    /// log₁₀ of the axis' bottom when `log`.
    pub log_floor: f64,
    pub series: Vec<ShownSeries>,
    /// The calibration set's pose ids, under the bars.
    pub axis_ids: Vec<String>,
    /// The run has outliers (the title says how they are marked).
    pub outliers: bool,
}

/// What the window shows of the document, kept for the generation it was made for.
#[derive(Debug, Clone, Default)]
pub struct Shown {
    generation: Option<u64>,
    run: Option<ShownRun>,
    figure: Option<ShownFigure>,
    error_scale: Option<ErrorScale>,
}

impl Shown {
    /// Makes the tables, sentences and series again when `doc` changed since they were
    /// made; else nothing.
    pub fn refresh(&mut self, doc: &Document) {
        if self.generation == Some(doc.generation) {
            return;
        }
        self.generation = Some(doc.generation);
        self.error_scale = Some(doc.error_scale());
        let p = doc
            .result
            .as_ref()
            .zip(doc.robot())
            .map(|(r, nominal)| Presentation::new(r, nominal));
        self.run = p.as_ref().map(shown_run);
        self.figure = doc.calibration_fitted().map(|f| {
            let figure =
                p.map_or_else(|| PoseFigure::before(&f.before), |p| p.calibration_figure());
            let outliers = p.map(|p| &p.id().outliers);
            shown_figure(&figure, &f.before, outliers.map(Vec::as_slice))
        });
    }

    /// The run's tables and sentences, once identified (after [`Shown::refresh`]).
    pub fn run(&self) -> Option<&ShownRun> {
        self.run.as_ref()
    }

    /// The unit and digits of the document's errors ([`Document::error_scale`]), for the
    /// pose table and the 3D view's box (after [`Shown::refresh`]; before it, the document's
    /// own, made now).
    pub fn error_scale(&self, doc: &Document) -> ErrorScale {
        self.error_scale.unwrap_or_else(|| doc.error_scale())
    }

    /// The per-pose chart, when the calibration set fits (after [`Shown::refresh`]).
    pub fn figure(&self) -> Option<&ShownFigure> {
        self.figure.as_ref()
    }
}

/// The file name of a source, for a narrow column (the whole path is in the tooltip).
fn short_name(source: &str) -> &str {
    source
        .rsplit(['/', '\\'])
        .next()
        .filter(|s| !s.is_empty())
        .unwrap_or(source)
}

fn shown_run(p: &Presentation<'_>) -> ShownRun {
    let outliers_line = p.outliers_line();
    let noise_too_small = p.noise_too_small();
    ShownRun {
        status_line: p.status_line(),
        errors: p.errors(),
        sources: p
            .sources()
            .iter()
            .map(|s| ShownSource {
                sentence: s.sentence(short_name(s.source)),
                source: s.source.to_string(),
            })
            .collect(),
        validation_warning: p.validation_warning(),
        rank_line: p.rank_line(),
        model_line: p.model_line(),
        gauge: p.gauge().map(|g| g.sentence()),
        registered_before: p.registered_before().map(|b| b.line),
        undetermined: p.undetermined_lines(),
        worst_outliers: (outliers_line.is_some() && !noise_too_small).then(|| p.worst_outliers()),
        outliers_line,
        noise_too_small,
        suggested_noise: p.suggested_noise(),
        cross_validation_line: p.cross_validation_line(),
        notes: p.notes().into_iter().map(str::to_string).collect(),
        choice: p.run.model_choice.as_ref().map(|choice| {
            let (scale, unit) = choice.display_unit();
            ShownChoice {
                sentence: choice.sentence(),
                table: choice.table(),
                unit,
                names: choice.candidates.iter().map(|c| c.name()).collect(),
                scores: choice
                    .candidates
                    .iter()
                    .enumerate()
                    .filter_map(|(index, c)| {
                        let s = c.scores()?;
                        Some(ShownScore {
                            index,
                            name: c.name(),
                            rms: s.cv_rms_position_mm * scale,
                            standard_error: s.cv_standard_error_mm * scale,
                        })
                    })
                    .collect(),
                chosen: choice.chosen,
            }
        }),
        extra_parameters: p.extra_parameters(),
        parameters: p.parameters(),
        singular_values: p.singular_values(),
        cost: p.cost(),
    }
}

fn shown_figure(
    figure: &PoseFigure<'_>,
    axis: &[PoseError],
    outliers: Option<&[crate::calib::Outlier]>,
) -> ShownFigure {
    let outliers = outliers.unwrap_or_default();
    // Only the calibrated model's outliers are marked, on its own bars.
    let marked: std::collections::HashSet<String> =
        outliers.iter().map(|o| o.id.to_string()).collect();
    ShownFigure {
        title: figure.title,
        unit: figure.unit,
        log: figure.log,
        log_floor: if figure.log { figure.log_floor() } else { 0.0 },
        series: figure
            .series
            .iter()
            .map(|s| {
                let ids: Vec<String> = s.errors.iter().map(|e| e.id.to_string()).collect();
                let outlier = ids
                    .iter()
                    .map(|id| s.kind == SeriesKind::After && marked.contains(id))
                    .collect();
                ShownSeries {
                    kind: s.kind,
                    values: s.values(figure.unit),
                    ids,
                    outlier,
                }
            })
            .collect(),
        axis_ids: axis.iter().map(|e| e.id.to_string()).collect(),
        outliers: !outliers.is_empty(),
    }
}
