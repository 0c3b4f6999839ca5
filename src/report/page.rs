//! What the page is made from, handed to every section: the robot, the calibration (a run,
//! or before one the calibration set's nominal errors) and the analyses made beside it. A
//! leaf: `mod.rs` builds it and runs the sections over it.

use crate::analysis::accuracy::Accuracy;
use crate::analysis::clearance::{ClearanceAtPose, ClearanceMap};
use crate::analysis::plan::Plan;
use crate::analysis::repeatability::Repeatability;
use crate::calib::{CalibrationRun, PoseError};
use crate::model::Robot;
use crate::present::{ErrorScale, Presentation};

/// What the report says of the calibration.
#[derive(Debug, Clone, Copy)]
pub enum Calibration<'a> {
    /// An identified run: everything the page shows of the calibration comes from it.
    Run(&'a CalibrationRun),
    /// Before identification: the calibration set's errors under the nominal robot.
    Nominal {
        robot_source: &'a str,
        source: &'a str,
        before: &'a [PoseError],
    },
}

/// The analyses made beside the calibration, each making a section when given.
#[derive(Debug, Clone, Copy, Default)]
pub struct Analyses<'a> {
    /// ISO 9283 repeatability per pose, and the file of points it came from.
    pub repeatability: Option<(&'a str, &'a [Repeatability])>,
    /// ISO 9283 pose accuracy of commanded targets, and the measurement file it came from.
    pub accuracy: Option<(&'a str, &'a Accuracy)>,
    pub clearance: Option<&'a ClearanceAtPose>,
    pub map: Option<&'a ClearanceMap>,
    pub plan: Option<&'a Plan>,
}

/// The page's inputs.
#[derive(Debug, Clone, Copy)]
pub struct Page<'a> {
    pub robot: &'a Robot,
    pub calibration: Calibration<'a>,
    pub analyses: &'a Analyses<'a>,
}

impl<'a> Page<'a> {
    /// The run as people read it, when there is one.
    pub fn run(&self) -> Option<Presentation<'a>> {
        match self.calibration {
            Calibration::Run(run) => Some(Presentation::new(run, self.robot)),
            Calibration::Nominal { .. } => None,
        }
    }

    /// The run, when it did more than the paper's plain fit: then the page has a Model
    /// section, and notes elsewhere point to it.
    pub fn beyond_the_paper(&self) -> Option<Presentation<'a>> {
        self.run().filter(Presentation::beyond_the_paper)
    }

    /// The unit and digits of the page's errors: the run's, or before one those of the
    /// nominal errors.
    pub fn error_scale(&self) -> ErrorScale {
        match self.run() {
            Some(p) => p.error_scale(),
            None => ErrorScale::of_all(self.before().iter().map(|e| e.position_mm)),
        }
    }

    /// The calibration set's "before": with frames or a tool, the instruments registered.
    pub fn before(&self) -> &'a [PoseError] {
        match self.calibration {
            Calibration::Run(run) => &run.calibration.before,
            Calibration::Nominal { before, .. } => before,
        }
    }

    pub fn robot_source(&self) -> &'a str {
        match self.calibration {
            Calibration::Run(run) => &run.robot_source,
            Calibration::Nominal { robot_source, .. } => robot_source,
        }
    }

    pub fn measurements_source(&self) -> &'a str {
        match self.calibration {
            Calibration::Run(run) => &run.calibration.source,
            Calibration::Nominal { source, .. } => source,
        }
    }
}
