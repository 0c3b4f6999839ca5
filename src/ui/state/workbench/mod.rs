//! The workbench: the document, the jog, the view, the background identification, the
//! Analysis and Measure tabs' state, the import wizard and the notifications, with the
//! actions a user takes on them (new, open, import, close, identify, jog, save, measure
//! live, import CMM features). No egui and no drawing: views call these and
//! tests drive them directly. Every action on a file logs one line to stderr; a failure is
//! a [`WorkbenchError`] naming the file and line, and leaves what was loaded untouched.

use std::path::{Path, PathBuf};

use crate::calib::choice::{ModelChoice, choose_model};
use crate::calib::{self, CalibError, CalibrationRun, Method, ModelRequest};
use crate::io;
use crate::measurement::{MeasuredKind, Measurement};
use crate::model::{FkOptions, LEGS, Pose, Robot};
use crate::report::{Analyses, Calibration};

use super::super::request::{NewDocument, SetRole};
use super::analysis::{AnalysisState, RepeatabilitySet};
use super::document::{Document, RobotEntry};
use super::error::WorkbenchError;
use super::import::ImportWizard;
use super::jobs::Job;
use super::jog::{JogModel, JogState};
use super::measure::{MeasurePoll, MeasureState, Note, PlannedPose, Prediction, Step};
use super::session::{SESSION_FORMAT, Session};
use super::settings::{IdentifySettings, SavedSettings};
use super::view::{FitTarget, OverlayPose, ViewState, default_magnification};

/// A message shown to the user without blocking.
#[derive(Debug, Clone, PartialEq)]
pub struct Notification {
    pub text: String,
    /// Something failed (red; stays until closed).
    pub error: bool,
    /// Nothing failed but the user should know (amber; stays until closed): data kept aside
    /// because it does not fit, a parameter the data cannot determine.
    pub warning: bool,
    pub id: u64,
}

/// The last few messages, newest last.
#[derive(Debug, Clone, Default)]
pub struct Notifications {
    pub items: Vec<Notification>,
    next_id: u64,
}

impl Notifications {
    pub fn info(&mut self, text: impl Into<String>) {
        self.push(text.into(), false, false);
    }

    pub fn warning(&mut self, text: impl Into<String>) {
        let text = text.into();
        eprintln!("warning: {text}");
        self.push(text, false, true);
    }

    pub fn error(&mut self, text: impl Into<String>) {
        let text = text.into();
        eprintln!("error: {text}");
        self.push(text, true, false);
    }

    /// An error, or a plain note when it is a cancel (the user's choice, not a failure).
    pub fn report(&mut self, e: &WorkbenchError) {
        if e.is_cancelled() {
            eprintln!("{e}");
            self.info(capitalised(&e.to_string()));
        } else {
            self.error(e.to_string());
        }
    }

    fn push(&mut self, text: String, error: bool, warning: bool) {
        self.next_id += 1;
        self.items.push(Notification {
            text,
            error,
            warning,
            id: self.next_id,
        });
        if self.items.len() > 6 {
            self.items.remove(0);
        }
    }
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// The whole state of the window.
pub struct Workbench {
    pub doc: Document,
    pub jog: JogState,
    pub view: ViewState,
    /// Method, model parts, robust, cross-validation and noise for the next identification:
    /// what `identify`'s flags say, checked as it checks them.
    pub settings: IdentifySettings,
    /// Identification running in the background.
    pub job: Option<Job<CalibrationRun>>,
    /// After a plain run that its noise model cannot explain: the model comparison, run in
    /// the background to tell whether a part explains the residuals.
    pub model_check: Option<Job<ModelChoice>>,
    /// What that comparison found, for the result it was run on.
    pub model_hint: Option<ModelChoice>,
    pub notes: Notifications,
    /// The Analysis tab: repeatability, clearance, maps, planning.
    pub analysis: AnalysisState,
    /// The Measure tab: a live measurement over I++ DME. Its session outlives the document
    /// (File > New keeps the connection); its poses go into the calibration set.
    pub measure: MeasureState,
    /// The CMM features import wizard, while it is open. It belongs to the document: a
    /// new document or the demo closes it.
    pub import: Option<ImportWizard>,
}

impl Workbench {
    /// The workbench with the built-in demo robot and measurements loaded.
    pub fn demo() -> Self {
        let wb = Self::with_document(Document::demo());
        for set in [&wb.doc.calibration, &wb.doc.validation]
            .into_iter()
            .flatten()
        {
            eprintln!("imported {} poses from {}", set.len(), set.source);
        }
        wb
    }

