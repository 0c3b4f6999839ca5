//! One calibration run, the identify → before / after / validation flow shared by every
//! front end: `hexcal identify`, `hexcal report` and the window. A run keeps the names of
//! what it was computed from (robot, calibration set, validation set), so whoever shows its
//! figures can say which data they belong to, and it can tell when a validation set gets
//! worse after calibration, the usual sign that it was measured on another machine or
//! session. After a run whose residuals no noise explains, it says whether the model
//! comparison should follow ([`CalibrationRun::model_check`]), so that the window and the
//! command line run the same comparison on the same runs.

use std::time::Instant;

use super::choice::{ModelChoice, choose_model, default_folds};
use super::cross::{CrossValidation, cross_validate, errors_after, errors_under};
use super::identify::{CalibError, Identification, IdentifyOptions, identify_with_progress};
use super::metrics::{ErrorSummary, PoseError, pose_errors, summarize};
use super::setup::ModelParts;
use crate::measurement::Measurement;
use crate::model::Robot;

/// A run's residuals this many times the variance its noise model predicts are what no
/// noise explains: the model comparison may find the part that does.
pub const UNEXPLAINED_VARIANCE: f64 = 4.0;

/// What a front end says while the comparison runs (the window with an ellipsis beside a
/// spinner, the command line on stderr with the candidates' count).
pub const MODEL_CHECK_STARTED: &str =
    "the residuals are beyond the noise model: comparing the model parts";

/// The model comparison behind a run whose parts were given and whose variance factor is
/// above [`UNEXPLAINED_VARIANCE`]: `--model auto`'s candidates, cross-validated on the run's
/// calibration poses with its options and folds. Made by [`CalibrationRun::model_check`] and
/// run apart from it (the window on a helper thread, once the result shows), so that every
/// front end compares on the same runs, with the same folds, and advises alike.
#[derive(Debug, Clone, Copy)]
pub struct ModelCheck {
    /// The run's options; the candidates replace its parts.
    pub options: IdentifyOptions,
    /// The run's `--cross-validate K`, else the default of `--model auto` for its poses.
    pub folds: usize,
    /// The parts the run fitted: the comparison advises only when it chooses others.
    pub used: ModelParts,
}

impl ModelCheck {
    /// Compares the candidates on `data` (the run's calibration poses) from `nominal`;
    /// `progress(done, total)` counts the fits and returns false to cancel. The choice when it
    /// differs from the run's parts (its [`ModelChoice::hint`] and
    /// [`ModelChoice::model_flag`] are what a front end shows), `None` when the run's parts
    /// were the comparison's too.
    pub fn run(
        &self,
        nominal: &Robot,
        data: &[Measurement],
        progress: &mut dyn FnMut(usize, usize) -> bool,
    ) -> Result<Option<ModelChoice>, CalibError> {
        let choice = choose_model(nominal, data, &self.options, self.folds, progress)?;
        Ok((choice.parts() != self.used).then_some(choice))
    }
}

/// A named set of measured poses: where they came from, and the poses.
#[derive(Debug, Clone, Copy)]
pub struct NamedData<'a> {
    /// The file (or other origin) the poses were read from, as shown to people.
    pub source: &'a str,
    pub measurements: &'a [Measurement],
}

/// Errors of one data set under the nominal and the calibrated model.
#[derive(Debug, Clone, PartialEq)]
pub struct SetErrors {
    pub source: String,
    pub before: Vec<PoseError>,
    pub after: Vec<PoseError>,
}

impl SetErrors {
    pub fn summary_before(&self) -> ErrorSummary {
        summarize(&self.before)
    }

    pub fn summary_after(&self) -> ErrorSummary {
        summarize(&self.after)
    }
}

