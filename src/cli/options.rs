//! The identification options every subcommand that identifies takes (`identify`,
//! `report`): the method, the weighting, the noise model, the model parts, `--robust` and
//! `--cross-validate` (FORMATS.md, "Identification of real set-ups"), `--model auto` among
//! them. A leaf like `common`, so that the subcommands share one parser and one set of
//! defaults without depending on each other, and a report is computed with exactly the
//! options `identify` would use.

use std::path::Path;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};

use hexcal::calib::choice;
use hexcal::calib::{IdentifyOptions, Method, ModelParts, ModelRequest, Weighting};
use hexcal::model::Robot;

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// The paper's loop: forward kinematics from the recorded commanded legs.
    FkLoop,
    /// Inverse-kinematics residual at the measured poses.
    IkResidual,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum WeightingArg {
    /// Inverse square root of each pose's residual covariance (leg clearance + CMM noise).
    Covariance,
    /// Angle rows scaled by the platform joint radius.
    Radius,
}

/// `#[command(flatten)]` into a subcommand's arguments.
#[derive(Args, Debug, Clone)]
pub struct IdentificationArgs {
    #[arg(long, value_enum, default_value = "fk-loop")]
    pub method: MethodArg,
    /// Row weighting of the least-squares problem.
    #[arg(long, value_enum, default_value = "covariance")]
    pub weighting: WeightingArg,
    /// Leg clearance band assumed by the covariance weighting (mm, full width).
    #[arg(long, default_value_t = 0.0091, value_name = "MM")]
    pub leg_clearance: f64,
    /// The instrument's position noise assumed by the weighting (mm, standard deviation
    /// per axis): a CMM's by default, a tracker's or motion capture's when it measured.
    #[arg(long, default_value_t = 0.0006, value_name = "MM")]
    pub cmm_noise: f64,
    /// The instrument's orientation noise (rad, standard deviation per axis); default: the
    /// position noise over the platform joint radius.
    #[arg(long, value_name = "RAD")]
    pub angle_noise: Option<f64>,
    /// Model parts to identify: joints[,scale][,quadratic][,base-frame][,tool], or auto
    /// (chosen by cross-validation: the fewest parameters within one standard error of the
    /// best).
    #[arg(long, default_value = "joints", value_name = "PARTS")]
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
    /// The options for identifying `poses` poses of `measurements` (named in messages) on
    /// `nominal`, whose platform radius sets the default orientation noise.
    pub fn options(
        &self,
        nominal: &Robot,
        poses: usize,
        measurements: &Path,
    ) -> Result<IdentifyOptions> {
        if !(self.leg_clearance > 0.0 && self.leg_clearance.is_finite()) {
            bail!(
                "--leg-clearance: expected a positive number of mm, found {}",
                self.leg_clearance
            );
        }
        if !(self.cmm_noise >= 0.0 && self.cmm_noise.is_finite()) {
            bail!(
                "--cmm-noise: expected a non-negative number of mm, found {}",
                self.cmm_noise
            );
        }
        let mut options = IdentifyOptions {
            method: match self.method {
                MethodArg::FkLoop => Method::FkLoop,
                MethodArg::IkResidual => Method::IkResidual,
            },
            weighting: match self.weighting {
                WeightingArg::Covariance => Weighting::Covariance,
                WeightingArg::Radius => Weighting::Radius,
            },
            ..Default::default()
        };
        // A uniform band of full width δ has σ = δ/√12.
        options.noise.leg_mm = self.leg_clearance / 12f64.sqrt();
        options.noise.cmm_position_mm = self.cmm_noise;
        options.noise.cmm_angle_rad = self.cmm_noise / nominal.platform_radius().max(1.0);
        if let Some(rad) = self.angle_noise {
            if !(rad >= 0.0 && rad.is_finite()) {
                bail!("--angle-noise: expected a non-negative number of rad, found {rad}");
            }
            options.noise.cmm_angle_rad = rad;
        }
        // With auto the parts are the choice's (`calib::choose_model`); the joints stand in
        // until then.
        options.parts = match self.model_request()? {
            ModelRequest::Parts(parts) => parts,
            ModelRequest::Auto => ModelParts::default(),
        };
        options.robust = self.robust;
        if let Some(k) = self.cross_validate {
            if k < 2 || k > poses {
                bail!(
                    "--cross-validate: expected between 2 and {poses} folds (the number of poses in {}), found {k}",
                    measurements.display()
                );
            }
            options.folds = Some(k);
        } else if self.chooses_model()? {
            let k = choice::default_folds(poses);
            if k < 2 {
                bail!(
                    "--model auto: cross-validation needs at least 2 poses, and {} has {poses}",
                    measurements.display()
                );
            }
            options.folds = Some(k);
        }
        Ok(options)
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
