//! The loaded work as a document: the robot (none, or one with its file), the calibration
//! and validation sets, and the calibration run computed from them. Changing the robot
//! never fails because of loaded data: a set that no longer fits is kept, marked with the
//! reason, and checked again whenever the robot changes. A set that does not fit is refused
//! at import (the loaded one stays), with the legs and the distances that do not fit. Every
//! change bumps [`Document::generation`], which the recovery file and the 3D view follow.
//! No egui here.

use std::path::Path;

use crate::calib::{self, CalibrationRun, NamedData, PoseError, check_fit};
use crate::io::{self, RobotDocument};
use crate::measurement::Measurement;
use crate::model::Robot;
use crate::present::{ErrorScale, Presentation};

use super::super::format::error_pair;
use super::super::request::SetRole;
use super::error::WorkbenchError;

/// The built-in demo: the illustrative SSPM robot and its simulated 13-pose experiment.
pub const DEMO_ROBOT: &str = include_str!("../../../assets/robots/sspm.toml");
pub const DEMO_MEASUREMENTS: &str =
    include_str!("../../../assets/datasets/sspm-demo/measurements.csv");
pub const DEMO_VALIDATION: &str = include_str!("../../../assets/datasets/sspm-demo/validation.csv");
pub const DEMO_VALIDATION_NAME: &str = "assets/datasets/sspm-demo/validation.csv (built in)";
pub const DEMO_ROBOT_NAME: &str = "assets/robots/sspm.toml (built in)";
pub const DEMO_MEASUREMENTS_NAME: &str = "assets/datasets/sspm-demo/measurements.csv (built in)";

/// The robot of the document and the file it came from.
#[derive(Debug, Clone)]
pub struct RobotEntry {
    pub doc: RobotDocument,
    /// Where it was read, as shown to people.
    pub source: String,
    /// The file's text, kept for sessions and the recovery file.
    pub text: String,
}

impl RobotEntry {
    /// Parses a robot file's text; on failure nothing is made.
    pub fn parse(text: String, source: String) -> Result<Self, WorkbenchError> {
        let doc = io::parse_robot(&text, Path::new(&source))?;
        Ok(Self { doc, source, text })
    }

    pub fn demo() -> Self {
        match Self::parse(DEMO_ROBOT.into(), DEMO_ROBOT_NAME.into()) {
            Ok(r) => r,
            // The file is compiled in and tested; a broken one is a bug, not user data.
            Err(e) => panic!("the built-in robot file is broken: {e}"),
        }
    }

    pub fn robot(&self) -> &Robot {
        &self.doc.robot
    }
}

/// A measurement set read against the current robot.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub data: Vec<Measurement>,
    /// The reader's warnings (legs near or past the stroke, …).
    pub warnings: Vec<String>,
    /// Errors of the nominal model, per pose.
    pub before: Vec<PoseError>,
}

/// Whether a set can be used with the current robot.
#[derive(Debug, Clone)]
pub enum Fit {
    Fits(Fitted),
    /// Kept, but not usable with this robot; the reason in words a user acts on.
    DoesNotFit(String),
}

/// One measurement set of the document: its source and text (re-read when the robot
/// changes, since commanded poses become legs through the robot) and how it fits.
#[derive(Debug, Clone)]
pub struct DataSet {
    pub role: SetRole,
    pub source: String,
    pub text: String,
    pub fit: Fit,
}

impl DataSet {
    /// The poses, when the set fits the robot.
    pub fn fitted(&self) -> Option<&Fitted> {
        match &self.fit {
            Fit::Fits(f) => Some(f),
            Fit::DoesNotFit(_) => None,
        }
    }

    pub fn misfit(&self) -> Option<&str> {
        match &self.fit {
            Fit::Fits(_) => None,
            Fit::DoesNotFit(why) => Some(why),
        }
    }

    pub fn len(&self) -> usize {
        self.fitted().map_or(0, |f| f.data.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn named(&self) -> Option<NamedData<'_>> {
        self.fitted().map(|f| NamedData {
            source: &self.source,
            measurements: &f.data,
        })
    }
}

/// The sentence for a set kept aside because it does not fit the robot.
fn kept_aside(set: &DataSet, why: &str) -> String {
    format!(
        "The {} {} does not fit this robot and is kept aside: {why}",
        set.role.name(),
        set.source
    )
}

/// Reads a measurement set against `robot`. A file error is an error; a set that reads but
/// does not fit the robot is [`Fit::DoesNotFit`].
fn read_set(
    robot: &Robot,
    role: SetRole,
    text: String,
    source: String,
) -> Result<DataSet, WorkbenchError> {
    let file = io::parse_measurements(&text, Path::new(&source), robot)?;
    let fit = match check_fit(robot, &file.measurements) {
        Ok(before) => Fit::Fits(Fitted {
            data: file.measurements,
            warnings: file.warnings,
            before,
        }),
        Err(why) => Fit::DoesNotFit(why.to_string()),
    };
    Ok(DataSet {
        role,
        source,
        text,
        fit,
    })
}

/// The whole loaded work.
#[derive(Debug, Clone, Default)]
pub struct Document {
    pub robot: Option<RobotEntry>,
    pub calibration: Option<DataSet>,
    pub validation: Option<DataSet>,
    /// The last identification, computed from the robot and sets it names; cleared when
    /// the robot or the calibration set changes.
    pub result: Option<CalibrationRun>,
    /// Bumped on every change.
    pub generation: u64,
}

impl Document {
    /// Nothing loaded.
    pub fn empty() -> Self {
        Self::default()
    }

