//! The workbench's state and the actions a user takes on it (load, import, identify, jog,
//! save), with no drawing. Panels call these; tests drive them directly. Every action that
//! touches a file logs one line to stderr and reports failure as a message that names the
//! file and line, leaving what was loaded untouched.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, channel};
use std::time::Instant;

use crate::calib::{self, Identification, IdentifyOptions, Method, PoseError};
use crate::io::{self, RobotDocument};
use crate::measurement::Measurement;
use crate::model::{FkOptions, LEGS, Pose, Robot};
use crate::render::OrbitCamera;

use super::scene::{ErrorShow, OverlayPose, default_magnification};

/// The built-in demo: the illustrative SSPM robot and its simulated 13-pose experiment.
pub const DEMO_ROBOT: &str = include_str!("../../assets/robots/sspm.toml");
pub const DEMO_MEASUREMENTS: &str =
    include_str!("../../assets/datasets/sspm-demo/measurements.csv");
pub const DEMO_VALIDATION: &str = include_str!("../../assets/datasets/sspm-demo/validation.csv");
pub const DEMO_VALIDATION_NAME: &str = "assets/datasets/sspm-demo/validation.csv (built in)";
pub const DEMO_ROBOT_NAME: &str = "assets/robots/sspm.toml (built in)";
pub const DEMO_MEASUREMENTS_NAME: &str = "assets/datasets/sspm-demo/measurements.csv (built in)";

/// Which model the jog panel drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JogModel {
    #[default]
    Nominal,
    Calibrated,
}

/// How the jog panel commands the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JogMode {
    #[default]
    Pose,
    Legs,
}

/// The jogged robot: its pose and the commanded legs that produce it.
#[derive(Debug, Clone)]
pub struct JogState {
    pub pose: Pose,
    pub mode: JogMode,
    pub model: JogModel,
    /// Commanded legs for leg-length mode (mm).
    pub legs: [f64; LEGS],
    /// Index into [`JOG_STEPS`].
    pub step: usize,
    /// Newton steps of the last forward kinematics.
    pub fk_iterations: Option<usize>,
    /// Why the last request was refused, if it was.
    pub message: Option<String>,
}

/// Jog steps: (label, mm, degrees).
pub const JOG_STEPS: [(&str, f64, f64); 5] = [
    ("1 µm / 0.001°", 0.001, 0.001),
    ("10 µm / 0.01°", 0.01, 0.01),
    ("0.1 mm / 0.1°", 0.1, 0.1),
    ("1 mm / 1°", 1.0, 1.0),
    ("5 mm / 5°", 5.0, 5.0),
];

/// The measurement set in use.
#[derive(Debug, Clone)]
pub struct MeasurementSet {
    pub name: String,
    pub text: String,
    pub data: Vec<Measurement>,
    pub warnings: Vec<String>,
    /// Errors of the nominal model, per pose.
    pub before: Vec<PoseError>,
}

/// A finished identification and the errors it leaves.
#[derive(Debug, Clone)]
pub struct IdentifyResult {
    pub identification: Identification,
    pub before: Vec<PoseError>,
    pub after: Vec<PoseError>,
    /// Errors of the calibrated model on the validation set, when one is loaded.
    pub validation_after: Option<Vec<PoseError>>,
    pub elapsed_ms: f64,
}

enum WorkerMsg {
    Progress(usize, f64),
    Done(Box<Result<IdentifyResult, String>>),
}

/// Identification running on a background thread.
pub struct IdentifyJob {
    rx: Receiver<WorkerMsg>,
    cancel: Arc<AtomicBool>,
    pub started: Instant,
    pub iteration: usize,
    pub cost: f64,
    pub method: Method,
}

