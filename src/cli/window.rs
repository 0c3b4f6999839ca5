//! The workbench window's flags (no subcommand) and its launch; only in builds with the
//! `gui` feature, so a headless build has neither the flags nor the window crates. The
//! files named on the command line are checked here so that a typo is one `error:` line,
//! not a window that opens empty.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};

use hexcal::calib::IdentifySettings;

use super::options::IdentificationArgs;

/// Flags of the workbench window (no subcommand).
#[derive(Args, Debug)]
pub struct WindowArgs {
    /// Robot file to open instead of the built-in demo robot.
    #[arg(long)]
    pub robot: Option<PathBuf>,
    /// Measurement CSV to import instead of the built-in demo data.
    #[arg(long)]
    pub measurements: Option<PathBuf>,
    /// Run identification once the data is loaded.
    #[arg(long)]
    pub identify: bool,
    /// Plan calibration poses on the Analysis tab once the window is up, with its settings
    /// (as its Plan poses button does; the time goes to the log).
    #[arg(long)]
    pub plan: bool,
    /// Write a PNG of the whole window once the scene (and identification) is complete, then exit.
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    /// Open a 1280×800 window, render N frames with the camera orbiting, print
    /// `frames N median X ms p95 Y ms` and exit.
    #[arg(long, value_name = "N")]
    pub bench_frames: Option<usize>,
    /// With --bench-frames: the same window with an empty central panel (the floor).
    #[arg(long, requires = "bench_frames")]
    pub bench_baseline: bool,
    /// 4× multisampling of the 3D view: auto is on for a GPU, off for a software renderer.
    #[arg(long, value_enum, default_value = "auto")]
    pub msaa: MsaaArg,
    /// Open the CMM features import wizard with these feature files.
    #[arg(long, value_name = "FILE", num_args = 1..)]
    pub import_features: Vec<PathBuf>,
    /// With --import-features: the label map (TOML) to start from.
    #[arg(long, value_name = "MAP.toml", requires = "import_features")]
    pub import_labels: Option<PathBuf>,
    /// With --import-features: the plan CSV (pose and l1..l6 or cmd_x..cmd_gamma).
    #[arg(long, value_name = "PLAN.csv", requires = "import_features")]
    pub import_plan: Option<PathBuf>,
    /// The Identify tab's settings, as `identify` takes them (and checked as it checks
    /// them); `--model auto` chooses the parts at the first identification.
    #[command(flatten)]
    pub identification: IdentificationArgs,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum MsaaArg {
    /// On for a GPU, off for a software rasteriser (or as last chosen in the View menu).
    #[default]
    Auto,
    On,
    Off,
}

/// The Identify tab's settings from the flags. What needs no data is refused here, as
/// `identify` refuses it; the folds are checked against the poses when the window
/// identifies.
pub fn launch_settings(flags: &IdentificationArgs) -> Result<IdentifySettings> {
    let settings = flags.settings()?;
    settings.validate()?;
    Ok(settings)
}

pub fn run(w: WindowArgs) -> Result<()> {
    for p in w
        .robot
        .iter()
        .chain(w.measurements.iter())
        .chain(w.import_features.iter())
        .chain(w.import_labels.iter())
        .chain(w.import_plan.iter())
    {
        if !p.exists() {
            bail!("{}: no such file", p.display());
        }
    }
    let identify_settings = launch_settings(&w.identification)?;
    hexcal::ui::run(hexcal::ui::LaunchOptions {
        identify_settings: Some(identify_settings),
        robot: w.robot,
        measurements: w.measurements,
        identify: w.identify,
        plan: w.plan,
        screenshot: w.screenshot,
        bench_frames: w.bench_frames,
        bench_baseline: w.bench_baseline,
        import_features: w.import_features,
        import_labels: w.import_labels,
        import_plan: w.import_plan,
        msaa: match w.msaa {
            MsaaArg::Auto => None,
            MsaaArg::On => Some(true),
            MsaaArg::Off => Some(false),
        },
    })
    .map_err(|e| anyhow::anyhow!("the window could not be opened: {e}"))
}
