//! The run's tables of figures: errors per set, errors per pose, the paper's 42 parameters,
//! the parameters beyond them, the outliers.

use super::run::Presentation;
use super::table::{Cell, Column, Row, Table};
use super::units::{self, ErrorScale, MM, Number, PLAIN, PPM, SIGMA, UM};
use crate::calib::setup::Param;
use crate::calib::{ErrorSummary, PARAMETERS, SessionFrames, params};

/// At most this many outliers are listed worst first in a long layout (the report); when
/// more poses than that are outliers, the noise model rather than the poses is the finding.
pub const MAX_LISTED_OUTLIERS: usize = 25;

/// A position error in `scale`'s unit.
pub fn position(scale: &ErrorScale, mm: f64) -> Cell {
    Cell::Number(scale.position(mm))
}

/// An angle error in `scale`'s unit; blank for a point measurement, which has none.
pub fn angle(scale: &ErrorScale, rad: Option<f64>) -> Cell {
    rad.map_or(Cell::Blank, |r| Cell::Number(scale.angle(r)))
}

/// The error table's columns and one row per (label, detail, errors): max and rms position
/// and angle, all in the unit the largest of them calls for.
pub fn error_table(
    rows: impl IntoIterator<Item = (String, Option<String>, ErrorSummary)>,
) -> Table {
    let rows: Vec<_> = rows.into_iter().collect();
    let scale = ErrorScale::of_all(rows.iter().map(|(_, _, s)| s.max_position_mm));
    Table {
        columns: vec![
            Column::new("", None),
            Column::new("max position", Some(scale.position)).short("max pos"),
            Column::new("rms position", Some(scale.position)).short("rms pos"),
            Column::new("max angle", Some(scale.angle)),
            Column::new("rms angle", Some(scale.angle)),
        ],
        rows: rows
            .into_iter()
            .map(|(label, detail, s)| Row {
                detail,
                ..Row::new(
                    label,
                    vec![
                        position(&scale, s.max_position_mm),
                        position(&scale, s.rms_position_mm),
                        angle(&scale, s.max_angle_rad),
                        angle(&scale, s.rms_angle_rad),
                    ],
                )
            })
            .collect(),
    }
}

/// How a parameter beyond the 42 is listed: six decimals of mm and degrees, ppm to 0.01 (the
/// resolution the 0.000001 % it replaced had), ppm/mm to six.
fn listed_decimals(unit: units::Unit) -> usize {
    if unit == PPM { 2 } else { 6 }
}

