//! The error measures of docs/FORMATS.md ("Error measures"), used in every report.
//!
//! The model pose for a measured row is forward kinematics of the model from the row's
//! commanded legs plus the model's `leg_offsets`, started at the model's `home`; position
//! error `|p_measured − p_model|`, angle error the rotation angle of `R_modelᵀ R_measured`.
//! With session frames or a tool the model's prediction is the same composition the
//! measurement is (`meas_from_base · platform · tool`), and a point measurement has no angle
//! error.

use nalgebra::Vector3;

use super::identify::CalibError;
use super::setup::{SessionFrames, platform_from_measured, target_pose};
use crate::measurement::{MeasuredKind, Measurement, PoseId};
use crate::model::pose::rotation_angle_between;
use crate::model::{FkFailure, Pose, Robot};

/// Error of one measured pose against a model.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseError {
    pub id: PoseId,
    /// `|p_measured − p_model|` (mm).
    pub position_mm: f64,
    /// Rotation angle of `R_modelᵀ R_measured` (rad); `None` for a point measurement.
    pub angle_rad: Option<f64>,
    /// `p_measured − p_model` in the base frame (mm): the error vector drawn in 3D.
    pub delta_position: Vector3<f64>,
    /// Where the model puts the platform for this row's commanded legs (base frame).
    pub model: Pose,
    /// Where the model puts the measured target (the platform, or its tool): base frame.
    pub model_target: Pose,
    /// Forward-kinematics iterations from home.
    pub iterations: usize,
    pub kind: MeasuredKind,
    /// The measured target (frame or point) carried into the base frame by the model's
    /// session frame: what is drawn against `model` in 3D.
    pub measured_in_base: Pose,
}

/// The position error (mm) left at each target when `model` compensates `truth`: the
/// commanded legs `IK_model(target) − δl_model` (as `hexcal compensate`) moved by the true
/// robot, without clearance. NaN where the true robot's forward kinematics fails.
pub fn compensation_errors(truth: &Robot, model: &Robot, targets: &[Pose]) -> Vec<f64> {
    targets
        .iter()
        .map(|t| {
            let commanded = model.commanded_legs(t);
            let fk = truth.forward_kinematics_from(
                &truth.geometric_from_commanded(&commanded),
                t,
                &Default::default(),
            );
            if fk.converged {
                (fk.pose.position - t.position).norm()
            } else {
                f64::NAN
            }
        })
        .collect()
}

/// Max and rms of the per-pose errors; the angle figures are `None` when no pose measured
/// an orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ErrorSummary {
    pub max_position_mm: f64,
    pub rms_position_mm: f64,
    pub max_angle_rad: Option<f64>,
    pub rms_angle_rad: Option<f64>,
}

/// Errors of every row of `data` against `robot`, measured in the base frame.
pub fn pose_errors(robot: &Robot, data: &[Measurement]) -> Result<Vec<PoseError>, CalibError> {
    pose_errors_in(robot, &SessionFrames::none(), data)
}

/// Errors of every row of `data` against `robot` seen through each session's frame in
/// `frames` (a session without one measures in the base frame).
pub fn pose_errors_in(
    robot: &Robot,
    frames: &SessionFrames,
    data: &[Measurement],
) -> Result<Vec<PoseError>, CalibError> {
    data.iter()
        .map(|m| {
            let fk = robot.forward_kinematics_commanded(&m.commanded_legs);
            if !fk.converged {
                return Err(CalibError::ForwardKinematics {
                    pose: m.id.clone(),
                    line: m.line,
                    reason: fk.failure.unwrap_or(FkFailure::IterationLimit),
                });
            }
            let frame = frames.get(&m.session);
            let predicted = target_pose(frame, &fk.pose, robot.tool.as_ref());
            let model_target = target_pose(None, &fk.pose, robot.tool.as_ref());
            let delta = m.measured.position - predicted.position;
            let measured_in_base = platform_from_measured(frame, &m.measured, None);
            Ok(PoseError {
                id: m.id.clone(),
                position_mm: delta.norm(),
                angle_rad: (m.kind == MeasuredKind::Frame)
                    .then(|| rotation_angle_between(&predicted.rotation(), &m.measured.rotation())),
                delta_position: match frame {
                    None => delta,
                    Some(f) => f.rotation().transpose() * delta,
                },
                model: fk.pose,
                model_target,
                iterations: fk.iterations,
                kind: m.kind,
                measured_in_base,
            })
        })
        .collect()
}

/// Max and rms over `errors` (all zero for an empty slice).
pub fn summarize(errors: &[PoseError]) -> ErrorSummary {
    if errors.is_empty() {
        return ErrorSummary::default();
    }
    let n = errors.len() as f64;
    let max_position_mm = errors.iter().map(|e| e.position_mm).fold(0.0, f64::max);
    let rms_position_mm = (errors.iter().map(|e| e.position_mm.powi(2)).sum::<f64>() / n).sqrt();
    let angles: Vec<f64> = errors.iter().filter_map(|e| e.angle_rad).collect();
    let (max_angle_rad, rms_angle_rad) = if angles.is_empty() {
        (None, None)
    } else {
        let m = angles.len() as f64;
        (
            Some(angles.iter().copied().fold(0.0, f64::max)),
            Some((angles.iter().map(|a| a.powi(2)).sum::<f64>() / m).sqrt()),
        )
    };
    ErrorSummary {
        max_position_mm,
        rms_position_mm,
        max_angle_rad,
        rms_angle_rad,
    }
}
