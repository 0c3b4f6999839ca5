//! The probing program of a live measurement (docs/FORMATS.md, "Live measurement"): where
//! the robot stands in the machine and how its plates are probed ([`ProbeSetup`]), the probe
//! targets of a plate ([`plate_targets`]) and the features that the touched points give
//! ([`plate_features`]): plane points as they are, each hole's centre as the least-squares
//! circle of its wall points in the plate's plane, with its diameter checked against the
//! nominal one. The frames are then built as the CMM import builds them ([`super::measure_pose`]).
//!
//! No I/O and no protocol here: `crate::measure` drives a CMM with these targets.
//!
//! One thing a file: `setup` the set-up and its checks, `program` a plate's targets and path,
//! `circle` the hole fit, `plate` the features a plate's touches give, `error` why it gives
//! none; unit tests in `tests.rs`.

mod circle;
mod error;
mod plate;
mod program;
mod setup;

/// Kept at this path for `measure`, which builds its frames with it.
pub(crate) use crate::cmm::homogeneous;
pub use circle::{FittedCircle, fit_circle};
pub use error::PlateError;
pub use plate::{DIAMETER_TOLERANCE, PlateResult, plate_features};
pub use program::{Plate, PlateProgram, Target, plate_targets};
pub use setup::{DEFAULT_MAX_FLATNESS_MM, ProbeSetup, SetupError};

#[cfg(test)]
mod tests;
