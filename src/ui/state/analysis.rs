//! The Analysis tab's state: the paper's Sec. 4 for the loaded robot. A repeatability run
//! (ISO 9283) of an imported points file; the pose accuracy (ISO 9283) of a measurement of
//! commanded targets, as after deploying a calibration; the clearance model (per-leg backlash and joint
//! clearance) and a Monte Carlo draw at the jog pose; worst-case maps over a slice of the
//! workspace; calibration pose planning for any instrument (the CMM, a tracker's points,
//! frames; sessions, model parts, the target's place, the instrument's noise). Maps, Monte
//! Carlo and planning run as [`Job`]s off the UI thread with progress and cancel; the numbers
//! are those of `hexcal repeatability`, `hexcal accuracy`, `hexcal clearance` and `hexcal plan`. No egui here:
//! `views::analysis` draws it.

use std::path::Path;
use std::sync::atomic::Ordering;

use crate::analysis::accuracy::{Accuracy, accuracy};
use crate::analysis::clearance::{
    ClearanceAtPose, ClearanceMap, ClearanceModel, MapValue, MonteCarlo, Slice, clearance_at,
    clearance_map, monte_carlo,
};
use crate::analysis::plan::{Instrument, Plan, PlanOptions, PlanSetup, instrument_noise, plan};
use crate::analysis::repeatability::{Repeatability, repeatability_by_pose};
use crate::io;
use crate::measurement::PoseId;
use crate::model::{LEGS, Pose, Robot, Tool};

use super::super::format::nice_ceiling;
use super::error::WorkbenchError;
use super::jobs::Job;

/// The demo's repeatability run: 475 cycles at three poses (`hexcal simulate
/// --repeatability 475`, seed 1).
pub const DEMO_POINTS: &str = include_str!("../../../assets/datasets/sspm-demo/repeatability.csv");
pub const DEMO_POINTS_NAME: &str = "assets/datasets/sspm-demo/repeatability.csv (built in)";

/// A repeatability run and its results per pose.
#[derive(Debug, Clone)]
pub struct RepeatabilitySet {
    pub name: String,
    /// The points CSV as read, kept for sessions.
    pub text: String,
    pub results: Vec<Repeatability>,
}

impl RepeatabilitySet {
    /// Reads a points CSV's text and computes its repeatability per pose.
    pub fn parse(text: &str, name: String) -> Result<Self, WorkbenchError> {
        let rows = io::parse_points(text, Path::new(&name))?;
        let grouped: Vec<(Option<PoseId>, nalgebra::Vector3<f64>)> =
            rows.iter().map(|r| (r.pose.clone(), r.point)).collect();
        let results = repeatability_by_pose(&grouped)
            .map_err(|e| WorkbenchError::analysis_in(format!("{name}: "), e))?;
        eprintln!(
            "read {} points of {} poses from {name}",
            rows.len(),
            results.len()
        );
        Ok(Self {
            name,
            text: text.to_string(),
            results,
        })
    }
}

/// A measurement of commanded targets and its pose accuracy.
#[derive(Debug, Clone)]
pub struct AccuracySet {
    pub name: String,
    /// The measurement CSV as read, kept for sessions.
    pub text: String,
    pub result: Accuracy,
    /// The reader's warnings (quaternions far from unit norm), shown with the result.
    pub warnings: Vec<String>,
}

impl AccuracySet {
    /// Reads a measurement CSV of commanded targets (`cmd_x … cmd_gamma`) and computes the
    /// accuracy of each target.
    pub fn parse(text: &str, name: String) -> Result<Self, WorkbenchError> {
        let file = io::accuracy::parse_commanded_poses(text, Path::new(&name))?;
        let result = accuracy(&file.rows)
            .map_err(|e| WorkbenchError::analysis_in(format!("{name}: "), e))?;
        eprintln!(
            "read {} rows of {} targets from {name}",
            result.rows,
            result.poses.len()
        );
        Ok(Self {
            name,
            text: text.to_string(),
            result,
            warnings: file.warnings,
        })
    }
}

/// Which slice a map covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SliceKind {
    Height,
    Tilt,
}

