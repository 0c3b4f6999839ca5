//! The measurement set-up a plan is made for (docs/FORMATS.md, "Planning for any instrument"):
//! the instrument, its sessions, the model parts to be identified, the target on the
//! platform, and the noise model an instrument's σ makes.

use nalgebra::Vector3;

use crate::analysis::AnalysisError;
use crate::calib::identify::{NoiseModel, PAPER_CMM_NOISE_MM, PAPER_PLATE_MM};
use crate::calib::setup::{Layout, ModelParts};
use crate::measurement::{MeasuredKind, numbered_sessions};
use crate::model::{Pose, Robot, Tool};

/// A laser tracker's or motion capture's σ per axis when none is given (mm): a few µm.
pub const TRACKER_NOISE_MM: f64 = 0.005;

/// What measures the calibration poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Instrument {
    /// A CMM probing the platform: its frame in the base frame (the paper's set-up).
    #[default]
    Cmm,
    /// A laser tracker or anything that sees one point on the platform, in its own frame.
    Points,
    /// Motion capture of a rigid body or anything that measures a frame, in its own frame.
    Frames,
}

impl Instrument {
    pub const ALL: [Instrument; 3] = [Instrument::Cmm, Instrument::Points, Instrument::Frames];

    /// The name `--instrument` takes.
    pub fn name(self) -> &'static str {
        match self {
            Instrument::Cmm => "cmm",
            Instrument::Points => "points",
            Instrument::Frames => "frames",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|i| i.name() == s)
    }

    /// A line for the window's chooser.
    pub fn describe(self) -> &'static str {
        match self {
            Instrument::Cmm => "CMM: platform frames in the base frame (the paper's set-up)",
            Instrument::Points => "points (laser tracker) in the instrument's own frame",
            Instrument::Frames => "frames (motion capture) in the instrument's own frame",
        }
    }

    /// What one measurement gives: a point (3 rows) or a frame (6).
    pub fn kind(self) -> MeasuredKind {
        match self {
            Instrument::Points => MeasuredKind::Point,
            Instrument::Cmm | Instrument::Frames => MeasuredKind::Frame,
        }
    }

    /// Whether it measures in a frame of its own, one per session (then sessions and the
    /// `base-frame` part apply).
    pub fn has_own_frame(self) -> bool {
        self != Instrument::Cmm
    }

    /// Its σ per axis when none is given (mm): the paper's CMM, or a tracker's few µm.
    pub fn default_noise_mm(self) -> f64 {
        match self {
            Instrument::Cmm => PAPER_CMM_NOISE_MM,
            Instrument::Points | Instrument::Frames => TRACKER_NOISE_MM,
        }
    }

    /// The parts identified when none are given: the joints, and for an instrument in its
    /// own frame that frame and the target's place, which nobody knows to a µm.
    pub fn default_parts(self) -> ModelParts {
        match self {
            Instrument::Cmm => ModelParts::default(),
            Instrument::Points | Instrument::Frames => ModelParts {
                base_frame: true,
                tool: true,
                ..ModelParts::default()
            },
        }
    }
}

/// The noise model of a plan for `instrument` with position noise `sigma_mm` per axis (the
/// legs' clearance as identification assumes it). The orientation noise is the position
/// noise over a plate's size: the paper's 40 mm plate for a CMM (so the default is
/// `NoiseModel::default()` itself), the platform joint radius otherwise, as the simulator's
/// tracker assumes.
pub fn instrument_noise(instrument: Instrument, sigma_mm: f64, robot: &Robot) -> NoiseModel {
    let plate = match instrument {
        Instrument::Cmm => PAPER_PLATE_MM,
        Instrument::Points | Instrument::Frames => {
            let r = robot.platform_radius();
            if r > 0.0 { r } else { PAPER_PLATE_MM }
        }
    };
    NoiseModel {
        position_noise_mm: sigma_mm,
        angle_noise_rad: sigma_mm / plate,
        ..NoiseModel::default()
    }
}

