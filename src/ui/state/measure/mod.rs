//! The Measure tab's state: a calibration measured live on a CMM over I++ DME (issue 15,
//! part 4; docs/FORMATS.md, "Live measurement"), with no drawing in it. The server's address, the
//! probe, the probe set-up, the plan (a file or the Analysis planner's) and the model that
//! predicts where the platform is; then the base, and the plan pose by pose. Every network
//! step (connect, base, pose, clear, end) is a [`Job`] on a helper thread that takes the
//! [`LiveSession`] with it and hands it back with the outcome, so the UI never waits on the
//! network; the points the probe touches come back over a channel while a plate is probed,
//! for the 3D view; Abort sends `AbortE()` from the UI thread through the session's
//! [`AbortHandle`] while the job waits on the server. What is measured is kept in a
//! [`LiveRecord`]; the workbench puts its poses into the document's calibration set as each
//! one arrives (`Workbench::poll_measure`), so the recovery file keeps them.
//!
//! This file has the state and what the panel reads of it; `run` has the jobs on the
//! session and their outcomes.

mod run;

use std::path::Path;
use std::sync::mpsc::{Receiver, channel};
use std::time::Duration;

use nalgebra::{Matrix4, Point3, Vector3};

use crate::cmm::Role;
use crate::cmm::probing::ProbeSetup;
use crate::io::{self, Commanded};
use crate::ippdme::{AbortHandle, ServerError};
use crate::measure::moves::{MoveTemplate, TemplateError};
pub use crate::measure::plan::PlannedPose;
use crate::measure::record::{LiveRecord, RecordedPose};
use crate::measure::{
    BaseMeasurement, LiveError, LiveEvent, LiveSession, PoseOutcome, ServerInfo, Stage,
};
use crate::measurement::{Measurement, PoseId};
use crate::model::{Pose, Robot};

use super::error::WorkbenchError;
use super::jobs::{Job, Progress};
use crate::ui::format::capitalised;

pub use crate::ippdme::DEFAULT_ADDRESS;
use crate::measure::DEFAULT_TIMEOUT_S;
/// How many of the conversation's last lines the panel keeps.
const TRANSCRIPT_LINES: usize = 60;

/// What became of a pose, as the panel lists it.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseResult {
    /// Its quality line ([`crate::measure::PoseQuality::describe`]).
    Measured(String),
    /// Probed twice and disagreeing with the prediction both times: its line
    /// ([`crate::measure::PoseOutcome::describe`], the reason in it).
    LeftOut(String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct PoseLine {
    pub id: PoseId,
    pub result: PoseResult,
}

/// Why the last step failed, as the panel shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The whole message: the stage, the command and the server's words.
    pub text: String,
    /// The server's error (code, severity and text), when it answered with one.
    pub server: Option<ServerError>,
    /// The session still carries commands: `ClearAllErrors()` can be sent.
    pub usable: bool,
    /// The user aborted it (`AbortE()`).
    pub aborted: bool,
    /// The server stopped the run on its own (an error event: an emergency stop, say).
    pub stopped: bool,
}

impl Failure {
    fn of(e: &LiveError) -> Self {
        let (server, usable) = match e {
            LiveError::Client { error, .. } => {
                (error.server_error().cloned(), error.connection_usable())
            }
            // Refusals and checks of ours: the server is as it was.
            _ => (None, true),
        };
        Failure {
            text: e.to_string(),
            server,
            usable,
            aborted: e.is_abort(),
            stopped: matches!(
                e,
                LiveError::Client {
                    error: crate::ippdme::ClientError::Stopped { .. },
                    ..
                }
            ),
        }
    }

    /// A failure on this side (the move command): the server knows nothing of it.
    fn local(text: String) -> Self {
        Failure {
            text,
            server: None,
            usable: true,
            aborted: false,
            stopped: false,
        }
    }

    /// Whether the server refuses everything but `ClearAllErrors()` now (an error of
    /// severity 2 or more, or an `AbortE()`; spec 8.1, 6.3.1.5).
    pub fn needs_clear(&self) -> bool {
        self.usable && (self.aborted || self.server.as_ref().is_some_and(ServerError::needs_clear))
    }
}

