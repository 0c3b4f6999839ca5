//! The jogged robot: a pose and the commanded legs that produce it, driven in pose or
//! leg-length mode on the nominal or the calibrated model. In pose mode α, β, γ turn about a
//! pivot point fixed to the platform (the tool point by default, as PI's `SPI` sets it) and
//! the steps go along and about the base's or the platform's axes
//! ([`Pose::jogged_about`]). A request that would leave the stroke, or that forward
//! kinematics cannot solve, leaves the robot where it was and says why. No egui here.

use nalgebra::Vector3;

use crate::model::{Axes, FkOptions, LEGS, Pose, Robot};

/// Which model the jog panel drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JogModel {
    #[default]
    Nominal,
    Calibrated,
}

/// How the jog panel commands the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JogMode {
    #[default]
    Pose,
    Legs,
}

/// Jog steps: (label, mm, degrees).
pub const JOG_STEPS: [(&str, f64, f64); 5] = [
    ("1 µm / 0.001°", 0.001, 0.001),
    ("10 µm / 0.01°", 0.01, 0.01),
    ("0.1 mm / 0.1°", 0.1, 0.1),
    ("1 mm / 1°", 1.0, 1.0),
    ("5 mm / 5°", 5.0, 5.0),
];

/// The jogged robot's state.
#[derive(Debug, Clone)]
pub struct JogState {
    pub pose: Pose,
    pub mode: JogMode,
    pub model: JogModel,
    /// Commanded legs for leg-length mode (mm).
    pub legs: [f64; LEGS],
    /// Index into [`JOG_STEPS`].
    pub step: usize,
    /// Newton steps of the last forward kinematics.
    pub fk_iterations: Option<usize>,
    /// Why the last request was refused, if it was.
    pub message: Option<String>,
    /// The point α, β, γ turn about, in the platform frame (mm).
    pub pivot: Vector3<f64>,
    /// The axes the steps go along and about.
    pub axes: Axes,
}

/// Where the pivot starts: the tool's point when the robot has a tool (what a tracker or a
/// probe sees, and what a user wants to stay put), else the platform origin.
pub fn default_pivot(robot: &Robot) -> Vector3<f64> {
    robot
        .tool
        .map(|t| t.position())
        .unwrap_or_else(Vector3::zeros)
}

impl Default for JogState {
    fn default() -> Self {
        Self {
            pose: Pose::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
            mode: JogMode::Pose,
            model: JogModel::Nominal,
            legs: [0.0; LEGS],
            step: 3,
            fk_iterations: None,
            message: None,
            pivot: Vector3::zeros(),
            axes: Axes::Base,
        }
    }
}

impl JogState {
    /// At `robot`'s home pose.
    pub fn at_home(robot: &Robot) -> Self {
        let mut j = Self {
            pivot: default_pivot(robot),
            ..Self::default()
        };
        j.reset(robot);
        j
    }

    /// The pivot frame's pose in the base frame: the pivot's position and the platform's
    /// orientation (what the pose fields show, and what `hexcal ik --pivot` takes).
    pub fn pivot_frame(&self) -> Pose {
        self.pose.pivot_frame(&self.pivot)
    }

    /// Puts the pivot frame at `frame` (the platform follows), within the same limits as
    /// [`JogState::jog_to`].
    pub fn jog_pivot_frame_to(&mut self, robot: &Robot, frame: Pose) -> bool {
        self.jog_to(robot, Pose::from_pivot_frame(&frame, &self.pivot))
    }

    /// Steps coordinate `k` (x, y, z in mm; α, β, γ in rad as a turn about the pivot) by
    /// `delta`, along or about [`JogState::axes`], within the same limits as
    /// [`JogState::jog_to`].
    pub fn jog_step(&mut self, robot: &Robot, k: usize, delta: f64) -> bool {
        let mut translation = Vector3::zeros();
        let mut rotation = Vector3::zeros();
        match k {
            0..3 => translation[k] = delta,
            3..6 => rotation[k - 3] = delta,
            _ => return false,
        }
        let pose = self
            .pose
            .jogged_about(&self.pivot, self.axes, &translation, &rotation);
        self.jog_to(robot, pose)
    }

