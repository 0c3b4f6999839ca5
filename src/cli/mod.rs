//! The `hexcal` command line (FORMATS.md, "Command line"): the parser, the subcommand enum
//! and the dispatch to one module per subcommand, each holding its `Args` and its `run`.
//! What several subcommands need lives in leaf modules that know no subcommand: `common`
//! (reading the robot and the measurements, stdout, ranges) and `legs` (targets to legs, for
//! `ik` and `compensate`), so no subcommand depends on another. Messages for people go to
//! stderr and summaries to stdout; files are written atomically by `io`.

use anyhow::Result;
use clap::{Parser, Subcommand};

mod common;
mod legs;
mod options;

mod clearance;
mod compensate;
mod features;
mod fk;
mod frames;
mod identify;
mod ik;
mod measure;
mod plan;
mod repeatability;
mod report;
mod simulate;
mod table;
#[cfg(feature = "gui")]
mod window;

#[derive(Parser, Debug)]
#[cfg_attr(
    not(feature = "gui"),
    command(
        after_help = "This build has no window (built without the `gui` feature): \
                          every use is through a subcommand."
    )
)]
#[command(
    name = "hexcal",
    version,
    about = "Calibrate a 6-SPS precision hexapod from CMM measurements (Zhang & Du, 2013)",
    long_about = "Calibrate a 6-SPS precision hexapod from CMM measurements, after Zhang & Du \
                  (2013). Units are mm and rad in every file; summaries show µm and mrad."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    #[cfg(feature = "gui")]
    #[command(flatten)]
    pub window: window::WindowArgs,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Identify the 42 parameters from measured poses and report errors before and after.
    Identify(identify::IdentifyArgs),
    /// Commanded legs that put the calibrated robot on each target: IK(target) − leg_offsets.
    Compensate(compensate::CompensateArgs),
    /// Forward kinematics: platform poses for commanded leg lengths.
    Fk(fk::FkArgs),
    /// Inverse kinematics: commanded leg lengths for target poses.
    Ik(ik::IkArgs),
    /// Simulate a robot with joint errors and a CMM experiment on it.
    Simulate(simulate::SimulateArgs),
    /// Print the probed features of a CMM export (features CSV, DMIS, CALYPSO, QIF) as a
    /// features CSV (mm).
    Features(features::FeaturesArgs),
    /// Build one platform frame per pose from probed features and write a measurement CSV.
    Frames(frames::FramesArgs),
    Measure(measure::MeasureArgs),
    /// ISO 9283 positional repeatability of repeated positions (points CSV).
    Repeatability(repeatability::RepeatabilityArgs),
    /// How the legs' clearance reaches the platform at a pose.
    Clearance(clearance::ClearanceArgs),
    /// Choose calibration poses that determine the 42 parameters best (D-optimal).
    Plan(plan::PlanArgs),
    /// Write a self-contained HTML report of a calibration.
    Report(report::ReportArgs),
    /// A correction table of commanded legs over a grid of poses, for controllers without the model.
    Table(table::TableArgs),
}

pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Identify(a)) => identify::run(a),
        Some(Command::Compensate(a)) => compensate::run(a),
        Some(Command::Fk(a)) => fk::run(a),
        Some(Command::Ik(a)) => ik::run(a),
        Some(Command::Simulate(a)) => simulate::run(a),
        Some(Command::Features(a)) => features::run(a),
        Some(Command::Frames(a)) => frames::run(a),
        Some(Command::Measure(a)) => measure::run(a),
        Some(Command::Repeatability(a)) => repeatability::run(a),
        Some(Command::Clearance(a)) => clearance::run(a),
        Some(Command::Plan(a)) => plan::run(a),
        Some(Command::Report(a)) => report::run(a),
        Some(Command::Table(a)) => table::run(a),
        #[cfg(feature = "gui")]
        None => window::run(cli.window),
        #[cfg(not(feature = "gui"))]
        None => Err(NoWindow.into()),
    }
}

/// Asked for the window in a build without one: a usage error (exit status 2, as clap's
/// are), not a failure of the work.
#[derive(Debug, thiserror::Error)]
#[error(
    "this build of hexcal has no window (it was built without the `gui` feature); use a subcommand (see `hexcal --help`)"
)]
pub struct NoWindow;

/// The exit status for an error: 2 for a usage error, 1 for everything else.
pub fn exit_code(e: &anyhow::Error) -> std::process::ExitCode {
    if e.is::<NoWindow>() {
        std::process::ExitCode::from(2)
    } else {
        std::process::ExitCode::FAILURE
    }
}