impl IdentifyJob {
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

/// A message shown to the user without blocking.
#[derive(Debug, Clone, PartialEq)]
pub struct Notification {
    pub text: String,
    pub error: bool,
    pub id: u64,
}

/// The whole state of the workbench.
pub struct Workbench {
    pub nominal: RobotDocument,
    pub robot_name: String,
    pub robot_text: String,
    pub measurements: Option<MeasurementSet>,
    /// Poses measured for checking only: evaluated before and after, never identified on.
    pub validation: Option<MeasurementSet>,
    pub result: Option<IdentifyResult>,
    pub job: Option<IdentifyJob>,
    pub method: Method,
    pub jog: JogState,
    pub camera: OrbitCamera,
    pub show: ErrorShow,
    pub magnification: f32,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    pub notifications: Vec<Notification>,
    next_id: u64,
    /// Set whenever the scene's extent changes, so the view can refit.
    pub fit_requested: bool,
    /// The Analysis tab: repeatability, clearance, maps, planning.
    pub analysis: super::analysis::AnalysisState,
}

impl Workbench {
    /// The workbench with the built-in demo robot and measurements loaded.
    pub fn demo() -> Self {
        let doc = io::parse_robot(DEMO_ROBOT, Path::new(DEMO_ROBOT_NAME))
            .unwrap_or_else(|e| panic!("the built-in robot file is broken: {e}"));
        let mut wb = Self::with_robot(doc, DEMO_ROBOT_NAME.into(), DEMO_ROBOT.into());
        if let Err(e) = wb.import_measurements_text(
            DEMO_MEASUREMENTS.to_string(),
            DEMO_MEASUREMENTS_NAME.to_string(),
        ) {
            wb.notify_error(e);
        }
        if let Err(e) = wb.import_validation_text(
            DEMO_VALIDATION.to_string(),
            DEMO_VALIDATION_NAME.to_string(),
        ) {
            wb.notify_error(e);
        }
        wb
    }

    pub fn with_robot(doc: RobotDocument, name: String, text: String) -> Self {
        let home = doc.robot.home;
        let legs = doc.robot.commanded_legs(&home);
        let analysis = super::analysis::AnalysisState::new(&doc.robot);
        Self {
            nominal: doc,
            robot_name: name,
            robot_text: text,
            measurements: None,
            validation: None,
            result: None,
            job: None,
            method: Method::FkLoop,
            jog: JogState {
                pose: home,
                mode: JogMode::Pose,
                model: JogModel::Nominal,
                legs,
                step: 3,
                fk_iterations: None,
                message: None,
            },
            camera: OrbitCamera::default(),
            show: ErrorShow::Both,
            magnification: 100.0,
            selected: None,
            hovered: None,
            notifications: Vec::new(),
            next_id: 0,
            fit_requested: true,
            analysis,
        }
    }

    pub fn notify(&mut self, text: impl Into<String>) {
        self.push_note(text.into(), false);
    }

    pub fn notify_error(&mut self, text: impl Into<String>) {
        let text = text.into();
        eprintln!("error: {text}");
        self.push_note(text, true);
    }

    fn push_note(&mut self, text: String, error: bool) {
        self.next_id += 1;
        self.notifications.push(Notification {
            text,
            error,
            id: self.next_id,
        });
        if self.notifications.len() > 6 {
            self.notifications.remove(0);
        }
    }

    /// The calibrated robot, once identification has run.
    pub fn calibrated(&self) -> Option<&Robot> {
        self.result.as_ref().map(|r| &r.identification.robot)
    }

    /// The model the jog panel drives.
    pub fn jog_robot(&self) -> &Robot {
        match (self.jog.model, self.calibrated()) {
            (JogModel::Calibrated, Some(r)) => r,
            _ => &self.nominal.robot,
        }
    }

    /// The other model, shown as a ghost at the same commanded legs.
    pub fn ghost(&self) -> Option<(&Robot, Pose)> {
        let other = match self.jog.model {
            JogModel::Nominal => self.calibrated()?,
            JogModel::Calibrated => &self.nominal.robot,
        };
        let commanded = self.jog_robot().commanded_legs(&self.jog.pose);
        let fk = other.forward_kinematics_from(
            &other.geometric_from_commanded(&commanded),
            &self.jog.pose,
            &FkOptions::default(),
        );
        fk.converged.then_some((other, fk.pose))
    }

