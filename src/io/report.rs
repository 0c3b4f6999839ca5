//! The `identify --json` document of docs/FORMATS.md, plus optional extensions (rank, weighting,
//! per-pose errors, undetermined combinations) that other tools may ignore.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::atomic::write_atomic;
use super::error::FileError;
use crate::calib::{
    CalibrationRun, ErrorSummary, Identification, ModelChoice, PARAMETERS, ParameterSet, PoseError,
    SetErrors,
};
use crate::model::LEGS;

#[derive(Debug, Serialize)]
pub struct PoseErrorJson {
    pub pose: String,
    pub position_mm: f64,
    pub angle_rad: Option<f64>,
}

impl From<&PoseError> for PoseErrorJson {
    fn from(e: &PoseError) -> Self {
        Self {
            pose: e.id.to_string(),
            position_mm: e.position_mm,
            angle_rad: e.angle_rad,
        }
    }
}

#[derive(Debug, Serialize)]
pub struct CombinationJson {
    /// Readable form, e.g. `0.71·δl1 − 0.70·b1.z`.
    pub combination: String,
    pub std_mm: Option<f64>,
    pub singular_value: f64,
}

/// Errors of one data set before and after calibration, per pose.
#[derive(Debug, Serialize)]
pub struct PerPoseJson {
    pub before: Vec<PoseErrorJson>,
    pub after: Vec<PoseErrorJson>,
}

