//! What a live measurement has measured so far, and its two files: the measurement CSV
//! (M) and the features CSV (F), both rewritten whole through `io`'s atomic writes after
//! every pose, F first, so that a pose is in M only when all its features are in F and a
//! crash at any moment leaves both files complete. `--resume` reads them back.

use std::path::Path;

use nalgebra::Vector3;

use super::{BaseMeasurement, PoseMeasured, features_of_base};
use crate::cmm::Feature;
use crate::io::{self, Commanded, FileError};
use crate::measurement::{Measurement, PoseId};
use crate::model::{LEGS, Pose, Robot};

/// One pose as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedPose {
    pub id: PoseId,
    pub commanded_legs: [f64; LEGS],
    /// `base_from_platform` as measured.
    pub measured: Pose,
    pub features: Vec<Feature>,
}

impl RecordedPose {
    /// A pose read back from a measurement set (a file, or the window's restored set): its
    /// frame without the features it was built from, which are not in the set.
    pub fn without_features(m: &Measurement) -> Self {
        RecordedPose {
            id: m.id.clone(),
            commanded_legs: m.commanded_legs,
            measured: m.measured,
            features: Vec::new(),
        }
    }
}

impl From<&PoseMeasured> for RecordedPose {
    fn from(p: &PoseMeasured) -> Self {
        RecordedPose {
            id: p.id.clone(),
            commanded_legs: p.commanded_legs,
            measured: p.measured.pose,
            features: p.features.clone(),
        }
    }
}

/// The base and the poses measured so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LiveRecord {
    pub base: Option<BaseMeasurement>,
    pub poses: Vec<RecordedPose>,
}

impl LiveRecord {
    pub fn is_done(&self, id: &PoseId) -> bool {
        self.poses.iter().any(|p| &p.id == id)
    }

    /// The poses as a measurement set, for identification.
    pub fn measurements(&self) -> Vec<Measurement> {
        self.poses
            .iter()
            .map(|p| Measurement::frame(p.id.clone(), p.commanded_legs, p.measured, 0))
            .collect()
    }

    /// Every feature, the base's first (`pose` = `base`).
    pub fn features(&self) -> Vec<Feature> {
        let mut out = self.base.as_ref().map(features_of_base).unwrap_or_default();
        for p in &self.poses {
            out.extend(p.features.iter().cloned());
        }
        out
    }

    /// Writes F (when given) and then M, each whole and atomically.
    pub fn write(
        &self,
        out: &Path,
        features: Option<&Path>,
        comment: &str,
    ) -> Result<(), FileError> {
        if let Some(f) = features {
            let text = io::features::features_to_csv(&self.features());
            io::write_atomic(f, text.as_bytes())?;
        }
        let rows: Vec<(PoseId, Commanded, Pose)> = self
            .poses
            .iter()
            .map(|p| (p.id.clone(), Commanded::Legs(p.commanded_legs), p.measured))
            .collect();
        io::write_measured_plan(out, &rows, comment)
    }

    /// Reads back what an interrupted run wrote: the poses of M, their features and the
    /// base from F. Features of a pose that M lacks (the run stopped between the two
    /// writes) are dropped: the pose is measured again. `up` orients the base normal.
    pub fn resume(
        out: &Path,
        features: Option<&Path>,
        robot: &Robot,
        up: &Vector3<f64>,
    ) -> Result<LiveRecord, FileError> {
        let mut record = LiveRecord::default();
        if out.exists() {
            let m = io::read_measurements(out, robot)?;
            record.poses = m
                .measurements
                .iter()
                .map(RecordedPose::without_features)
                .collect();
        }
        let Some(f) = features.filter(|f| f.exists()) else {
            return Ok(record);
        };
        let file = io::features::read_features(f)?;
        let mut base = Vec::new();
        for feature in file.features {
            match feature.pose.as_deref() {
                None | Some("") | Some("base") => base.push(feature),
                Some(p) => {
                    let id = PoseId::parse(p);
                    if let Some(r) = record.poses.iter_mut().find(|r| r.id == id) {
                        r.features.push(feature);
                    }
                }
            }
        }
        if !base.is_empty() {
            record.base = Some(BaseMeasurement::from_features(base, up).map_err(|e| {
                FileError::new(f, format!("its base rows give no base frame: {e}"))
            })?);
        }
        Ok(record)
    }
}