    // ---- files ------------------------------------------------------------------------

    /// Replaces the robot from a file; on failure nothing changes.
    pub fn open_robot(&mut self, path: &Path) -> Result<(), String> {
        let text = io::read_text(path, "a robot file (TOML)").map_err(|e| e.to_string())?;
        self.load_robot_text(text, path.display().to_string())
    }

    pub fn load_robot_text(&mut self, text: String, name: String) -> Result<(), String> {
        let doc = io::parse_robot(&text, Path::new(&name)).map_err(|e| e.to_string())?;
        // Measurements given as cmd_* poses depend on the nominal robot: re-read them.
        let reread = |set: &Option<MeasurementSet>| -> Result<Option<MeasurementSet>, String> {
            match set {
                Some(m) => Self::parse_measurement_set(&doc.robot, m.text.clone(), m.name.clone())
                    .map(Some)
                    .map_err(|e| format!("{e} (with the new robot {name})")),
                None => Ok(None),
            }
        };
        let remeasured = reread(&self.measurements)?;
        let revalidated = reread(&self.validation)?;
        eprintln!("loaded robot '{}' from {name}", doc.robot.name);
        let camera = self.camera;
        let show = self.show;
        let method = self.method;
        let notes = std::mem::take(&mut self.notifications);
        let next_id = self.next_id;
        let job = self.job.take();
        if let Some(j) = &job {
            j.cancel();
        }
        // Repeatability and the clearance model belong to the machine's data, not the model.
        let repeatability = self.analysis.repeatability.take();
        let clearance = self.analysis.model;
        *self = Self::with_robot(doc, name.clone(), text);
        self.analysis.repeatability = repeatability;
        self.analysis.model = clearance;
        self.camera = camera;
        self.show = show;
        self.method = method;
        self.notifications = notes;
        self.next_id = next_id;
        if let Some(m) = remeasured {
            self.set_measurements(m);
        }
        self.validation = revalidated;
        self.notify(format!(
            "Loaded robot '{}' from {name}",
            self.nominal.robot.name
        ));
        Ok(())
    }

    fn parse_measurement_set(
        robot: &Robot,
        text: String,
        name: String,
    ) -> Result<MeasurementSet, String> {
        let file =
            io::parse_measurements(&text, Path::new(&name), robot).map_err(|e| e.to_string())?;
        let before =
            calib::pose_errors(robot, &file.measurements).map_err(|e| format!("{name}: {e}"))?;
        Ok(MeasurementSet {
            name,
            text,
            data: file.measurements,
            warnings: file.warnings,
            before,
        })
    }

    /// Imports a measurement CSV; on failure nothing changes.
    pub fn import_measurements(&mut self, path: &Path) -> Result<(), String> {
        let text = io::read_text(path, "a measurement CSV").map_err(|e| e.to_string())?;
        self.import_measurements_text(text, path.display().to_string())
    }

    pub fn import_measurements_text(&mut self, text: String, name: String) -> Result<(), String> {
        let set = Self::parse_measurement_set(&self.nominal.robot, text, name)?;
        eprintln!("imported {} poses from {}", set.data.len(), set.name);
        for w in &set.warnings {
            eprintln!("warning: {w}");
        }
        let note = format!("Imported {} poses from {}", set.data.len(), set.name);
        let warnings = set.warnings.clone();
        self.set_measurements(set);
        self.notify(note);
        for w in warnings {
            self.notify_error(w);
        }
        Ok(())
    }

    /// Imports a validation set (same format); on failure nothing changes.
    pub fn import_validation(&mut self, path: &Path) -> Result<(), String> {
        let text = io::read_text(path, "a measurement CSV").map_err(|e| e.to_string())?;
        self.import_validation_text(text, path.display().to_string())
    }

