//! What the workbench writes and reads back: the calibrated robot, the JSON, the report, the
//! residual table and compensated legs (each written to a temporary file, then renamed), and
//! the session that restores the document, the settings, the jog's pivot and axes and the
//! Analysis tab.

use crate::calib::{CalibrationRun, Method};
use crate::io;
use crate::model::Axes;
use crate::report::{Analyses, Calibration};
use crate::ui::request::SetRole;
use crate::ui::state::analysis::{AccuracySet, RepeatabilitySet};
use crate::ui::state::document::{Document, RobotEntry};
use crate::ui::state::error::WorkbenchError;
use crate::ui::state::session::{SESSION_FORMAT, Session};
use crate::ui::state::settings::SavedSettings;
use nalgebra::Vector3;
use std::path::Path;

use super::Workbench;

impl Workbench {
    pub(super) fn run(&self) -> Result<&CalibrationRun, WorkbenchError> {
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
        let entry = self.robot_entry()?;
        let source = Path::new(&entry.source);
        // A nominal robot read from a file is named in the calibrated one, so that deploying
        // it finds the controller's kinematics; the built-in demo's has no file to name.
        let extra = if source.is_file() && source.extension().is_some_and(|e| e == "toml") {
            io::naming_nominal(&entry.doc.extra, source, path)
        } else {
            entry.doc.extra.clone()
        };
        io::write_robot(path, run.robot(), &extra, &run.robot_file_comment())?;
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
            accuracy: None,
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
            accuracy_name: self.analysis.accuracy.as_ref().map(|a| a.name.clone()),
            accuracy_csv: self.analysis.accuracy.as_ref().map(|a| a.text.clone()),
            accuracy_earlier_name: self
                .analysis
                .accuracy_earlier
                .as_ref()
                .map(|a| a.name.clone()),
            accuracy_earlier_csv: self
                .analysis
                .accuracy_earlier
                .as_ref()
                .map(|a| a.text.clone()),
            backlash_mm: Some(self.analysis.model.backlash_mm),
            joint_clearance_mm: Some(self.analysis.model.joint_clearance_mm),
            jog_pivot_mm: Some(self.jog.pivot.into()),
            jog_axes: Some(self.jog.axes.name().into()),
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
        // Parse everything before changing anything.
        let parsed = parse_session(&s, origin)?;
        let in_session = |e| in_session(e, origin);
        let mut doc = Document {
            robot: parsed.robot,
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
        if let Some(p) = parsed.points {
            self.analysis.set_repeatability(p);
        }
        self.analysis.accuracy = parsed.accuracy;
        self.analysis.accuracy_earlier = parsed.accuracy_earlier;
        self.analysis.model = parsed.clearance;
        self.settings = s.identify.unwrap_or_default().settings(parsed.method);
        self.view.camera = s.camera;
        self.view.magnification = s.magnification.clamp(1.0, 10_000.0);
        self.view.fit = None;
        if let Some(p) = parsed.pivot {
            self.jog.pivot = p;
        }
        self.jog.axes = parsed.axes;
        if s.identified && self.doc.identification_inputs().is_ok() {
            // Identification is deterministic and takes milliseconds: run it again rather
            // than trusting stored numbers.
            self.identify_blocking()?;
        }
        Ok(())
    }
}

/// What a session file gives besides its data sets, each part checked.
struct ParsedSession {
    method: Method,
    robot: Option<RobotEntry>,
    points: Option<RepeatabilitySet>,
    accuracy: Option<AccuracySet>,
    accuracy_earlier: Option<AccuracySet>,
    clearance: crate::analysis::clearance::ClearanceModel,
    axes: Axes,
    pivot: Option<Vector3<f64>>,
}

/// Every part of `s` parsed and checked, or the first that is not, naming the session
/// file `origin`.
fn parse_session(s: &Session, origin: &Path) -> Result<ParsedSession, WorkbenchError> {
    let in_session = |e| in_session(e, origin);
    let method = Method::parse(&s.method).ok_or_else(|| {
        io::FileError::new(
            origin,
            format!(
                "key 'method': expected fk-loop or ik-residual, found \"{}\"",
                s.method
            ),
        )
    })?;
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
    let accuracy_set = |csv: &Option<String>, name: &Option<String>| match csv {
        Some(csv) => AccuracySet::parse(csv, name.clone().unwrap_or_else(|| "accuracy".into()))
            .map(Some)
            .map_err(in_session),
        None => Ok(None),
    };
    let accuracy = accuracy_set(&s.accuracy_csv, &s.accuracy_name)?;
    let accuracy_earlier = accuracy_set(&s.accuracy_earlier_csv, &s.accuracy_earlier_name)?;
    let mut clearance = crate::analysis::clearance::ClearanceModel::default();
    if let (Some(b), Some(u)) = (s.backlash_mm, s.joint_clearance_mm) {
        clearance.backlash_mm = b;
        clearance.joint_clearance_mm = u;
        clearance.validate().map_err(|e| {
            io::FileError::new(origin, format!("{e}"))
                .field("keys 'backlash_mm', 'joint_clearance_mm'")
        })?;
    }
    let axes = match s.jog_axes.as_deref() {
        None => Axes::Base,
        Some(a) => Axes::parse(a).ok_or_else(|| {
            io::FileError::new(
                origin,
                format!("key 'jog_axes': expected \"base\" or \"platform\", found \"{a}\""),
            )
        })?,
    };
    let pivot = match s.jog_pivot_mm {
        Some(p) if p.iter().all(|v| v.is_finite()) => Some(Vector3::from(p)),
        Some(_) => {
            return Err(io::FileError::new(
                origin,
                "key 'jog_pivot_mm': expected three finite numbers (mm)",
            )
            .into());
        }
        None => None,
    };
    Ok(ParsedSession {
        method,
        robot,
        points,
        accuracy,
        accuracy_earlier,
        clearance,
        axes,
        pivot,
    })
}

/// A file error inside a session names the session too.
fn in_session(e: WorkbenchError, origin: &Path) -> WorkbenchError {
    match e {
        WorkbenchError::File(mut f) => {
            f.message = format!("{} (in session {})", f.message, origin.display());
            WorkbenchError::File(f)
        }
        e => e,
    }
}
