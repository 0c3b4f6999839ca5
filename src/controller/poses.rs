//! Controllers that take poses (docs/FORMATS.md, "Controllers that take poses"): PI's C-887,
//! Symetrie's and most vendors' hexapod controllers run their own nominal kinematics and
//! accept a pose, not legs. Such a controller commands `IK_nominal(P) − δl_nominal` for a
//! pose `P`; to make it command the legs `c` the calibrated model needs for a target, it must
//! be given `P = FK_nominal(c)`, the pose the nominal robot would reach with those legs.

use crate::model::{FkFailure, FkOptions, LEGS, Pose, Robot};

/// Forward kinematics here must give back legs to well below the 1e-8 mm the contract asks.
const TOLERANCE_MM: f64 = 1e-11;

/// Why no pose to command exists for a target.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseCommandError {
    #[error("the calibrated model needs no finite leg for this target (leg {leg})")]
    NoLegs { leg: usize },
    #[error("the controller's forward kinematics does not reach the legs the target needs: {0}")]
    Unreachable(String),
}

/// The pose to command to a controller running `controller`'s kinematics so that `calibrated`
/// arrives at `target`, and the legs that both then command (mm).
pub fn pose_to_command(
    calibrated: &Robot,
    controller: &Robot,
    target: &Pose,
) -> Result<(Pose, [f64; LEGS]), PoseCommandError> {
    let legs = calibrated.commanded_legs(target);
    if let Some(leg) = legs.iter().position(|l| !l.is_finite()) {
        return Err(PoseCommandError::NoLegs { leg: leg + 1 });
    }
    let options = FkOptions {
        tolerance_mm: TOLERANCE_MM,
        ..FkOptions::default()
    };
    // The pose to command is near the target (the calibration is small), so the search
    // starts there, on the target's assembly mode.
    let fk = controller.forward_kinematics_from(
        &controller.geometric_from_commanded(&legs),
        target,
        &options,
    );
    if fk.converged {
        Ok((fk.pose, legs))
    } else {
        let why = fk.failure.unwrap_or(FkFailure::IterationLimit);
        Err(PoseCommandError::Unreachable(format!(
            "{why} (residual {:.3e} mm)",
            fk.residual_mm
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_controller_commands_the_legs_the_calibrated_robot_needs() {
        let nominal = crate::sspm_robot();
        let mut cal = nominal.clone();
        cal.leg_offsets = [0.02, -0.01, 0.015, 0.0, -0.02, 0.01];
        cal.leg_scale = [2e-4, 0.0, -1e-4, 3e-4, 0.0, 1e-4];
        cal.platform_joints[1].y += 0.05;
        for target in [nominal.home, Pose::new(3.0, -2.0, 104.0, 0.02, -0.03, 0.05)] {
            let (p, legs) = pose_to_command(&cal, &nominal, &target).unwrap();
            let commanded = nominal.commanded_legs(&p);
            for i in 0..LEGS {
                assert!(
                    (commanded[i] - legs[i]).abs() < 1e-8,
                    "{commanded:?} {legs:?}"
                );
            }
            assert!(
                (p.position - target.position).norm() > 1e-3,
                "the pose moved"
            );
        }
    }
}
