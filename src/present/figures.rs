//! The series the charts draw: position error per pose (before, after, held out) on the
//! calibration and the validation set, the singular values and the cost per iteration.
//! The front ends choose colours and layout by the series' kind; names, units and values
//! come from here, and whether the bars stand on a logarithmic axis: when one series is
//! tens of times smaller than another (a 50 mm before, a 0.5 mm after), a linear axis
//! would leave the small one invisible (docs/FORMATS.md, "Units people read").

use super::run::Presentation;
use super::units::{ErrorScale, Unit};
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
    /// The values in `unit` (the figure's).
    pub fn values(&self, unit: Unit) -> Vec<f64> {
        self.errors
            .iter()
            .map(|e| e.position_mm * unit.scale)
            .collect()
    }

    fn largest_mm(&self) -> f64 {
        self.errors
            .iter()
            .map(|e| e.position_mm)
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max)
    }
}

/// A series whose largest bar is below this fraction of the figure's largest puts the
/// figure on a logarithmic axis.
pub const LOG_BELOW: f64 = 0.1;

/// Position error per pose of one set: its title and the series side by side, labelled by
/// the first series' pose ids.
#[derive(Debug, Clone)]
pub struct PoseFigure<'a> {
    pub title: &'static str,
    /// The unit of the largest error ([`ErrorScale`]): µm on a precision stage, mm on a
    /// metre-size robot.
    pub unit: Unit,
    /// Bars on log₁₀ of the values: some series is below [`LOG_BELOW`] of the largest.
    pub log: bool,
    pub series: Vec<PoseSeries<'a>>,
}

impl<'a> PoseFigure<'a> {
    /// The figure of `series`, its unit and axis chosen from their values.
    pub fn new(title: &'static str, series: Vec<PoseSeries<'a>>) -> Self {
        let largest: Vec<f64> = series.iter().map(PoseSeries::largest_mm).collect();
        let top = largest.iter().copied().fold(0.0, f64::max);
        Self {
            title,
            unit: ErrorScale::of(top).position,
            log: top > 0.0 && largest.iter().any(|l| *l < LOG_BELOW * top),
            series,
        }
    }

    /// The calibration set's figure of a set not identified yet: its nominal errors alone.
    pub fn before(errors: &'a [PoseError]) -> Self {
        Self::new(
            "Position error per calibration pose",
            vec![PoseSeries {
                kind: SeriesKind::Before,
                errors,
            }],
        )
    }

    /// The bottom of a logarithmic axis (log₁₀ of the figure's unit): the decade below the
    /// smallest positive value, so that every bar stands above it.
    pub fn log_floor(&self) -> f64 {
        let smallest = self
            .series
            .iter()
            .flat_map(|s| s.values(self.unit))
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        if smallest.is_finite() {
            smallest.log10().floor()
        } else {
            0.0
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
        let mut series = vec![
            PoseSeries {
                kind: SeriesKind::Before,
                errors: &run.calibration.before,
            },
            PoseSeries {
                kind: SeriesKind::After,
                errors: &run.calibration.after,
            },
        ];
        if let Some(cv) = &run.cross_validation {
            series.push(PoseSeries {
                kind: SeriesKind::HeldOut,
                errors: &cv.errors,
            });
        }
        PoseFigure::new("Position error per calibration pose", series)
    }

    /// The validation set, before and after, when there is one.
    pub fn validation_figure(&self) -> Option<PoseFigure<'a>> {
        let v = self.run.validation.as_ref()?;
        Some(PoseFigure::new(
            "Position error per validation pose",
            vec![
                PoseSeries {
                    kind: SeriesKind::Before,
                    errors: &v.before,
                },
                PoseSeries {
                    kind: SeriesKind::After,
                    errors: &v.after,
                },
            ],
        ))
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

/// The error colour scale's stops (sRGB, a short viridis: 0 → dark blue, 1 → yellow), so
/// that a colour means the same error in the window's 3D view and maps and in the report's
/// heat maps.
pub const ERROR_SCALE_SRGB: [[u8; 3]; 5] = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
];
