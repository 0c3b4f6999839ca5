//! The CSV formats of docs/FORMATS.md, a module per format: measurements, targets, points,
//! legs, forward-kinematics poses, correction tables and plans (with the measurement CSV
//! written from a plan), over `table`, what they share.
//!
//! Readers find columns by header name in any order, skip `#` comment lines and ignore extra
//! columns; each bad cell is reported with its file, line and column. Writers use Rust's
//! shortest round-trip float formatting so numbers parse back to the same `f64`. Every public
//! item is re-exported here, so `io::csv_files::…` names all of them.

pub mod correction;
pub mod legs;
pub mod measurements;
pub mod plan;
pub mod points;
pub mod poses;
pub(crate) mod table;
pub mod targets;

pub use correction::{write_correction_table, write_pose_table};
pub use legs::{read_legs, write_legs};
pub use measurements::{
    MeasurementFile, parse_measurements, read_measurements, write_measurements,
};
pub use plan::{
    Commanded, PlanColumns, PlanRow, measured_plan_csv, measured_plan_header, measured_plan_rows,
    read_plan, read_plan_rows, write_measured_plan,
};
pub use points::{PointRow, parse_points, read_points, write_points};
pub use poses::write_poses;
pub use table::{ORTHONORMAL_TOLERANCE, csv_field};
pub use targets::{read_targets, write_session_targets, write_targets};
