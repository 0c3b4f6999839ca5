//! Reading and writing the interchange formats of FORMATS.md: the robot TOML file, the
//! measurement, targets, legs and poses CSV files, and the identification JSON.
//!
//! Every reader returns a [`FileError`] that names the file, the line and the column or key,
//! and what was expected; nothing here panics on user data. Every writer goes through
//! [`write_atomic`], so a failed write never leaves a partial file or replaces a good one.

pub mod analysis;
mod atomic;
pub mod csv_files;
pub mod features;
pub mod live;
pub mod qif;
pub mod report;
pub mod robot_file;
mod text;

use std::fmt;
use std::path::{Path, PathBuf};

pub use atomic::write_atomic;
pub use csv_files::{
    Commanded, MeasurementFile, PointRow, measured_plan_csv, parse_measurements, parse_points,
    read_legs, read_measurements, read_plan, read_points, read_targets, write_correction_table,
    write_legs, write_measured_plan, write_measurements, write_points, write_poses,
    write_session_targets, write_targets,
};
pub use robot_file::{RobotDocument, parse_robot, read_robot, robot_to_toml, write_robot};
pub use text::read_text;

/// A problem with a file, located as precisely as the format allows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub struct FileError {
    pub path: PathBuf,
    /// 1-based line, when the problem is on one.
    pub line: Option<usize>,
    /// The column (CSV) or key (TOML) concerned, already phrased, e.g. `column 'l3'`.
    pub field: Option<String>,
    /// What was wrong and what was expected.
    pub message: String,
}

impl FileError {
    pub fn new(path: &Path, message: impl Into<String>) -> Self {
        Self {
            path: path.to_path_buf(),
            line: None,
            field: None,
            message: message.into(),
        }
    }

    pub fn at_line(mut self, line: usize) -> Self {
        self.line = Some(line);
        self
    }

    pub fn at_line_opt(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }

    pub fn field(mut self, field: impl Into<String>) -> Self {
        self.field = Some(field.into());
        self
    }
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "{field}: ")?;
        }
        f.write_str(&self.message)
    }
}