/// Why a run stopped without a result.
#[derive(Debug, Clone, thiserror::Error)]
pub enum RunError {
    // The set's name is not called `source`: thiserror would take such a field for the
    // underlying error.
    #[error("{set}: evaluating the {which} model: {error}")]
    Evaluate {
        set: String,
        which: &'static str,
        error: CalibError,
    },
    #[error("{set}: identification failed: {error}")]
    Identify { set: String, error: CalibError },
    #[error("identification was cancelled")]
    Cancelled,
}

/// A finished calibration: the identification and the errors it leaves on each set.
#[derive(Debug, Clone)]
pub struct CalibrationRun {
    /// The nominal robot the run started from, and where it was read.
    pub robot_source: String,
    pub identification: Identification,
    /// The calibration set (identified on).
    pub calibration: SetErrors,
    /// The validation set (evaluated only), when one was given.
    pub validation: Option<SetErrors>,
    /// The held-out predictions, with `--cross-validate K`.
    pub cross_validation: Option<CrossValidation>,
    /// What the figures needed beyond the plain fit (a frame fitted alone), for the report.
    pub notes: Vec<String>,
    /// The options the run was made with, so that a late validation set is treated alike.
    pub options: IdentifyOptions,
    /// How the parts were chosen, with `--model auto` ([`Self::run_with_choice`]).
    pub model_choice: Option<ModelChoice>,
    pub elapsed_ms: f64,
}

impl CalibrationRun {
    /// Identifies `nominal` from `calibration` and evaluates both models on both sets;
    /// `progress(iteration, cost)` returns false to cancel.
    pub fn run(
        nominal: &Robot,
        robot_source: &str,
        calibration: NamedData<'_>,
        validation: Option<NamedData<'_>>,
        options: &IdentifyOptions,
        progress: &mut dyn FnMut(usize, f64) -> bool,
    ) -> Result<Self, RunError> {
        Self::finish(
            nominal,
            robot_source,
            calibration,
            validation,
            options,
            progress,
            None,
        )
    }

    /// The run that goes on with the parts `choice` chose ([`choose_model`],
    /// `--model auto`), exactly as if they had been given with `--cross-validate K`: the
    /// choice's fit and folds of those parts are taken over, not computed again, and the
    /// choice is kept for the table and the sentence. `options` as given to the choice.
    pub fn run_with_choice(
        nominal: &Robot,
        robot_source: &str,
        calibration: NamedData<'_>,
        validation: Option<NamedData<'_>>,
        options: &IdentifyOptions,
        mut choice: ModelChoice,
        progress: &mut dyn FnMut(usize, f64) -> bool,
    ) -> Result<Self, RunError> {
        let options = choice.options(options);
        let fit = choice.take_fit();
        let mut run = Self::finish(
            nominal,
            robot_source,
            calibration,
            validation,
            &options,
            progress,
            fit,
        )?;
        run.model_choice = Some(choice);
        Ok(run)
    }