/// The Analysis tab's state.
pub struct AnalysisState {
    pub repeatability: Option<RepeatabilitySet>,
    pub selected: usize,
    pub accuracy: Option<AccuracySet>,
    /// The same targets measured earlier (before deploying), to compare with.
    pub accuracy_earlier: Option<AccuracySet>,
    pub show_cloud: bool,
    pub cloud_magnification: f32,
    pub model: ClearanceModel,
    pub mc_samples: usize,
    pub mc_job: Option<Job<(Pose, MonteCarlo)>>,
    pub monte_carlo: Option<(Pose, MonteCarlo)>,
    pub slice_kind: SliceKind,
    pub map_z_mm: f64,
    pub map_half_mm: f64,
    pub map_half_deg: f64,
    pub map_n: usize,
    pub map_value: MapValue,
    pub map_job: Option<Job<ClearanceMap>>,
    pub map: Option<ClearanceMap>,
    /// Bumped when a Monte Carlo draw, a map or a plan arrives or goes (the 3D view
    /// rebuilds its scene then, and only then).
    pub results_generation: u64,
    /// Bumped when the repeatability run changes (the recovery file follows it).
    pub inputs_generation: u64,
    /// Bumped when a new map arrives, so a view can keep its image until then.
    pub map_generation: u64,
    /// The plan's settings; `plan_options.setup` holds the instrument, its sessions and the
    /// model parts, while the tool and the noise are the two fields below, made into the
    /// setup and the noise model when planning starts.
    pub plan_options: PlanOptions,
    /// Where the measured target sits on the platform (mm, platform frame); all zero is the
    /// platform frame's origin.
    pub plan_tool_mm: [f64; 3],
    /// The measured frame's angles α, β, γ on the platform (rad) when the tool is a frame
    /// (a robot file's `tool = [x, y, z, α, β, γ]`, as `hexcal plan` keeps it), else `None`:
    /// a point.
    pub plan_tool_angles_rad: Option<[f64; 3]>,
    /// The instrument's σ per axis (mm).
    pub plan_noise_mm: f64,
    pub plan_job: Option<Job<Plan>>,
    pub plan: Option<Plan>,
    pub show_plan: bool,
    /// Draw an x–y map as tiles at its height in the 3D view.
    pub show_map_3d: bool,
    /// Whether the tab is on screen this frame (then its 3D overlays are drawn).
    pub visible: bool,
}

impl AnalysisState {
    /// The tab's defaults, with the map's height at `robot`'s home (0 without a robot).
    pub fn new(robot: Option<&Robot>) -> Self {
        Self {
            repeatability: None,
            selected: 0,
            accuracy: None,
            accuracy_earlier: None,
            show_cloud: true,
            cloud_magnification: 2000.0,
            model: ClearanceModel::default(),
            mc_samples: 100_000,
            mc_job: None,
            monte_carlo: None,
            slice_kind: SliceKind::Height,
            map_z_mm: robot.map_or(0.0, |r| r.home.position.z),
            map_half_mm: 40.0,
            map_half_deg: 20.0,
            map_n: 200,
            map_value: MapValue::WorstPosition,
            map_job: None,
            map: None,
            map_generation: 0,
            inputs_generation: 0,
            results_generation: 0,
            plan_options: PlanOptions::default(),
            plan_tool_mm: [0.0; 3],
            plan_tool_angles_rad: None,
            plan_noise_mm: Instrument::Cmm.default_noise_mm(),
            plan_job: None,
            plan: None,
            show_plan: true,
            show_map_3d: false,
            visible: false,
        }
    }

    /// Reads a points CSV; on failure the current run stays.
    pub fn load_points(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a points CSV (cycle, x, y, z[, pose])")?;
        self.load_points_text(&text, path.display().to_string())
    }

    pub fn load_points_text(&mut self, text: &str, name: String) -> Result<(), WorkbenchError> {
        let set = RepeatabilitySet::parse(text, name)?;
        self.set_repeatability(set);
        Ok(())
    }

    pub fn set_repeatability(&mut self, set: RepeatabilitySet) {
        let results = &set.results;
        // The largest deviation drawn about 40 mm out, a fifth of a typical robot.
        let largest = results
            .iter()
            .map(|r| r.max_distance_mm)
            .fold(0.0, f64::max);
        if largest > 0.0 {
            self.cloud_magnification =
                (nice_ceiling(40.0 / largest / 2.0) as f32).clamp(1.0, 100_000.0);
        }
        self.repeatability = Some(set);
        self.selected = 0;
        self.inputs_generation += 1;
    }

    /// Reads a measurement CSV of commanded targets; on failure the current one stays.
    pub fn load_accuracy(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a measurement CSV of commanded target poses")?;
        self.load_accuracy_text(&text, path.display().to_string())
    }

    pub fn load_accuracy_text(&mut self, text: &str, name: String) -> Result<(), WorkbenchError> {
        self.accuracy = Some(AccuracySet::parse(text, name)?);
        self.inputs_generation += 1;
        Ok(())
    }

