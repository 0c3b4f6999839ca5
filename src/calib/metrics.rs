//! The error measures of FORMATS.md ("Error measures"), used in every report.
//!
//! The model pose for a measured row is forward kinematics of the model from the row's
//! commanded legs plus the model's `leg_offsets`, started at the model's `home`; position
//! error `|p_measured − p_model|`, angle error the rotation angle of `R_modelᵀ R_measured`.

use nalgebra::Vector3;

use super::identify::CalibError;
use crate::measurement::{Measurement, PoseId};
use crate::model::pose::rotation_angle_between;
use crate::model::{FkFailure, Pose, Robot};

/// Error of one measured pose against a model.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseError {
    pub id: PoseId,
    /// `|p_measured − p_model|` (mm).
    pub position_mm: f64,
    /// Rotation angle of `R_modelᵀ R_measured` (rad).
    pub angle_rad: f64,
    /// `p_measured − p_model` in the base frame (mm): the error vector drawn in 3D.
    pub delta_position: Vector3<f64>,
    /// Where the model puts the platform for this row's commanded legs.
    pub model: Pose,
    /// Forward-kinematics iterations from home.
    pub iterations: usize,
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

/// Max and rms of the per-pose errors.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ErrorSummary {
    pub max_position_mm: f64,
    pub rms_position_mm: f64,
    pub max_angle_rad: f64,
    pub rms_angle_rad: f64,
}

/// Errors of every row of `data` against `robot`.
pub fn pose_errors(robot: &Robot, data: &[Measurement]) -> Result<Vec<PoseError>, CalibError> {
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
            let delta = m.measured.position - fk.pose.position;
            Ok(PoseError {
                id: m.id.clone(),
                position_mm: delta.norm(),
                angle_rad: rotation_angle_between(&fk.pose.rotation(), &m.measured.rotation()),
                delta_position: delta,
                model: fk.pose,
                iterations: fk.iterations,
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
    let fold = |f: fn(&PoseError) -> f64| {
        let max = errors.iter().map(f).fold(0.0, f64::max);
        let rms = (errors.iter().map(|e| f(e).powi(2)).sum::<f64>() / n).sqrt();
        (max, rms)
    };
    let (max_position_mm, rms_position_mm) = fold(|e| e.position_mm);
    let (max_angle_rad, rms_angle_rad) = fold(|e| e.angle_rad);
    ErrorSummary {
        max_position_mm,
        rms_position_mm,
        max_angle_rad,
        rms_angle_rad,
    }
}