    /// The demo robot with no data.
    pub fn demo_robot() -> Self {
        Self {
            robot: Some(RobotEntry::demo()),
            ..Self::default()
        }
    }

    /// The demo robot with its 13 calibration and 20 validation poses.
    pub fn demo() -> Self {
        let mut d = Self::demo_robot();
        for (role, text, name) in [
            (
                SetRole::Calibration,
                DEMO_MEASUREMENTS,
                DEMO_MEASUREMENTS_NAME,
            ),
            (SetRole::Validation, DEMO_VALIDATION, DEMO_VALIDATION_NAME),
        ] {
            if let Err(e) = d.import(role, text.into(), name.into()) {
                panic!("the built-in demo data is broken: {e}");
            }
        }
        d
    }

    pub fn robot(&self) -> Option<&Robot> {
        self.robot.as_ref().map(RobotEntry::robot)
    }

    pub fn set(&self, role: SetRole) -> Option<&DataSet> {
        match role {
            SetRole::Calibration => self.calibration.as_ref(),
            SetRole::Validation => self.validation.as_ref(),
        }
    }

    fn slot(&mut self, role: SetRole) -> &mut Option<DataSet> {
        match role {
            SetRole::Calibration => &mut self.calibration,
            SetRole::Validation => &mut self.validation,
        }
    }

    /// The calibration set's poses, when it fits.
    pub fn calibration_fitted(&self) -> Option<&Fitted> {
        self.calibration.as_ref().and_then(DataSet::fitted)
    }

    pub fn calibrated(&self) -> Option<&Robot> {
        self.result.as_ref().map(CalibrationRun::robot)
    }

    fn touch(&mut self) {
        self.generation += 1;
    }

    /// Replaces the robot. Each loaded set is read again against it; one that no longer
    /// fits is kept and marked. Returns a sentence per set whose fit changed.
    pub fn set_robot(&mut self, entry: Option<RobotEntry>) -> Vec<String> {
        self.robot = entry;
        self.result = None;
        let mut notes = Vec::new();
        for role in [SetRole::Calibration, SetRole::Validation] {
            let Some(set) = self.slot(role).take() else {
                continue;
            };
            let was_fit = set.fitted().is_some();
            let (text, source) = (set.text, set.source);
            // A text that read before reads again; if not, it is kept aside like a misfit.
            let reread = self
                .read(role, text.clone(), source.clone())
                .unwrap_or_else(|e| DataSet {
                    role,
                    source,
                    text,
                    fit: Fit::DoesNotFit(e.to_string()),
                });
            match (&reread.fit, was_fit) {
                (Fit::DoesNotFit(why), _) => notes.push(kept_aside(&reread, why)),
                (Fit::Fits(_), false) => notes.push(format!(
                    "The {} {} fits this robot again",
                    role.name(),
                    reread.source
                )),
                (Fit::Fits(_), true) => {}
            }
            *self.slot(role) = Some(reread);
        }
        self.touch();
        notes
    }

    /// Reads a set against the current robot (without one, it does not fit).
    fn read(&self, role: SetRole, text: String, source: String) -> Result<DataSet, WorkbenchError> {
        match self.robot() {
            Some(robot) => read_set(robot, role, text, source),
            None => Ok(DataSet {
                role,
                source,
                text,
                fit: Fit::DoesNotFit("no robot is loaded (File > Open robot…)".into()),
            }),
        }
    }

    /// Puts a set in `role` as a session brings it back: a file error is an error, a set
    /// that does not fit the robot is kept aside (and the sentence saying so returned).
    pub fn restore(
        &mut self,
        role: SetRole,
        text: String,
        source: String,
    ) -> Result<Option<String>, WorkbenchError> {
        let set = self.read(role, text, source)?;
        let note = set.misfit().map(|why| kept_aside(&set, why));
        *self.slot(role) = Some(set);
        self.touch();
        Ok(note)
    }

