//! The one error type of the window's actions. A panel shows it as a notification; a
//! cancel is told apart by its variant, never by its text.

use crate::analysis::AnalysisError;
use crate::calib::RunError;
use crate::io::FileError;

#[derive(Debug, Clone, thiserror::Error)]
pub enum WorkbenchError {
    /// A file could not be read or written (names the file, line and what was expected).
    #[error(transparent)]
    File(#[from] FileError),
    /// Identification or the evaluation of a model failed.
    #[error(transparent)]
    Calibration(RunError),
    /// An analysis (clearance, map, plan, repeatability) failed.
    #[error("{context}{error}")]
    Analysis {
        context: String,
        error: AnalysisError,
    },
    /// A measurement set does not fit the robot (says which legs and by how much).
    #[error("{set}: {why} Nothing loaded was changed.")]
    DoesNotFit { set: String, why: String },
    /// The user stopped long work.
    #[error("{what} cancelled")]
    Cancelled { what: String },
    /// A plan of live measurement that cannot be measured (names each bad row).
    #[error(transparent)]
    Plan(#[from] crate::measure::plan::PlanError),
    /// The action needs something first (a robot, measurements, a result); says what.
    #[error("{0}")]
    NeedsFirst(String),
    /// The worker thread ended without an answer.
    #[error("{what}: the worker stopped")]
    WorkerStopped { what: String },
}

impl WorkbenchError {
    pub fn needs(text: impl Into<String>) -> Self {
        Self::NeedsFirst(text.into())
    }

    pub fn analysis(error: AnalysisError) -> Self {
        Self::analysis_in("", error)
    }

    pub fn analysis_in(context: impl Into<String>, error: AnalysisError) -> Self {
        match error {
            AnalysisError::Cancelled => Self::Cancelled {
                what: "the analysis".into(),
            },
            error => Self::Analysis {
                context: context.into(),
                error,
            },
        }
    }

    pub fn is_cancelled(&self) -> bool {
        matches!(self, Self::Cancelled { .. })
    }
}

impl From<RunError> for WorkbenchError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Cancelled => Self::Cancelled {
                what: "identification".into(),
            },
            e => Self::Calibration(e),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cancels_are_told_by_variant() {
        assert!(WorkbenchError::from(RunError::Cancelled).is_cancelled());
        assert!(WorkbenchError::analysis(AnalysisError::Cancelled).is_cancelled());
        assert!(!WorkbenchError::needs("open a robot first").is_cancelled());
        assert_eq!(
            WorkbenchError::from(RunError::Cancelled).to_string(),
            "identification cancelled"
        );
    }
}
