//! The series the charts draw: position error per pose (before, after, held out) on the
//! calibration and the validation set, the singular values and the cost per iteration.
//! The front ends choose colours and layout by the series' kind; names, units and values
//! come from here.

use super::run::Presentation;
use super::units::{UM, Unit};
use crate::calib::PoseError;

/// Which errors a series holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesKind {
    Before,
    After,
    /// Predicted by the model fitted without the pose's fold.
    HeldOut,
}

impl SeriesKind {
    pub fn name(self) -> &'static str {
        match self {
            SeriesKind::Before => "before",
            SeriesKind::After => "after",
            SeriesKind::HeldOut => "held out",
        }
    }
}

/// One bar per pose: its position error.
#[derive(Debug, Clone, Copy)]
pub struct PoseSeries<'a> {
    pub kind: SeriesKind,
    pub errors: &'a [PoseError],
}

impl PoseSeries<'_> {
    /// The values in the figure's unit ([`POSE_FIGURE_UNIT`]).
    pub fn values(&self) -> Vec<f64> {
        self.errors
            .iter()
            .map(|e| e.position_mm * POSE_FIGURE_UNIT.scale)
            .collect()
    }
}

/// The unit of the per-pose figures.
pub const POSE_FIGURE_UNIT: Unit = UM;

/// Position error per pose of one set: its title and the series side by side, labelled by
/// the first series' pose ids.
#[derive(Debug, Clone)]
pub struct PoseFigure<'a> {
    pub title: &'static str,
    pub unit: Unit,
    pub series: Vec<PoseSeries<'a>>,
}

impl<'a> PoseFigure<'a> {
    /// The calibration set's figure of a set not identified yet: its nominal errors alone.
    pub fn before(errors: &'a [PoseError]) -> Self {
        Self {
            title: "Position error per calibration pose",
            unit: POSE_FIGURE_UNIT,
            series: vec![PoseSeries {
                kind: SeriesKind::Before,
                errors,
            }],
        }
    }

    /// The pose ids under the bars.
    pub fn labels(&self) -> Vec<String> {
        self.series.first().map_or_else(Vec::new, |s| {
            s.errors.iter().map(|e| e.id.to_string()).collect()
        })
    }
}

/// A curve over an index: singular values, cost per iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub title: &'static str,
    pub x_label: &'static str,
    pub y_label: &'static str,
    pub points: Vec<(f64, f64)>,
    /// Drawn on a logarithmic axis: the values span decades.
    pub log: bool,
}

impl<'a> Presentation<'a> {
    /// The calibration set: before, after and, when cross-validated, held out.
    pub fn calibration_figure(&self) -> PoseFigure<'a> {
        let run = self.run;
        let mut f = PoseFigure::before(&run.calibration.before);
        f.series.push(PoseSeries {
            kind: SeriesKind::After,
            errors: &run.calibration.after,
        });
        if let Some(cv) = &run.cross_validation {
            f.series.push(PoseSeries {
                kind: SeriesKind::HeldOut,
                errors: &cv.errors,
            });
        }
        f
    }

    /// The validation set, before and after, when there is one.
    pub fn validation_figure(&self) -> Option<PoseFigure<'a>> {
        let v = self.run.validation.as_ref()?;
        Some(PoseFigure {
            title: "Position error per validation pose",
            unit: POSE_FIGURE_UNIT,
            series: vec![
                PoseSeries {
                    kind: SeriesKind::Before,
                    errors: &v.before,
                },
                PoseSeries {
                    kind: SeriesKind::After,
                    errors: &v.after,
                },
            ],
        })
    }

    /// The singular values of the weighted identification Jacobian, largest first.
    pub fn singular_values(&self) -> Curve {
        Curve {
            title: "Singular values of the weighted identification Jacobian",
            x_label: "index",
            y_label: "singular value",
            points: self
                .id()
                .singular_values
                .iter()
                .enumerate()
                .map(|(k, v)| ((k + 1) as f64, *v))
                .collect(),
            log: true,
        }
    }

    /// The cost at the start and after each accepted step.
    pub fn cost(&self) -> Curve {
        Curve {
            title: "Cost per iteration",
            x_label: "iteration",
            y_label: "cost",
            points: self
                .id()
                .cost_history
                .iter()
                .enumerate()
                .map(|(k, c)| (k as f64, *c))
                .collect(),
            log: true,
        }
    }
}
