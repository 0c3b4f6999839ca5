//! The hexapod's geometry: the twelve joint centres, the leg offsets and the stroke.
//!
//! A [`Robot`] is both the nominal model read from a robot file and any identified model;
//! the 42 calibration parameters of Eq. 7 are exactly its `leg_offsets`, `base_joints` and
//! `platform_joints`, so a calibrated robot is written back in the same format. Real legs
//! read through a screw lead, an encoder or a spool also have a scale and a quadratic term
//! (docs/MODEL.md, "Beyond the paper"), and a tracker sees a target fixed to the platform, the
//! [`Tool`]; both are optional and absent from the paper's machine.

use nalgebra::{Matrix3, Vector3};

use super::pose::Pose;

/// Why a geometry is no robot ([`Robot::validate`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    #[error("every coordinate must be a finite number")]
    NotFinite,
    #[error("leg_min ({leg_min}) must be a finite number below leg_max ({leg_max})")]
    Stroke { leg_min: f64, leg_max: f64 },
}

/// Number of legs of a 6-SPS hexapod.
pub const LEGS: usize = 6;

/// The measured target in the platform frame, `platform_from_target` (docs/FORMATS.md, `tool`):
/// a reflector or marker (a point) or a measured frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tool {
    Point(Vector3<f64>),
    Frame(Pose),
}

impl Tool {
    /// The target's origin in the platform frame.
    pub fn position(&self) -> Vector3<f64> {
        match self {
            Tool::Point(p) => *p,
            Tool::Frame(f) => f.position,
        }
    }

    /// The target's rotation relative to the platform (identity for a point).
    pub fn rotation(&self) -> Matrix3<f64> {
        match self {
            Tool::Point(_) => Matrix3::identity(),
            Tool::Frame(f) => f.rotation(),
        }
    }

    /// The numbers of the robot file's `tool` key: 3 for a point, 6 for a frame.
    pub fn to_vec(&self) -> Vec<f64> {
        match self {
            Tool::Point(p) => p.iter().copied().collect(),
            Tool::Frame(f) => f.to_array().to_vec(),
        }
    }

    pub fn is_finite(&self) -> bool {
        self.to_vec().iter().all(|x| x.is_finite())
    }
}

/// Hexapod geometry in the paper's frames (docs/MODEL.md, "Frames and pose").
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// Free text naming the machine.
    pub name: String,
    /// `b_i`: base joint centres in the base frame `o-xyz` (mm).
    pub base_joints: [Vector3<f64>; LEGS],
    /// `a_i`: platform joint centres in the platform frame `p-uvw` (mm).
    pub platform_joints: [Vector3<f64>; LEGS],
    /// `δl_i`: real joint-to-joint length = commanded length + `δl_i` (mm).
    pub leg_offsets: [f64; LEGS],
    /// Shortest joint-to-joint length the legs reach (mm).
    pub leg_min: f64,
    /// Longest joint-to-joint length the legs reach (mm).
    pub leg_max: f64,
    /// Start pose of forward kinematics.
    pub home: Pose,
    /// `s_i`: leg scale error (dimensionless), `l = c + δl + s (c − r) + q (c − r)²`.
    pub leg_scale: [f64; LEGS],
    /// `q_i`: quadratic leg error (1/mm).
    pub leg_quadratic: [f64; LEGS],
    /// `r_i`: the commanded length about which scale and quadratic act (mm); `None` is mid
    /// stroke, so that `δl` stays the offset there and the three terms stay apart.
    pub leg_reference: Option<[f64; LEGS]>,
    /// The measured target on the platform, when the robot file names one.
    pub tool: Option<Tool>,
}

impl Robot {
    /// The joint-to-joint vectors `C_i = p + R a_i − b_i` of Eq. 1 (and Eq. 7).
    pub fn leg_vectors(&self, pose: &Pose) -> [Vector3<f64>; LEGS] {
        self.leg_vectors_rotated(&pose.position, &pose.rotation())
    }

    pub(crate) fn leg_vectors_rotated(
        &self,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
    ) -> [Vector3<f64>; LEGS] {
        std::array::from_fn(|i| position + rotation * self.platform_joints[i] - self.base_joints[i])
    }

    /// Inverse kinematics, Eq. 1: `l_i = |p + R a_i − b_i|`, the real joint-to-joint lengths.
    pub fn inverse_kinematics(&self, pose: &Pose) -> [f64; LEGS] {
        self.leg_vectors(pose).map(|c| c.norm())
    }

    /// The commanded lengths about which `leg_scale` and `leg_quadratic` act (mm).
    pub fn leg_reference_lengths(&self) -> [f64; LEGS] {
        self.leg_reference
            .unwrap_or([0.5 * (self.leg_min + self.leg_max); LEGS])
    }

