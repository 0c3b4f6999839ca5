//! What a live session reports as it goes ([`LiveEvent`]) and what it returns: the base
//! ([`BaseMeasurement`]), each pose measured ([`PoseMeasured`] with its [`PoseQuality`]) or
//! left out ([`PoseOutcome`]), and the features file's rows and the 3D view's points of them.

use nalgebra::Vector3;

use super::Stage;
use crate::cmm::{
    Feature, FittedPlane, FrameError, Geometry, MeasuredPose, PlateFrame, Role, fit_plane,
    plate_frame,
};
use crate::measurement::PoseId;
use crate::model::{LEGS, Pose};

/// What the session reports as it goes, for progress lines and the 3D view.
#[derive(Debug, Clone, PartialEq)]
pub enum LiveEvent {
    /// A point was touched (machine coordinates).
    Touched {
        stage: Stage,
        role: Role,
        point: Vector3<f64>,
        /// 1-based count of points of this plate, and how many it has.
        index: usize,
        of: usize,
    },
    /// The pose disagreed with the prediction and is probed again.
    Retrying { stage: Stage, reason: String },
}

impl LiveEvent {
    /// The line the CLI prints and the window shows as a warning: a retry's, with its
    /// reason; a touch has none (it is progress, not news).
    pub fn describe(&self) -> Option<String> {
        match self {
            LiveEvent::Touched { .. } => None,
            LiveEvent::Retrying { stage, reason } => {
                Some(format!("{stage}: probing again: {reason}"))
            }
        }
    }
}

/// The base, measured once: its features and its frame (`mcs_from_base`).
#[derive(Debug, Clone, PartialEq)]
pub struct BaseMeasurement {
    pub features: Vec<Feature>,
    pub frame: PlateFrame,
}

impl BaseMeasurement {
    /// The base frame from its features (as measured earlier, read back from a features
    /// file): plane points or a fitted plane, the centre and the marker hole. `up` orients
    /// the normal (the set-up's face normal).
    pub fn from_features(features: Vec<Feature>, up: &Vector3<f64>) -> Result<Self, FrameError> {
        let plane: Vec<&Feature> = features
            .iter()
            .filter(|f| f.label == Role::BasePlane.name())
            .collect();
        let find = |role: Role| {
            features
                .iter()
                .find(|f| f.label == role.name())
                .ok_or_else(|| FrameError::TooFewPlanePoints {
                    role: role.name(),
                    found: 0,
                    sources: "no such feature".into(),
                })
        };
        let fitted = fit_plane(Role::BasePlane, &plane)?;
        let frame = plate_frame(
            Role::BasePlane,
            fitted,
            find(Role::BaseCenter)?,
            find(Role::BaseMarker)?,
            up,
        )?;
        Ok(BaseMeasurement { features, frame })
    }

    /// The base's line, for the CLI and the window alike: its flatness
    /// ([`FittedPlane::describe`]) and where its frame's origin is in the machine.
    pub fn describe(&self) -> String {
        let o = self.frame.origin();
        format!(
            "{}, mcs_from_base origin {:.3}, {:.3}, {:.3} mm",
            self.frame.plane.describe(),
            o.x,
            o.y,
            o.z
        )
    }
}

/// How well a measured pose agrees with itself and with the prediction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseQuality {
    /// The platform's plane, fitted to its touched points (its flatness).
    pub plane: FittedPlane,
    /// Measured diameters of the centre and the marker hole (mm).
    pub diameters_mm: [f64; 2],
    /// The diameter the server should report (nominal, less the tip when it reports tip
    /// centres).
    pub expected_diameter_mm: f64,
    /// Distance of the measured platform origin from the predicted one (mm).
    pub from_prediction_mm: f64,
    /// 1 when the first probing passed, 2 when it took the second.
    pub attempts: usize,
}

impl PoseQuality {
    /// The progress line's text, for the CLI and the window alike: the platform's flatness
    /// ([`FittedPlane::describe`]), diameters and distance to the prediction.
    pub fn describe(&self) -> String {
        format!(
            "{}, holes {:.3} / {:.3} mm (expected {:.3} mm), {:.3} mm from the prediction{}",
            self.plane.describe(),
            self.diameters_mm[0],
            self.diameters_mm[1],
            self.expected_diameter_mm,
            self.from_prediction_mm,
            if self.attempts > 1 {
                ", on the second probing"
            } else {
                ""
            }
        )
    }
}

/// A measured pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseMeasured {
    pub id: PoseId,
    pub commanded_legs: [f64; LEGS],
    /// `base_from_platform` as the model predicted it.
    pub predicted: Pose,
    pub measured: MeasuredPose,
    /// The platform's features (plane points, centre and marker circles), pose-labelled.
    pub features: Vec<Feature>,
    pub quality: PoseQuality,
}

/// What became of a pose.
#[derive(Debug, Clone, PartialEq)]
pub enum PoseOutcome {
    Measured(Box<PoseMeasured>),
    /// Probed twice, disagreeing with the prediction both times: not written as good.
    LeftOut {
        id: PoseId,
        reason: String,
    },
}

impl PoseOutcome {
    /// What became of the pose, for the CLI's line and the window's note alike: its
    /// quality ([`PoseQuality::describe`]), or that it was left out and why.
    pub fn describe(&self) -> String {
        match self {
            PoseOutcome::Measured(p) => p.quality.describe(),
            PoseOutcome::LeftOut { reason, .. } => {
                format!("left out after two probings: {reason}")
            }
        }
    }
}

/// The features file's base rows and platform rows of a measured pose, in the features
/// CSV's convention (`pose` = `base` for the base).
pub fn features_of_base(base: &BaseMeasurement) -> Vec<Feature> {
    base.features
        .iter()
        .map(|f| Feature {
            pose: Some("base".into()),
            ..f.clone()
        })
        .collect()
}

/// A plate's geometry for the 3D view: where each of its points was touched.
pub fn touched_points(features: &[Feature]) -> Vec<Vector3<f64>> {
    features
        .iter()
        .filter_map(|f| match f.geometry {
            Geometry::Point(p) => Some(p),
            _ => None,
        })
        .collect()
}
