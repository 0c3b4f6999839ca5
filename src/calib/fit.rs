//! Whether a measurement set fits a robot, said in words a user acts on. A set measured on
//! one machine and checked against another (a robot file of another size, the demo robot
//! with one's own data) fails in forward kinematics; this module says which legs are out of
//! the stroke and by how much, and asks whether it is the robot the poses were measured on,
//! instead of only "forward kinematics did not converge".

use std::fmt;

use super::identify::CalibError;
use super::metrics::{PoseError, pose_errors};
use crate::measurement::{Measurement, PoseId};
use crate::model::{LEGS, Robot};

/// One commanded leg outside the robot's stroke.
#[derive(Debug, Clone, PartialEq)]
pub struct LegOutside {
    pub pose: PoseId,
    /// Line in the measurement file (0 when not from a file).
    pub line: usize,
    /// 0-based leg index.
    pub leg: usize,
    /// Joint-to-joint length the commanded leg means on this robot (mm).
    pub length_mm: f64,
    /// How far beyond the nearer stroke limit (mm, positive).
    pub beyond_mm: f64,
}

/// Why a set does not fit a robot.
#[derive(Debug, Clone, PartialEq)]
pub struct NotFit {
    pub robot: String,
    pub stroke_mm: (f64, f64),
    pub poses: usize,
    /// Poses with at least one leg outside the stroke.
    pub poses_outside: usize,
    /// The worst leg outside the stroke, if any.
    pub worst: Option<LegOutside>,
    /// Commanded legs outside the stroke, over all poses.
    pub legs_outside: usize,
    /// The evaluation that failed (forward kinematics from home, usually).
    pub error: CalibError,
}

impl fmt::Display for NotFit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (lo, hi) = self.stroke_mm;
        match &self.worst {
            Some(w) => {
                write!(
                    f,
                    "{} of {} poses command legs outside the stroke of robot '{}' ({lo}–{hi} mm joint to joint): ",
                    self.poses_outside, self.poses, self.robot
                )?;
                write!(f, "pose {}", w.pose)?;
                if w.line > 0 {
                    write!(f, " (line {})", w.line)?;
                }
                write!(
                    f,
                    " puts leg {} at {:.3} mm, {:.3} mm beyond the stroke",
                    w.leg + 1,
                    w.length_mm,
                    w.beyond_mm
                )?;
                if self.legs_outside > 1 {
                    write!(f, ", and {} more legs are out", self.legs_outside - 1)?;
                }
                write!(f, ". Is this the robot they were measured on?")
            }
            None => write!(
                f,
                "robot '{}' cannot reach the measured poses: {}. Is this the robot they were measured on?",
                self.robot, self.error
            ),
        }
    }
}

/// The nominal errors of `data` on `robot`, or why the set does not fit it.
pub fn check_fit(robot: &Robot, data: &[Measurement]) -> Result<Vec<PoseError>, Box<NotFit>> {
    let error = match pose_errors(robot, data) {
        Ok(errors) => return Ok(errors),
        Err(e) => e,
    };
    let mut worst: Option<LegOutside> = None;
    let mut legs_outside = 0;
    let mut poses_outside = 0;
    for m in data {
        let legs = robot.geometric_from_commanded(&m.commanded_legs);
        let outside = robot.legs_outside_stroke(&legs);
        if !outside.is_empty() {
            poses_outside += 1;
        }
        for &i in outside.iter().filter(|&&i| i < LEGS) {
            legs_outside += 1;
            let beyond = (robot.leg_min - legs[i]).max(legs[i] - robot.leg_max);
            if worst.as_ref().is_none_or(|w| beyond > w.beyond_mm) {
                worst = Some(LegOutside {
                    pose: m.id.clone(),
                    line: m.line,
                    leg: i,
                    length_mm: legs[i],
                    beyond_mm: beyond,
                });
            }
        }
    }
    Err(Box::new(NotFit {
        robot: robot.name.clone(),
        stroke_mm: (robot.leg_min, robot.leg_max),
        poses: data.len(),
        poses_outside,
        worst,
        legs_outside,
        error,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{SimOptions, simulate_experiment};

    #[test]
    fn a_set_of_another_robot_names_the_worst_leg() {
        let robot = crate::sspm_robot();
        let data = simulate_experiment(&robot, SimOptions::default(), 1, 13, 0)
            .unwrap()
            .calibration_measurements();
        assert!(check_fit(&robot, &data).is_ok());
        let mut big = robot.clone();
        big.name = "big".into();
        for b in &mut big.base_joints {
            *b *= 2.0;
        }
        let e = check_fit(&big, &data).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("robot 'big'"), "{text}");
        assert!(
            text.contains("Is this the robot they were measured on?"),
            "{text}"
        );
        assert_eq!(e.poses, 13);
    }

    #[test]
    fn legs_outside_the_stroke_are_counted_and_the_worst_named() {
        let robot = crate::sspm_robot();
        let mut data = simulate_experiment(&robot, SimOptions::default(), 1, 13, 0)
            .unwrap()
            .calibration_measurements();
        data[2].commanded_legs[4] = robot.leg_max + 500.0;
        data[2].line = 4;
        let e = check_fit(&robot, &data).unwrap_err();
        let w = e.worst.clone().unwrap();
        assert_eq!((w.leg, w.line), (4, 4));
        assert!(w.beyond_mm > 400.0);
        assert_eq!(e.poses_outside, 1);
        let text = e.to_string();
        assert!(text.contains("1 of 13 poses"), "{text}");
        assert!(text.contains("leg 5"), "{text}");
        assert!(text.contains("(line 4)"), "{text}");
    }
}
