//! `hexcal simulate`'s flags: which make a tracker experiment, which a served CMM leaves no
//! room for, and the leg errors both take.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use hexcal::sim::SimOptions;

use super::super::values::{non_negative, parse_scale, range_text};

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Nominal robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Number of calibration poses.
    #[arg(long, default_value_t = 13)]
    pub poses: usize,
    /// Number of validation poses.
    #[arg(long, default_value_t = 20)]
    pub validation_poses: usize,
    /// Random seed: the same seed gives the same robot and data.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory for measurements.csv, validation.csv and truth.toml.
    #[arg(long)]
    pub out_dir: PathBuf,
    /// Standard deviation of each joint coordinate error (mm).
    #[arg(long, default_value_t = SimOptions::default().joint_error_mm, value_name = "MM")]
    pub joint_error: f64,
    /// Standard deviation of each leg offset error (mm).
    #[arg(long, default_value_t = SimOptions::default().offset_error_mm, value_name = "MM")]
    pub offset_error: f64,
    /// Range of the per-leg clearance band δ_i (mm), MIN:MAX or one number.
    #[arg(long, default_value = range_text(SimOptions::default().clearance_mm), value_name = "MIN:MAX")]
    pub clearance: String,
    /// CMM position noise, standard deviation per axis (mm).
    #[arg(long, default_value_t = SimOptions::default().position_noise_mm, value_name = "MM")]
    pub cmm_noise: f64,
    /// No clearance and no CMM noise.
    #[arg(long)]
    pub noise_free: bool,
    /// Also write the probed features (features.csv, features.dmo and features.qif with site labels and
    /// labels.toml), with the robot on its side in machine coordinates, and plan.csv.
    #[arg(long, conflicts_with_all = TRACKER_FLAGS)]
    pub features: bool,
    /// With --features: write the DMIS and QIF files in inches.
    #[arg(long, requires = "features")]
    pub inch: bool,
    /// Also write repeatability.csv: CYCLES repeated moves to home and to the first two
    /// calibration targets, measured on the CMM (the paper ran 475).
    #[arg(long, value_name = "CYCLES", conflicts_with_all = TRACKER_FLAGS)]
    pub repeatability: Option<usize>,
    /// Tracker experiment: the instrument sees one point on the platform (a reflector or
    /// marker), written as x, y, z only. Without it a tracker experiment measures frames.
    #[arg(long)]
    pub tracker: bool,
    /// Tracker experiment: N placements of the instrument (a session column when N > 1),
    /// each with its own random frame; 0 measures in the base frame. Default 1.
    #[arg(long, value_name = "N")]
    pub sessions: Option<usize>,
    /// Tracker experiment: distance of the instrument from the base origin (mm).
    #[arg(long, value_name = "MM")]
    pub instrument_distance: Option<f64>,
    /// Tracker experiment: the target in the platform frame, x,y,z (or
    /// x,y,z,alpha,beta,gamma for frames), or `random`. Default: the platform origin.
    #[arg(long, value_name = "X,Y,Z|random", allow_hyphen_values = true)]
    pub tool: Option<String>,
    /// Tracker experiment or --serve-ippdme: standard deviation of each leg's scale error,
    /// a fraction (0.0005) or in ppm (500ppm).
    #[arg(long, value_name = "S")]
    pub scale_error: Option<String>,
    /// Tracker experiment or --serve-ippdme: standard deviation of each leg's quadratic
    /// error (1/mm).
    #[arg(long, value_name = "Q")]
    pub quadratic_error: Option<f64>,
    /// Tracker experiment: N calibration poses with a gross position error (an occluded
    /// marker), listed in gross.csv and truth.toml.
    #[arg(long, value_name = "N")]
    pub gross: Option<usize>,
    /// Tracker experiment: size of each gross error (mm). Default 2.
    #[arg(long, value_name = "MM")]
    pub gross_size: Option<f64>,
    /// Tracker experiment: the instrument's position noise, standard deviation per axis
    /// (mm). Default: --cmm-noise.
    #[arg(long, value_name = "MM")]
    pub position_noise: Option<f64>,
    /// Tracker experiment measuring frames: the instrument's orientation noise per axis
    /// (rad). Default: the position noise over the platform joint radius.
    #[arg(long, value_name = "RAD")]
    pub angle_noise: Option<f64>,
    /// Write truth.toml, then serve a simulated CMM over I++ DME 1.4 on 127.0.0.1:PORT
    /// (0: a free port, printed) until killed: PtMeas touches the true plates where the
    /// true robot stands for the legs in --robot-state, with the CMM noise.
    #[arg(
        long,
        value_name = "PORT",
        requires = "robot_state",
        conflicts_with_all = SERVE_CONFLICTS
    )]
    pub serve_ippdme: Option<u16>,
    /// With --serve-ippdme: the robot-state file, one line l1,l2,l3,l4,l5,l6 (mm) that a
    /// move command writes, read at every PtMeas; home legs while it does not exist.
    #[arg(long, value_name = "FILE", requires = "serve_ippdme")]
    pub robot_state: Option<PathBuf>,
    /// With --serve-ippdme: the probe set-up TOML (where the base stands in the machine,
    /// the plates' holes and radii); the defaults without it.
    #[arg(long, value_name = "S.toml", requires = "serve_ippdme")]
    pub setup: Option<PathBuf>,
}

/// What --serve-ippdme leaves no room for: a tracker experiment, and the files of a CMM
/// experiment besides truth.toml.
const SERVE_CONFLICTS: [&str; 10] = [
    "tracker",
    "sessions",
    "instrument_distance",
    "tool",
    "gross",
    "gross_size",
    "position_noise",
    "angle_noise",
    "features",
    "repeatability",
];

/// The options that make a tracker experiment.
const TRACKER_FLAGS: [&str; 10] = [
    "tracker",
    "sessions",
    "instrument_distance",
    "tool",
    "scale_error",
    "quadratic_error",
    "gross",
    "gross_size",
    "position_noise",
    "angle_noise",
];

impl SimulateArgs {
    pub(super) fn is_tracker(&self) -> bool {
        self.tracker
            || self.sessions.is_some()
            || self.instrument_distance.is_some()
            || self.tool.is_some()
            // A served CMM takes leg errors too; only without it do they make a tracker.
            || (self.serve_ippdme.is_none()
                && (self.scale_error.is_some() || self.quadratic_error.is_some()))
            || self.gross.is_some()
            || self.gross_size.is_some()
            || self.position_noise.is_some()
            || self.angle_noise.is_some()
    }
}
/// `--scale-error` and `--quadratic-error` (none given: 0).
pub(super) fn leg_errors(a: &SimulateArgs) -> Result<(f64, f64)> {
    let scale = match &a.scale_error {
        None => 0.0,
        Some(s) => parse_scale(s)?,
    };
    let quadratic = non_negative("--quadratic-error", a.quadratic_error.unwrap_or(0.0))?;
    Ok((scale, quadratic))
}
