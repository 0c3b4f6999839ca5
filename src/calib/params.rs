//! The 42 calibration parameters `ΔS` of Eq. 7 and their layout.
//!
//! `ΔS = [δl_1..δl_6, δb_1..δb_6, δa_1..δa_6]`: six leg-length offsets, then the x, y, z
//! errors of each base joint, then those of each platform joint. The vector form is what the
//! least-squares solver sees; a [`Robot`] is what everything else uses.

use nalgebra::{DVector, Vector3};

use crate::model::{LEGS, Robot};

/// Number of calibration parameters.
pub const PARAMETERS: usize = 42;

/// Column of `δl_i` in `ΔS`.
pub const fn leg_offset_index(leg: usize) -> usize {
    leg
}

/// Column of coordinate `axis` (0 = x, 1 = y, 2 = z) of base joint `b_leg` in `ΔS`.
pub const fn base_joint_index(leg: usize, axis: usize) -> usize {
    LEGS + 3 * leg + axis
}

/// Column of coordinate `axis` of platform joint `a_leg` in `ΔS`.
pub const fn platform_joint_index(leg: usize, axis: usize) -> usize {
    4 * LEGS + 3 * leg + axis
}

/// Human-readable name of parameter `k` (legs and joints numbered from 1, as in the paper).
pub fn parameter_name(k: usize) -> String {
    const AXES: [char; 3] = ['x', 'y', 'z'];
    if k < LEGS {
        format!("δl{}", k + 1)
    } else if k < 4 * LEGS {
        let j = k - LEGS;
        format!("b{}.{}", j / 3 + 1, AXES[j % 3])
    } else {
        let j = k - 4 * LEGS;
        format!("a{}.{}", j / 3 + 1, AXES[j % 3])
    }
}

/// The parameters of `robot` as one vector in the `ΔS` layout.
pub fn to_vector(robot: &Robot) -> DVector<f64> {
    let mut v = DVector::zeros(PARAMETERS);
    for i in 0..LEGS {
        v[leg_offset_index(i)] = robot.leg_offsets[i];
        for a in 0..3 {
            v[base_joint_index(i, a)] = robot.base_joints[i][a];
            v[platform_joint_index(i, a)] = robot.platform_joints[i][a];
        }
    }
    v
}

/// `robot` with its 42 parameters replaced by `v` (everything else kept).
pub fn with_vector(robot: &Robot, v: &DVector<f64>) -> Robot {
    let mut out = robot.clone();
    for i in 0..LEGS {
        out.leg_offsets[i] = v[leg_offset_index(i)];
        out.base_joints[i] = Vector3::from_fn(|a, _| v[base_joint_index(i, a)]);
        out.platform_joints[i] = Vector3::from_fn(|a, _| v[platform_joint_index(i, a)]);
    }
    out
}

/// Parameters grouped as in the robot file and the `identify --json` output.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParameterSet {
    pub leg_offsets: [f64; LEGS],
    pub base_joints: [[f64; 3]; LEGS],
    pub platform_joints: [[f64; 3]; LEGS],
}

impl ParameterSet {
    pub fn from_vector(v: &DVector<f64>) -> Self {
        Self {
            leg_offsets: std::array::from_fn(|i| v[leg_offset_index(i)]),
            base_joints: std::array::from_fn(|i| {
                std::array::from_fn(|a| v[base_joint_index(i, a)])
            }),
            platform_joints: std::array::from_fn(|i| {
                std::array::from_fn(|a| v[platform_joint_index(i, a)])
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_cover_every_parameter_once() {
        let names: std::collections::BTreeSet<_> = (0..PARAMETERS).map(parameter_name).collect();
        assert_eq!(names.len(), PARAMETERS);
        assert_eq!(parameter_name(0), "δl1");
        assert_eq!(parameter_name(base_joint_index(5, 2)), "b6.z");
        assert_eq!(parameter_name(platform_joint_index(0, 1)), "a1.y");
    }
}
