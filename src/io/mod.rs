//! Reading and writing the interchange formats of docs/FORMATS.md: the robot TOML file, the
//! measurement, targets, legs and poses CSV files, and the identification JSON.
//!
//! Every reader returns a [`FileError`] that names the file, the line and the column or key,
//! and what was expected; nothing here panics on user data. Every writer goes through
//! [`write_atomic`], so a failed write never leaves a partial file or replaces a good one.

pub mod accuracy;
pub mod analysis;
mod atomic;
pub mod csv_files;
mod error;
pub mod features;
pub mod linuxcnc;
pub mod live;
pub mod report;
pub mod robot_file;
mod text;
mod toml_file;

pub use atomic::write_atomic;
pub use csv_files::{
    Commanded, MeasurementFile, PlanColumns, PlanRow, PointRow, csv_field, measured_plan_csv,
    measured_plan_header, measured_plan_rows, parse_measurements, parse_points, read_legs,
    read_measurements, read_plan, read_plan_rows, read_points, read_targets,
    write_correction_table, write_legs, write_measured_plan, write_measurements, write_points,
    write_pose_table, write_poses, write_session_targets, write_targets,
};
pub use error::FileError;
/// The QIF reader at the path it was first published at, `hexcal::io::qif`.
pub use features::qif;
pub use robot_file::{
    CALIBRATED_FROM, RobotDocument, naming_nominal, parse_robot, read_robot, robot_to_toml,
    write_robot,
};
pub use text::read_text;
