//! The `hexcal` command line (docs/FORMATS.md, "Command line"): the parser, the subcommand enum
//! and the dispatch to one module per subcommand, each holding its `Args` and its `run`.
//! What several subcommands need lives in leaf modules that know no subcommand: `common`
//! (reading the robot and the measurements, stdout), `values` (what flags take: ranges,
//! points, poses, tools) and `legs` (targets to legs, for `ik` and `compensate`), so no subcommand depends on another. Messages for people go to
//! stderr and summaries to stdout; files are written atomically by `io`.

use anyhow::Result;
use clap::{Parser, Subcommand};

mod common;
mod legs;
mod options;
mod values;

mod accuracy;
mod clearance;
mod compensate;
mod deploy;
mod features;
mod fk;
mod frames;
mod identify;
mod ik;
mod import;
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
                  (2013), or from a laser tracker's or motion capture's. Units are mm and rad \
                  in every file; summaries show the units people read (µm or mm, mrad or \
                  degrees, ppm for a leg scale)."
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
    /// Identify the model's parameters (the joints, and the parts --model adds) from
    /// measured poses and report errors before and after.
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
    /// Measure a calibration live on a CMM over I++ DME, pose by pose (the robot moved by a
    /// command or by you).
    Measure(measure::MeasureArgs),
    /// ISO 9283 positional repeatability of repeated positions (points CSV).
    Repeatability(repeatability::RepeatabilityArgs),
    /// ISO 9283 pose accuracy of measured poses commanded as targets (cmd_x … cmd_gamma).
    Accuracy(accuracy::AccuracyArgs),
    /// How the legs' clearance reaches the platform at a pose.
    Clearance(clearance::ClearanceArgs),
    /// Choose calibration poses that determine the parameters --model names best
    /// (D-optimal).
    Plan(plan::PlanArgs),
    /// Write a self-contained HTML report of a calibration.
    Report(report::ReportArgs),
    /// A correction table of commanded legs over a grid of poses, for controllers without the model.
    Table(table::TableArgs),
    /// Give a calibrated robot to a controller (LinuxCNC's genhexkins).
    Deploy(deploy::DeployArgs),
    /// A robot file from a controller's config (LinuxCNC's genhexkins).
    Import(import::ImportArgs),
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
        Some(Command::Accuracy(a)) => accuracy::run(a),
        Some(Command::Clearance(a)) => clearance::run(a),
        Some(Command::Plan(a)) => plan::run(a),
        Some(Command::Report(a)) => report::run(a),
        Some(Command::Table(a)) => table::run(a),
        Some(Command::Deploy(a)) => deploy::run(a),
        Some(Command::Import(a)) => import::run(a),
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

/// The identification flags as `identify`, `report` and the window parse them, and the
/// verdict of each front end on the same input: one table, so that no front end accepts
/// what another refuses.
#[cfg(test)]
mod tests {
    use std::path::Path;

    use clap::Parser;

    use super::options::IdentificationArgs;
    use super::{Cli, Command};

