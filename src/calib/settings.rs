//! The identification settings every front end takes (docs/FORMATS.md, "Identification of real
//! set-ups"): the method, the weighting, the model parts (or `--model auto`), `--robust`,
//! `--cross-validate` and the noise the weighting assumes. One type with one default, one
//! check and one conversion to [`IdentifyOptions`], so that `hexcal identify`, `hexcal
//! report`, the window's flags, the Identify tab and a program using the library give the
//! same input the same verdict and the same run. What depends on the robot (the orientation
//! noise, by default the position noise over the platform joint radius) is computed in
//! [`IdentifySettings::to_options`] and nowhere else.

use super::choice::{ModelRequest, default_folds};
use super::identify::{
    IdentifyOptions, Method, NoiseModel, PAPER_CMM_NOISE_MM, PAPER_LEG_CLEARANCE_MM, Weighting,
};
use super::setup::ModelParts;
use crate::model::Robot;

/// What an identification is asked to do, as the command line's flags say it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifySettings {
    /// `--method`.
    pub method: Method,
    /// `--weighting`.
    pub weighting: Weighting,
    /// `--model`: the parts named (the joints always among them).
    pub parts: ModelParts,
    /// `--model auto`: the parts are chosen by cross-validation ([`super::choose_model`]);
    /// `parts` stand in until the choice is made.
    pub choose_parts: bool,
    /// `--robust`: Huber re-weighting of the poses the noise model does not explain.
    pub robust: bool,
    /// `--cross-validate K`: K-fold cross-validation by pose, `None` for none (with
    /// `choose_parts`, the choice's default).
    pub folds: Option<usize>,
    /// `--cmm-noise`: the instrument's position noise, σ per axis (mm).
    pub position_noise_mm: f64,
    /// `--angle-noise`: the instrument's orientation noise, σ per axis (rad); `None`: the
    /// position noise over the platform joint radius ([`NoiseModel::default_angle_rad`]).
    pub angle_noise_rad: Option<f64>,
    /// `--leg-clearance`: the legs' clearance band, full width (mm).
    pub leg_clearance_mm: f64,
}

impl IdentifySettings {
    /// `hexcal identify`'s defaults: the paper's method, model and noise (its legs and its
    /// CMM).
    pub const DEFAULT: IdentifySettings = IdentifySettings {
        method: Method::FkLoop,
        weighting: Weighting::Covariance,
        parts: ModelParts {
            scale: false,
            quadratic: false,
            base_frame: false,
            tool: false,
        },
        choose_parts: false,
        robust: false,
        folds: None,
        position_noise_mm: PAPER_CMM_NOISE_MM,
        angle_noise_rad: None,
        leg_clearance_mm: PAPER_LEG_CLEARANCE_MM,
    };
}

impl Default for IdentifySettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A setting identification cannot run with, named by its flag (the Identify tab's field
/// shows the same words), with what was expected.
///
/// Every noise σ must be positive and finite, for every weighting: a zero instrument noise
/// claims a perfect instrument, so the covariance weighting would judge each residual
/// against the legs' clearance alone (standardized residuals, outliers, a-posteriori σ),
/// and the radius weighting does not read the instrument's noise at all, so refusing zero
/// there costs nothing and keeps one verdict for one input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    #[error("--leg-clearance: expected a positive number of mm, found {0}")]
    LegClearance(f64),
    #[error("--cmm-noise: expected a positive number of mm, found {0}")]
    PositionNoise(f64),
    #[error("--angle-noise: expected a positive number of rad, found {0}")]
    AngleNoise(f64),
    #[error("--cross-validate: expected at least 2 folds, found {0}")]
    TooFewFolds(usize),
    #[error(
        "--cross-validate: expected between 2 and {poses} folds (the number of poses in {set}), found {folds}"
    )]
    Folds {
        folds: usize,
        poses: usize,
        /// The calibration set, as messages name it.
        set: String,
    },
    #[error("--model auto: cross-validation needs at least 2 poses, and {set} has {poses}")]
    TooFewToChoose { poses: usize, set: String },
}

fn positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

