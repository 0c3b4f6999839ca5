//! The hexapod's geometry: the twelve joint centres, the leg offsets and the stroke.
//!
//! A [`Robot`] is both the nominal model read from a robot file and any identified model;
//! the 42 calibration parameters of Eq. 7 are exactly its `leg_offsets`, `base_joints` and
//! `platform_joints`, so a calibrated robot is written back in the same format.

use nalgebra::{Matrix3, Vector3};

use super::pose::Pose;

/// Number of legs of a 6-SPS hexapod.
pub const LEGS: usize = 6;

/// Hexapod geometry in the paper's frames (MODEL.md, "Frames and pose").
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

    /// The lengths to command so that the real legs are `geometric`: `l − δl`.
    pub fn commanded_from_geometric(&self, geometric: &[f64; LEGS]) -> [f64; LEGS] {
        std::array::from_fn(|i| geometric[i] - self.leg_offsets[i])
    }

    /// The real legs produced by commanding `commanded`: `l_cmd + δl`.
    pub fn geometric_from_commanded(&self, commanded: &[f64; LEGS]) -> [f64; LEGS] {
        std::array::from_fn(|i| commanded[i] + self.leg_offsets[i])
    }

    /// Commanded lengths that put this robot on `target`: `IK(target) − δl` (FORMATS.md,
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
    pub fn validate(&self) -> Result<(), String> {
        let finite = self
            .base_joints
            .iter()
            .chain(self.platform_joints.iter())
            .all(|v| v.iter().all(|x| x.is_finite()))
            && self.leg_offsets.iter().all(|x| x.is_finite())
            && self.home.is_finite();
        if !finite {
            return Err("every coordinate must be a finite number".into());
        }
        if !(self.leg_min.is_finite() && self.leg_max.is_finite() && self.leg_min < self.leg_max) {
            return Err(format!(
                "leg_min ({}) must be a finite number below leg_max ({})",
                self.leg_min, self.leg_max
            ));
        }
        Ok(())
    }
}