    pub fn import_validation_text(&mut self, text: String, name: String) -> Result<(), String> {
        let set = Self::parse_measurement_set(&self.nominal.robot, text, name)?;
        eprintln!(
            "imported {} validation poses from {}",
            set.data.len(),
            set.name
        );
        let note = format!(
            "Imported {} validation poses from {}",
            set.data.len(),
            set.name
        );
        if let Some(r) = &mut self.result {
            r.validation_after = calib::pose_errors(&r.identification.robot, &set.data).ok();
        }
        self.validation = Some(set);
        self.notify(note);
        Ok(())
    }

    fn set_measurements(&mut self, set: MeasurementSet) {
        if let Some(j) = self.job.take() {
            j.cancel();
        }
        let largest = set.before.iter().map(|e| e.position_mm).fold(0.0, f64::max);
        self.magnification = default_magnification(&self.nominal.robot, largest);
        self.measurements = Some(set);
        self.result = None;
        self.selected = None;
        self.hovered = None;
        self.jog.model = JogModel::Nominal;
        self.fit_requested = true;
    }

    /// The measured poses with the models' predictions, for drawing.
    pub fn overlay(&self) -> Vec<OverlayPose> {
        let Some(m) = &self.measurements else {
            return Vec::new();
        };
        m.data
            .iter()
            .enumerate()
            .map(|(j, meas)| OverlayPose {
                measured: meas.measured,
                before: m.before.get(j).map(|e| e.model),
                after: self
                    .result
                    .as_ref()
                    .and_then(|r| r.after.get(j))
                    .map(|e| e.model),
            })
            .collect()
    }

    // ---- identification ---------------------------------------------------------------

    /// Starts identification on a background thread; `wake` is called on every report so
    /// the window can repaint.
    pub fn start_identify(&mut self, wake: impl Fn() + Send + 'static) -> Result<(), String> {
        if self.job.is_some() {
            return Err("identification is already running".into());
        }
        let Some(m) = &self.measurements else {
            return Err("import measurements first (Data, Import measurements…)".into());
        };
        if m.data.len() < calib::MIN_POSES {
            return Err(format!(
                "{}: identification needs at least {} poses, the file has {}",
                m.name,
                calib::MIN_POSES,
                m.data.len()
            ));
        }
        let robot = self.nominal.robot.clone();
        let data = m.data.clone();
        let before = m.before.clone();
        let validation = self.validation.as_ref().map(|v| v.data.clone());
        let options = IdentifyOptions {
            method: self.method,
            ..Default::default()
        };
        let (tx, rx) = channel();
        let cancel = Arc::new(AtomicBool::new(false));
        let stop = cancel.clone();
        eprintln!(
            "identification started: {} poses from {}, method {}",
            data.len(),
            m.name,
            self.method.name()
        );
        let started = Instant::now();
        std::thread::spawn(move || {
            let progress_tx = tx.clone();
            let outcome = calib::identify_with_progress(&robot, &data, &options, &mut |i, c| {
                let _ = progress_tx.send(WorkerMsg::Progress(i, c));
                wake();
                !stop.load(Ordering::Relaxed)
            })
            .map_err(|e| e.to_string())
            .and_then(|identification| {
                let after =
                    calib::pose_errors(&identification.robot, &data).map_err(|e| e.to_string())?;
                let validation_after = match &validation {
                    Some(v) => Some(
                        calib::pose_errors(&identification.robot, v)
                            .map_err(|e| format!("validation set: {e}"))?,
                    ),
                    None => None,
                };
                Ok(IdentifyResult {
                    identification,
                    before,
                    after,
                    validation_after,
                    elapsed_ms: started.elapsed().as_secs_f64() * 1e3,
                })
            });
            let _ = tx.send(WorkerMsg::Done(Box::new(outcome)));
            wake();
        });
        self.job = Some(IdentifyJob {
            rx,
            cancel,
            started,
            iteration: 0,
            cost: f64::NAN,
            method: self.method,
        });
        Ok(())
    }

