//! A correction table for controllers that cannot run the model: over a grid of target
//! poses, the commanded legs that put the calibrated robot on each target
//! (`IK_cal(target) − δl_cal`, as `hexcal compensate`) and their difference from what the
//! nominal model would command. A controller looks up or interpolates the corrections.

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

/// The table over every grid pose whose calibrated joint-to-joint legs lie in the stroke, and
/// the number of grid poses left out because they do not.
pub fn correction_table(
    nominal: &Robot,
    calibrated: &Robot,
    grid: &Grid,
) -> (Vec<TableRow>, usize) {
    let axes: Vec<Vec<f64>> = grid.iter().map(GridAxis::values).collect();
    let mut rows = Vec::new();
    let mut skipped = 0;
    let mut idx = [0usize; 6];
    loop {
        let target = Pose::from_array(std::array::from_fn(|k| axes[k][idx[k]]));
        let legs = calibrated.commanded_legs(&target);
        // The stroke limits the joint-to-joint lengths (docs/FORMATS.md).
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
        // Odometer order: x fastest.
        let mut k = 0;
        while k < 6 {
            idx[k] += 1;
            if idx[k] < axes[k].len() {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
        if k == 6 {
            break;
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
