//! The workbench's identification: started in the background from the document's sets and
//! settings (or the model choice first), polled, finished into the document's result, and,
//! after a plain run its noise cannot explain, the model comparison behind it that says
//! which part would.

use crate::calib::choice::{ModelChoice, choose_model};
use crate::calib::{self, CalibError, CalibrationRun, ModelRequest};
use crate::measurement::Measurement;
use crate::ui::format::capitalised;
use crate::ui::state::error::WorkbenchError;
use crate::ui::state::jobs::Job;
use crate::ui::state::settings::IdentifySettings;
use crate::ui::state::view::{FitTarget, default_magnification};

use super::Workbench;

impl Workbench {
    /// Starts identification on a background thread; `wake` is called on every report so
    /// the window can repaint.
    pub fn start_identify(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        // `--model auto` from the window's flags chooses at the first identification.
        self.start_identify_with(wake, self.settings.choose_parts)
    }

    /// "Choose from the data" (`--model auto`): the candidates compared by cross-validation
    /// (docs/FORMATS.md, "Model choice"), then the run with the chosen parts, as one job.
    pub fn start_choose_model(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        self.start_identify_with(wake, true)
    }

    fn start_identify_with(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
        choose: bool,
    ) -> Result<(), WorkbenchError> {
        if self.job.is_some() {
            return Err(WorkbenchError::needs("identification is already running"));
        }
        let (robot, calibration, validation) = self.doc.identification_inputs()?;
        if let Some(v) = self
            .doc
            .validation
            .as_ref()
            .and_then(|v| v.misfit().map(|_| v))
        {
            self.notes.warning(format!(
                "The validation set {} does not fit this robot: identifying without it",
                v.source
            ));
        }
        let nominal = robot.robot().clone();
        let robot_source = robot.source.clone();
        let cal = (
            calibration.source.to_string(),
            calibration.measurements.to_vec(),
        );
        let val = validation.map(|v| (v.source.to_string(), v.measurements.to_vec()));
        let settings = IdentifySettings {
            choose_parts: choose,
            ..self.settings
        };
        let options = settings
            .options_for(&nominal, cal.1.len(), &cal.0)
            .map_err(|e| WorkbenchError::needs(e.to_string()))?;
        let what = format!(
            "{} of {} poses from {}, method {}",
            if choose {
                "model choice and identification"
            } else {
                "identification"
            },
            cal.1.len(),
            cal.0,
            options.method.name()
        );
        // With a choice `options_for` has the folds (asked for, or the default).
        let folds = options
            .folds
            .unwrap_or_else(|| calib::choice::default_folds(cal.1.len()));
        self.stop_model_check();
        self.job = Some(Job::spawn(what, 0, wake, move |p| {
            fn named((s, m): &(String, Vec<Measurement>)) -> calib::NamedData<'_> {
                calib::NamedData {
                    source: s,
                    measurements: m,
                }
            }
            let mut iterations = |i: usize, c: f64| {
                p.set(i);
                p.status(format!("iteration {i}, cost {c:.4e}"));
                !p.cancelled()
            };
            if !choose {
                return Ok(CalibrationRun::run(
                    &nominal,
                    &robot_source,
                    named(&cal),
                    val.as_ref().map(named),
                    &options,
                    &mut iterations,
                )?);
            }
            let choice = choose_model(&nominal, &cal.1, &options, folds, &mut |done, total| {
                p.status(format!("comparing the model parts: fit {done} of {total}"));
                !p.cancelled()
            })
            .map_err(|e| choice_failed(format!("{} (model choice)", cal.0), e))?;
            Ok(CalibrationRun::run_with_choice(
                &nominal,
                &robot_source,
                named(&cal),
                val.as_ref().map(named),
                &options,
                choice,
                &mut iterations,
            )?)
        }));
        Ok(())
    }

    /// The comparison after a plain run whose residuals are well beyond its noise model
    /// ([`CalibrationRun::model_check`], as the command line runs it): in the background, so
    /// the result shows at once and the hint follows when the folds are done.
    fn start_model_check(&mut self, run: &CalibrationRun) {
        let Some(check) = run.model_check() else {
            return;
        };
        let Ok((robot, calibration, _)) = self.doc.identification_inputs() else {
            return;
        };
        let nominal = robot.robot().clone();
        let data = calibration.measurements.to_vec();
        let what = format!("comparing the model parts on {}", calibration.source);
        self.model_check = Some(Job::spawn(
            what,
            0,
            || {},
            move |p| {
                Ok(check
                    .run(&nominal, &data, &mut |done, _| {
                        p.set(done);
                        !p.cancelled()
                    })
                    .map_err(|e| choice_failed("model check".into(), e))?)
            },
        ));
    }

    /// Takes the background comparison's result: the hint stands when it chose other parts
    /// than the result's.
    pub fn poll_model_check(&mut self) -> bool {
        let Some(outcome) = self.model_check.as_ref().and_then(Job::poll) else {
            return false;
        };
        self.model_check = None;
        self.finish_model_check(outcome);
        true
    }

    fn finish_model_check(&mut self, outcome: Result<Option<ModelChoice>, WorkbenchError>) {
        match outcome {
            Ok(Some(choice)) => {
                eprintln!("model check: {}", choice.sentence());
                self.model_hint = Some(choice);
            }
            Ok(None) => eprintln!("model check: the run's parts are the comparison's too"),
            Err(e) => eprintln!("model check stopped: {e}"),
        }
    }

    /// Waits for the background comparison and takes its result (tests, scripts).
    pub fn wait_model_check(&mut self) {
        if let Some(job) = self.model_check.take() {
            let outcome = job.wait();
            self.finish_model_check(outcome);
        }
    }

    /// The hint's parts ticked, and identification again with them.
    pub fn take_model_hint(&mut self) -> bool {
        match self.model_hint.take() {
            Some(choice) => {
                self.settings = self
                    .settings
                    .with_model(ModelRequest::Parts(choice.parts()));
                true
            }
            None => false,
        }
    }

    /// Takes the background identification's result; true when it just finished.
    pub fn poll_identify(&mut self) -> bool {
        let Some(outcome) = self.job.as_ref().and_then(Job::poll) else {
            return false;
        };
        self.job = None;
        self.finish_identify(outcome);
        true
    }

    fn finish_identify(&mut self, outcome: Result<CalibrationRun, WorkbenchError>) {
        match outcome {
            Ok(run) => {
                let id = &run.identification;
                eprintln!(
                    "identification finished in {} iterations ({:.1} ms)",
                    id.iterations, run.elapsed_ms
                );
                let before = run.calibration.summary_before();
                let after = run.calibration.summary_after();
                let outliers = if id.outliers.is_empty() {
                    String::new()
                } else {
                    format!(", {} outliers", id.outliers.len())
                };
                // In the unit the run's tables use, so the status line reads as they do.
                let scale = crate::present::ErrorScale::of_all([
                    before.max_position_mm,
                    after.max_position_mm,
                ]);
                let figure = |mm: f64| scale.position(mm).with_unit();
                let mut notes = vec![(
                    format!(
                        "Identification of {} finished in {} iterations: position error before {} worst, {} rms; after {} worst, {} rms{outliers}",
                        run.calibration.source,
                        id.iterations,
                        figure(before.max_position_mm),
                        figure(before.rms_position_mm),
                        figure(after.max_position_mm),
                        figure(after.rms_position_mm)
                    ),
                    false,
                )];
                for c in &id.undetermined {
                    notes.push((
                        format!(
                            "The data cannot determine {}; it was left at its nominal value",
                            c.describe()
                        ),
                        true,
                    ));
                }
                if let Some(w) = run.validation_warning() {
                    notes.push((capitalised(&w), true));
                }
                if let Some(choice) = &run.model_choice {
                    // The choice ticks its parts, as if the user had: the next run fits them
                    // (a `--model auto` from the flags has been carried out).
                    self.settings = self
                        .settings
                        .with_model(ModelRequest::Parts(choice.parts()));
                    notes.push((choice.sentence(), false));
                }
                self.start_model_check(&run);
                let registered = run.identification.registered.is_some();
                let largest = run
                    .calibration
                    .before
                    .iter()
                    .map(|e| e.position_mm)
                    .fold(0.0, f64::max);
                if self.doc.set_result(run) {
                    if registered {
                        // The measurements were in the instrument's frame, possibly metres
                        // away; registered, they sit on the platform: frame them there, at
                        // the magnification their registered errors need.
                        if let Some(robot) = self.doc.robot() {
                            self.view.magnification = default_magnification(robot, largest);
                        }
                        self.view.fit = Some(FitTarget::Scene);
                    }
                    for (text, warning) in notes {
                        if warning {
                            self.notes.warning(text);
                        } else {
                            self.notes.info(text);
                        }
                    }
                } else {
                    self.stop_model_check();
                    self.notes.info(
                        "Identification finished on data that is no longer loaded: result dropped",
                    );
                }
            }
            Err(e) => {
                eprintln!("identification stopped: {e}");
                if e.is_cancelled() {
                    self.notes.report(&e);
                } else {
                    self.notes.error(format!("Identification failed: {e}"));
                }
            }
        }
    }

    /// Runs identification to completion, waiting on the worker (the `--identify` start-up
    /// path, sessions and tests).
    pub fn identify_blocking(&mut self) -> Result<(), WorkbenchError> {
        self.start_identify(|| {})?;
        if let Some(job) = self.job.take() {
            let outcome = job.wait();
            let failed = outcome.as_ref().err().cloned();
            self.finish_identify(outcome);
            if let Some(e) = failed {
                return Err(e);
            }
        }
        Ok(())
    }
}

fn choice_failed(set: String, error: CalibError) -> calib::RunError {
    match error {
        CalibError::Cancelled => calib::RunError::Cancelled,
        error => calib::RunError::Identify { set, error },
    }
}