    /// Moves to `pose` if every leg stays inside the stroke; otherwise keeps the last valid
    /// pose and says why.
    pub fn jog_to(&mut self, robot: &Robot, pose: Pose) -> bool {
        let legs = robot.inverse_kinematics(&pose);
        if let Some(&i) = robot.legs_outside_stroke(&legs).first() {
            self.message = Some(format!(
                "Refused: leg {} would be {:.3} mm, outside the stroke {}–{} mm",
                i + 1,
                legs[i],
                robot.leg_min,
                robot.leg_max
            ));
            return false;
        }
        if !pose.is_finite() || robot.condition_number(&pose) > 1e6 {
            self.message = Some("Refused: that pose is singular".into());
            return false;
        }
        self.legs = robot.commanded_from_geometric(&legs);
        self.pose = pose;
        self.message = None;
        true
    }

    /// Commands leg lengths: forward kinematics warm-started from the current pose.
    pub fn jog_legs(&mut self, robot: &Robot, commanded: [f64; LEGS]) -> bool {
        let real = robot.geometric_from_commanded(&commanded);
        if let Some(&i) = robot.legs_outside_stroke(&real).first() {
            self.message = Some(format!("Refused: {}", robot.outside_stroke(i, real[i])));
            return false;
        }
        let fk = robot.forward_kinematics_from(&real, &self.pose, &FkOptions::default());
        if !fk.converged {
            self.message = Some(format!(
                "Refused: forward kinematics did not converge ({})",
                fk.failure.map(|f| f.to_string()).unwrap_or_default()
            ));
            return false;
        }
        self.pose = fk.pose;
        self.legs = commanded;
        self.fk_iterations = Some(fk.iterations);
        self.message = None;
        true
    }

    pub fn reset(&mut self, robot: &Robot) {
        self.pose = robot.home;
        self.legs = robot.commanded_legs(&robot.home);
        self.message = None;
        self.fk_iterations = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Tool;

    fn demo() -> Robot {
        crate::io::parse_robot(
            super::super::document::DEMO_ROBOT,
            std::path::Path::new("sspm.toml"),
        )
        .expect("the demo robot")
        .robot
    }

    #[test]
    fn the_pivot_starts_at_the_tool_point_or_the_platform_origin() {
        let mut robot = demo();
        assert_eq!(JogState::at_home(&robot).pivot, Vector3::zeros());
        robot.tool = Some(Tool::Point(Vector3::new(30.0, -20.0, 15.0)));
        assert_eq!(
            JogState::at_home(&robot).pivot,
            Vector3::new(30.0, -20.0, 15.0)
        );
    }

    #[test]
    fn a_turn_step_keeps_the_pivot_and_a_refused_one_keeps_the_pose() {
        let robot = demo();
        let mut jog = JogState::at_home(&robot);
        jog.pivot = Vector3::new(10.0, 5.0, 20.0);
        let before = jog.pivot_frame().position;
        for axes in [Axes::Base, Axes::Platform] {
            jog.axes = axes;
            for k in 3..6 {
                assert!(jog.jog_step(&robot, k, 1f64.to_radians()));
                assert!((jog.pivot_frame().position - before).norm() < 1e-9);
            }
        }
        assert_eq!(jog.legs, robot.commanded_legs(&jog.pose));
        let kept = jog.pose;
        assert!(!jog.jog_step(&robot, 3, 80f64.to_radians()));
        assert_eq!(jog.pose, kept);
        assert!(
            jog.message
                .as_deref()
                .is_some_and(|m| m.starts_with("Refused"))
        );
    }
}
