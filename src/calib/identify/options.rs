//! The settings of an identification and why one fails: the residual formulation, the row
//! weighting, the noise model the weighting assumes (docs/FORMATS.md, "Identification of real
//! set-ups": `--cmm-noise`, `--leg-clearance`), the solver's limits, and [`CalibError`].
//! A leaf: every other part of identification uses it, it uses none of them.

use crate::calib::params::PARAMETERS;
use crate::calib::setup::ModelParts;
use crate::measurement::PoseId;
use crate::model::{FkFailure, FkOptions, Robot};

/// Fewest poses that give at least as many equations as parameters (Eq. 13).
pub const MIN_POSES: usize = 7;

/// Residual formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The paper's loop: forward kinematics from the recorded commanded legs.
    #[default]
    FkLoop,
    /// Inverse-kinematics residual at the measured poses.
    IkResidual,
}

impl Method {
    pub fn name(&self) -> &'static str {
        match self {
            Method::FkLoop => "fk-loop",
            Method::IkResidual => "ik-residual",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "fk-loop" => Some(Method::FkLoop),
            "ik-residual" => Some(Method::IkResidual),
            _ => None,
        }
    }
}

/// How residual rows are weighted (kept in the window's sessions by its name).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weighting {
    /// Inverse square root of each pose's residual covariance from [`NoiseModel`].
    #[default]
    Covariance,
    /// Angle rows times the platform joint radius, every row divided by the leg noise: the
    /// simple unit-balancing weight docs/MODEL.md mentions, kept for comparison.
    Radius,
}

impl Weighting {
    pub fn name(&self) -> &'static str {
        match self {
            Weighting::Covariance => "covariance",
            Weighting::Radius => "radius",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "covariance" => Some(Weighting::Covariance),
            "radius" => Some(Weighting::Radius),
            _ => None,
        }
    }
}

/// The random errors of one measurement, as standard deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Leg-length noise (mm): the clearance band `δ` uniform over ±δ/2 has σ = δ/√12.
    pub leg_mm: f64,
    /// CMM position noise per axis (mm).
    pub position_noise_mm: f64,
    /// CMM orientation noise per axis (rad).
    pub angle_noise_rad: f64,
}

/// The paper's legs (Sec. 4): a clearance band of 8.3–9.9 µm, 9.1 µm mid band (full width,
/// mm); `--leg-clearance`'s default.
pub const PAPER_LEG_CLEARANCE_MM: f64 = 0.0091;

/// The paper's CMM: 0.6 µm per axis (σ, mm); `--cmm-noise`'s default.
pub const PAPER_CMM_NOISE_MM: f64 = 0.0006;

/// The paper's platform plate (mm), over which its CMM's position noise becomes an
/// orientation noise.
pub const PAPER_PLATE_MM: f64 = 40.0;

impl Default for NoiseModel {
    /// The paper's machine: 8.3–9.9 µm leg clearance (9.1 µm mid band), a 0.6 µm CMM, and an
    /// orientation error of 0.6 µm over a 40 mm plate. A robot of another size has another
    /// orientation noise: [`crate::calib::IdentifySettings::to_options`] gives the one
    /// `hexcal identify` uses on any robot.
    fn default() -> Self {
        Self {
            leg_mm: PAPER_LEG_CLEARANCE_MM / 12f64.sqrt(),
            position_noise_mm: PAPER_CMM_NOISE_MM,
            angle_noise_rad: PAPER_CMM_NOISE_MM / PAPER_PLATE_MM,
        }
    }
}

impl NoiseModel {
    /// The noise model of legs with a clearance band `leg_clearance_mm` wide (uniform, so
    /// σ = δ/√12) and an instrument with position noise `position_mm` per axis and angle
    /// noise `angle_rad` (by default [`NoiseModel::default_angle_rad`] on `robot`).
    pub fn of(
        robot: &Robot,
        leg_clearance_mm: f64,
        position_mm: f64,
        angle_rad: Option<f64>,
    ) -> Self {
        Self {
            leg_mm: leg_clearance_mm / 12f64.sqrt(),
            position_noise_mm: position_mm,
            angle_noise_rad: angle_rad
                .unwrap_or_else(|| Self::default_angle_rad(robot, position_mm)),
        }
    }

    /// The orientation noise an instrument with position noise `position_mm` per axis shows
    /// on `robot` when none is given: that noise over the platform joint radius (at least
    /// 1 mm), the size of the plate or target carrier it sees the orientation on.
    pub fn default_angle_rad(robot: &Robot, position_mm: f64) -> f64 {
        position_mm / robot.platform_radius().max(1.0)
    }
}

