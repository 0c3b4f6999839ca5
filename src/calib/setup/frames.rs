//! The instrument's frame in each session, `meas_from_base` ([`SessionFrames`]): fitted by
//! identification or given, looked up by session name.

use crate::measurement::Measurement;
use crate::model::Pose;

/// The instrument's frame in each session: `meas_from_base`, fitted or given.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SessionFrames {
    /// `(session, meas_from_base)` in order of first appearance in the data.
    pub frames: Vec<(String, Pose)>,
}

impl SessionFrames {
    /// No frames: every session measures in the base frame.
    pub fn none() -> Self {
        Self::default()
    }

    /// Identity frames for each session of `data`.
    pub fn identity_for(data: &[Measurement]) -> Self {
        Self {
            frames: crate::measurement::sessions(data)
                .into_iter()
                .map(|s| (s, Pose::default()))
                .collect(),
        }
    }

    pub fn get(&self, session: &str) -> Option<&Pose> {
        self.frames
            .iter()
            .find(|(s, _)| s == session)
            .map(|(_, p)| p)
    }

    pub fn index(&self, session: &str) -> Option<usize> {
        self.frames.iter().position(|(s, _)| s == session)
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}
