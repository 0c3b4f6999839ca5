//! The workbench's side of live measurement (the Measure tab): the model that predicts the
//! platform, the base and pose jobs, the plan from a file or the planner, and the measured
//! poses put into the document's calibration set (after a crash, the restored set).

use crate::io;
use crate::measure::plan::{PlannedPose, check_plan, plan_of_rows};
use crate::model::Pose;
use crate::ui::request::SetRole;
use crate::ui::state::error::WorkbenchError;
use crate::ui::state::measure::{MeasurePoll, Note, Prediction, Step};
use std::path::Path;

use super::Workbench;

impl Workbench {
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
        let rows = io::read_plan_rows(path)?;
        let model = self.measuring_model()?;
        let plan = plan_of_rows(rows, &model.robot);
        let source = path.display().to_string();
        check_plan(&source, &plan, &model.robot, &self.measure.setup)?;
        self.measure.set_plan(plan, source)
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
        let plan: Vec<PlannedPose> = targets
            .iter()
            .enumerate()
            .map(|(i, t)| {
                PlannedPose::of_target(crate::measurement::PoseId::from(i + 1), *t, &model.robot)
            })
            .collect();
        let source = "the Analysis planner".to_string();
        check_plan(&source, &plan, &model.robot, &self.measure.setup)?;
        self.measure.set_plan(plan, source)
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

    /// Whether the poses measured live were commanded as targets (a plan of target poses),
    /// so that their accuracy can be judged.
    pub fn live_targets_measured(&self) -> bool {
        self.measure.record.poses.iter().any(|p| p.target.is_some())
    }

    /// Puts the poses measured live into the Analysis tab's accuracy section, as if their
    /// measurement CSV were imported there.
    pub fn put_live_accuracy(&mut self) -> Result<(), WorkbenchError> {
        let Some((text, name)) = self.measure.measurement_csv() else {
            return Err(WorkbenchError::needs("no pose is measured yet"));
        };
        self.analysis.load_accuracy_text(&text, name.clone())?;
        if let Some(a) = &self.analysis.accuracy {
            self.notes.info(format!(
                "Accuracy of {name} (Analysis tab): {}",
                crate::present::analyses::accuracy_summary(&a.result)
            ));
        }
        Ok(())
    }

    /// Whether the calibration set is the one measured live now.
    pub fn live_poses_in_document(&self) -> bool {
        self.doc
            .calibration
            .as_ref()
            .is_some_and(|s| s.source == self.measure.set_name())
    }
}