/// A point the probe touched (machine coordinates), of the base or of a pose's platform.
#[derive(Debug, Clone, PartialEq)]
pub struct TouchedPoint {
    pub stage: Stage,
    pub role: Role,
    pub mcs: Vector3<f64>,
}

/// The model that predicts where the platform is for the commanded legs, and its name.
#[derive(Debug, Clone)]
pub struct Prediction {
    pub robot: Robot,
    pub name: String,
}

/// What a job is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum Activity {
    Connecting(String),
    ChangingTool(String),
    Base,
    Pose(PoseId),
    Moving(PoseId),
    Clearing,
    Disconnecting,
}

impl Activity {
    fn describe(&self) -> String {
        match self {
            Activity::Connecting(a) => format!("connecting to {a}"),
            Activity::ChangingTool(t) => format!("changing the probe to {t}"),
            Activity::Base => "measuring the base".into(),
            Activity::Pose(id) => format!("measuring pose {id}"),
            Activity::Moving(id) => format!("moving the robot to pose {id}"),
            Activity::Clearing => "clearing the server's errors".into(),
            Activity::Disconnecting => "ending the session".into(),
        }
    }

    /// Whether the job waits on the probe, so that `AbortE()` stops it.
    fn probing(&self) -> bool {
        matches!(self, Activity::Base | Activity::Pose(_))
    }
}

/// What a finished step brought.
enum Done {
    Connected,
    Base(BaseMeasurement),
    Pose { index: usize, outcome: PoseOutcome },
    Moved(PoseId),
    Cleared,
    Closed,
}

/// Where the session is after a job.
enum SessionBack {
    /// The job did not take it (a move command).
    Untouched,
    Back(Box<LiveSession>),
    /// Closed, never opened, or a connection that no longer carries commands.
    Gone,
}

struct Finished {
    session: SessionBack,
    /// The conversation's last lines, taken while the session was still at hand.
    transcript: Vec<String>,
    outcome: Result<Done, Failure>,
}

/// A message for the status bar.
#[derive(Debug, Clone, PartialEq)]
pub enum Note {
    Info(String),
    Warning(String),
    Error(String),
}

/// What [`MeasureState::poll`] brought this frame.
#[derive(Debug, Default)]
pub struct MeasurePoll {
    pub notes: Vec<Note>,
    /// A pose was measured: the document's calibration set is to follow the record.
    pub poses_changed: bool,
    /// What "Measure the rest" does next, once this news is taken.
    pub step: Option<Step>,
}

/// A step of "Measure the rest": move to the next pose, or measure where the robot is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    Move,
    Measure,
}

/// The Measure tab's state.
pub struct MeasureState {
    /// `host:port` of the I++ DME server.
    pub address: String,
    pub timeout_s: f64,
    /// The probe asked for (`None`: the first the server lists that can measure).
    pub tool: Option<String>,
    pub setup: ProbeSetup,
    /// Where the set-up came from ("defaults" or the file).
    pub setup_source: String,
    pub plan: Vec<PlannedPose>,
    pub plan_source: Option<String>,
    /// The plan's index of the pose to measure next.
    pub next: usize,
    /// Run through `sh -c` to move the robot, `{pose}` and `{l1}` … `{l6}` filled in, each
    /// one quoted word (`crate::measure::moves`); empty for none (the user moves the robot).
    pub move_command: String,
    /// The model that predicts the platform, fixed when the base is measured so that a
    /// run cleared by the poses arriving does not change it half-way.
    pub prediction: Option<Prediction>,
    /// What the server said of itself; `Some` while a session is open.
    pub info: Option<ServerInfo>,
    /// The base and the poses measured.
    pub record: LiveRecord,
    /// The address the record was measured through.
    record_address: Option<String>,
    /// Each pose done, in the order done (one line per pose, the last result).
    pub lines: Vec<PoseLine>,
    /// The base's points and the last pose's, as they arrive.
    pub touched: Vec<TouchedPoint>,
    pub failure: Option<Failure>,
    pub transcript: Vec<String>,
    /// Whether the tab is on screen (then the 3D view shows the points and the ghost).
    pub visible: bool,
    /// Bumped whenever what the 3D view shows of it changes.
    pub generation: u64,
    session: Option<LiveSession>,
    /// "Measure the rest" is under way: each finished move is followed by its measurement,
    /// each measured pose by the move to the next, until the plan is done or a step fails.
    pub measuring_rest: bool,
    abort: Option<AbortHandle>,
    job: Option<(Activity, Job<Finished>)>,
    events: Option<Receiver<LiveEvent>>,
}

