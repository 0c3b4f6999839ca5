//! Live measurement (issue 15; docs/FORMATS.md, "Live measurement"): a CMM driven over
//! I++ DME, plate by plate and pose by pose. [`LiveSession`] opens the session (version,
//! machine class, tools, homing, the probe), probes the base once, which gives the real
//! `mcs_from_base`, then probes each pose's platform where the robot model puts it for the
//! commanded legs, builds the frame as the CMM import builds it and checks it; a pose whose
//! features disagree with the prediction is probed once more, then left out.
//!
//! Front ends (`hexcal measure`, the window's Measure panel) own the files and the moves;
//! this module owns the order of commands, the checks and the wording of what went wrong.
//!
//! One thing a file: `session` opens and ends the session (the server's info, the probe
//! chosen), `probe` measures the base and each pose (the touches checked, one re-probe),
//! `results` what a session reports and returns, `error` where and why it stopped,
//! `timeout` the wait for one reply; `record`, `moves` and `plan` are the front ends' files,
//! move command and plan checks.

pub mod moves;
pub mod plan;
pub mod record;

mod error;
mod probe;
mod results;
mod session;
mod timeout;

/// "Surface not found": a reason to probe the pose again rather than to stop.
pub use crate::ippdme::codes::SURFACE_NOT_FOUND;
pub use error::{Disagreement, LiveError, Stage, TouchError};
pub use results::{
    BaseMeasurement, LiveEvent, PoseMeasured, PoseOutcome, PoseQuality, features_of_base,
    touched_points,
};
pub use session::{LiveSession, NOT_PROBES, ServerInfo, default_probe, not_probes_words};
pub use timeout::{DEFAULT_TIMEOUT_S, MAX_TIMEOUT_S, TimeoutError, reply_timeout};