    /// Takes the background thread's reports; true when identification just finished.
    pub fn poll_identify(&mut self) -> bool {
        let Some(job) = &mut self.job else {
            return false;
        };
        let mut done = None;
        while let Ok(msg) = job.rx.try_recv() {
            match msg {
                WorkerMsg::Progress(i, c) => {
                    job.iteration = i;
                    job.cost = c;
                }
                WorkerMsg::Done(r) => done = Some(*r),
            }
        }
        let Some(outcome) = done else {
            return false;
        };
        self.job = None;
        match outcome {
            Ok(r) => {
                let id = &r.identification;
                eprintln!(
                    "identification finished in {} iterations ({:.1} ms)",
                    id.iterations, r.elapsed_ms
                );
                let after = calib::summarize(&r.after);
                let before = calib::summarize(&r.before);
                self.notify(format!(
                    "Identification finished in {} iterations: worst position error {:.1} µm before, {:.1} µm after",
                    id.iterations,
                    before.max_position_mm * 1e3,
                    after.max_position_mm * 1e3
                ));
                for c in &id.undetermined {
                    self.notify_error(format!(
                        "The data cannot determine {}; it was left at its nominal value",
                        c.describe()
                    ));
                }
                self.result = Some(r);
            }
            Err(e) => {
                eprintln!("identification stopped: {e}");
                if e.contains("cancelled") {
                    self.notify("Identification cancelled");
                } else {
                    self.notify_error(format!("Identification failed: {e}"));
                }
            }
        }
        true
    }

    /// Runs identification to completion on this thread (the `--identify` start-up path
    /// and tests use it through the same worker).
    pub fn identify_blocking(&mut self) -> Result<(), String> {
        self.start_identify(|| {})?;
        while self.job.is_some() {
            std::thread::sleep(std::time::Duration::from_millis(2));
            self.poll_identify();
        }
        Ok(())
    }

    // ---- jogging ------------------------------------------------------------------------

    /// Moves the jogged robot to `pose` if every leg stays inside the stroke; otherwise
    /// keeps the last valid pose and says why.
    pub fn jog_to(&mut self, pose: Pose) -> bool {
        let robot = self.jog_robot();
        let legs = robot.inverse_kinematics(&pose);
        let outside = robot.legs_outside_stroke(&legs);
        if let Some(&i) = outside.first() {
            self.jog.message = Some(format!(
                "Refused: leg {} would be {:.3} mm, outside the stroke {}–{} mm",
                i + 1,
                legs[i],
                robot.leg_min,
                robot.leg_max
            ));
            return false;
        }
        if !pose.is_finite() || robot.condition_number(&pose) > 1e6 {
            self.jog.message = Some("Refused: that pose is singular".into());
            return false;
        }
        let commanded = robot.commanded_from_geometric(&legs);
        self.jog.pose = pose;
        self.jog.legs = commanded;
        self.jog.message = None;
        true
    }

    /// Commands leg lengths: forward kinematics warm-started from the current pose.
    pub fn jog_legs(&mut self, commanded: [f64; LEGS]) -> bool {
        let robot = self.jog_robot();
        let real = robot.geometric_from_commanded(&commanded);
        if let Some(&i) = robot.legs_outside_stroke(&real).first() {
            self.jog.message = Some(format!(
                "Refused: leg {} at {:.3} mm is outside the stroke {}–{} mm",
                i + 1,
                real[i],
                robot.leg_min,
                robot.leg_max
            ));
            return false;
        }
        let fk = robot.forward_kinematics_from(&real, &self.jog.pose, &FkOptions::default());
        if !fk.converged {
            self.jog.message = Some(format!(
                "Refused: forward kinematics did not converge ({})",
                fk.failure.map(|f| f.to_string()).unwrap_or_default()
            ));
            return false;
        }
        self.jog.pose = fk.pose;
        self.jog.legs = commanded;
        self.jog.fk_iterations = Some(fk.iterations);
        self.jog.message = None;
        true
    }

