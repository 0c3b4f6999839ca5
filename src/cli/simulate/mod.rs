//! `hexcal simulate`: a synthetic robot with joint errors and a CMM experiment on it
//! (measurements.csv, validation.csv, truth.toml), and on request the probed features and a
//! repeatability run, so every other subcommand can be tried without a machine. The true
//! robot is written with the clearance it was simulated with, to judge an identification.
//!
//! Any of the tracker options makes a tracker experiment instead (`sim::tracker`): sessions
//! with their own instrument frames, a point or frame target on the platform, leg scale and
//! quadratic errors, gross errors. Its truth.toml also holds each session's true frame and
//! the gross poses, and gross.csv says how far each was thrown, so that an identification
//! of every part can be judged. Without those options nothing written changes.
//!
//! `--serve-ippdme PORT` makes the same true robot a simulated CMM instead (docs/FORMATS.md,
//! "Live measurement"): truth.toml is written as without it, then an I++ DME 1.4 server
//! (`ippdme::server`) answers on 127.0.0.1:PORT over `sim::cmm_world`, the plates standing
//! where the true robot puts them for the legs in the `--robot-state` file, read at every
//! `PtMeas`.

mod cmm;
mod flags;
mod serve;
mod tracker;

use anyhow::Result;

use hexcal::calib::NoiseModel;
use hexcal::sim::SimOptions;

use super::common::read_robot;
use super::values::parse_range;

pub use flags::SimulateArgs;

pub fn run(a: SimulateArgs) -> Result<()> {
    let doc = read_robot(&a.robot)?;
    let mut options = SimOptions {
        joint_error_mm: a.joint_error,
        offset_error_mm: a.offset_error,
        clearance_mm: parse_range("--clearance", &a.clearance)?,
        position_noise_mm: a.cmm_noise,
        angle_noise_rad: NoiseModel::default_angle_rad(&doc.robot, a.cmm_noise),
        ..Default::default()
    };
    if a.is_tracker() {
        return tracker::run(&a, &doc, options);
    }
    if a.noise_free {
        options = options.noise_free();
    }
    if let Some(port) = a.serve_ippdme {
        return serve::run(&a, &doc, options, port);
    }
    cmm::run(&a, &doc, options)
}