    /// Whether the legs have a scale or quadratic term: without one, the leg model is the
    /// paper's `l = c + δl` and is computed exactly as that.
    pub fn has_leg_nonlinearity(&self) -> bool {
        self.leg_scale
            .iter()
            .chain(self.leg_quadratic.iter())
            .any(|x| *x != 0.0)
    }

    /// `c − r` and `(c − r)²` per leg: `∂l/∂s` and `∂l/∂q` (docs/MODEL.md, "Beyond the paper").
    pub fn leg_model_derivatives(&self, commanded: &[f64; LEGS]) -> ([f64; LEGS], [f64; LEGS]) {
        let r = self.leg_reference_lengths();
        let u: [f64; LEGS] = std::array::from_fn(|i| commanded[i] - r[i]);
        (u, u.map(|x| x * x))
    }

    /// The lengths to command so that the real legs are `geometric`: the exact inverse of
    /// [`Self::geometric_from_commanded`] (`l − δl` for the paper's legs). NaN for a leg
    /// whose quadratic term cannot reach the length.
    pub fn commanded_from_geometric(&self, geometric: &[f64; LEGS]) -> [f64; LEGS] {
        if !self.has_leg_nonlinearity() {
            return std::array::from_fn(|i| geometric[i] - self.leg_offsets[i]);
        }
        let r = self.leg_reference_lengths();
        std::array::from_fn(|i| {
            // q u² + (1 + s) u + (r + δl − l) = 0 for u = c − r; the root that continues the
            // linear one as q → 0, in the form that does not cancel.
            let (a, b) = (self.leg_quadratic[i], 1.0 + self.leg_scale[i]);
            let c = r[i] + self.leg_offsets[i] - geometric[i];
            let disc = b * b - 4.0 * a * c;
            if disc < 0.0 || b <= 0.0 {
                return f64::NAN;
            }
            r[i] - 2.0 * c / (b + disc.sqrt())
        })
    }

    /// The real legs produced by commanding `commanded`:
    /// `c + δl + s (c − r) + q (c − r)²` (docs/FORMATS.md, robot file).
    pub fn geometric_from_commanded(&self, commanded: &[f64; LEGS]) -> [f64; LEGS] {
        if !self.has_leg_nonlinearity() {
            return std::array::from_fn(|i| commanded[i] + self.leg_offsets[i]);
        }
        let (u, u2) = self.leg_model_derivatives(commanded);
        std::array::from_fn(|i| {
            commanded[i]
                + self.leg_offsets[i]
                + self.leg_scale[i] * u[i]
                + self.leg_quadratic[i] * u2[i]
        })
    }

    /// Commanded lengths that put this robot on `target`: `IK(target) − δl` (docs/FORMATS.md,
    /// `hexcal compensate`).
    pub fn commanded_legs(&self, target: &Pose) -> [f64; LEGS] {
        self.commanded_from_geometric(&self.inverse_kinematics(target))
    }

    /// Indices of the legs whose length lies outside `[leg_min, leg_max]`.
    pub fn legs_outside_stroke(&self, legs: &[f64; LEGS]) -> Vec<usize> {
        (0..LEGS)
            .filter(|&i| !(self.leg_min..=self.leg_max).contains(&legs[i]))
            .collect()
    }

    /// The sentence that refuses leg `i` (0-based) at `length` mm, outside the stroke.
    pub fn outside_stroke(&self, i: usize, length: f64) -> String {
        format!(
            "leg {} at {length:.3} mm is outside the stroke {}–{} mm",
            i + 1,
            self.leg_min,
            self.leg_max
        )
    }

    /// Mean radius of the platform joints about the platform origin (mm): the length that
    /// turns an angle error into a displacement at the joints.
    pub fn platform_radius(&self) -> f64 {
        self.platform_joints
            .iter()
            .map(|a| a.xy().norm())
            .sum::<f64>()
            / LEGS as f64
    }

    /// Mean radius of the base joints about the base origin (mm).
    pub fn base_radius(&self) -> f64 {
        self.base_joints.iter().map(|b| b.xy().norm()).sum::<f64>() / LEGS as f64
    }

    /// Whether every number of the geometry is finite and the stroke is a real interval.
    pub fn validate(&self) -> Result<(), RobotError> {
        let finite = self
            .base_joints
            .iter()
            .chain(self.platform_joints.iter())
            .all(|v| v.iter().all(|x| x.is_finite()))
            && self
                .leg_offsets
                .iter()
                .chain(self.leg_scale.iter())
                .chain(self.leg_quadratic.iter())
                .chain(self.leg_reference.iter().flatten())
                .all(|x| x.is_finite())
            && self.tool.is_none_or(|t| t.is_finite())
            && self.home.is_finite();
        if !finite {
            return Err(RobotError::NotFinite);
        }
        if !(self.leg_min.is_finite() && self.leg_max.is_finite() && self.leg_min < self.leg_max) {
            return Err(RobotError::Stroke {
                leg_min: self.leg_min,
                leg_max: self.leg_max,
            });
        }
        Ok(())
    }
}