impl Default for MeasureState {
    fn default() -> Self {
        Self {
            address: DEFAULT_ADDRESS.into(),
            timeout_s: DEFAULT_TIMEOUT_S,
            tool: None,
            setup: ProbeSetup::default(),
            setup_source: "defaults".into(),
            plan: Vec::new(),
            plan_source: None,
            next: 0,
            move_command: String::new(),
            prediction: None,
            info: None,
            record: LiveRecord::default(),
            record_address: None,
            lines: Vec::new(),
            touched: Vec::new(),
            failure: None,
            transcript: Vec::new(),
            visible: false,
            generation: 0,
            session: None,
            measuring_rest: false,
            abort: None,
            job: None,
            events: None,
        }
    }
}

/// Runs a move command to its end, or kills it when the job is cancelled (Abort).
fn run_move_command(
    template: &MoveTemplate,
    pose: &PlannedPose,
    p: &Progress,
) -> Result<(), Failure> {
    template
        .run(&pose.move_values(), &|| p.cancelled())
        .map_err(|e| Failure::local(e.to_string()))
}

/// The name of a live set is `measured live on ADDRESS (I++ DME), N poses`.
const LIVE_SET_PREFIX: &str = "measured live on ";
const LIVE_SET_SUFFIX: &str = " (I++ DME)";

/// The address in a live set's name; `None` for any other set.
pub fn live_set_address(source: &str) -> Option<&str> {
    let rest = source.strip_prefix(LIVE_SET_PREFIX)?;
    Some(&rest[..rest.find(LIVE_SET_SUFFIX)?])
}

/// How long a closing window waits for the server to end the session.
pub const EXIT_WAIT: Duration = Duration::from_secs(2);

fn last_lines(session: &LiveSession) -> Vec<String> {
    let all = session.transcript();
    let from = all.len().saturating_sub(TRANSCRIPT_LINES);
    all[from..].to_vec()
}

impl MeasureState {
    /// Whether a session is open (possibly out on a job's thread).
    pub fn connected(&self) -> bool {
        self.info.is_some()
    }

    pub fn busy(&self) -> bool {
        self.job.is_some()
    }

    pub fn activity(&self) -> Option<&Activity> {
        self.job.as_ref().map(|(a, _)| a)
    }

    /// The running job's progress (0 to 1, when known) and its line for the status bar.
    pub fn progress(&self) -> Option<(Option<f32>, String)> {
        self.job.as_ref().map(|(_, j)| {
            let status = j.status();
            let text = if status.is_empty() {
                j.what.clone()
            } else {
                format!("{}: {status}", j.what)
            };
            (j.fraction(), text)
        })
    }

    /// The plan's poses not measured yet.
    pub fn poses_to_do(&self) -> usize {
        self.plan
            .iter()
            .filter(|p| !self.record.is_done(&p.id))
            .count()
    }

    pub fn next_pose(&self) -> Option<&PlannedPose> {
        self.plan.get(self.next)
    }

    /// Whether the step needs the server's errors cleared first.
    pub fn needs_clear(&self) -> bool {
        self.failure.as_ref().is_some_and(Failure::needs_clear) && self.connected()
    }

