//! hexcal: calibration of 6-SPS precision hexapods from CMM measurements, after Zhang & Du
//! (2013). The library holds everything that needs no window: the kinematic model
//! ([`model`]), the error model and identification ([`calib`]), the simulated robot and CMM
//! ([`sim`]), the file formats ([`io`]) and one presentation of a run's results for every
//! front end ([`present`]). The `hexcal` binary puts a command line on top.
//! The 3D renderer (`render`) and the workbench window (`ui`) come with the cargo feature
//! `gui` (on by default); `default-features = false` leaves them, and every GPU and window
//! crate, out.
//!
//! One calibration, as `hexcal identify` runs it (the README's library example):
//!
//! ```
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use hexcal::calib::{CalibrationRun, IdentifySettings, NamedData};
//! use std::path::Path;
//!
//! let doc = hexcal::io::read_robot(Path::new("assets/robots/sspm.toml"))?;
//! let m = "assets/datasets/sspm-demo/measurements.csv";
//! let data = hexcal::io::read_measurements(Path::new(m), &doc.robot)?.measurements;
//! // identify's flags and their defaults; the noise that depends on the robot is set for it
//! let options = IdentifySettings::default().to_options(&doc.robot)?;
//! let run = CalibrationRun::run(
//!     &doc.robot,
//!     "sspm.toml",
//!     NamedData { source: m, measurements: &data },
//!     None,
//!     &options,
//!     &mut |_iteration, _cost| true, // false cancels
//! )?;
//! assert!(run.calibration.summary_after().rms_position_mm < 0.01);
//! # Ok(())
//! # }
//! ```

pub mod analysis;
pub mod calib;
pub mod cmm;
pub mod controller;
pub mod io;
pub mod ippdme;
pub mod measure;
pub mod measurement;
pub mod model;
pub mod present;
#[cfg(feature = "gui")]
pub mod render;
pub mod report;
pub mod sim;
#[cfg(feature = "gui")]
pub mod ui;

/// The built-in SSPM robot, for the unit tests of every module.
#[cfg(test)]
pub(crate) fn sspm_robot() -> model::Robot {
    match io::parse_robot(
        include_str!("../assets/robots/sspm.toml"),
        std::path::Path::new("assets/robots/sspm.toml"),
    ) {
        Ok(doc) => doc.robot,
        Err(e) => panic!("the built-in robot file is broken: {e}"),
    }
}
