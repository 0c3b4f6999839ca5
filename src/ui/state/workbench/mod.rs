//! The workbench: the document, the jog, the view, the background identification, the
//! Analysis and Measure tabs' state, the import wizard and the notifications, with the
//! actions a user takes on them (new, open, import, close, identify, jog, save, measure
//! live, import CMM features). No egui and no drawing: views call these and
//! tests drive them directly. Every action on a file logs one line to stderr; a failure is
//! a [`WorkbenchError`] naming the file and line, and leaves what was loaded untouched.
//!
//! The actions are one `impl Workbench` split by what they touch: this file has the
//! document, the view, the jog and the import wizard; `identify` the background
//! identification and the model check; `live` the Measure tab's jobs; `files` what is
//! written and the sessions.

mod controller;
mod files;
mod identify;
mod live;

use std::path::{Path, PathBuf};

use crate::calib::choice::ModelChoice;
use crate::calib::{self, CalibrationRun};
use crate::io;
use crate::measurement::MeasuredKind;
use crate::model::{FkOptions, LEGS, Pose, Robot};

use super::super::format::capitalised;
use super::super::request::{NewDocument, SetRole};
use super::analysis::AnalysisState;
use super::document::{Document, RobotEntry};
use super::error::WorkbenchError;
use super::import::ImportWizard;
use super::jobs::Job;
use super::jog::{JogModel, JogState};
use super::measure::MeasureState;
use super::settings::IdentifySettings;
use super::shown::Shown;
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
    /// the background to tell whether a part explains the residuals (its choice when it
    /// differs from the run's parts).
    pub model_check: Option<Job<Option<ModelChoice>>>,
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
    /// The LinuxCNC config the robot was imported from: Deploy to LinuxCNC writes a copy of
    /// it, and takes its units and home offsets.
    pub linuxcnc_config: Option<std::path::PathBuf>,
    /// The run's tables, sentences and series as the Identify tab and the charts show
    /// them, made once per change of the document, not every frame.
    pub shown: Shown,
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
            linuxcnc_config: None,
            shown: Shown::default(),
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
        self.load_robot_text(text, path.display().to_string())?;
        self.linuxcnc_config = None;
        Ok(())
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
}