#[derive(Debug, Serialize)]
pub struct IdentifyJson {
    pub method: String,
    pub converged: bool,
    pub iterations: usize,
    pub poses: usize,
    pub before: ErrorSummary,
    pub after: ErrorSummary,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation_before: Option<ErrorSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation_after: Option<ErrorSummary>,
    pub parameters: ParametersJson,
    pub std_dev: ParametersJson,
    pub singular_values: Vec<f64>,
    /// `null` when the Jacobian is rank deficient (infinite condition number).
    pub condition_number: Option<f64>,
    // Extensions.
    pub weighting: String,
    pub rank: usize,
    pub variance_factor: f64,
    pub cost_history: Vec<f64>,
    pub undetermined: Vec<CombinationJson>,
    pub per_pose: PerPoseJson,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation_per_pose: Option<PerPoseJson>,
    /// The model parts fitted (docs/FORMATS.md, "Identification of real set-ups").
    pub model: Vec<String>,
    /// How `--model auto` chose the parts (docs/FORMATS.md, "Model choice").
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_selection: Option<ModelSelectionJson>,
    pub outliers: Vec<OutlierJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cross_validation: Option<CrossValidationJson>,
    /// Directions of the joints fixed by the gauge of the frames and tool.
    #[serde(skip_serializing_if = "is_zero")]
    pub gauge: usize,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// `parameters` / `std_dev`: the paper's 42, then each optional part when it is in the model.
#[derive(Debug, Serialize)]
pub struct ParametersJson {
    #[serde(flatten)]
    pub joints: ParameterSet,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_scale: Option<[f64; LEGS]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_quadratic: Option<[f64; LEGS]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub leg_reference: Option<[f64; LEGS]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub base_frame: Option<BTreeMap<String, [f64; 6]>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tool: Option<Vec<f64>>,
}

impl ParametersJson {
    /// The values (`std = false`) or standard deviations (`std = true`) of `id`.
    fn of(id: &Identification, std: bool) -> Self {
        let layout = &id.layout;
        let values = if std {
            id.std_dev.clone()
        } else {
            layout.to_vector(&id.robot, &id.frames)
        };
        let per_leg = |first: Option<usize>| -> Option<[f64; LEGS]> {
            first.map(|k| std::array::from_fn(|i| values[k + i]))
        };
        Self {
            joints: ParameterSet::from_vector(&values.rows(0, PARAMETERS).into_owned()),
            leg_scale: per_leg(layout.scale_index(0)),
            leg_quadratic: per_leg(layout.quadratic_index(0)),
            leg_reference: (!std && (layout.parts.scale || layout.parts.quadratic))
                .then(|| id.robot.leg_reference_lengths()),
            base_frame: layout.parts.base_frame.then(|| {
                layout
                    .sessions
                    .iter()
                    .enumerate()
                    .filter_map(|(s, name)| {
                        let k = layout.frame_index(s)?;
                        Some((name.clone(), std::array::from_fn(|c| values[k + c])))
                    })
                    .collect()
            }),
            tool: layout
                .tool_index()
                .map(|k| (0..layout.tool_len).map(|c| values[k + c]).collect()),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct OutlierJson {
    pub pose: String,
    pub weight: f64,
    pub standardized_residual: f64,
}

/// `"model_selection"` (docs/FORMATS.md, "Model choice").
#[derive(Debug, Serialize)]
pub struct ModelSelectionJson {
    pub rule: &'static str,
    pub folds: usize,
    pub chosen: Vec<String>,
    pub candidates: Vec<CandidateJson>,
    /// Extension: with `--robust`, the poses no candidate's figures count (outliers).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub excluded_poses: Vec<String>,
}

/// One candidate of the model choice; the figures are `null` and `error` says why when it
/// could not be fitted.
#[derive(Debug, Serialize)]
pub struct CandidateJson {
    pub model: Vec<String>,
    pub parameters: usize,
    pub fit_rms_position_mm: Option<f64>,
    pub cv_rms_position_mm: Option<f64>,
    pub cv_standard_error_mm: Option<f64>,
    /// Extension: each fold's held-out position rms.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fold_rms_position_mm: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

fn names(parts: crate::calib::ModelParts) -> Vec<String> {
    parts.names().iter().map(|s| s.to_string()).collect()
}

impl From<&ModelChoice> for ModelSelectionJson {
    fn from(c: &ModelChoice) -> Self {
        Self {
            rule: crate::calib::choice::RULE,
            folds: c.folds,
            chosen: names(c.parts()),
            candidates: c
                .candidates
                .iter()
                .map(|k| {
                    let s = k.scores();
                    CandidateJson {
                        model: names(k.parts),
                        parameters: k.parameters,
                        fit_rms_position_mm: s.map(|s| s.fit_rms_position_mm),
                        cv_rms_position_mm: s.map(|s| s.cv_rms_position_mm),
                        cv_standard_error_mm: s.map(|s| s.cv_standard_error_mm),
                        fold_rms_position_mm: s.map(|s| s.fold_rms_position_mm.clone()),
                        error: k.outcome.as_ref().err().map(|e| e.to_string()),
                    }
                })
                .collect(),
            excluded_poses: c.excluded.iter().map(|p| p.to_string()).collect(),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct CrossValidationJson {
    pub folds: usize,
    #[serde(flatten)]
    pub errors: ErrorSummary,
}

/// Errors before and after calibration of one data set.
pub struct ErrorsBeforeAfter<'a> {
    pub before: &'a [PoseError],
    pub after: &'a [PoseError],
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

impl IdentifyJson {
    pub fn new(
        id: &Identification,
        calibration: ErrorsBeforeAfter<'_>,
        validation: Option<ErrorsBeforeAfter<'_>>,
    ) -> Self {
        use crate::calib::summarize;
        let per_pose = |e: &ErrorsBeforeAfter<'_>| PerPoseJson {
            before: e.before.iter().map(Into::into).collect(),
            after: e.after.iter().map(Into::into).collect(),
        };
        Self {
            method: id.method.name().into(),
            converged: id.converged,
            iterations: id.iterations,
            poses: id.poses,
            before: summarize(calibration.before),
            after: summarize(calibration.after),
            validation_before: validation.as_ref().map(|v| summarize(v.before)),
            validation_after: validation.as_ref().map(|v| summarize(v.after)),
            parameters: ParametersJson::of(id, false),
            std_dev: ParametersJson::of(id, true),
            singular_values: id.singular_values.clone(),
            condition_number: finite(id.condition_number),
            weighting: id.weighting.name().into(),
            rank: id.rank,
            variance_factor: id.variance_factor,
            cost_history: id.cost_history.clone(),
            undetermined: id
                .undetermined
                .iter()
                .map(|c| CombinationJson {
                    combination: c.describe(),
                    std_mm: finite(c.std_mm),
                    singular_value: c.singular_value,
                })
                .collect(),
            per_pose: per_pose(&calibration),
            validation_per_pose: validation.as_ref().map(per_pose),
            model: names(id.layout.parts),
            model_selection: None,
            outliers: id
                .outliers
                .iter()
                .map(|o| OutlierJson {
                    pose: o.id.to_string(),
                    weight: o.weight,
                    standardized_residual: o.standardized_residual,
                })
                .collect(),
            cross_validation: None,
            gauge: id.gauge,
            notes: vec![],
        }
    }

    /// The document of a finished run: its identification, and the errors it leaves on the
    /// calibration set and, when there was one, the validation set.
    pub fn from_run(run: &CalibrationRun) -> Self {
        fn set(e: &SetErrors) -> ErrorsBeforeAfter<'_> {
            ErrorsBeforeAfter {
                before: &e.before,
                after: &e.after,
            }
        }
        let mut doc = Self::new(
            &run.identification,
            set(&run.calibration),
            run.validation.as_ref().map(set),
        );
        doc.cross_validation = run.cross_validation.as_ref().map(|cv| CrossValidationJson {
            folds: cv.folds,
            errors: cv.summary(),
        });
        doc.model_selection = run.model_choice.as_ref().map(Into::into);
        doc.notes = run.notes.clone();
        doc
    }

    /// Writes the document, atomically.
    pub fn write(&self, path: &Path) -> Result<(), FileError> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| FileError::new(path, format!("cannot encode JSON: {e}")))?;
        write_atomic(path, text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::{IdentifyOptions, NamedData};
    use crate::sim::{SimOptions, simulate_experiment};

    /// `from_run` is the document the command line wrote before there was a run type.
    #[test]
    fn from_run_is_the_document_of_its_parts() {
        let nominal = crate::sspm_robot();
        let exp = simulate_experiment(&nominal, SimOptions::default(), 1, 13, 5).unwrap();
        let (cal, val) = (
            exp.calibration_measurements(),
            exp.validation_measurements(),
        );
        let run = CalibrationRun::run(
            &nominal,
            "r.toml",
            NamedData {
                source: "m.csv",
                measurements: &cal,
            },
            Some(NamedData {
                source: "v.csv",
                measurements: &val,
            }),
            &IdentifyOptions::default(),
            &mut |_, _| true,
        )
        .unwrap();
        let v = run.validation.as_ref().unwrap();
        let parts = IdentifyJson::new(
            &run.identification,
            ErrorsBeforeAfter {
                before: &run.calibration.before,
                after: &run.calibration.after,
            },
            Some(ErrorsBeforeAfter {
                before: &v.before,
                after: &v.after,
            }),
        );
        let json = |d: &IdentifyJson| serde_json::to_string(d).unwrap();
        assert_eq!(json(&IdentifyJson::from_run(&run)), json(&parts));
        assert!(json(&parts).contains("\"validation_after\""));
    }
}
