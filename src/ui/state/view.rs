//! What the 3D view shows and from where, with no egui: the camera, which error vectors,
//! their magnification, the selected and hovered pose, and what the next fit should frame.

use crate::model::{Pose, Robot};
use crate::render::OrbitCamera;

/// Which error vectors to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ErrorShow {
    Before,
    #[default]
    After,
    Both,
}

/// What a fit of the camera frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FitTarget {
    /// The robot and the measured poses.
    Scene,
    /// The measured frames and their magnified arrows only: they usually sit within a few
    /// millimetres of the platform and are lost in a view of the whole robot.
    Measured,
}

/// One measured pose as drawn: the measured frame and the models' predictions.
#[derive(Debug, Clone, Copy)]
pub struct OverlayPose {
    pub measured: Pose,
    /// Nominal model's pose for the commanded legs.
    pub before: Option<Pose>,
    /// Calibrated model's pose for the commanded legs.
    pub after: Option<Pose>,
    /// A point measurement: a position without orientation, drawn without a triad.
    pub point: bool,
    /// Listed among the identification's outliers.
    pub outlier: bool,
}

/// The view's state.
#[derive(Debug, Clone)]
pub struct ViewState {
    pub camera: OrbitCamera,
    pub show: ErrorShow,
    pub magnification: f32,
    pub selected: Option<usize>,
    pub hovered: Option<usize>,
    /// A fit to do at the next frame (the view knows its aspect ratio).
    pub fit: Option<FitTarget>,
}

impl Default for ViewState {
    fn default() -> Self {
        Self {
            camera: OrbitCamera::default(),
            show: ErrorShow::Both,
            magnification: 100.0,
            selected: None,
            hovered: None,
            fit: Some(FitTarget::Scene),
        }
    }
}

/// A rough size of the robot (mm): the base diameter.
pub fn robot_size(robot: &Robot) -> f32 {
    (robot.base_radius() * 2.0).max(1.0) as f32
}

/// Magnification that makes the largest error about a sixth of the robot, rounded to the
/// nearest 1, 2 or 5 times a power of ten.
pub fn default_magnification(robot: &Robot, largest_error_mm: f64) -> f32 {
    if largest_error_mm <= 0.0 || !largest_error_mm.is_finite() {
        return 100.0;
    }
    let raw = f64::from(robot_size(robot)) / 6.0 / largest_error_mm;
    // The 1-2-5 value nearest on a log scale.
    let p = 10f64.powf(raw.log10().floor());
    let nice = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .min_by(|a, b| {
            let d = |m: f64| ((m * p) / raw).ln().abs();
            d(*a).total_cmp(&d(*b))
        })
        .unwrap_or(1.0);
    (nice * p).clamp(1.0, 10_000.0) as f32
}
