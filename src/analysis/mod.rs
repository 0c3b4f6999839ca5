//! The paper's Sec. 4 analysis and what goes beyond it, with no I/O: repeatability after
//! ISO 9283 ([`repeatability`]), how the legs' clearance reaches the platform at a pose and
//! over the workspace ([`clearance`]), and which poses to measure so that identification
//! determines the 42 parameters best ([`plan`]).

pub mod accuracy;
pub mod clearance;
pub mod plan;
pub mod repeatability;
pub mod table;

/// Why an analysis could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("pose {pose}: {n} cycles, ISO 9283 repeatability needs at least 3")]
    TooFewCycles { pose: String, n: usize },
    #[error("the {what} must be a finite, non-negative number, found {value}")]
    Negative { what: String, value: f64 },
    #[error("the pose {pose} is singular: the Jacobian cannot be inverted there")]
    Singular { pose: String },
    #[error("{0}")]
    Plan(String),
    #[error("pose {pose}: the coordinates are too large, their deviations overflow")]
    Overflow { pose: String },
    #[error("cancelled")]
    Cancelled,
}