    /// Reads the earlier measurement to compare with; on failure the current one stays.
    pub fn load_accuracy_earlier(&mut self, path: &Path) -> Result<(), WorkbenchError> {
        let text = io::read_text(path, "a measurement CSV of commanded target poses")?;
        self.accuracy_earlier = Some(AccuracySet::parse(&text, path.display().to_string())?);
        self.inputs_generation += 1;
        Ok(())
    }

    pub fn clearance_at(
        &self,
        robot: &Robot,
        pose: &Pose,
    ) -> Result<ClearanceAtPose, WorkbenchError> {
        clearance_at(robot, pose, &self.model).map_err(WorkbenchError::analysis)
    }

    pub fn start_monte_carlo(
        &mut self,
        robot: &Robot,
        pose: Pose,
        wake: impl Fn() + Send + Sync + 'static,
    ) {
        if self.mc_job.is_some() {
            return;
        }
        let (robot, model, n) = (robot.clone(), self.model, self.mc_samples);
        self.mc_job = Some(Job::spawn(
            format!("Monte Carlo of {n} samples"),
            0,
            wake,
            move |_| {
                let at = clearance_at(&robot, &pose, &model).map_err(WorkbenchError::analysis)?;
                Ok((pose, monte_carlo(&at, n, 1)))
            },
        ));
    }

    pub fn map_slice(&self) -> Slice {
        match self.slice_kind {
            SliceKind::Height => Slice::Height {
                z_mm: self.map_z_mm,
                half_mm: self.map_half_mm,
            },
            SliceKind::Tilt => Slice::Tilt {
                half_rad: self.map_half_deg.to_radians(),
            },
        }
    }

    pub fn start_map(&mut self, robot: &Robot, wake: impl Fn() + Send + Sync + 'static) {
        if self.map_job.is_some() {
            return;
        }
        let (robot, model, slice, value, n) = (
            robot.clone(),
            self.model,
            self.map_slice(),
            self.map_value,
            self.map_n.clamp(2, 1000),
        );
        self.map_job = Some(Job::spawn(
            format!("worst-case map {n}×{n}"),
            n,
            wake,
            move |p| {
                clearance_map(
                    &robot,
                    &model,
                    slice,
                    value,
                    n,
                    p.counter(),
                    p.cancel_flag(),
                )
                .map_err(WorkbenchError::analysis)
            },
        ));
    }

    /// Plans for another instrument: its default parts and noise, one session, and the
    /// target where `robot`'s file puts it for an instrument in its own frame (as `hexcal
    /// plan` does), else at the platform's origin.
    pub fn set_plan_instrument(&mut self, instrument: Instrument, robot: Option<&Robot>) {
        let setup = &mut self.plan_options.setup;
        if setup.instrument == instrument {
            return;
        }
        *setup = PlanSetup::for_instrument(instrument);
        self.plan_noise_mm = instrument.default_noise_mm();
        let tool = robot
            .and_then(|r| r.tool)
            .filter(|_| instrument.has_own_frame());
        self.plan_tool_mm = tool.map_or([0.0; 3], |t| t.position().into());
        self.plan_tool_angles_rad = match tool {
            Some(Tool::Frame(f)) => Some(f.angles.into()),
            _ => None,
        };
    }

    /// The tool the plan is made for: a frame when it has angles, a point off the
    /// platform's origin, else none (the platform frame itself).
    pub fn plan_tool(&self) -> Option<Tool> {
        let [x, y, z] = self.plan_tool_mm;
        match self.plan_tool_angles_rad {
            Some([a, b, c]) => Some(Tool::Frame(Pose::new(x, y, z, a, b, c))),
            None => (self.plan_tool_mm != [0.0; 3])
                .then(|| Tool::Point(nalgebra::Vector3::new(x, y, z))),
        }
    }

    /// The settings a plan starts with: the setup with the tool, and the instrument's noise.
    pub fn plan_run_options(&self, robot: &Robot) -> PlanOptions {
        let mut options = self.plan_options;
        options.setup.tool = self.plan_tool();
        options.noise = instrument_noise(options.setup.instrument, self.plan_noise_mm, robot);
        options
    }

    pub fn start_plan(&mut self, robot: &Robot, wake: impl Fn() + Send + Sync + 'static) {
        if self.plan_job.is_some() {
            return;
        }
        let options = self.plan_run_options(robot);
        let robot = robot.clone();
        self.plan_job = Some(Job::spawn(
            format!(
                "planning {} poses from {} candidates",
                options.poses, options.candidates
            ),
            options.max_sweeps,
            wake,
            move |p| {
                plan(&robot, &options, p.cancel_flag(), &|sweep, _| {
                    p.counter().store(sweep, Ordering::Relaxed);
                })
                .map_err(WorkbenchError::analysis)
            },
        ));
    }

