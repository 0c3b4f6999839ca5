//! The measurement set-up around the robot (docs/MODEL.md, "Beyond the paper"; docs/FORMATS.md,
//! "Identification of real set-ups"): which parts of the model are identified, the pose of
//! the base frame in each session's instrument frame (`meas_from_base`), the target on the
//! platform (`platform_from_target`, the robot's [`Tool`](crate::model::Tool)), and the layout of the parameter
//! vector the solver sees. A measured pose is
//! `meas_from_base · base_from_platform(legs) · platform_from_target`.
//!
//! The paper's set-up (a CMM probing the base plate, the platform frame measured, no tool) is
//! the case with no frames and no tool, and every function here then computes exactly what
//! the 42-parameter code did, so old files give the same bytes.
//!
//! One thing a file: [`parts`] (which parts `--model` names), [`frames`] (each session's
//! `meas_from_base`), [`composition`] (the prediction above, its inverse, residual and
//! derivatives), [`layout`] (the parameter vector: columns, names, units, scales, gauge) and
//! [`rigid_fit`](mod@rigid_fit) (Kabsch, a frame's first guess). Every item is re-exported here, so
//! `calib::setup::…` names all of them.

pub mod composition;
pub mod frames;
pub mod layout;
pub mod parts;
pub mod rigid_fit;

pub use composition::{
    Predicted, left_jacobian, platform_from_measured, target_from_platform_motion, target_pose,
    target_residual,
};
pub use frames::SessionFrames;
pub use layout::{Layout, Param, Unit, machine_size, tool_from_vec};
pub use parts::{ModelParts, ModelPartsError, PART_NAMES};
pub use rigid_fit::rigid_fit;
