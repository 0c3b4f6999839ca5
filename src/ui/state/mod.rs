//! The window's state, with no egui in it: the document (robot, measurement sets, the
//! calibration run), the jog, the view, background jobs, the Analysis tab's, the Measure
//! tab's and the import wizard's state, sessions and the recovery file. Views in
//! `ui::views` read and change it; tests drive it directly.

pub mod analysis;
pub mod document;
pub mod error;
pub mod import;
pub mod jobs;
pub mod jog;
pub mod measure;
pub mod paths;
pub mod session;
pub mod settings;
pub mod shown;
pub mod view;
pub mod workbench;

pub use document::{DataSet, Document, Fit, RobotEntry};
pub use error::WorkbenchError;
pub use jobs::Job;
pub use workbench::Workbench;