/// Settings of [`super::identify`].
#[derive(Debug, Clone, Copy)]
pub struct IdentifyOptions {
    pub method: Method,
    pub weighting: Weighting,
    pub noise: NoiseModel,
    /// Most Levenberg–Marquardt steps.
    pub max_iterations: usize,
    /// Singular values below `rcond · σ_max` are numerically zero.
    pub rcond: f64,
    /// A parameter combination whose predicted standard deviation (with the noise the fit
    /// shows, a-posteriori) exceeds this fraction of the scale on which it matters (the
    /// machine's size for a joint, see [`crate::calib::Layout::effect_scale`]) is called undetermined and
    /// left at its starting value rather than fitted to noise.
    pub max_relative_std: f64,
    pub fk: FkOptions,
    /// The optional model parts (`--model`).
    pub parts: ModelParts,
    /// Huber re-weighting of poses (`--robust`).
    pub robust: bool,
    /// K-fold cross-validation by pose (`--cross-validate K`), done by
    /// [`crate::calib::CalibrationRun`]; `identify` itself ignores it.
    pub folds: Option<usize>,
}

/// Huber's constant: a pose whose standardized residual exceeds it is down-weighted.
pub const HUBER_K: f64 = 2.0;

/// Standardized residual above which a pose is listed as an outlier (docs/FORMATS.md).
pub const OUTLIER_LIMIT: f64 = 3.0;

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            method: Method::FkLoop,
            weighting: Weighting::Covariance,
            noise: NoiseModel::default(),
            max_iterations: 50,
            rcond: 1e-10,
            max_relative_std: 0.01,
            fk: FkOptions::default(),
            parts: ModelParts::default(),
            robust: false,
            folds: None,
        }
    }
}

/// Why identification could not run or finish.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibError {
    #[error(
        "identification needs at least {needed} poses ({rows} equations each for {parameters} parameters), found {found}"
    )]
    TooFewPoses {
        found: usize,
        needed: usize,
        rows: usize,
        parameters: usize,
    },
    #[error("forward kinematics did not converge for pose {pose}{}: {reason}", line_note(*.line))]
    ForwardKinematics {
        pose: PoseId,
        /// Line of the measurement in its file (0 when not from a file).
        line: usize,
        reason: FkFailure,
    },
    #[error("pose {pose} is singular: its Jacobian cannot be inverted")]
    SingularPose { pose: PoseId },
    #[error("the residuals are not finite numbers (check the input for extreme values)")]
    NonFinite,
    #[error("identification was cancelled")]
    Cancelled,
    #[error(
        "the ik-residual method needs measured frames (position and orientation); point measurements are identified with the fk-loop method"
    )]
    PointsNeedFkLoop,
    #[error(
        "pose {pose}{} is a point measurement among frames (or the other way round): one data set holds one kind",
        line_note(*.line)
    )]
    MixedKinds { pose: PoseId, line: usize },
    #[error(
        "cross-validation needs between 2 and the number of poses ({poses}) folds, found {folds}"
    )]
    Folds { folds: usize, poses: usize },
    #[error(
        "the nominal robot misses the measurements by {rms_mm:.0} mm rms, more than the machine's size ({size_mm:.0} mm): they are in an instrument's own frame, which only a model with base-frame can fit"
    )]
    NotInBaseFrame { rms_mm: f64, size_mm: f64 },
    #[error(
        "choosing the model by {folds}-fold cross-validation leaves {train} of the {poses} poses to fit each fold, fewer than the {needed} the paper's model needs: measure more poses, or name the model parts"
    )]
    TooFewToChoose {
        folds: usize,
        poses: usize,
        train: usize,
        needed: usize,
    },
}

impl CalibError {
    /// The paper's count: 7 frames for 42 parameters.
    pub fn too_few(found: usize) -> Self {
        CalibError::TooFewPoses {
            found,
            needed: MIN_POSES,
            rows: 6,
            parameters: PARAMETERS,
        }
    }
}

fn line_note(line: usize) -> String {
    if line > 0 {
        format!(" (line {line})")
    } else {
        String::new()
    }
}

/// The fewest poses that determine `free` parameters with `rows` residual rows each (and
/// never fewer than the paper's [`MIN_POSES`]).
pub fn poses_needed(free: usize, rows: usize) -> usize {
    free.div_ceil(rows).max(MIN_POSES)
}
