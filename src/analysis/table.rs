//! A correction table for controllers that cannot run the model: over a grid of target
//! poses, the commanded legs that put the calibrated robot on each target
//! (`IK_cal(target) − δl_cal`, as `hexcal compensate`) and their difference from what the
//! nominal model would command. A controller looks up or interpolates the corrections.

use crate::controller::poses::pose_to_command;
use crate::model::{LEGS, Pose, Robot};

/// One axis of the grid: from `min` to `max` in `steps` equal steps (mm or rad); a single
/// value when `min == max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridAxis {
    pub min: f64,
    pub max: f64,
    pub step: f64,
}

impl GridAxis {
    pub fn fixed(v: f64) -> Self {
        Self {
            min: v,
            max: v,
            step: 0.0,
        }
    }

    /// The values along the axis; the last is `max` when the step divides the range.
    pub fn values(&self) -> Vec<f64> {
        if self.step.is_nan() || self.step <= 0.0 || self.max <= self.min {
            return vec![self.min];
        }
        let n = ((self.max - self.min) / self.step + 1e-9).floor() as usize;
        (0..=n).map(|k| self.min + k as f64 * self.step).collect()
    }
}

/// The six axes x, y, z, α, β, γ.
pub type Grid = [GridAxis; 6];

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct TableRow {
    pub target: Pose,
    /// Commanded legs for the calibrated model (mm).
    pub legs: [f64; LEGS],
    /// `legs` minus the nominal model's commanded legs (mm).
    pub correction: [f64; LEGS],
}

/// The poses of `grid`, x varying fastest, one at a time (a grid may hold millions).
pub fn grid_poses(grid: &Grid) -> impl Iterator<Item = Pose> {
    let axes: Vec<Vec<f64>> = grid.iter().map(GridAxis::values).collect();
    let mut idx = Some([0usize; 6]);
    std::iter::from_fn(move || {
        let at = idx?;
        let pose = Pose::from_array(std::array::from_fn(|k| axes[k][at[k]]));
        let mut next = at;
        let mut k = 0;
        while k < 6 {
            next[k] += 1;
            if next[k] < axes[k].len() {
                break;
            }
            next[k] = 0;
            k += 1;
        }
        idx = (k < 6).then_some(next);
        Some(pose)
    })
}

/// The table over every grid pose whose calibrated joint-to-joint legs lie in the stroke, and
/// the number of grid poses left out because they do not.
pub fn correction_table(
    nominal: &Robot,
    calibrated: &Robot,
    grid: &Grid,
) -> (Vec<TableRow>, usize) {
    let mut rows = Vec::new();
    let mut skipped = 0;
    for target in grid_poses(grid) {
        let legs = calibrated.commanded_legs(&target);
        if calibrated
            .legs_outside_stroke(&calibrated.inverse_kinematics(&target))
            .is_empty()
        {
            let nominal_legs = nominal.commanded_legs(&target);
            rows.push(TableRow {
                target,
                legs,
                correction: std::array::from_fn(|i| legs[i] - nominal_legs[i]),
            });
        } else {
            skipped += 1;
        }
    }
    (rows, skipped)
}

/// One row of `table --poses`: a target and the pose to command to a controller running
/// the nominal kinematics so that the calibrated robot arrives there.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseTableRow {
    pub target: Pose,
    pub command: Pose,
}

/// The poses to command over `grid` (docs/FORMATS.md, "Controllers that take poses"): the
/// targets inside the stroke whose pose the controller's forward kinematics reaches, and how
/// many were left out.
pub fn pose_table(
    controller: &Robot,
    calibrated: &Robot,
    grid: &Grid,
) -> (Vec<PoseTableRow>, usize) {
    let mut rows = Vec::new();
    let mut skipped = 0;
    for target in grid_poses(grid) {
        let inside = calibrated
            .legs_outside_stroke(&calibrated.inverse_kinematics(&target))
            .is_empty();
        match pose_to_command(calibrated, controller, &target) {
            Ok((command, _)) if inside => rows.push(PoseTableRow { target, command }),
            _ => skipped += 1,
        }
    }
    (rows, skipped)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sspm() -> Robot {
        crate::sspm_robot()
    }

    #[test]
    fn axis_values_include_both_ends() {
        let a = GridAxis {
            min: -10.0,
            max: 10.0,
            step: 5.0,
        };
        assert_eq!(a.values(), vec![-10.0, -5.0, 0.0, 5.0, 10.0]);
        assert_eq!(GridAxis::fixed(3.0).values(), vec![3.0]);
    }

    #[test]
    fn corrections_are_the_difference_of_the_two_models_commands() {
        let nominal = sspm();
        let mut cal = nominal.clone();
        cal.leg_offsets[2] += 0.05;
        cal.base_joints[0].x += 0.1;
        let h = nominal.home.to_array();
        let mut grid: Grid = std::array::from_fn(|k| GridAxis::fixed(h[k]));
        grid[0] = GridAxis {
            min: -20.0,
            max: 20.0,
            step: 10.0,
        };
        grid[2] = GridAxis {
            min: h[2] - 1000.0,
            max: h[2],
            step: 1000.0,
        };
        let (rows, skipped) = correction_table(&nominal, &cal, &grid);
        assert_eq!(rows.len(), 5, "z − 1000 mm is out of the stroke");
        assert_eq!(skipped, 5);
        for r in &rows {
            let n = nominal.commanded_legs(&r.target);
            for (i, ni) in n.iter().enumerate() {
                assert!((r.correction[i] - (r.legs[i] - ni)).abs() < 1e-12);
            }
            // The offset change of leg 3 is taken off its command.
            assert!(r.correction[2] < 0.0);
        }
    }
}