    /// The name of the calibration set the measured poses make.
    pub fn set_name(&self) -> String {
        let address = self.record_address.as_deref().unwrap_or(&self.address);
        let n = self.record.poses.len();
        // The count is part of the name so that a result computed on fewer poses is never
        // taken for one of the set as it is now.
        format!(
            "{LIVE_SET_PREFIX}{address}{LIVE_SET_SUFFIX}, {n} pose{}",
            if n == 1 { "" } else { "s" }
        )
    }

    /// Takes back the poses of a set measured live before (restored from the recovery file
    /// after a crash, say), so the run goes on from the first pose it lacks and every pose
    /// measured from now on joins them. Their features are not in the set; the base is
    /// measured again. `false` when `source` names no live set or a run has poses already.
    pub fn continue_set(&mut self, source: &str, data: &[Measurement]) -> bool {
        let Some(address) = live_set_address(source) else {
            return false;
        };
        if self.job.is_some() || !self.record.poses.is_empty() || data.is_empty() {
            return false;
        }
        self.record.poses = data.iter().map(RecordedPose::without_features).collect();
        self.record_address = Some(address.to_string());
        self.address = address.to_string();
        if !self.plan.is_empty() {
            self.next = self.first_to_do(0);
        }
        self.generation += 1;
        eprintln!("continuing {source}");
        true
    }

    /// The measured poses as a measurement CSV (commanded legs and measured frames) and the
    /// set's name; `None` before the first pose.
    pub fn measurement_csv(&self) -> Option<(String, String)> {
        if self.record.poses.is_empty() {
            return None;
        }
        let rows: Vec<(PoseId, Commanded, Pose)> = self
            .record
            .poses
            .iter()
            .map(|p| (p.id.clone(), p.commanded(), p.measured))
            .collect();
        let comment = format!(
            "Measured live by hexcal {} on {} (I++ DME)",
            env!("CARGO_PKG_VERSION"),
            self.record_address.as_deref().unwrap_or(&self.address)
        );
        Some((io::measured_plan_csv(&rows, &comment), self.set_name()))
    }

    /// `mcs_from_base`: the measured one once the base is measured, else where the set-up
    /// says the robot stands.
    pub fn mcs_from_base(&self) -> Matrix4<f64> {
        match &self.record.base {
            Some(b) => b.frame.mcs_from_plate,
            None => self.setup.mcs_from_base(),
        }
    }

    /// The touched points in the base frame (the 3D view's world), each with whether it is
    /// on the platform.
    pub fn touched_in_base(&self) -> Vec<(Vector3<f64>, bool)> {
        let Some(base_from_mcs) = self.mcs_from_base().try_inverse() else {
            return Vec::new();
        };
        self.touched
            .iter()
            .map(|t| {
                let p = base_from_mcs.transform_point(&Point3::from(t.mcs));
                (p.coords, !t.role.is_base())
            })
            .collect()
    }

    /// The move command, checked (`None` when there is none): a plan of target poses gives
    /// its template `{x}` … `{c}` too.
    pub fn move_template(&self) -> Option<Result<MoveTemplate, TemplateError>> {
        let template = self.move_command.trim();
        let targets = self.plan.iter().any(|p| p.target.is_some());
        (!template.is_empty()).then(|| MoveTemplate::parse(template, targets))
    }

    /// The move command line for the next pose, or why the command cannot be used; `None`
    /// without a command or a pose.
    pub fn next_move_line(&self) -> Option<Result<String, TemplateError>> {
        let pose = self.next_pose()?;
        Some(self.move_template()?.map(|t| t.line(&pose.move_values())))
    }

    fn idle(&self) -> Result<(), WorkbenchError> {
        match &self.job {
            Some((a, _)) => Err(WorkbenchError::needs(format!(
                "wait until {} is done, or abort it",
                a.describe()
            ))),
            None => Ok(()),
        }
    }

    fn timeout(&self) -> Result<Duration, WorkbenchError> {
        crate::measure::reply_timeout(self.timeout_s)
            .map_err(|e| WorkbenchError::needs(format!("the timeout: {e}")))
    }