impl Presentation<'_> {
    /// Before / after on the calibration set, on the validation set, and the held-out
    /// predictions, in the order [`CalibrationRun::summary_rows`](crate::calib::CalibrationRun::summary_rows)
    /// gives.
    pub fn errors(&self) -> Table {
        let folds = self.run.cross_validation.as_ref().map(|cv| cv.folds);
        error_table(self.run.summary_rows().into_iter().map(|(label, s)| {
            let detail = match (label, folds) {
                ("cross-validated", Some(k)) => Some(format!("held out ({k} folds)")),
                _ => None,
            };
            (label.to_string(), detail, s)
        }))
    }

    /// Each calibration pose's position and angle error before and after, in the run's
    /// [`Self::error_scale`].
    pub fn per_pose(&self) -> Table {
        let set = &self.run.calibration;
        let scale = self.error_scale();
        Table {
            columns: vec![
                Column::new("pose", None),
                Column::new("position before", Some(scale.position)),
                Column::new("position after", Some(scale.position)),
                Column::new("angle before", Some(scale.angle)),
                Column::new("angle after", Some(scale.angle)),
            ],
            rows: set
                .before
                .iter()
                .zip(&set.after)
                .map(|(b, a)| {
                    Row::new(
                        b.id.to_string(),
                        vec![
                            position(&scale, b.position_mm),
                            position(&scale, a.position_mm),
                            angle(&scale, b.angle_rad),
                            angle(&scale, a.angle_rad),
                        ],
                    )
                })
                .collect(),
        }
    }

    /// The paper's 42: nominal in mm, identified in mm to the last digit of its σ, the
    /// change and σ in µm, or in mm where the largest σ reaches a millimetre (a metre-size
    /// robot), σ to two significant digits and the change to σ's last digit.
    pub fn parameters(&self) -> Table {
        let old = params::to_vector(self.nominal);
        let new = params::to_vector(&self.id().robot);
        let std = &self.id().std_dev;
        let largest = (0..PARAMETERS)
            .map(|k| std[k])
            .filter(|s| s.is_finite())
            .fold(0.0, f64::max);
        let change_unit = if largest >= 1.0 { MM } else { UM };
        Table {
            columns: vec![
                Column::new("parameter", None).short("param"),
                Column::new("nominal", Some(MM)),
                Column::new("identified", Some(MM)),
                Column::new("change", Some(change_unit)),
                Column::new("σ", Some(change_unit)),
            ],
            rows: (0..PARAMETERS)
                .map(|k| {
                    // The identified value's digits stop where its σ's do, never past the
                    // nominal's four.
                    let identified = Number::to_sigma(new[k], std[k], MM);
                    Row::new(
                        params::parameter_name(k),
                        vec![
                            Cell::Number(Number::new(old[k], MM, 4)),
                            Cell::Number(Number {
                                decimals: identified.decimals.min(4),
                                ..identified
                            }),
                            Cell::Number(
                                Number::to_sigma(new[k] - old[k], std[k], change_unit).signed(),
                            ),
                            Cell::Number(Number::to_sigma(std[k], std[k], change_unit)),
                        ],
                    )
                })
                .collect(),
        }
    }

    /// The unit and digits of the run's errors: from the largest position error of the
    /// calibration and validation sets, before and after, so that every table of the run
    /// reads in one unit.
    pub fn error_scale(&self) -> ErrorScale {
        let run = self.run;
        let sets = std::iter::once(&run.calibration).chain(run.validation.as_ref());
        ErrorScale::of_all(sets.flat_map(|s| {
            [
                s.summary_before().max_position_mm,
                s.summary_after().max_position_mm,
            ]
        }))
    }

    /// The parameters beyond the 42 (leg scale in ppm, quadratic terms in ppm/mm, each
    /// session's frame and the tool in mm and degrees), each cell with its own unit; a leg
    /// scale more than 3σ from nominal, a real conversion error, is flagged. None for the
    /// paper's model.
    pub fn extra_parameters(&self) -> Option<Table> {
        let id = self.id();
        let layout = &id.layout;
        if layout.len() <= PARAMETERS {
            return None;
        }
        let old = layout.to_vector(self.nominal, &SessionFrames::none());
        let new = layout.to_vector(&id.robot, &id.frames);
        let rows = (PARAMETERS..layout.len())
            .map(|k| {
                let unit = units::of_parameter(layout.unit(k));
                let d = listed_decimals(unit);
                let number = |v: f64| Cell::Number(Number::new(v, unit, d));
                // A frame has no nominal value: the robot file holds none.
                let nominal = if matches!(layout.params()[k], Param::Frame(..)) {
                    Cell::Text("-".into())
                } else {
                    number(old[k])
                };
                // The identified value to its σ's last digit and σ to two significant
                // digits (docs/FORMATS.md, "Units people read"), never finer than listed.
                let sigma = id.std_dev[k];
                let to_sigma = |v: f64| {
                    let n = Number::to_sigma(v, sigma, unit);
                    Cell::Number(Number {
                        decimals: n.decimals.min(d),
                        ..n
                    })
                };
                Row {
                    flagged: unit == PPM && (new[k] - old[k]).abs() > 3.0 * sigma,
                    ..Row::new(
                        layout.name(k),
                        vec![nominal, to_sigma(new[k]), to_sigma(sigma)],
                    )
                }
            })
            .collect();
        Some(Table {
            columns: vec![
                Column::new("parameter", None).short("param"),
                Column::new("nominal", None),
                Column::new("identified", None),
                Column::new("σ", None),
            ],
            rows,
        })
    }

    /// The outliers in the run's order: standardized residual, weight, and the position
    /// error the calibrated model leaves on each.
    pub fn outliers(&self) -> Table {
        let id = self.id();
        let after = &self.run.calibration.after;
        let scale = self.error_scale();
        Table {
            columns: vec![
                Column::new("pose", None),
                Column::new("standardized residual", Some(SIGMA)),
                Column::new("weight (0–1)", None).short("weight"),
                Column::new("position error after", Some(scale.position)),
            ],
            rows: id
                .outliers
                .iter()
                .map(|o| {
                    let error = after
                        .iter()
                        .find(|e| e.id == o.id)
                        .map_or(Cell::Blank, |e| position(&scale, e.position_mm));
                    Row::new(
                        o.id.to_string(),
                        vec![
                            Cell::Number(Number::new(o.standardized_residual, SIGMA, 2)),
                            Cell::Number(Number::new(o.weight, PLAIN, 3)),
                            error,
                        ],
                    )
                })
                .collect(),
        }
    }

    /// The [`MAX_LISTED_OUTLIERS`] worst outliers, worst first.
    pub fn worst_outliers(&self) -> Table {
        let mut t = self.outliers();
        let residual = |r: &Row| r.cells[0].number().map_or(0.0, |n| n.value);
        t.rows.sort_by(|a, b| residual(b).total_cmp(&residual(a)));
        t.rows.truncate(MAX_LISTED_OUTLIERS);
        t
    }
}
