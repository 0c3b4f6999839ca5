//! What a live measurement has measured so far, and its two files: the measurement CSV
//! (M) and the features CSV (F), both rewritten whole through `io`'s atomic writes after
//! every pose, F first, so that a pose is in M only when all its features are in F and a
//! crash at any moment leaves both files complete. `--resume` reads them back, and keeps
//! the text of what they held byte for byte: the new poses' rows are appended to it, never
//! the old ones parsed and written again (a frame read back as numbers does not always
//! print as the same digits).

use std::path::Path;

use nalgebra::Vector3;

use super::{BaseMeasurement, PoseMeasured, features_of_base};
use crate::cmm::Feature;
use crate::io::{self, Commanded, FileError, PlanColumns};
use crate::measurement::{Measurement, PoseId};
use crate::model::{LEGS, Pose, Robot};

/// One pose as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedPose {
    pub id: PoseId,
    pub commanded_legs: [f64; LEGS],
    /// The target pose the legs were commanded for, in a plan of target poses.
    pub target: Option<Pose>,
    /// `base_from_platform` as measured.
    pub measured: Pose,
    pub features: Vec<Feature>,
}

impl RecordedPose {
    /// What was commanded, as M records it: the legs, and the target they were for.
    pub fn commanded(&self) -> Commanded {
        match self.target {
            Some(target) => Commanded::Target {
                legs: self.commanded_legs,
                target,
            },
            None => Commanded::Legs(self.commanded_legs),
        }
    }

    /// A pose read back from a measurement set (a file, or the window's restored set): its
    /// frame without the features it was built from, which are not in the set.
    pub fn without_features(m: &Measurement) -> Self {
        RecordedPose {
            id: m.id.clone(),
            commanded_legs: m.commanded_legs,
            target: None,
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
            target: None,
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
    /// What `--resume` found in the files, written again as it was.
    kept: Kept,
}

/// The text of M and F as a resumed run found it: the first `poses` of the record and,
/// when `base` says so, the base are in it.
#[derive(Debug, Clone, Default, PartialEq)]
struct Kept {
    measurements: Option<String>,
    /// The commanded columns of the kept M, which the rows appended follow.
    columns: Option<PlanColumns>,
    features: Option<String>,
    poses: usize,
    base: bool,
}

/// `text` with a line end at its end.
fn ended(mut text: String) -> String {
    if !text.is_empty() && !text.ends_with('\n') {
        text.push('\n');
    }
    text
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

    /// Writes F (when given) and then M, each whole and atomically; after `--resume`, the
    /// text they held followed by the rows measured since.
    pub fn write(
        &self,
        out: &Path,
        features: Option<&Path>,
        comment: &str,
    ) -> Result<(), FileError> {
        let new = &self.poses[self.kept.poses.min(self.poses.len())..];
        if let Some(f) = features {
            let mut text = Vec::new();
            let mut rows = Vec::new();
            match &self.kept.features {
                Some(kept) => {
                    text.extend_from_slice(kept.as_bytes());
                    if !self.kept.base {
                        rows.extend(self.base.as_ref().map(features_of_base).unwrap_or_default());
                    }
                    rows.extend(new.iter().flat_map(|p| p.features.iter().cloned()));
                    // Writing to memory cannot fail.
                    let _ = io::features::write_feature_rows(&mut text, &rows);
                }
                None => {
                    let _ = io::features::write_features_csv(&mut text, &self.features());
                }
            }
            io::write_atomic(f, &text)?;
        }
        let rows = |poses: &[RecordedPose]| -> Vec<(PoseId, Commanded, Pose)> {
            poses
                .iter()
                .map(|p| (p.id.clone(), p.commanded(), p.measured))
                .collect()
        };
        let text = match (&self.kept.measurements, self.kept.columns) {
            (Some(kept), Some(columns)) => {
                format!("{kept}{}", io::measured_plan_rows(&rows(new), columns))
            }
            _ => io::measured_plan_csv(&rows(&self.poses), comment),
        };
        io::write_atomic(out, text.as_bytes())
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
            let text = io::read_text(out, "a measurement CSV")?;
            let kinds = [PlanColumns::Legs, PlanColumns::LegsAndTarget];
            let headers = kinds.map(io::measured_plan_header);
            let columns = kinds[check_header(out, &text, &headers)?];
            let m = io::parse_measurements(&text, out, robot)?;
            record.poses = m
                .measurements
                .iter()
                .map(RecordedPose::without_features)
                .collect();
            record.kept.measurements = Some(ended(text));
            record.kept.columns = Some(columns);
            record.kept.poses = record.poses.len();
        }
        let Some(f) = features.filter(|f| f.exists()) else {
            return Ok(record);
        };
        let text = io::read_text(f, "a features CSV")?;
        check_header(f, &text, &[io::features::FEATURES_HEADER])?;
        let file = io::features::parse_features_csv(&text, f)?;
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
            record.kept.base = true;
        }
        let done: Vec<PoseId> = record.poses.iter().map(|p| p.id.clone()).collect();
        record.kept.features = Some(ended(kept_rows(f, &text, |pose| {
            matches!(pose, "" | "base") || done.contains(&PoseId::parse(pose))
        })?));
        Ok(record)
    }
}

/// Refuses to append to a file whose header is none of those hexcal writes: the new rows
/// would not line up with its columns. Returns which of `expected` it is.
fn check_header(path: &Path, text: &str, expected: &[&str]) -> Result<usize, FileError> {
    let found = text
        .lines()
        .enumerate()
        .find(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let expected_text = expected.join("' or '");
    let expected = |l: &str| expected.iter().position(|e| l.trim_end() == *e);
    match found {
        Some((_, l)) if expected(l).is_some() => Ok(expected(l).unwrap_or(0)),
        Some((n, l)) => Err(FileError::new(
            path,
            format!(
                "--resume appends to a file hexcal measure wrote, with the header '{expected_text}'; this one has '{}'",
                l.trim_end()
            ),
        )
        .at_line(n + 1)),
        None => Err(FileError::new(
            path,
            format!("--resume: the file has no header (expected '{expected_text}')"),
        )),
    }
}

/// The text of a features CSV with only the records whose pose `keep` accepts, each as it
/// was in the file (comments and the header kept): the features of a pose M lacks (the run
/// stopped between the two writes) are dropped, the pose is measured again.
fn kept_rows(path: &Path, text: &str, keep: impl Fn(&str) -> bool) -> Result<String, FileError> {
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let bad = |e: csv::Error| FileError::new(path, e.to_string());
    let column = reader
        .headers()
        .map_err(bad)?
        .iter()
        .position(|h| h.trim() == "pose");
    let mut starts = Vec::new();
    let mut record = csv::StringRecord::new();
    while reader.read_record(&mut record).map_err(bad)? {
        let start = record.position().map_or(0, |p| p.byte() as usize);
        let pose = column.and_then(|c| record.get(c)).unwrap_or("").trim();
        starts.push((start, keep(pose)));
    }
    let header_end = starts.first().map_or(text.len(), |(s, _)| *s);
    let mut out = text[..header_end].to_string();
    for (k, (start, kept)) in starts.iter().enumerate() {
        let end = starts.get(k + 1).map_or(text.len(), |(s, _)| *s);
        if *kept {
            out.push_str(&text[*start..end]);
        }
    }
    Ok(out)
}
