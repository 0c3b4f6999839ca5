//! The presentation of one run: a [`CalibrationRun`] and the nominal robot it started from,
//! from which the tables, sentences and figures of `tables`, `sentences`, `model` and
//! `figures` are made. A leaf: the other modules of `present` add to it.

use crate::calib::{CalibrationRun, Identification};
use crate::model::Robot;

/// A finished run as people read it. Made once per showing from the run; each table,
/// sentence or figure is computed when asked for, so the window pays only for what it
/// draws.
#[derive(Debug, Clone, Copy)]
pub struct Presentation<'a> {
    pub run: &'a CalibrationRun,
    /// The robot the run started from: the "nominal" of every table.
    pub nominal: &'a Robot,
}

impl<'a> Presentation<'a> {
    pub fn new(run: &'a CalibrationRun, nominal: &'a Robot) -> Self {
        Self { run, nominal }
    }

    pub fn id(&self) -> &'a Identification {
        &self.run.identification
    }

    /// Point measurements (a tracker's reflector, a marker): no angle anywhere.
    pub fn points(&self) -> bool {
        self.run
            .calibration
            .before
            .iter()
            .all(|e| e.angle_rad.is_none())
    }

    /// Whether the run did anything the paper's plain fit does not (other parts, robust
    /// weights, cross-validation) or found anything it does not report (outliers,
    /// undetermined combinations, notes): then there is more to say than the paper's tables.
    pub fn beyond_the_paper(&self) -> bool {
        let id = self.id();
        !id.layout.parts.is_joints_only()
            || self.run.options.robust
            || self.run.cross_validation.is_some()
            || !id.outliers.is_empty()
            || !id.undetermined.is_empty()
            || !self.run.notes.is_empty()
    }

    /// The poses the noise model cannot explain are most of them, and the residuals far
    /// beyond it: then the noise model, not the poses, is wrong.
    pub fn noise_too_small(&self) -> bool {
        let id = self.id();
        id.outliers.len() * 2 > id.poses && id.variance_factor > 9.0
    }

    /// The instrument noise that would explain the residuals: the one assumed times the
    /// square root of the variance factor.
    pub fn suggested_noise_mm(&self) -> f64 {
        self.run.options.noise.position_noise_mm * self.id().variance_factor.sqrt()
    }
}