    pub fn with_document(doc: Document) -> Self {
        let robot = doc.robot();
        let mut wb = Self {
            jog: robot.map(JogState::at_home).unwrap_or_default(),
            analysis: AnalysisState::new(robot),
            doc,
            view: ViewState::default(),
            settings: IdentifySettings::default(),
            job: None,
            model_check: None,
            model_hint: None,
            notes: Notifications::default(),
            measure: MeasureState::default(),
            import: None,
        };
        wb.measurements_changed();
        wb
    }

    pub fn robot(&self) -> Option<&Robot> {
        self.doc.robot()
    }

    /// The calibrated robot, once identification has run.
    pub fn calibrated(&self) -> Option<&Robot> {
        self.doc.calibrated()
    }

    /// The model the jog panel drives.
    pub fn jog_robot(&self) -> Option<&Robot> {
        match (self.jog.model, self.calibrated()) {
            (JogModel::Calibrated, Some(r)) => Some(r),
            _ => self.robot(),
        }
    }

    /// The other model, shown as a ghost at the same commanded legs.
    pub fn ghost(&self) -> Option<(&Robot, Pose)> {
        let other = match self.jog.model {
            JogModel::Nominal => self.calibrated()?,
            JogModel::Calibrated => self.robot()?,
        };
        let commanded = self.jog_robot()?.commanded_legs(&self.jog.pose);
        let fk = other.forward_kinematics_from(
            &other.geometric_from_commanded(&commanded),
            &self.jog.pose,
            &FkOptions::default(),
        );
        fk.converged.then_some((other, fk.pose))
    }

    /// Stops identification in progress (its inputs are changing).
    fn stop_identify(&mut self) {
        if let Some(j) = self.job.take() {
            j.cancel();
            eprintln!("identification stopped: its inputs changed");
        }
        self.stop_model_check();
    }

    fn stop_model_check(&mut self) {
        if let Some(j) = self.model_check.take() {
            j.cancel();
        }
        self.model_hint = None;
    }

    // ---- the document ---------------------------------------------------------------

    /// Starts a new document; the Analysis tab's inputs (repeatability run, clearance
    /// model) go too.
    pub fn new_document(&mut self, kind: NewDocument) {
        self.stop_identify();
        let doc = match kind {
            NewDocument::DemoRobot => Document::demo_robot(),
            NewDocument::Empty => Document::empty(),
        };
        let generation = self.doc.generation + 1;
        let notes = std::mem::take(&mut self.notes);
        let measure = std::mem::take(&mut self.measure);
        let camera = self.view.camera;
        *self = Self::with_document(doc);
        self.doc.generation = generation;
        self.notes = notes;
        self.measure = measure;
        self.view.camera = camera;
        self.notes.info(match kind {
            NewDocument::DemoRobot => "New document with the demo robot: import measurements next",
            NewDocument::Empty => "New empty document: open a robot next (File > Open robot…)",
        });
        eprintln!("new document");
    }

    /// Replaces the document with the demo's robot and data.
    pub fn open_demo(&mut self) {
        self.stop_identify();
        let generation = self.doc.generation + 1;
        let notes = std::mem::take(&mut self.notes);
        let measure = std::mem::take(&mut self.measure);
        *self = Self::demo();
        self.doc.generation = generation;
        self.notes = notes;
        self.measure = measure;
        self.notes
            .info("Opened the demo: the SSPM robot with 13 calibration and 20 validation poses");
        eprintln!("opened the demo");
    }

    /// Replaces the robot from a file; on a file error nothing changes. Loaded sets that do
    /// not fit the new robot are kept and marked.
    pub fn open_robot(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a robot file (TOML)")?;
        self.load_robot_text(text, path.display().to_string())
    }

    pub fn load_robot_text(&mut self, text: String, name: String) -> Result<(), WorkbenchError> {
        let entry = RobotEntry::parse(text, name)?;
        eprintln!(
            "loaded robot '{}' from {}",
            entry.robot().name,
            entry.source
        );
        self.stop_identify();
        let note = format!(
            "Loaded robot '{}' from {}",
            entry.robot().name,
            entry.source
        );
        let misfits = self.doc.set_robot(Some(entry));
        self.robot_changed();
        self.notes.info(note);
        for m in misfits {
            self.notes.warning(m);
        }
        Ok(())
    }