    pub fn reset_jog(&mut self) {
        let home = self.jog_robot().home;
        let robot = self.jog_robot();
        let legs = robot.commanded_legs(&home);
        self.jog.pose = home;
        self.jog.legs = legs;
        self.jog.message = None;
        self.jog.fk_iterations = None;
    }

    /// Selects measured pose `j` and drives the jogged model to it (forward kinematics of
    /// its commanded legs).
    pub fn select_pose(&mut self, j: Option<usize>) {
        self.selected = j;
        let Some(j) = j else { return };
        let Some(cmd) = self
            .measurements
            .as_ref()
            .and_then(|m| m.data.get(j))
            .map(|m| m.commanded_legs)
        else {
            return;
        };
        self.jog_legs(cmd);
    }

    // ---- writing ------------------------------------------------------------------------

    pub fn save_calibrated(&mut self, path: &Path) -> Result<(), String> {
        let Some(r) = &self.result else {
            return Err("run identification first".into());
        };
        let comment = format!(
            "Identified by hexcal {} ({}) from {} poses of {}",
            env!("CARGO_PKG_VERSION"),
            r.identification.method.name(),
            r.identification.poses,
            self.measurements.as_ref().map_or("", |m| m.name.as_str())
        );
        io::write_robot(path, &r.identification.robot, &self.nominal.extra, &comment)
            .map_err(|e| e.to_string())?;
        self.wrote(path);
        Ok(())
    }

    pub fn export_json(&mut self, path: &Path) -> Result<(), String> {
        let Some(r) = &self.result else {
            return Err("run identification first".into());
        };
        let doc = io::report::IdentifyJson::new(
            &r.identification,
            io::report::ErrorsBeforeAfter {
                before: &r.before,
                after: &r.after,
            },
            match (&self.validation, &r.validation_after) {
                (Some(v), Some(a)) => Some(io::report::ErrorsBeforeAfter {
                    before: &v.before,
                    after: a,
                }),
                _ => None,
            },
        );
        doc.write(path).map_err(|e| e.to_string())?;
        self.wrote(path);
        Ok(())
    }

    /// Writes the HTML report of the calibration with whatever analysis has been made:
    /// repeatability, clearance at the jog pose (and its map), the plan.
    pub fn write_report(&mut self, path: &Path) -> Result<(), String> {
        let Some(m) = &self.measurements else {
            return Err("import measurements first".into());
        };
        let a = &self.analysis;
        let clearance = a.clearance_at(&self.nominal.robot, &self.jog.pose).ok();
        let r = self.result.as_ref();
        let input = crate::report::ReportInput {
            title: format!("Calibration of '{}'", self.nominal.robot.name),
            robot: &self.nominal.robot,
            robot_source: self.robot_name.clone(),
            measurements_source: m.name.clone(),
            before: &m.before,
            identification: r.map(|r| &r.identification),
            after: r.map(|r| r.after.as_slice()),
            validation_source: self.validation.as_ref().map(|v| v.name.clone()),
            validation_before: self.validation.as_ref().map(|v| v.before.as_slice()),
            validation_after: r.and_then(|r| r.validation_after.as_deref()),
            repeatability: a
                .repeatability
                .as_ref()
                .map(|s| (s.name.clone(), s.results.as_slice())),
            clearance: clearance.as_ref(),
            map: a.map.as_ref(),
            plan: a.plan.as_ref(),
        };
        let page = crate::report::html(&input);
        io::write_atomic(path, page.as_bytes()).map_err(|e| e.to_string())?;
        self.wrote(path);
        Ok(())
    }