    const ROBOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/robots/sspm.toml");
    const DATA: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/datasets/sspm-demo/measurements.csv"
    );
    /// The demo's calibration poses (the window's demo document holds the same file).
    const POSES: usize = 13;

    /// The flags after `hexcal identify …`, `hexcal report …` and, with the window, `hexcal`.
    fn parsed(flags: &[&str]) -> Vec<IdentificationArgs> {
        let with = |head: &[&str]| {
            let args: Vec<&str> = head.iter().chain(flags).copied().collect();
            Cli::try_parse_from(&args).unwrap_or_else(|e| panic!("{args:?}: {e}"))
        };
        let files = ["--robot", ROBOT, "--measurements", DATA];
        let mut out = Vec::new();
        match with(&[&["hexcal", "identify"][..], &files].concat()).command {
            Some(Command::Identify(a)) => out.push(a.identification),
            other => panic!("not identify: {other:?}"),
        }
        match with(&[&["hexcal", "report", "--out", "r.html"][..], &files].concat()).command {
            Some(Command::Report(a)) => out.push(a.identification),
            other => panic!("not report: {other:?}"),
        }
        #[cfg(feature = "gui")]
        out.push(with(&["hexcal"]).window.identification);
        out
    }

    /// The verdict: `Ok`, or the message.
    type Verdict = Result<(), String>;

    fn command_line(args: &IdentificationArgs) -> Verdict {
        let robot = hexcal::io::read_robot(Path::new(ROBOT)).unwrap().robot;
        args.options(&robot, POSES, Path::new(DATA))
            .map(|_| ())
            .map_err(|e| e.to_string())
    }

    /// The window started with the flags, then Identify pressed on the demo.
    #[cfg(feature = "gui")]
    fn window(args: &IdentificationArgs) -> Verdict {
        let settings = super::window::launch_settings(args).map_err(|e| e.to_string())?;
        let mut wb = hexcal::ui::state::Workbench::demo();
        wb.settings = settings;
        wb.identify_blocking().map_err(|e| e.to_string())?;
        let run = wb.doc.result.as_ref().ok_or("no result")?;
        assert_eq!(
            run.options.method, settings.method,
            "the window ran what it was given"
        );
        Ok(())
    }

    #[test]
    fn every_front_end_gives_the_same_flags_the_same_verdict() {
        // (flags, None for accepted or the words the refusal must contain)
        let table: &[(&[&str], Option<&[&str]>)] = &[
            (&[], None),
            (&["--cmm-noise", "0.002", "--robust"], None),
            (
                &["--cmm-noise", "0"],
                Some(&["--cmm-noise", "positive", "found 0"]),
            ),
            (&["--cmm-noise=-1"], Some(&["--cmm-noise", "positive"])),
            (&["--cmm-noise", "NaN"], Some(&["--cmm-noise"])),
            (
                &["--weighting", "radius", "--cmm-noise", "0"],
                Some(&["--cmm-noise", "positive"]),
            ),
            (&["--weighting", "radius"], None),
            (&["--angle-noise", "0.00002"], None),
            (
                &["--angle-noise", "0"],
                Some(&["--angle-noise", "positive"]),
            ),
            (&["--leg-clearance", "0.01"], None),
            (
                &["--leg-clearance", "0"],
                Some(&["--leg-clearance", "positive"]),
            ),
            (&["--leg-clearance", "inf"], Some(&["--leg-clearance"])),
            (&["--cross-validate", "4"], None),
            (&["--cross-validate", "1"], Some(&["--cross-validate", "2"])),
            (
                &["--cross-validate", "14"],
                Some(&["--cross-validate", "between 2 and 13"]),
            ),
            (&["--method", "ik-residual"], None),
            (&["--model", "joints,scale", "--cross-validate", "3"], None),
            (&["--model", "auto"], None),
            (&["--model", "scale"], Some(&["--model", "joints"])),
            (&["--model", "joints,auto"], Some(&["--model", "or auto"])),
        ];
        for (flags, refused) in table {
            let front_ends = parsed(flags);
            // Compared as printed, so that a NaN equals itself.
            let first = format!("{:?}", front_ends[0]);
            for other in &front_ends[1..] {
                assert_eq!(format!("{other:?}"), first, "{flags:?}: parsed differently");
            }
            #[cfg_attr(not(feature = "gui"), allow(unused_mut))]
            let mut verdicts = vec![("identify and report", command_line(&front_ends[0]))];
            #[cfg(feature = "gui")]
            verdicts.push(("the window", window(&front_ends[2])));
            for (who, verdict) in verdicts {
                match (refused, verdict) {
                    (None, Ok(())) => {}
                    (Some(words), Err(e)) => {
                        for w in *words {
                            assert!(e.contains(w), "{flags:?} in {who}: '{e}' lacks '{w}'");
                        }
                    }
                    (None, Err(e)) => panic!("{flags:?} refused by {who}: {e}"),
                    (Some(_), Ok(())) => panic!("{flags:?} accepted by {who}"),
                }
            }
        }
    }

    /// No flags are the library's defaults, which the README's example uses.
    #[test]
    fn no_flags_are_the_librarys_defaults() {
        for args in parsed(&[]) {
            assert_eq!(
                args.settings().unwrap(),
                hexcal::calib::IdentifySettings::default()
            );
        }
    }
}