    /// Imports a measurement set's text into `role`. A file error, or a set that does not
    /// fit the robot, is refused and the loaded set stays. Returns the reader's warnings.
    pub fn import(
        &mut self,
        role: SetRole,
        text: String,
        source: String,
    ) -> Result<Vec<String>, WorkbenchError> {
        let Some(robot) = self.robot() else {
            return Err(WorkbenchError::needs(format!(
                "{source}: open the robot these poses were measured on first (File > Open robot…): the measurements are read against it"
            )));
        };
        let set = read_set(robot, role, text, source.clone())?;
        if let Fit::DoesNotFit(why) = &set.fit {
            return Err(WorkbenchError::DoesNotFit {
                set: source,
                why: why.clone(),
            });
        }
        let warnings = set.fitted().map(|f| f.warnings.clone()).unwrap_or_default();
        match role {
            SetRole::Calibration => self.result = None,
            SetRole::Validation => {
                if let (Some(run), Some(named)) = (&mut self.result, set.named()) {
                    let before = set.fitted().map(|f| f.before.clone()).unwrap_or_default();
                    if run.set_validation(named, before).is_err() {
                        run.validation = None;
                    }
                }
            }
        }
        *self.slot(role) = Some(set);
        self.touch();
        Ok(warnings)
    }

    /// Closes a set; a result computed from the calibration set goes with it.
    pub fn close(&mut self, role: SetRole) -> Option<DataSet> {
        let set = self.slot(role).take()?;
        match role {
            SetRole::Calibration => self.result = None,
            SetRole::Validation => {
                if let Some(run) = &mut self.result {
                    run.validation = None;
                }
            }
        }
        self.touch();
        Some(set)
    }

    /// What identification runs on, or why it cannot start (in words to act on).
    pub fn identification_inputs(
        &self,
    ) -> Result<(&RobotEntry, NamedData<'_>, Option<NamedData<'_>>), WorkbenchError> {
        let robot = self
            .robot
            .as_ref()
            .ok_or_else(|| WorkbenchError::needs("open a robot first (File > Open robot…)"))?;
        let set = self.calibration.as_ref().ok_or_else(|| {
            WorkbenchError::needs(
                "import measurements first (File > Import measurements… or Import CMM features…)",
            )
        })?;
        if let Some(why) = set.misfit() {
            return Err(WorkbenchError::needs(format!(
                "the calibration set {} does not fit robot '{}': {why} Open the robot it was measured on, or import poses measured on this one.",
                set.source,
                robot.robot().name
            )));
        }
        let named = set
            .named()
            .ok_or_else(|| WorkbenchError::needs("no poses"))?;
        if named.measurements.len() < calib::MIN_POSES {
            return Err(WorkbenchError::needs(format!(
                "{}: identification needs at least {} poses, the set has {}",
                set.source,
                calib::MIN_POSES,
                named.measurements.len()
            )));
        }
        let validation = self.validation.as_ref().and_then(DataSet::named);
        Ok((robot, named, validation))
    }

    /// The unit and digits of the document's errors: the run's once identified, else those
    /// of the calibration set's nominal errors.
    pub fn error_scale(&self) -> ErrorScale {
        match (self.result.as_ref(), self.robot()) {
            (Some(run), Some(nominal)) => Presentation::new(run, nominal).error_scale(),
            _ => ErrorScale::of_all(
                self.calibration_fitted()
                    .into_iter()
                    .flat_map(|f| f.before.iter().map(|e| e.position_mm)),
            ),
        }
    }

    /// Calibration pose `j`'s errors as people read them: `before: 12.30 µm, 0.4000 mrad`
    /// and, once identified, `after: …` (the pose table and the 3D view's box show these),
    /// in `scale` ([`Document::error_scale`], which the window keeps in its `Shown`).
    pub fn pose_error_lines(&self, j: usize, scale: &ErrorScale) -> Vec<String> {
        let before = self.calibration_fitted().and_then(|f| f.before.get(j));
        let after = self
            .result
            .as_ref()
            .and_then(|r| r.calibration.after.get(j));
        [("before", before), ("after", after)]
            .into_iter()
            .filter_map(|(name, e)| {
                e.map(|e| format!("{name}: {}", error_pair(scale, e.position_mm, e.angle_rad)))
            })
            .collect()
    }

    /// Keeps a finished run if it was computed from what is loaded now.
    pub fn set_result(&mut self, run: CalibrationRun) -> bool {
        let current = self.robot.as_ref().map(|r| r.source.as_str()) == Some(&run.robot_source)
            && self.calibration.as_ref().map(|s| s.source.as_str())
                == Some(&run.calibration.source);
        if current {
            self.result = Some(run);
            self.touch();
        }
        current
    }
}