/// The measurement set-up a plan is made for; the default is the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanSetup {
    pub instrument: Instrument,
    /// Placements of the instrument, each with its own frame; pose k is measured in session
    /// k mod N.
    pub sessions: usize,
    /// The parts to be identified.
    pub parts: ModelParts,
    /// The measured target on the platform (platform frame); `None` is the platform frame's
    /// origin. A point instrument uses only its position.
    pub tool: Option<Tool>,
}

impl Default for PlanSetup {
    fn default() -> Self {
        Self::for_instrument(Instrument::Cmm)
    }
}

impl PlanSetup {
    /// One session, the instrument's default parts, the target at the platform's origin.
    pub fn for_instrument(instrument: Instrument) -> Self {
        Self {
            instrument,
            sessions: 1,
            parts: instrument.default_parts(),
            tool: None,
        }
    }

    /// Whether this is the paper's set-up, planned by the 42-parameter code as it always
    /// was.
    pub fn is_paper(&self) -> bool {
        self.instrument == Instrument::Cmm
            && self.sessions == 1
            && self.parts.is_joints_only()
            && self.tool.is_none()
    }

    /// The sessions' names (`default` for one).
    pub fn session_names(&self) -> Vec<String> {
        numbered_sessions(self.sessions)
    }

    /// The parameter vector identification will fit for this set-up.
    pub fn layout(&self) -> Layout {
        let kind = self.instrument.kind();
        let tool_len = if self.parts.tool { kind.rows() } else { 0 };
        Layout::new(self.parts, self.session_names(), tool_len)
    }

    /// Refuses what the instrument cannot do.
    pub fn check(&self) -> Result<(), AnalysisError> {
        if self.sessions == 0 {
            return Err(AnalysisError::Plan(
                "a plan needs at least one session (one placement of the instrument)".into(),
            ));
        }
        if !self.instrument.has_own_frame() && self.sessions > 1 {
            return Err(AnalysisError::Plan(format!(
                "{} sessions were asked for, but a CMM measures in the base frame: sessions are for an instrument with its own frame (points or frames)",
                self.sessions
            )));
        }
        if !self.instrument.has_own_frame() && self.parts.base_frame {
            return Err(AnalysisError::Plan(
                "the model part base-frame needs an instrument with its own frame (points or frames): a CMM measures in the base frame".into(),
            ));
        }
        // A point measured on the platform stays where it is when every platform joint turns
        // about it (forward kinematics turns the platform back), so no design determines
        // those 3 combinations of the 42 and the information matrix of any design is
        // singular: with the tool fitted they are in its gauge instead.
        if self.instrument.kind() == MeasuredKind::Point && !self.parts.tool {
            return Err(AnalysisError::Plan(format!(
                "a point instrument cannot tell the platform joints turned about the target from the nominal ones (3 combinations of the 42 that no design determines): add the part tool (model {},tool), or plan for frames",
                self.parts.names().join(",")
            )));
        }
        if self.tool.is_some_and(|t| !t.is_finite()) {
            return Err(AnalysisError::Plan(
                "the tool must be finite numbers (mm, rad)".into(),
            ));
        }
        Ok(())
    }

    /// The tool as the measurements see it: a point for a point instrument, a frame
    /// otherwise; zero when the part is fitted and none is given (identify starts there).
    pub(super) fn tool_for_kind(&self) -> Option<Tool> {
        let kind = self.instrument.kind();
        let tool = match (self.tool, self.parts.tool) {
            (Some(t), _) => t,
            (None, true) => Tool::Point(Vector3::zeros()),
            (None, false) => return None,
        };
        Some(match (kind, tool) {
            (MeasuredKind::Point, t) => Tool::Point(t.position()),
            (MeasuredKind::Frame, Tool::Point(p)) => Tool::Frame(Pose {
                position: p,
                angles: Vector3::zeros(),
            }),
            (MeasuredKind::Frame, t) => t,
        })
    }
}