impl IdentifySettings {
    /// What `--model` asks for.
    pub fn model(&self) -> ModelRequest {
        if self.choose_parts {
            ModelRequest::Auto
        } else {
            ModelRequest::Parts(self.parts)
        }
    }

    /// The settings with `--model` set to `model` (with `auto`, the joints stand in).
    pub fn with_model(self, model: ModelRequest) -> Self {
        match model {
            ModelRequest::Auto => Self {
                parts: ModelParts::default(),
                choose_parts: true,
                ..self
            },
            ModelRequest::Parts(parts) => Self {
                parts,
                choose_parts: false,
                ..self
            },
        }
    }

    /// The noise values can weight a fit (positive and finite), and the folds, when asked
    /// for, are at least 2. What needs the data (folds against the poses) is checked by
    /// [`IdentifySettings::options_for`].
    pub fn validate(&self) -> Result<(), SettingsError> {
        self.validate_noise()?;
        match self.folds {
            Some(k) if k < 2 => Err(SettingsError::TooFewFolds(k)),
            _ => Ok(()),
        }
    }

    fn validate_noise(&self) -> Result<(), SettingsError> {
        if !positive(self.leg_clearance_mm) {
            return Err(SettingsError::LegClearance(self.leg_clearance_mm));
        }
        if !positive(self.position_noise_mm) {
            return Err(SettingsError::PositionNoise(self.position_noise_mm));
        }
        if let Some(a) = self.angle_noise_rad.filter(|a| !positive(*a)) {
            return Err(SettingsError::AngleNoise(a));
        }
        Ok(())
    }

    /// The noise model on `robot` (the orientation noise by default the position noise over
    /// its platform joint radius).
    pub fn noise(&self, robot: &Robot) -> NoiseModel {
        NoiseModel::of(
            robot,
            self.leg_clearance_mm,
            self.position_noise_mm,
            self.angle_noise_rad,
        )
    }

    /// The options `hexcal identify` uses with these settings on `robot`, checked first.
    /// With `choose_parts` the parts are the stand-in until [`super::choose_model`] has
    /// chosen, and `folds` stays as asked (the choice's default folds depend on the data:
    /// [`IdentifySettings::options_for`]).
    pub fn to_options(&self, robot: &Robot) -> Result<IdentifyOptions, SettingsError> {
        self.validate()?;
        Ok(self.options_unchecked(robot))
    }

    /// [`IdentifySettings::to_options`] for a calibration set of `poses` poses named
    /// `source` in messages: the folds checked against the poses, and `--model auto`'s
    /// folds when none were asked for ([`default_folds`]).
    pub fn options_for(
        &self,
        robot: &Robot,
        poses: usize,
        source: &str,
    ) -> Result<IdentifyOptions, SettingsError> {
        self.validate_noise()?;
        let folds = match self.folds {
            Some(k) if k < 2 || k > poses => {
                return Err(SettingsError::Folds {
                    folds: k,
                    poses,
                    set: source.to_string(),
                });
            }
            Some(k) => Some(k),
            None if self.choose_parts => {
                let k = default_folds(poses);
                if k < 2 {
                    return Err(SettingsError::TooFewToChoose {
                        poses,
                        set: source.to_string(),
                    });
                }
                Some(k)
            }
            None => None,
        };
        Ok(IdentifyOptions {
            folds,
            ..self.options_unchecked(robot)
        })
    }

