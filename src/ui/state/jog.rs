//! The jogged robot: a pose and the commanded legs that produce it, driven in pose or
//! leg-length mode on the nominal or the calibrated model. A request that would leave the
//! stroke, or that forward kinematics cannot solve, leaves the robot where it was and says
//! why. No egui here.

use crate::model::{FkOptions, LEGS, Pose, Robot};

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
        }
    }
}

impl JogState {
    /// At `robot`'s home pose.
    pub fn at_home(robot: &Robot) -> Self {
        let mut j = Self::default();
        j.reset(robot);
        j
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
