//! The measurement set that identification takes: per pose, the commanded leg lengths the
//! robot was driven with and the platform frame the CMM measured (docs/FORMATS.md, "Measurement
//! CSV"). Shared by the readers in `io`, the simulator and the calibration engine.

use std::cmp::Ordering;
use std::fmt;

use crate::model::{LEGS, Pose};

/// A pose id as written in a file. Integers compare as integers, so `7` and `007` are the
/// same pose; anything else compares as text.
#[derive(Debug, Clone)]
pub enum PoseId {
    Number(i64),
    Text(String),
}

impl PoseId {
    pub fn parse(s: &str) -> Self {
        let t = s.trim();
        match t.parse::<i64>() {
            Ok(n) => PoseId::Number(n),
            Err(_) => PoseId::Text(t.to_string()),
        }
    }
}

impl From<usize> for PoseId {
    fn from(n: usize) -> Self {
        PoseId::Number(n as i64)
    }
}

impl fmt::Display for PoseId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PoseId::Number(n) => write!(f, "{n}"),
            PoseId::Text(s) => f.write_str(s),
        }
    }
}

impl PartialEq for PoseId {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for PoseId {}
impl PartialOrd for PoseId {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for PoseId {
    fn cmp(&self, other: &Self) -> Ordering {
        match (self, other) {
            (PoseId::Number(a), PoseId::Number(b)) => a.cmp(b),
            (PoseId::Number(_), PoseId::Text(_)) => Ordering::Less,
            (PoseId::Text(_), PoseId::Number(_)) => Ordering::Greater,
            (PoseId::Text(a), PoseId::Text(b)) => a.cmp(b),
        }
    }
}
impl std::hash::Hash for PoseId {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        match self {
            PoseId::Number(n) => {
                0u8.hash(state);
                n.hash(state)
            }
            PoseId::Text(s) => {
                1u8.hash(state);
                s.hash(state)
            }
        }
    }
}

/// What the instrument measured of the platform (docs/FORMATS.md, "Measurement CSV").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeasuredKind {
    /// A full frame: position and orientation (a CMM's probed frame, motion capture).
    #[default]
    Frame,
    /// One point fixed to the platform (a tracker reflector): position only.
    Point,
}

impl MeasuredKind {
    /// Residual rows a pose of this kind gives: 6 for a frame, 3 for a point.
    pub fn rows(self) -> usize {
        match self {
            MeasuredKind::Frame => 6,
            MeasuredKind::Point => 3,
        }
    }
}

/// The session key of a file without a `session` column (docs/FORMATS.md).
pub const DEFAULT_SESSION: &str = "default";

/// The names of `n` instrument placements as the simulator writes them and the planner
/// plans them: one is [`DEFAULT_SESSION`] (a file needs no `session` column then), more are
/// `session-1` … `session-n`.
pub fn numbered_sessions(n: usize) -> Vec<String> {
    if n <= 1 {
        vec![DEFAULT_SESSION.to_string()]
    } else {
        (1..=n).map(|s| format!("session-{s}")).collect()
    }
}

/// One measured pose: what the robot was told and where the CMM found its platform.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    pub id: PoseId,
    /// Commanded joint-to-joint leg lengths as recorded when the robot was driven (mm).
    pub commanded_legs: [f64; LEGS],
    /// What was measured, in the instrument's frame: the platform frame (or the tool's), or
    /// for a point measurement only `measured.position` (its angles are zero and unused).
    pub measured: Pose,
    pub kind: MeasuredKind,
    /// The measurement set-up (the instrument's placement) the pose was measured in.
    pub session: String,
    /// Line of the source file the row came from, for messages (0 when not from a file).
    pub line: usize,
}

impl Measurement {
    /// A measured platform frame in the base frame, the paper's case.
    pub fn frame(id: PoseId, commanded_legs: [f64; LEGS], measured: Pose, line: usize) -> Self {
        Self {
            id,
            commanded_legs,
            measured,
            kind: MeasuredKind::Frame,
            session: DEFAULT_SESSION.to_string(),
            line,
        }
    }
}

/// The sessions of `data` in order of first appearance.
pub fn sessions(data: &[Measurement]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for m in data {
        if !out.contains(&m.session) {
            out.push(m.session.clone());
        }
    }
    out
}