    fn robot_changed(&mut self) {
        let robot = self.doc.robot().cloned();
        self.jog = robot.as_ref().map(JogState::at_home).unwrap_or_default();
        self.analysis.robot_changed(robot.as_ref());
        self.measurements_changed();
    }

    fn measurements_changed(&mut self) {
        self.rescale_errors();
        self.jog.model = JogModel::Nominal;
        self.view.fit = Some(FitTarget::Scene);
    }

    /// The magnification for the calibration set's errors, and no selection.
    fn rescale_errors(&mut self) {
        let largest = self
            .doc
            .calibration_fitted()
            .map(|f| f.before.iter().map(|e| e.position_mm).fold(0.0, f64::max));
        if let (Some(robot), Some(largest)) = (self.doc.robot(), largest) {
            self.view.magnification = default_magnification(robot, largest);
        }
        self.view.selected = None;
        self.view.hovered = None;
    }

    /// Imports a measurement CSV as the calibration set; on failure nothing changes.
    pub fn import_measurements(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a measurement CSV")?;
        self.import_text(SetRole::Calibration, text, path.display().to_string())
    }

    /// Imports a validation set (same format); on failure nothing changes.
    pub fn import_validation(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a measurement CSV")?;
        self.import_text(SetRole::Validation, text, path.display().to_string())
    }

    pub fn import_measurements_text(
        &mut self,
        text: String,
        name: String,
    ) -> Result<(), WorkbenchError> {
        self.import_text(SetRole::Calibration, text, name)
    }

    pub fn import_text(
        &mut self,
        role: SetRole,
        text: String,
        name: String,
    ) -> Result<(), WorkbenchError> {
        if role == SetRole::Calibration {
            self.stop_identify();
        }
        let warnings = self.doc.import(role, text, name.clone())?;
        let n = self.doc.set(role).map_or(0, |s| s.len());
        let what = match role {
            SetRole::Calibration => "poses",
            SetRole::Validation => "validation poses",
        };
        eprintln!("imported {n} {what} from {name}");
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        if role == SetRole::Calibration {
            self.measurements_changed();
        }
        self.notes.info(format!("Imported {n} {what} from {name}"));
        for w in warnings {
            self.notes.warning(w);
        }
        Ok(())
    }

    /// Closes a measurement set.
    pub fn close(&mut self, role: SetRole) {
        if role == SetRole::Calibration {
            self.stop_identify();
        }
        if let Some(set) = self.doc.close(role) {
            eprintln!("closed the {} {}", role.name(), set.source);
            self.notes
                .info(format!("Closed the {} {}", role.name(), set.source));
            if role == SetRole::Calibration {
                self.measurements_changed();
            }
        }
    }

    /// The measured poses with the models' predictions, for drawing.
    pub fn overlay(&self) -> Vec<OverlayPose> {
        let Some(f) = self.doc.calibration_fitted() else {
            return Vec::new();
        };
        let run = self.doc.result.as_ref();
        // Once identified, "before" is the run's (instruments registered to the nominal
        // model when the model has frames or a tool).
        let before = run.map_or(&f.before, |r| &r.calibration.before);
        let after = run.map(|r| &r.calibration.after);
        let outliers = run.map(|r| &r.identification.outliers);
        f.data
            .iter()
            .enumerate()
            .map(|(j, meas)| {
                let a = after.and_then(|a| a.get(j));
                let b = before.get(j);
                // Drawn in the base frame: the measurement carried there by the session's
                // frame, each model's target one error vector away from it.
                let measured = a.or(b).map_or(meas.measured, |e| e.measured_in_base);
                let tail = |e: &calib::PoseError| Pose {
                    position: measured.position - e.delta_position,
                    angles: e.model_target.angles,
                };
                OverlayPose {
                    measured,
                    before: b.map(tail),
                    after: a.map(tail),
                    point: meas.kind == MeasuredKind::Point,
                    outlier: outliers.is_some_and(|o| o.iter().any(|o| o.id == meas.id)),
                }
            })
            .collect()
    }

