//! The Identify tab's choices, with no egui: which model parts, robust or not, how many
//! cross-validation folds, and the noise the weighting assumes. They become the same
//! `IdentifyOptions` the command line builds from its flags, and they are kept in sessions.

use crate::calib::{IdentifyOptions, Method, ModelParts, NoiseModel};
use crate::model::Robot;

/// What the user chose for the next identification.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct IdentifySettings {
    pub parts: ModelParts,
    pub robust: bool,
    /// K of K-fold cross-validation; below 2 is off.
    pub folds: usize,
    /// The instrument's position noise, σ per axis (mm).
    pub position_noise_mm: f64,
    /// The instrument's angle noise, σ per axis (mrad); `None`: the position noise over the
    /// platform joint radius, as `identify` does.
    pub angle_noise_mrad: Option<f64>,
    /// The legs' clearance band, full width (mm).
    pub leg_clearance_mm: f64,
}

impl Default for IdentifySettings {
    /// `hexcal identify`'s defaults: the paper's model and a CMM.
    fn default() -> Self {
        Self {
            parts: ModelParts::default(),
            robust: false,
            folds: 0,
            position_noise_mm: 0.0006,
            angle_noise_mrad: None,
            leg_clearance_mm: 0.0091,
        }
    }
}

impl IdentifySettings {
    /// The options `hexcal identify` would use with the same flags.
    pub fn options(&self, method: Method, robot: &Robot) -> IdentifyOptions {
        IdentifyOptions {
            method,
            parts: self.parts,
            robust: self.robust,
            folds: (self.folds >= 2).then_some(self.folds),
            noise: NoiseModel {
                leg_mm: self.leg_clearance_mm / 12f64.sqrt(),
                cmm_position_mm: self.position_noise_mm,
                cmm_angle_rad: self.angle_noise_mrad.map_or_else(
                    || self.position_noise_mm / robot.platform_radius().max(1.0),
                    |m| m * 1e-3,
                ),
            },
            ..Default::default()
        }
    }

    /// The cross-validation folds as a count people read: `None` when off.
    pub fn folds(&self) -> Option<usize> {
        (self.folds >= 2).then_some(self.folds)
    }

    /// Whether the noise values can weight a fit: positive and finite.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.position_noise_mm > 0.0 && self.position_noise_mm.is_finite()) {
            return Err("the instrument's position noise must be a positive number of mm".into());
        }
        if self
            .angle_noise_mrad
            .is_some_and(|a| !(a > 0.0 && a.is_finite()))
        {
            return Err("the instrument's angle noise must be a positive number of mrad".into());
        }
        if !(self.leg_clearance_mm > 0.0 && self.leg_clearance_mm.is_finite()) {
            return Err("the leg clearance must be a positive number of mm".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_command_lines() {
        let robot = crate::sspm_robot();
        let o = IdentifySettings::default().options(Method::FkLoop, &robot);
        assert_eq!(o.noise.cmm_position_mm, 0.0006);
        assert_eq!(o.noise.leg_mm, 0.0091 / 12f64.sqrt());
        assert_eq!(o.noise.cmm_angle_rad, 0.0006 / robot.platform_radius());
        assert!(o.parts.is_joints_only() && !o.robust && o.folds.is_none());
        let s = IdentifySettings {
            folds: 1,
            angle_noise_mrad: Some(2.0),
            ..Default::default()
        };
        assert_eq!(s.folds(), None);
        assert_eq!(s.options(Method::FkLoop, &robot).noise.cmm_angle_rad, 0.002);
        assert!(
            IdentifySettings {
                position_noise_mm: 0.0,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
    }
}
