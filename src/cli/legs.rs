//! Targets to commanded legs, what `ik` and `compensate` both do: the arithmetic
//! (`IK_model(target) − leg_offsets`) is the same whether the robot file is nominal or
//! calibrated, so the two subcommands differ only in their help texts. `ik --pivot` gives
//! the targets as poses of a pivot frame; they become platform poses here first.

use std::path::Path;

use anyhow::Result;

use hexcal::io;
use hexcal::measurement::PoseId;
use hexcal::model::{LEGS, Pose};
use nalgebra::Vector3;

use super::common::read_robot;

/// Reads `robot` and `targets`, writes the commanded legs of every target to `out`, and
/// warns (without failing) about the targets whose legs leave the stroke. With a `pivot`
/// (platform frame, mm) each target is the pivot frame's pose and the platform's is
/// `target · platform_from_pivot⁻¹` ([`Pose::from_pivot_frame`]).
pub fn write_legs_for_targets(
    robot: &Path,
    targets: &Path,
    out: &Path,
    pivot: Option<&Vector3<f64>>,
) -> Result<()> {
    let doc = read_robot(robot)?;
    let r = &doc.robot;
    let targets = io::read_targets(targets)?;
    let mut outside = Vec::new();
    let legs: Vec<(PoseId, [f64; LEGS])> = targets
        .iter()
        .map(|(id, t)| {
            let platform = match pivot {
                Some(c) => Pose::from_pivot_frame(t, c),
                None => *t,
            };
            let geometric = r.inverse_kinematics(&platform);
            if !r.legs_outside_stroke(&geometric).is_empty() {
                outside.push(id.to_string());
            }
            (id.clone(), r.commanded_from_geometric(&geometric))
        })
        .collect();
    if !outside.is_empty() {
        eprintln!(
            "warning: legs outside the stroke {}–{} mm for pose {}",
            r.leg_min,
            r.leg_max,
            outside.join(", ")
        );
    }
    io::write_legs(out, &legs)?;
    eprintln!("wrote {} leg sets to {}", legs.len(), out.display());
    Ok(())
}
