//! The kinematic model of the 6-SPS hexapod: geometry, pose, inverse and forward kinematics
//! and the Jacobian (docs/MODEL.md Eq. 1–6). Pure nalgebra f64; no I/O, no GUI.

pub mod kinematics;
pub mod pose;
pub mod robot;

pub use kinematics::{FkFailure, FkOptions, FkResult};
pub use pose::{Axes, Pose};
pub use robot::{LEGS, Robot, RobotError, Tool};