    fn options_unchecked(&self, robot: &Robot) -> IdentifyOptions {
        IdentifyOptions {
            method: self.method,
            weighting: self.weighting,
            noise: self.noise(robot),
            parts: self.parts,
            robust: self.robust,
            folds: self.folds,
            ..IdentifyOptions::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The demo robot with its platform four times as wide: its orientation noise is the
    /// position noise over that radius, not over the paper's plate.
    fn large_robot() -> Robot {
        let mut robot = crate::sspm_robot();
        for a in robot.platform_joints.iter_mut() {
            *a *= 4.0;
        }
        robot
    }

    #[test]
    fn the_defaults_are_the_papers_and_the_angle_noise_follows_the_robot() {
        let robot = large_robot();
        let o = IdentifySettings::default().to_options(&robot).unwrap();
        assert_eq!(o.noise.position_noise_mm, 0.0006);
        assert_eq!(o.noise.leg_mm, 0.0091 / 12f64.sqrt());
        assert_eq!(o.noise.angle_noise_rad, 0.0006 / robot.platform_radius());
        assert_ne!(
            o.noise.angle_noise_rad,
            NoiseModel::default().angle_noise_rad
        );
        assert_eq!(o.noise.leg_mm, NoiseModel::default().leg_mm);
        assert!(o.parts.is_joints_only() && !o.robust && o.folds.is_none());
        assert_eq!(
            (o.method, o.weighting),
            (Method::FkLoop, Weighting::Covariance)
        );
        let d = IdentifyOptions::default();
        assert_eq!(
            (o.max_iterations, o.rcond, o.max_relative_std),
            (d.max_iterations, d.rcond, d.max_relative_std)
        );
        let given = IdentifySettings {
            angle_noise_rad: Some(0.002),
            ..Default::default()
        };
        assert_eq!(
            given.to_options(&robot).unwrap().noise.angle_noise_rad,
            0.002
        );
    }

    #[test]
    fn every_noise_must_be_positive_and_finite() {
        let bad = |s: IdentifySettings| s.validate().unwrap_err().to_string();
        let d = IdentifySettings::default();
        for x in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = bad(IdentifySettings {
                position_noise_mm: x,
                ..d
            });
            assert!(e.starts_with("--cmm-noise: expected a positive"), "{e}");
            let e = bad(IdentifySettings {
                leg_clearance_mm: x,
                ..d
            });
            assert!(e.starts_with("--leg-clearance"), "{e}");
            let e = bad(IdentifySettings {
                angle_noise_rad: Some(x),
                ..d
            });
            assert!(e.starts_with("--angle-noise"), "{e}");
        }
        // The radius weighting does not read the instrument's noise; the verdict is the same.
        let radius = IdentifySettings {
            weighting: Weighting::Radius,
            position_noise_mm: 0.0,
            ..d
        };
        assert_eq!(radius.validate(), Err(SettingsError::PositionNoise(0.0)));
        assert!(radius.to_options(&crate::sspm_robot()).is_err());
    }

    #[test]
    fn folds_are_checked_against_the_poses_and_auto_takes_the_default() {
        let robot = crate::sspm_robot();
        let d = IdentifySettings::default();
        let with = |folds| IdentifySettings { folds, ..d };
        assert_eq!(with(Some(1)).validate(), Err(SettingsError::TooFewFolds(1)));
        assert!(
            with(Some(40)).validate().is_ok(),
            "the poses are not known yet"
        );
        let e = with(Some(40)).options_for(&robot, 13, "m.csv").unwrap_err();
        assert_eq!(
            e.to_string(),
            "--cross-validate: expected between 2 and 13 folds (the number of poses in m.csv), found 40"
        );
        assert!(with(Some(1)).options_for(&robot, 13, "m.csv").is_err());
        assert_eq!(
            with(Some(13))
                .options_for(&robot, 13, "m.csv")
                .unwrap()
                .folds,
            Some(13)
        );
        assert_eq!(d.options_for(&robot, 13, "m.csv").unwrap().folds, None);
        let auto = d.with_model(ModelRequest::Auto);
        assert_eq!(auto.model(), ModelRequest::Auto);
        assert_eq!(
            auto.options_for(&robot, 13, "m.csv").unwrap().folds,
            Some(5)
        );
        assert_eq!(auto.options_for(&robot, 3, "m.csv").unwrap().folds, Some(3));
        assert_eq!(
            auto.options_for(&robot, 1, "m.csv").unwrap_err(),
            SettingsError::TooFewToChoose {
                poses: 1,
                set: "m.csv".into()
            }
        );
        let parts = ModelParts {
            scale: true,
            ..Default::default()
        };
        let named = auto.with_model(ModelRequest::Parts(parts));
        assert_eq!((named.parts, named.choose_parts), (parts, false));
    }
}