    fn ready_to_probe(&self) -> Result<(), WorkbenchError> {
        self.idle()?;
        if !self.connected() {
            return Err(WorkbenchError::needs(
                "connect to the CMM's I++ DME server first",
            ));
        }
        if self.needs_clear() {
            return Err(WorkbenchError::needs(
                "the server is in its error state: clear the errors first (ClearAllErrors)",
            ));
        }
        Ok(())
    }

    /// Takes a plan; the next pose is its first not yet measured.
    pub fn set_plan(
        &mut self,
        plan: Vec<PlannedPose>,
        source: String,
    ) -> Result<(), WorkbenchError> {
        self.idle()?;
        if plan.is_empty() {
            return Err(WorkbenchError::needs(format!(
                "{source}: the plan has no poses"
            )));
        }
        eprintln!("measure plan: {} poses from {source}", plan.len());
        self.plan = plan;
        self.plan_source = Some(source);
        self.next = self.first_to_do(0);
        self.generation += 1;
        Ok(())
    }

    /// The first pose from `from` on (or, past the end, from the start) not yet measured;
    /// the plan's length when every pose is.
    fn first_to_do(&self, from: usize) -> usize {
        let todo = |k: &usize| !self.record.is_done(&self.plan[*k].id);
        (from..self.plan.len())
            .find(todo)
            .or_else(|| (0..from.min(self.plan.len())).find(todo))
            .unwrap_or(self.plan.len())
    }

    /// Chooses the pose to measure next (to measure a left-out one again, say).
    pub fn choose_next(&mut self, index: usize) {
        if index < self.plan.len() && self.job.is_none() {
            self.next = index;
            self.generation += 1;
        }
    }

    /// Reads a probe set-up file; on failure the current set-up stays.
    pub fn load_setup(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        self.idle()?;
        let setup = io::live::read_probe_setup(path)?;
        self.set_setup(setup, path.display().to_string());
        Ok(())
    }

    pub fn default_setup(&mut self) -> Result<(), WorkbenchError> {
        self.idle()?;
        self.set_setup(ProbeSetup::default(), "defaults".into());
        Ok(())
    }

    fn set_setup(&mut self, setup: ProbeSetup, source: String) {
        eprintln!("probe set-up from {source}");
        self.setup = setup;
        self.setup_source = source;
        // An open session probes with the new set-up from its next plate on.
        if let Some(s) = &mut self.session {
            s.setup = setup;
        }
        self.generation += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::LEGS;

    #[test]
    fn nothing_starts_without_a_session_or_a_plan() {
        let mut m = MeasureState::default();
        assert!(m.measure_base(|| {}).is_err());
        assert!(m.measure_next(|| {}).is_err());
        assert!(m.run_move(|| {}).is_err());
        assert!(m.set_plan(Vec::new(), "empty.csv".into()).is_err());
        m.timeout_s = -1.0;
        assert!(m.connect(|| {}).is_err());
        assert!(!m.busy());
        assert!(m.abort().is_none());
    }

    #[test]
    fn the_next_pose_skips_those_measured_and_wraps_around() {
        let mut m = MeasureState::default();
        let plan: Vec<PlannedPose> = (1..=4)
            .map(|i| PlannedPose {
                id: PoseId::from(i),
                line: None,
                legs: [300.0; LEGS],
                target: None,
            })
            .collect();
        for id in [1, 3] {
            m.record.poses.push(RecordedPose {
                id: PoseId::from(id),
                commanded_legs: [300.0; LEGS],
                target: None,
                measured: Pose::new(0.0, 0.0, 100.0, 0.0, 0.0, 0.0),
                features: Vec::new(),
            });
        }
        m.set_plan(plan, "p.csv".into()).unwrap();
        assert_eq!(m.next, 1, "pose 2");
        assert_eq!(m.first_to_do(2), 3, "pose 4");
        assert_eq!(m.first_to_do(4), 1, "back to pose 2");
        let (csv, name) = m.measurement_csv().unwrap();
        assert!(name.ends_with("2 poses"), "{name}");
        assert_eq!(csv.lines().filter(|l| !l.starts_with('#')).count(), 3);
    }
}