    /// Collects finished jobs; returns a message for each (errors flagged).
    pub fn poll(&mut self) -> Vec<(String, bool)> {
        let mut notes = Vec::new();
        let mut finish = |what: String, label: &str, r: Result<(), WorkbenchError>| match r {
            Ok(()) => {
                eprintln!("{what}");
                notes.push((what, false));
            }
            // Cancelling is the user's choice, not a failure.
            Err(e) if e.is_cancelled() => {
                let text = format!("{label} cancelled");
                eprintln!("{text}");
                notes.push((text, false));
            }
            Err(e) => notes.push((e.to_string(), true)),
        };
        if let Some(r) = self.mc_job.as_ref().and_then(Job::poll) {
            let j = self.mc_job.take();
            let secs = j.map_or(0.0, |j| j.started.elapsed().as_secs_f64());
            finish(
                format!("Monte Carlo finished in {secs:.2} s"),
                "Monte Carlo",
                r.map(|mc| self.monte_carlo = Some(mc)),
            );
        }
        if let Some(r) = self.map_job.as_ref().and_then(Job::poll) {
            let j = self.map_job.take();
            let secs = j.map_or(0.0, |j| j.started.elapsed().as_secs_f64());
            finish(
                format!("worst-case map finished in {secs:.2} s"),
                "The worst-case map",
                r.map(|m| {
                    self.map = Some(m);
                    self.map_generation += 1;
                }),
            );
        }
        if let Some(r) = self.plan_job.as_ref().and_then(Job::poll) {
            let j = self.plan_job.take();
            let secs = j.map_or(0.0, |j| j.started.elapsed().as_secs_f64());
            finish(
                format!("planning finished in {secs:.2} s"),
                "Planning",
                r.map(|p| self.plan = Some(p)),
            );
        }
        if !notes.is_empty() {
            self.results_generation += 1;
        }
        notes
    }

    pub fn busy(&self) -> bool {
        self.mc_job.is_some() || self.map_job.is_some() || self.plan_job.is_some()
    }

    /// Writes the planned targets (targets CSV, with each target's session when the plan
    /// has several, as `hexcal plan` writes them).
    pub fn export_plan_targets(&self, path: &Path) -> Result<(), WorkbenchError> {
        let p = self
            .plan
            .as_ref()
            .ok_or_else(|| WorkbenchError::needs("plan the poses first"))?;
        let ids = (1..).map(PoseId::from);
        if p.setup.sessions > 1 {
            let rows: Vec<(PoseId, Pose, String)> = ids
                .zip(p.targets.iter().zip(&p.sessions))
                .map(|(id, (t, s))| (id, *t, s.clone()))
                .collect();
            return Ok(io::write_session_targets(path, &rows)?);
        }
        let rows: Vec<(PoseId, Pose)> = ids.zip(p.targets.iter().copied()).collect();
        Ok(io::write_targets(path, &rows)?)
    }

    /// Writes the planned targets' commanded legs on `robot` (legs CSV).
    pub fn export_plan_legs(&self, robot: &Robot, path: &Path) -> Result<(), WorkbenchError> {
        let p = self
            .plan
            .as_ref()
            .ok_or_else(|| WorkbenchError::needs("plan the poses first"))?;
        let rows: Vec<(PoseId, [f64; LEGS])> = p
            .targets
            .iter()
            .enumerate()
            .map(|(i, t)| (PoseId::from(i + 1), robot.commanded_legs(t)))
            .collect();
        Ok(io::write_legs(path, &rows)?)
    }

    /// Forgets what was computed for a robot (map, plan, Monte Carlo), cancelling work in
    /// progress: they belong to the robot, unlike the repeatability run and the clearance
    /// model, which belong to the machine's data.
    pub fn robot_changed(&mut self, robot: Option<&Robot>) {
        if let Some(j) = self.mc_job.take() {
            j.cancel();
        }
        if let Some(j) = self.map_job.take() {
            j.cancel();
        }
        if let Some(j) = self.plan_job.take() {
            j.cancel();
        }
        self.monte_carlo = None;
        self.map = None;
        self.plan = None;
        self.map_generation += 1;
        self.results_generation += 1;
        if let Some(r) = robot {
            self.map_z_mm = r.home.position.z;
        }
    }
}
