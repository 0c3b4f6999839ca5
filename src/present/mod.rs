//! One presentation of a calibration run for every front end: the command line's summary
//! (`hexcal identify`), the HTML report (`report`) and the window's Identify tab each only
//! lay out what is made here from a [`CalibrationRun`](crate::calib::CalibrationRun), so a
//! unit, a number's digits or a sentence changes in one place and the three agree.
//!
//! - `units`: the units people read (µm, mrad, degrees, ppm for a leg scale, ppm/mm for a
//!   quadratic leg term) and [`Number`], a value with its unit and digits;
//! - `table`: [`Table`]s of [`Column`]s (name, unit) and [`Row`]s of [`Cell`]s;
//! - `run`: [`Presentation`], the run with the nominal robot it started from;
//! - `tables`: errors per set and per pose, the 42 parameters and the others, the outliers;
//! - `model`: the model beyond the paper's: parts, [`Gauge`], noise, legs, frames and tool,
//!   outliers, cross-validation, the model choice;
//! - `sentences`: the summary's lines and the report's short sentences, where the figures
//!   come from ([`Source`]), the headline figures;
//! - `figures`: the series the charts draw;
//! - `analyses`: the tables of the analyses beside a run (repeatability, clearance, a
//!   plan's quality) and the digits of the frame checks.
//!
//! Pure (no I/O, no GUI crate); it uses `model`, `calib` and `analysis` only.

pub mod analyses;
mod figures;
mod model;
mod run;
mod sentences;
mod table;
mod tables;
pub mod units;

pub use figures::{Curve, ERROR_SCALE_SRGB, LOG_BELOW, PoseFigure, PoseSeries, SeriesKind};
pub use model::{Gauge, Legs, Outliers, Paragraph, RegisteredBefore, SCALE_FLAG_SIGMAS};
pub use run::Presentation;
pub use sentences::{Source, data_sentence, units_note};
pub use table::{Cell, Column, Row, Table};
pub use tables::{MAX_LISTED_OUTLIERS, angle, error_table, position};
pub use units::{ErrorScale, Number, Unit};
