//! The identification flags (docs/FORMATS.md, "Identification of real set-ups"): the method, the
//! weighting, the noise model, the model parts (`--model auto` among them), `--robust` and
//! `--cross-validate`, one clap struct flattened into `identify`, `report` and the window's
//! flags, beside `InputArgs`, the files they read. They are the fields of the library's `calib::IdentifySettings`, which holds the
//! defaults, the checks and the options built from them, so every front end gives the same
//! flags the same verdict and the same run. A leaf like `common`: the subcommands share it
//! without depending on each other.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Args, ValueEnum};

use hexcal::calib::{IdentifyOptions, IdentifySettings, Method, ModelRequest, Weighting};
use hexcal::model::Robot;

/// The files an identification reads, flattened into `identify` and `report` so that both
/// take them with the same names and help.
#[derive(Args, Debug)]
pub struct InputArgs {
    /// Nominal robot file (TOML).
    #[arg(long)]
    pub robot: PathBuf,
    /// Measurement CSV to identify from: commanded legs and measured platform frames.
    #[arg(long)]
    pub measurements: PathBuf,
    /// Validation measurement CSV, evaluated before and after but not identified on.
    #[arg(long)]
    pub validate: Option<PathBuf>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The paper's loop: forward kinematics from the recorded commanded legs.
    FkLoop,
    /// Inverse-kinematics residual at the measured poses.
    IkResidual,
}

impl MethodArg {
    const fn of(m: Method) -> Self {
        match m {
            Method::FkLoop => MethodArg::FkLoop,
            Method::IkResidual => MethodArg::IkResidual,
        }
    }
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum WeightingArg {
    /// Inverse square root of each pose's residual covariance (leg clearance + CMM noise).
    Covariance,
    /// Angle rows scaled by the platform joint radius.
    Radius,
}

impl WeightingArg {
    const fn of(w: Weighting) -> Self {
        match w {
            Weighting::Covariance => WeightingArg::Covariance,
            Weighting::Radius => WeightingArg::Radius,
        }
    }
}

/// The library's defaults, which `--help` shows.
const DEFAULT: IdentifySettings = IdentifySettings::DEFAULT;

/// `#[command(flatten)]` into a subcommand's (or the window's) arguments.
#[derive(Args, Debug, Clone)]
pub struct IdentificationArgs {
    /// How the residuals are formed: through forward kinematics (the paper's loop) or as
    /// inverse kinematics at the measured poses.
    #[arg(long, value_enum, default_value_t = MethodArg::of(DEFAULT.method))]
    pub method: MethodArg,
    /// Row weighting of the least-squares problem.
    #[arg(long, value_enum, default_value_t = WeightingArg::of(DEFAULT.weighting))]
    pub weighting: WeightingArg,
    /// Leg clearance band assumed by the covariance weighting (mm, full width).
    #[arg(long, default_value_t = DEFAULT.leg_clearance_mm, value_name = "MM")]
    pub leg_clearance: f64,
    /// The instrument's position noise assumed by the weighting (mm, standard deviation
    /// per axis, positive): a CMM's by default, a tracker's or motion capture's when it
    /// measured.
    #[arg(long, default_value_t = DEFAULT.position_noise_mm, value_name = "MM")]
    pub cmm_noise: f64,
    /// The instrument's orientation noise (rad, standard deviation per axis, positive);
    /// default: the position noise over the platform joint radius.
    #[arg(long, value_name = "RAD")]
    pub angle_noise: Option<f64>,
    /// Model parts to identify: joints[,scale][,quadratic][,base-frame][,tool], or auto
    /// (chosen by cross-validation: the fewest parameters within one standard error of the
    /// best).
    #[arg(long, default_value = IdentifySettings::DEFAULT.parts.names().join(","), value_name = "PARTS")]
    pub model: String,
    /// Down-weight poses the noise model cannot explain (Huber, k = 2, re-weighted).
    #[arg(long)]
    pub robust: bool,
    /// K-fold cross-validation by pose: each fold predicted by the model fitted without it
    /// (default 5 with --model auto).
    #[arg(long, value_name = "K")]
    pub cross_validate: Option<usize>,
}

impl IdentificationArgs {
    /// The settings the flags name (not yet checked: [`IdentifySettings::validate`]); only
    /// `--model` is parsed here.
    pub fn settings(&self) -> Result<IdentifySettings> {
        Ok(IdentifySettings {
            method: match self.method {
                MethodArg::FkLoop => Method::FkLoop,
                MethodArg::IkResidual => Method::IkResidual,
            },
            weighting: match self.weighting {
                WeightingArg::Covariance => Weighting::Covariance,
                WeightingArg::Radius => Weighting::Radius,
            },
            robust: self.robust,
            folds: self.cross_validate,
            position_noise_mm: self.cmm_noise,
            angle_noise_rad: self.angle_noise,
            leg_clearance_mm: self.leg_clearance,
            ..IdentifySettings::DEFAULT
        }
        .with_model(self.model_request()?))
    }

    /// The options for identifying `poses` poses of `measurements` (named in messages) on
    /// `nominal`, whose platform radius sets the default orientation noise.
    pub fn options(
        &self,
        nominal: &Robot,
        poses: usize,
        measurements: &Path,
    ) -> Result<IdentifyOptions> {
        let source = measurements.display().to_string();
        Ok(self.settings()?.options_for(nominal, poses, &source)?)
    }

    /// What `--model` asks for.
    pub fn model_request(&self) -> Result<ModelRequest> {
        ModelRequest::parse(&self.model).map_err(|e| anyhow::anyhow!("--model: {e}"))
    }

    /// Whether `--model auto` asks for the parts to be chosen.
    pub fn chooses_model(&self) -> Result<bool> {
        Ok(self.model_request()? == ModelRequest::Auto)
    }
}