    // ---- identification ---------------------------------------------------------------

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
    /// (FORMATS.md, "Model choice"), then the run with the chosen parts, as one job.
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
    /// (variance factor above [`UNEXPLAINED_VARIANCE`]): in the background, so the result
    /// shows at once and the hint follows when the folds are done.
    fn start_model_check(&mut self, run: &CalibrationRun) {
        if run.model_choice.is_some() || run.identification.variance_factor <= UNEXPLAINED_VARIANCE
        {
            return;
        }
        let Ok((robot, calibration, _)) = self.doc.identification_inputs() else {
            return;
        };
        let nominal = robot.robot().clone();
        let data = calibration.measurements.to_vec();
        let folds = run
            .options
            .folds
            .unwrap_or_else(|| calib::choice::default_folds(data.len()));
        let options = run.options;
        let what = format!("comparing the model parts on {}", calibration.source);
        self.model_check = Some(Job::spawn(
            what,
            0,
            || {},
            move |p| {
                Ok(
                    choose_model(&nominal, &data, &options, folds, &mut |done, _| {
                        p.set(done);
                        !p.cancelled()
                    })
                    .map_err(|e| choice_failed("model check".into(), e))?,
                )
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

    fn finish_model_check(&mut self, outcome: Result<ModelChoice, WorkbenchError>) {
        match outcome {
            Ok(choice) => {
                let used = self.doc.result.as_ref().map(|r| r.options.parts);
                if used.is_some_and(|u| u != choice.parts()) {
                    eprintln!("model check: {}", choice.sentence());
                    self.model_hint = Some(choice);
                }
            }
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
                let mut notes = vec![(
                    format!(
                        "Identification of {} finished in {} iterations: position error before {:.1} µm worst, {:.1} µm rms; after {:.1} µm worst, {:.1} µm rms{outliers}",
                        run.calibration.source,
                        id.iterations,
                        before.max_position_mm * 1e3,
                        before.rms_position_mm * 1e3,
                        after.max_position_mm * 1e3,
                        after.rms_position_mm * 1e3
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

    // ---- live measurement ---------------------------------------------------------------

    /// The model that predicts where the platform is: the calibrated one once identified,
    /// else the nominal robot.
    pub fn live_model(&self) -> Option<Prediction> {
        if let Some(run) = &self.doc.result {
            return Some(Prediction {
                robot: run.robot().clone(),
                name: format!("the calibrated model (from {})", run.calibration.source),
            });
        }
        self.doc.robot.as_ref().map(|r| Prediction {
            robot: r.robot().clone(),
            name: format!("the nominal robot '{}' of {}", r.robot().name, r.source),
        })
    }

    /// The model of the measurement under way, else the one that would start it.
    fn measuring_model(&self) -> Result<Prediction, WorkbenchError> {
        self.measure
            .prediction
            .clone()
            .or_else(|| self.live_model())
            .ok_or_else(|| {
                WorkbenchError::needs(
                    "open a robot first (File > Open robot…): it predicts where the platform is",
                )
            })
    }

    /// Probes the base; the model that predicts the poses is fixed from here on.
    pub fn start_measure_base(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        let model = self.live_model().ok_or_else(|| {
            WorkbenchError::needs(
                "open a robot first (File > Open robot…): it predicts where the platform is",
            )
        })?;
        self.measure.measure_base(wake)?;
        self.measure.prediction = Some(model);
        Ok(())
    }

    /// Probes the plan's next pose (the robot must stand there). The jogged model goes to
    /// its commanded legs, so the 3D view shows the robot where it is probed.
    pub fn start_measure_pose(
        &mut self,
        wake: impl Fn() + Send + Sync + 'static,
    ) -> Result<(), WorkbenchError> {
        if self.measure.prediction.is_none() {
            self.measure.prediction = Some(self.measuring_model()?);
        }
        let legs = self.measure.next_pose().map(|p| p.legs);
        self.measure.measure_next(wake)?;
        if let Some(legs) = legs {
            self.jog_legs(legs);
        }
        Ok(())
    }

    /// Takes the plan to measure from a plan CSV (legs, or commanded poses made legs by the
    /// prediction model).
    pub fn load_measure_plan(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let rows = io::read_plan(path)?;
        let model = self.measuring_model()?;
        let plan = rows
            .into_iter()
            .map(|(id, c)| PlannedPose {
                id,
                legs: match c {
                    io::Commanded::Legs(l) => l,
                    io::Commanded::Pose(p) => model.robot.commanded_legs(&p),
                },
            })
            .collect();
        self.measure.set_plan(plan, path.display().to_string())
    }

    /// Takes the Analysis planner's poses (ids 1…N, as its exports number them) as the
    /// plan, their legs from the prediction model.
    pub fn measure_plan_from_planner(&mut self) -> Result<(), WorkbenchError> {
        let model = self.measuring_model()?;
        let targets = self
            .analysis
            .plan
            .as_ref()
            .map(|p| p.targets.clone())
            .ok_or_else(|| WorkbenchError::needs("plan the poses first (Analysis tab)"))?;
        let plan = targets
            .iter()
            .enumerate()
            .map(|(i, t)| PlannedPose {
                id: crate::measurement::PoseId::from(i + 1),
                legs: model.robot.commanded_legs(t),
            })
            .collect();
        self.measure.set_plan(plan, "the Analysis planner".into())
    }

    /// Where the prediction model puts the platform at the next pose: the ghost in 3D.
    pub fn measure_ghost(&self) -> Option<Pose> {
        let legs = self.measure.next_pose()?.legs;
        let model = self.measuring_model().ok()?;
        let fk = model.robot.forward_kinematics_commanded(&legs);
        fk.converged.then_some(fk.pose)
    }

    /// Takes the Measure tab's news (call each frame); measured poses go into the
    /// calibration set.
    pub fn poll_measure(&mut self, wake: impl Fn() + Send + Sync + 'static) {
        let polled = self.measure.poll();
        self.apply_measure(polled, wake);
    }

    /// Waits for the Measure tab's running step and takes its news (tests, scripts); a
    /// "Measure the rest" goes on to its next step.
    pub fn wait_measure(&mut self) {
        let polled = self.measure.wait();
        self.apply_measure(polled, || {});
    }

    fn apply_measure(&mut self, polled: MeasurePoll, wake: impl Fn() + Send + Sync + 'static) {
        for n in polled.notes {
            match n {
                Note::Info(t) => self.notes.info(t),
                Note::Warning(t) => self.notes.warning(t),
                Note::Error(t) => self.notes.error(t),
            }
        }
        if polled.poses_changed
            && let Err(e) = self.put_live_poses()
        {
            self.notes.report(&e);
        }
        let next = match polled.step {
            Some(Step::Move) => self.measure.run_move(wake),
            Some(Step::Measure) => self.start_measure_pose(wake),
            None => Ok(()),
        };
        if let Err(e) = next {
            self.measure.measuring_rest = false;
            self.notes.report(&e);
        }
    }

    /// Makes the poses measured live the calibration set (all of them, as one set, read
    /// against the robot as an import is). On failure they stay in the Measure tab.
    pub fn put_live_poses(&mut self) -> Result<(), WorkbenchError> {
        let Some((text, name)) = self.measure.measurement_csv() else {
            return Err(WorkbenchError::needs("no pose is measured yet"));
        };
        self.stop_identify();
        let warnings = self.doc.import(SetRole::Calibration, text, name.clone())?;
        for w in warnings {
            eprintln!("warning: {w}");
        }
        eprintln!("calibration set: {name}");
        // As after an import, but the camera stays where the user put it: a pose arrives
        // every few seconds.
        self.rescale_errors();
        Ok(())
    }

    /// The calibration set's name when it was measured live but is not the run's now (it
    /// came back from the recovery file after a crash): the Measure tab offers to go on
    /// with it.
    pub fn live_set_to_continue(&self) -> Option<&str> {
        let set = self.doc.calibration.as_ref()?;
        (self.measure.record.poses.is_empty()
            && set.fitted().is_some()
            && crate::ui::state::measure::live_set_address(&set.source).is_some())
        .then_some(set.source.as_str())
    }

    /// Goes on with the live set in the document: its poses count as measured, the next
    /// pose is the first it lacks, and new poses join it.
    pub fn continue_live_set(&mut self) -> Result<(), WorkbenchError> {
        let Some(set) = self.doc.calibration.as_ref() else {
            return Err(WorkbenchError::needs("no calibration set to go on with"));
        };
        let Some(fitted) = set.fitted() else {
            return Err(WorkbenchError::needs(
                "the calibration set does not fit the robot",
            ));
        };
        if !self.measure.continue_set(&set.source, &fitted.data) {
            return Err(WorkbenchError::needs(format!(
                "'{}' is not a set measured live, or a run is under way",
                set.source
            )));
        }
        // Its name now carries the same count: the document's set is the run's.
        self.put_live_poses()
    }

    /// Whether the calibration set is the one measured live now.
    pub fn live_poses_in_document(&self) -> bool {
        self.doc
            .calibration
            .as_ref()
            .is_some_and(|s| s.source == self.measure.set_name())
    }

    // ---- the CMM features import wizard -------------------------------------------------

    /// Opens the import wizard, or keeps the one open with what it has.
    pub fn open_import(&mut self) -> &mut ImportWizard {
        self.import.get_or_insert_with(ImportWizard::new)
    }

    /// Closes the wizard, leaving the loaded measurements as they were.
    pub fn close_import(&mut self) {
        self.import = None;
    }

    /// The open wizard: its files, map and plan actions need one.
    pub fn wizard(&mut self) -> Result<&mut ImportWizard, WorkbenchError> {
        self.import
            .as_mut()
            .ok_or_else(|| WorkbenchError::needs("the import wizard was closed"))
    }

    /// Adds feature files to the wizard, opening it; each file that fails is reported and
    /// the others are kept. Returns how many were read.
    pub fn add_feature_files(&mut self, paths: &[PathBuf]) -> usize {
        let w = self.open_import();
        let errors = w.add_files(paths);
        let total = w.features.len();
        let added = paths.len() - errors.len();
        for e in errors {
            self.notes.report(&e);
        }
        if added > 0 {
            self.notes.info(format!(
                "{added} feature files read, {total} features in all"
            ));
        }
        added
    }

    /// Writes the wizard's frames as a measurement CSV (the poses it would use).
    pub fn save_frames_csv(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let (text, n) = self.wizard()?.measurement_csv()?;
        io::write_atomic(path, text.as_bytes())?;
        self.notes
            .info(format!("Wrote {n} poses to {}", path.display()));
        Ok(())
    }

    /// Makes the wizard's frames the calibration set and closes it; on failure the wizard
    /// stays open and the old measurements stay loaded.
    pub fn use_imported_frames(&mut self) -> Result<(), WorkbenchError> {
        let w = self.wizard()?;
        let (text, _) = w.measurement_csv()?;
        let name = w.set_name();
        self.import_measurements_text(text, name)?;
        self.import = None;
        Ok(())
    }

    // ---- jogging ------------------------------------------------------------------------

    /// Moves the jogged robot to `pose` if every leg stays inside the stroke.
    pub fn jog_to(&mut self, pose: Pose) -> bool {
        self.jogged()
            .is_some_and(|(jog, robot)| jog.jog_to(robot, pose))
    }

    /// Commands leg lengths: forward kinematics warm-started from the current pose.
    pub fn jog_legs(&mut self, commanded: [f64; LEGS]) -> bool {
        self.jogged()
            .is_some_and(|(jog, robot)| jog.jog_legs(robot, commanded))
    }

    pub fn reset_jog(&mut self) {
        if let Some((jog, robot)) = self.jogged() {
            jog.reset(robot);
        }
    }

    /// The jog state with the model it drives (borrowed apart, so no copy of the robot).
    fn jogged(&mut self) -> Option<(&mut JogState, &Robot)> {
        let robot = match (self.jog.model, self.doc.calibrated()) {
            (JogModel::Calibrated, Some(r)) => r,
            _ => self.doc.robot()?,
        };
        Some((&mut self.jog, robot))
    }

    /// Selects measured pose `j` and drives the jogged model to it (forward kinematics of
    /// its commanded legs).
    pub fn select_pose(&mut self, j: Option<usize>) {
        self.view.selected = j;
        let Some(j) = j else { return };
        let Some(cmd) = self
            .doc
            .calibration_fitted()
            .and_then(|f| f.data.get(j))
            .map(|m| m.commanded_legs)
        else {
            return;
        };
        self.jog_legs(cmd);
    }

    // ---- writing ------------------------------------------------------------------------

    fn run(&self) -> Result<&CalibrationRun, WorkbenchError> {
        self.doc
            .result
            .as_ref()
            .ok_or_else(|| WorkbenchError::needs("run identification first (Identify, Ctrl+R)"))
    }

    fn robot_entry(&self) -> Result<&RobotEntry, WorkbenchError> {
        self.doc
            .robot
            .as_ref()
            .ok_or_else(|| WorkbenchError::needs("open a robot first (File > Open robot…)"))
    }

    pub fn save_calibrated(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let run = self.run()?;
        let extra = &self.robot_entry()?.doc.extra;
        io::write_robot(path, run.robot(), extra, &run.robot_file_comment())?;
        self.wrote(path);
        Ok(())
    }

    pub fn export_json(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let run = self.run()?;
        io::report::IdentifyJson::from_run(run).write(path)?;
        self.wrote(path);
        Ok(())
    }

    /// Writes the HTML report of the calibration with whatever analysis has been made:
    /// repeatability, clearance at the jog pose (and its map), the plan.
    pub fn write_report(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let robot = self.robot_entry()?;
        let set = self
            .doc
            .calibration
            .as_ref()
            .ok_or_else(|| WorkbenchError::needs("import measurements first"))?;
        let fitted = set.fitted().ok_or_else(|| {
            WorkbenchError::needs(format!(
                "the calibration set {} does not fit robot '{}'",
                set.source,
                robot.robot().name
            ))
        })?;
        let a = &self.analysis;
        let clearance = a.clearance_at(robot.robot(), &self.jog.pose).ok();
        let calibration = match &self.doc.result {
            Some(run) => Calibration::Run(run),
            None => Calibration::Nominal {
                robot_source: &robot.source,
                source: &set.source,
                before: &fitted.before,
            },
        };
        let analyses = Analyses {
            repeatability: a
                .repeatability
                .as_ref()
                .map(|s| (s.name.as_str(), s.results.as_slice())),
            clearance: clearance.as_ref(),
            map: a.map.as_ref(),
            plan: a.plan.as_ref(),
        };
        let page = crate::report::html(robot.robot(), calibration, &analyses);
        io::write_atomic(path, page.as_bytes())?;
        self.wrote(path);
        Ok(())
    }

    /// Writes the correction table of the calibrated model over home ±15 mm in x, y, z
    /// (5 mm steps), as `hexcal table` does by default.
    pub fn export_table(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        use crate::analysis::table::{GridAxis, correction_table};
        let run = self.run()?;
        let entry = self.robot_entry()?;
        let nominal = entry.robot();
        let h = nominal.home.to_array();
        let grid = std::array::from_fn(|k| {
            if k < 3 {
                GridAxis {
                    min: h[k] - 15.0,
                    max: h[k] + 15.0,
                    step: 5.0,
                }
            } else {
                GridAxis::fixed(h[k])
            }
        });
        let (rows, skipped) = correction_table(nominal, run.robot(), &grid);
        let comment = format!(
            "Correction table by hexcal {}: commanded legs of the calibrated model (l1..l6) and their change from the nominal {} (dl1..dl6), mm and rad; {skipped} grid poses outside the stroke left out",
            env!("CARGO_PKG_VERSION"),
            entry.source
        );
        io::write_correction_table(path, &rows, &comment)?;
        self.wrote(path);
        Ok(())
    }

    /// Writes the legs that put the calibrated robot (or the nominal one, before
    /// identification) on each target of `targets`.
    pub fn export_legs(&mut self, targets: &Path, out: &Path) -> Result<(), WorkbenchError> {
        let robot = match self.calibrated() {
            Some(r) => r,
            None => self.robot_entry()?.robot(),
        };
        let targets = io::read_targets(targets)?;
        let legs: Vec<_> = targets
            .iter()
            .map(|(id, t)| (id.clone(), robot.commanded_legs(t)))
            .collect();
        io::write_legs(out, &legs)?;
        self.wrote(out);
        Ok(())
    }

    pub fn wrote(&mut self, path: &Path) {
        eprintln!("wrote {}", path.display());
        self.notes.info(format!("Wrote {}", path.display()));
    }

    // ---- sessions -----------------------------------------------------------------------

    /// What the recovery file follows: the document and the Analysis tab's inputs.
    pub fn generation(&self) -> u64 {
        self.doc.generation + self.analysis.inputs_generation
    }

    pub fn session(&self) -> Session {
        let robot = self.doc.robot.as_ref();
        let set = |role| self.doc.set(role);
        Session {
            format: SESSION_FORMAT.into(),
            version: 1,
            robot_name: robot.map(|r| r.source.clone()),
            robot_toml: robot.map(|r| r.text.clone()),
            measurements_name: set(SetRole::Calibration).map(|m| m.source.clone()),
            measurements_csv: set(SetRole::Calibration).map(|m| m.text.clone()),
            validation_name: set(SetRole::Validation).map(|m| m.source.clone()),
            validation_csv: set(SetRole::Validation).map(|m| m.text.clone()),
            method: self.settings.method.name().into(),
            identify: Some(SavedSettings::from(&self.settings)),
            identified: self.doc.result.is_some(),
            camera: self.view.camera,
            magnification: self.view.magnification,
            points_name: self.analysis.repeatability.as_ref().map(|r| r.name.clone()),
            points_csv: self.analysis.repeatability.as_ref().map(|r| r.text.clone()),
            backlash_mm: Some(self.analysis.model.backlash_mm),
            joint_clearance_mm: Some(self.analysis.model.joint_clearance_mm),
        }
    }

    pub fn save_session(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = serde_json::to_string_pretty(&self.session())
            .map_err(|e| io::FileError::new(path, format!("cannot encode the session: {e}")))?;
        io::write_atomic(path, text.as_bytes())?;
        self.wrote(path);
        Ok(())
    }

    /// Loads a session file; on failure nothing changes.
    pub fn load_session(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a hexcal session (JSON)")?;
        let s = Session::parse(&text, path)?;
        self.apply_session(s, path)?;
        eprintln!("loaded session {}", path.display());
        self.notes
            .info(format!("Loaded session {}", path.display()));
        Ok(())
    }

    /// Replaces everything with a session's contents; on failure nothing changes. Sets
    /// that do not fit the session's robot are kept and marked, as on a robot change.
    pub fn apply_session(&mut self, s: Session, origin: &Path) -> Result<(), WorkbenchError> {
        let in_session = |e: WorkbenchError| match e {
            WorkbenchError::File(mut f) => {
                f.message = format!("{} (in session {})", f.message, origin.display());
                WorkbenchError::File(f)
            }
            e => e,
        };
        let method = Method::parse(&s.method).ok_or_else(|| {
            io::FileError::new(
                origin,
                format!(
                    "key 'method': expected fk-loop or ik-residual, found \"{}\"",
                    s.method
                ),
            )
        })?;
        // Parse everything before changing anything.
        let robot = match (&s.robot_toml, &s.robot_name) {
            (Some(toml), name) => Some(
                RobotEntry::parse(toml.clone(), name.clone().unwrap_or_else(|| "robot".into()))
                    .map_err(in_session)?,
            ),
            (None, _) => None,
        };
        let points = match &s.points_csv {
            Some(csv) => Some(
                RepeatabilitySet::parse(
                    csv,
                    s.points_name.clone().unwrap_or_else(|| "points".into()),
                )
                .map_err(in_session)?,
            ),
            None => None,
        };
        let mut clearance = crate::analysis::clearance::ClearanceModel::default();
        if let (Some(b), Some(u)) = (s.backlash_mm, s.joint_clearance_mm) {
            clearance.backlash_mm = b;
            clearance.joint_clearance_mm = u;
            clearance.validate().map_err(|e| {
                io::FileError::new(origin, format!("{e}"))
                    .field("keys 'backlash_mm', 'joint_clearance_mm'")
            })?;
        }
        let mut doc = Document {
            robot,
            ..Document::empty()
        };
        // A set that does not fit the session's robot is kept aside, as on a robot change.
        let mut kept_aside = Vec::new();
        for (role, csv, name) in [
            (
                SetRole::Calibration,
                &s.measurements_csv,
                &s.measurements_name,
            ),
            (SetRole::Validation, &s.validation_csv, &s.validation_name),
        ] {
            let Some(csv) = csv else { continue };
            let name = name.clone().unwrap_or_else(|| role.name().into());
            kept_aside.extend(doc.restore(role, csv.clone(), name).map_err(in_session)?);
        }
        self.stop_identify();
        let generation = self.doc.generation + 1;
        let notes = std::mem::take(&mut self.notes);
        let measure = std::mem::take(&mut self.measure);
        // Features being imported are not the session's: the wizard stays as it was.
        let import = self.import.take();
        *self = Self::with_document(doc);
        self.doc.generation = generation;
        self.notes = notes;
        self.measure = measure;
        self.import = import;
        for note in kept_aside {
            self.notes.warning(note);
        }
        if let Some(p) = points {
            self.analysis.set_repeatability(p);
        }
        self.analysis.model = clearance;
        self.settings = s.identify.unwrap_or_default().settings(method);
        self.view.camera = s.camera;
        self.view.magnification = s.magnification.clamp(1.0, 10_000.0);
        self.view.fit = None;
        if s.identified && self.doc.identification_inputs().is_ok() {
            // Identification is deterministic and takes milliseconds: run it again rather
            // than trusting stored numbers.
            self.identify_blocking()?;
        }
        Ok(())
    }
}

/// A run's residuals this many times the variance its noise model predicts are what no
/// noise explains: the model comparison may find the part that does.
pub const UNEXPLAINED_VARIANCE: f64 = 4.0;

fn choice_failed(set: String, error: CalibError) -> calib::RunError {
    match error {
        CalibError::Cancelled => calib::RunError::Cancelled,
        error => calib::RunError::Identify { set, error },
    }
}
