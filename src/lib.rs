//! hexcal: calibration of 6-SPS precision hexapods from CMM measurements, after Zhang & Du
//! (2013). The library holds everything that needs no window: the kinematic model
//! ([`model`]), the error model and identification ([`calib`]), the simulated robot and CMM
//! ([`sim`]) and the file formats ([`io`]). The `hexcal` binary puts a command line on top.
//! The 3D renderer (`render`) and the workbench window (`ui`) come with the cargo feature
//! `gui` (on by default); `default-features = false` leaves them, and every GPU and window
//! crate, out.

pub mod analysis;
pub mod calib;
pub mod cmm;
pub mod io;
pub mod measurement;
pub mod model;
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