    fn finish(
        nominal: &Robot,
        robot_source: &str,
        calibration: NamedData<'_>,
        validation: Option<NamedData<'_>>,
        options: &IdentifyOptions,
        progress: &mut dyn FnMut(usize, f64) -> bool,
        fitted: Option<(Identification, CrossValidation)>,
    ) -> Result<Self, RunError> {
        let started = Instant::now();
        let fail = |set: NamedData<'_>, which: &'static str| {
            let set = set.source.to_string();
            move |error| RunError::Evaluate { set, which, error }
        };
        let (identification, folded) = match fitted {
            Some((id, cv)) => (id, Some(cv)),
            None => (
                identify_with_progress(nominal, calibration.measurements, options, progress)
                    .map_err(|error| match error {
                        CalibError::Cancelled => RunError::Cancelled,
                        error => RunError::Identify {
                            set: calibration.source.to_string(),
                            error,
                        },
                    })?,
                None,
            ),
        };
        let mut notes = Vec::new();
        // "Before" is the nominal model, with the instruments registered to it when the
        // model has frames or a tool (docs/FORMATS.md).
        let before_of = |set: NamedData<'_>, notes: &mut Vec<String>| {
            let errors = match &identification.registered {
                None => pose_errors(nominal, set.measurements).map_err(fail(set, "nominal"))?,
                Some(reg) => {
                    let (e, n) = errors_under(
                        &reg.robot,
                        &reg.frames,
                        identification.layout.parts.base_frame,
                        set.measurements,
                        options,
                        set.source,
                    )
                    .map_err(fail(set, "nominal"))?;
                    notes.extend(n);
                    e
                }
            };
            Ok::<_, RunError>(errors)
        };
        let after_of = |set: NamedData<'_>, notes: &mut Vec<String>| {
            let (e, n) = errors_after(&identification, set.measurements, options, set.source)
                .map_err(fail(set, "calibrated"))?;
            notes.extend(n);
            Ok::<_, RunError>(e)
        };
        let before = before_of(calibration, &mut notes)?;
        let after = after_of(calibration, &mut notes)?;
        let validation = match validation {
            Some(v) => Some(SetErrors {
                source: v.source.to_string(),
                before: before_of(v, &mut notes)?,
                after: after_of(v, &mut notes)?,
            }),
            None => None,
        };
        // Before and after each note the same frame fitted alone: say it once.
        let mut seen = std::collections::HashSet::new();
        notes.retain(|n| seen.insert(n.clone()));
        let cross_validation = match (options.folds, folded) {
            (_, Some(cv)) => {
                notes.extend(cv.notes.iter().cloned());
                Some(cv)
            }
            (None, None) => None,
            (Some(k), None) => {
                let cv = cross_validate(
                    nominal,
                    calibration.measurements,
                    options,
                    k,
                    &mut |_, _| progress(identification.iterations, 0.0),
                )
                .map_err(|error| match error {
                    CalibError::Cancelled => RunError::Cancelled,
                    error => RunError::Identify {
                        set: format!("{} (cross-validation)", calibration.source),
                        error,
                    },
                })?;
                notes.extend(cv.notes.iter().cloned());
                Some(cv)
            }
        };
        Ok(Self {
            robot_source: robot_source.to_string(),
            identification,
            calibration: SetErrors {
                source: calibration.source.to_string(),
                before,
                after,
            },
            validation,
            cross_validation,
            notes,
            options: *options,
            model_choice: None,
            elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// Takes `set` as the validation set from now on: `before` is its nominal errors, and
    /// the calibrated model is evaluated on it here.
    pub fn set_validation(
        &mut self,
        set: NamedData<'_>,
        before: Vec<PoseError>,
    ) -> Result<(), RunError> {
        let (after, notes) = errors_after(
            &self.identification,
            set.measurements,
            &self.options,
            set.source,
        )
        .map_err(|error| RunError::Evaluate {
            set: set.source.to_string(),
            which: "calibrated",
            error,
        })?;
        self.notes.extend(notes);
        self.validation = Some(SetErrors {
            source: set.source.to_string(),
            before,
            after,
        });
        Ok(())
    }

    /// The comparison to run behind this run, when its parts were given (not chosen by
    /// `--model auto`) and its residuals are beyond what its noise model explains (variance
    /// factor above [`UNEXPLAINED_VARIANCE`]); `None` otherwise.
    pub fn model_check(&self) -> Option<ModelCheck> {
        if self.model_choice.is_some()
            || self.identification.variance_factor <= UNEXPLAINED_VARIANCE
        {
            return None;
        }
        Some(ModelCheck {
            options: self.options,
            folds: self
                .options
                .folds
                .unwrap_or_else(|| default_folds(self.identification.poses)),
            used: self.options.parts,
        })
    }

    /// The calibrated model.
    pub fn robot(&self) -> &Robot {
        &self.identification.robot
    }

    /// True when calibration made the validation set's rms position error worse: a model
    /// fitted on one machine does not help on data from another (or from a moved set-up).
    pub fn validation_worsened(&self) -> bool {
        self.validation.as_ref().is_some_and(|v| {
            summarize(&v.after).rms_position_mm > summarize(&v.before).rms_position_mm
        })
    }

    /// The sentence to show beside a worse validation set, naming it.
    pub fn validation_warning(&self) -> Option<String> {
        let v = self
            .validation
            .as_ref()
            .filter(|_| self.validation_worsened())?;
        Some(format!(
            "the validation set {} is worse after calibration (rms position error {:.1} µm before, {:.1} µm after): it may not belong to this robot or measurement session",
            v.source,
            summarize(&v.before).rms_position_mm * 1e3,
            summarize(&v.after).rms_position_mm * 1e3
        ))
    }

    /// The comment written at the top of the calibrated robot file.
    pub fn robot_file_comment(&self) -> String {
        let id = &self.identification;
        format!(
            "Identified by hexcal {} ({}, {} weighting) from {} poses of {}",
            env!("CARGO_PKG_VERSION"),
            id.method.name(),
            id.weighting.name(),
            id.poses,
            self.calibration.source
        )
    }

    /// Summary rows (label, errors) in the order every front end shows them.
    pub fn summary_rows(&self) -> Vec<(&'static str, ErrorSummary)> {
        let mut rows = vec![
            ("before", self.calibration.summary_before()),
            ("after", self.calibration.summary_after()),
        ];
        if let Some(v) = &self.validation {
            rows.push(("validation before", v.summary_before()));
            rows.push(("validation after", v.summary_after()));
        }
        if let Some(cv) = &self.cross_validation {
            rows.push(("cross-validated", cv.summary()));
        }
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimOptions, simulate_experiment};

    #[test]
    fn a_validation_set_from_another_machine_is_flagged() {
        let nominal = crate::sspm_robot();
        let ours = simulate_experiment(&nominal, SimOptions::default(), 1, 13, 20).unwrap();
        // Another machine whose joint errors are ours reversed: a model fitted to ours
        // doubles its errors. (An independent random machine need not get worse in rms: with
        // seed 2 its rms position error still fell from 629 to 533 µm.)
        let mut other = ours.simulator.clone();
        let (n, t) = (
            crate::calib::params::to_vector(&nominal),
            crate::calib::params::to_vector(&other.truth),
        );
        other.truth = crate::calib::params::with_vector(&nominal, &(&n * 2.0 - t));
        let targets: Vec<_> = ours.validation.iter().map(|(_, t)| *t).collect();
        let theirs: Vec<Measurement> = other
            .measure(&targets, 1)
            .unwrap()
            .into_iter()
            .map(|(m, _)| m)
            .collect();
        let options = IdentifyOptions::default();
        let run = |v: &[Measurement]| {
            CalibrationRun::run(
                &nominal,
                "sspm.toml",
                NamedData {
                    source: "cal.csv",
                    measurements: &ours.calibration_measurements(),
                },
                Some(NamedData {
                    source: "val.csv",
                    measurements: v,
                }),
                &options,
                &mut |_, _| true,
            )
        };
        let good = run(&ours.validation_measurements()).unwrap();
        assert!(!good.validation_worsened());
        assert!(good.validation_warning().is_none());
        assert_eq!(good.validation.as_ref().unwrap().source, "val.csv");
        assert_eq!(good.calibration.source, "cal.csv");
        assert_eq!(good.summary_rows().len(), 4);
        let bad = run(&theirs).unwrap();
        assert!(bad.validation_worsened(), "{:?}", bad.summary_rows());
        assert!(bad.validation_warning().unwrap().contains("val.csv"));
    }

    #[test]
    fn cancelling_is_its_own_error() {
        let nominal = crate::sspm_robot();
        let data = simulate_experiment(&nominal, SimOptions::default(), 1, 13, 0).unwrap();
        let r = CalibrationRun::run(
            &nominal,
            "r",
            NamedData {
                source: "d",
                measurements: &data.calibration_measurements(),
            },
            None,
            &IdentifyOptions::default(),
            &mut |_, _| false,
        );
        assert!(matches!(r, Err(RunError::Cancelled)));
    }
}
