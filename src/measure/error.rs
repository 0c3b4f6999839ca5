//! Where a live measurement stopped ([`Stage`]) and why ([`LiveError`]): the client's error
//! with the stage it happened in, a measurement that cannot go on, no such tool or no probe,
//! a set-up that cannot be probed with; and why a plate disagrees with the prediction
//! ([`Disagreement`]), which is no stop: the pose is probed again, then left out.

use nalgebra::Vector3;

use crate::cmm::probing::{PlateError, SetupError};
use crate::ippdme::{ClientError, ServerError};
use crate::measurement::PoseId;

/// Where a failure happened.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Stage {
    Session,
    Base,
    Pose(PoseId),
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stage::Session => f.write_str("session"),
            Stage::Base => f.write_str("base"),
            Stage::Pose(p) => write!(f, "pose {p}"),
        }
    }
}

/// Why a live measurement stopped.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    // The client's error is part of the message, not a source: the binary joins a chain
    // of sources, and the window shows one string.
    #[error("{stage}: {error}")]
    Client { stage: Stage, error: ClientError },
    #[error("{stage}: {message}")]
    Measurement { stage: Stage, message: String },
    #[error("the server has no tool '{asked}'; it lists {}", tools.join(", "))]
    NoSuchTool { asked: String, tools: Vec<String> },
    #[error("the server lists no probe (only {}): choose one with --tool", tools.join(", "))]
    NoProbe { tools: Vec<String> },
    #[error("the probe set-up: {0}")]
    Setup(SetupError),
}

impl From<SetupError> for LiveError {
    fn from(e: SetupError) -> Self {
        LiveError::Setup(e)
    }
}

impl LiveError {
    pub(super) fn client(stage: &Stage, error: ClientError) -> Self {
        LiveError::Client {
            stage: stage.clone(),
            error,
        }
    }

    /// Whether it was an abort the user asked for.
    pub fn is_abort(&self) -> bool {
        matches!(
            self,
            LiveError::Client {
                error: ClientError::Aborted { .. },
                ..
            }
        )
    }
}

/// Why a plate's probing disagrees with the prediction: a touch that is not where it was
/// sent, no surface where the plate should be, touches that give no plate's features.
#[derive(Debug, thiserror::Error)]
pub enum Disagreement {
    #[error("{role} point {index}: {why}")]
    Touch {
        role: &'static str,
        /// 1-based, among the feature's points.
        index: usize,
        why: TouchError,
    },
    #[error("no surface found: {command}: {error}")]
    NoSurface { command: String, error: ServerError },
    #[error(transparent)]
    Plate(#[from] PlateError),
}

/// Why one touch is not taken: its point is not where it was sent, or its reply's data
/// cannot be taken as they are (the touch failed, the conversation did not).
#[derive(Debug, thiserror::Error)]
pub enum TouchError {
    #[error("the server reported a point that is not finite")]
    NotFinite,
    #[error(
        "the probe reported ({:.3}, {:.3}, {:.3}) mm, {off_mm:.3} mm from its target (the set-up allows {tolerance_mm:.3} mm)",
        point.x,
        point.y,
        point.z
    )]
    FarOff {
        point: Vector3<f64>,
        off_mm: f64,
        tolerance_mm: f64,
    },
    #[error("{0}")]
    BadData(ClientError),
}