    /// Writes the correction table of the calibrated model over home ±15 mm in x, y, z
    /// (5 mm steps), as `hexcal table` does by default.
    pub fn export_table(&mut self, path: &Path) -> Result<(), String> {
        use crate::analysis::table::{GridAxis, correction_table};
        let Some(r) = &self.result else {
            return Err("run identification first".into());
        };
        let h = self.nominal.robot.home.to_array();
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
        let (rows, skipped) = correction_table(&self.nominal.robot, &r.identification.robot, &grid);
        let comment = format!(
            "Correction table by hexcal {}: commanded legs of the calibrated model (l1..l6) and their change from the nominal {} (dl1..dl6), mm and rad; {skipped} grid poses outside the stroke left out",
            env!("CARGO_PKG_VERSION"),
            self.robot_name
        );
        io::write_correction_table(path, &rows, &comment).map_err(|e| e.to_string())?;
        self.wrote(path);
        Ok(())
    }

    /// Writes the legs that put the calibrated robot (or the nominal one, before
    /// identification) on each target of `targets`.
    pub fn export_legs(&mut self, targets: &Path, out: &Path) -> Result<(), String> {
        let robot = self.calibrated().unwrap_or(&self.nominal.robot).clone();
        let targets = io::read_targets(targets).map_err(|e| e.to_string())?;
        let legs: Vec<_> = targets
            .iter()
            .map(|(id, t)| (id.clone(), robot.commanded_legs(t)))
            .collect();
        io::write_legs(out, &legs).map_err(|e| e.to_string())?;
        self.wrote(out);
        Ok(())
    }

    pub fn wrote(&mut self, path: &Path) {
        eprintln!("wrote {}", path.display());
        self.notify(format!("Wrote {}", path.display()));
    }

    // ---- sessions -----------------------------------------------------------------------

    pub fn session(&self) -> Session {
        Session {
            format: SESSION_FORMAT.into(),
            version: 1,
            robot_name: self.robot_name.clone(),
            robot_toml: self.robot_text.clone(),
            measurements_name: self.measurements.as_ref().map(|m| m.name.clone()),
            measurements_csv: self.measurements.as_ref().map(|m| m.text.clone()),
            validation_name: self.validation.as_ref().map(|m| m.name.clone()),
            validation_csv: self.validation.as_ref().map(|m| m.text.clone()),
            method: self.method.name().into(),
            identified: self.result.is_some(),
            camera: self.camera,
            magnification: self.magnification,
            points_name: self.analysis.repeatability.as_ref().map(|r| r.name.clone()),
            points_csv: self.analysis.repeatability.as_ref().map(|r| r.text.clone()),
            backlash_mm: Some(self.analysis.model.backlash_mm),
            joint_clearance_mm: Some(self.analysis.model.joint_clearance_mm),
        }
    }

    pub fn save_session(&mut self, path: &Path) -> Result<(), String> {
        let text = serde_json::to_string_pretty(&self.session()).map_err(|e| e.to_string())?;
        io::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())?;
        self.wrote(path);
        Ok(())
    }

    /// Loads a session file; on failure nothing changes.
    pub fn load_session(&mut self, path: &Path) -> Result<(), String> {
        let text = io::read_text(path, "a hexcal session (JSON)").map_err(|e| e.to_string())?;
        let s: Session = serde_json::from_str(&text)
            .map_err(|e| format!("{}:{}: not a hexcal session: {e}", path.display(), e.line()))?;
        if s.format != SESSION_FORMAT {
            return Err(format!(
                "{}: key 'format': expected \"{SESSION_FORMAT}\", found \"{}\"",
                path.display(),
                s.format
            ));
        }
        let method = Method::parse(&s.method).ok_or_else(|| {
            format!(
                "{}: key 'method': expected fk-loop or ik-residual, found \"{}\"",
                path.display(),
                s.method
            )
        })?;
        // Parse everything before changing anything.
        let doc = io::parse_robot(&s.robot_toml, Path::new(&s.robot_name))
            .map_err(|e| format!("{} (in session {})", e, path.display()))?;
        let set = match (&s.measurements_csv, &s.measurements_name) {
            (Some(csv), name) => Some(
                Self::parse_measurement_set(
                    &doc.robot,
                    csv.clone(),
                    name.clone().unwrap_or_else(|| "measurements".into()),
                )
                .map_err(|e| format!("{e} (in session {})", path.display()))?,
            ),
            _ => None,
        };
        let validation = match &s.validation_csv {
            Some(csv) => Some(
                Self::parse_measurement_set(
                    &doc.robot,
                    csv.clone(),
                    s.validation_name
                        .clone()
                        .unwrap_or_else(|| "validation".into()),
                )
                .map_err(|e| format!("{e} (in session {})", path.display()))?,
            ),
            None => None,
        };
        let points = match &s.points_csv {
            Some(csv) => Some(
                super::analysis::RepeatabilitySet::parse(
                    csv,
                    s.points_name.clone().unwrap_or_else(|| "points".into()),
                )
                .map_err(|e| format!("{e} (in session {})", path.display()))?,
            ),
            None => None,
        };
        let mut clearance = crate::analysis::clearance::ClearanceModel::default();
        if let (Some(b), Some(u)) = (s.backlash_mm, s.joint_clearance_mm) {
            clearance.backlash_mm = b;
            clearance.joint_clearance_mm = u;
            clearance.validate().map_err(|e| {
                format!(
                    "{}: keys 'backlash_mm', 'joint_clearance_mm': {e}",
                    path.display()
                )
            })?;
        }
        let notes = std::mem::take(&mut self.notifications);
        let next_id = self.next_id;
        if let Some(j) = self.job.take() {
            j.cancel();
        }
        *self = Self::with_robot(doc, s.robot_name, s.robot_toml);
        if let Some(p) = points {
            self.analysis.set_repeatability(p);
        }
        self.analysis.model = clearance;
        self.notifications = notes;
        self.next_id = next_id;
        self.method = method;
        if let Some(set) = set {
            eprintln!("imported {} poses from {}", set.data.len(), set.name);
            self.set_measurements(set);
        }
        self.validation = validation;
        self.camera = s.camera;
        self.magnification = s.magnification.clamp(1.0, 10_000.0);
        self.fit_requested = false;
        eprintln!("loaded session {}", path.display());
        self.notify(format!("Loaded session {}", path.display()));
        if s.identified {
            // Identification is deterministic and takes milliseconds: run it again rather
            // than trusting stored numbers.
            self.identify_blocking()?;
        }
        Ok(())
    }
}

pub const SESSION_FORMAT: &str = "hexcal-session";

/// A saved workbench: the robot and measurements themselves (not only their paths, so a
/// session survives the files moving), the method, and the view.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Session {
    pub format: String,
    pub version: u32,
    pub robot_name: String,
    pub robot_toml: String,
    pub measurements_name: Option<String>,
    pub measurements_csv: Option<String>,
    #[serde(default)]
    pub validation_name: Option<String>,
    #[serde(default)]
    pub validation_csv: Option<String>,
    pub method: String,
    /// Whether identification had been run; it is re-run on load.
    pub identified: bool,
    pub camera: OrbitCamera,
    pub magnification: f32,
    /// The Analysis tab's repeatability run and clearance model (sessions from before they
    /// were kept have neither).
    #[serde(default)]
    pub points_name: Option<String>,
    #[serde(default)]
    pub points_csv: Option<String>,
    #[serde(default)]
    pub backlash_mm: Option<[f64; LEGS]>,
    #[serde(default)]
    pub joint_clearance_mm: Option<[f64; LEGS]>,
}

/// Paths of recently used files, newest first.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct RecentFiles {
    pub files: Vec<PathBuf>,
}

impl RecentFiles {
    pub fn add(&mut self, path: &Path) {
        let p = path.to_path_buf();
        self.files.retain(|f| f != &p);
        self.files.insert(0, p);
        self.files.truncate(10);
    }
}
