//! Platform pose `X = [x y z α β γ]` and its rotation, in the paper's Z-Y-X convention.
//!
//! `R = Rot(z,γ) Rot(y,β) Rot(x,α)` (docs/MODEL.md, "Frames and pose"). Everything that turns
//! angles into matrices and back lives here so the convention is written down once: the
//! error model needs `∂R/∂α, ∂R/∂β, ∂R/∂γ` (Eq. 9) and forward kinematics needs the map
//! `E` from Euler-angle rates to the base-frame angular velocity. Jogging about a pivot
//! point (PI's `SPI`) and the pivot frame of `hexcal ik --pivot` are here too, so the window
//! and the command line turn the platform the same way.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};

/// A platform pose in the base frame: position in mm, Z-Y-X Euler angles in rad. The default
/// is the identity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Origin of the platform frame `p-uvw` in the base frame `o-xyz` (mm).
    pub position: Vector3<f64>,
    /// `[α, β, γ]`: rotations about the fixed x, y and z axes, applied in that order (rad).
    pub angles: Vector3<f64>,
}

impl Pose {
    pub fn new(x: f64, y: f64, z: f64, alpha: f64, beta: f64, gamma: f64) -> Self {
        Self {
            position: Vector3::new(x, y, z),
            angles: Vector3::new(alpha, beta, gamma),
        }
    }

    pub fn from_array(v: [f64; 6]) -> Self {
        Self::new(v[0], v[1], v[2], v[3], v[4], v[5])
    }

    pub fn to_array(&self) -> [f64; 6] {
        [
            self.position.x,
            self.position.y,
            self.position.z,
            self.angles.x,
            self.angles.y,
            self.angles.z,
        ]
    }

    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::from(self.to_array())
    }

    /// Builds the pose of a frame given by its origin and rotation matrix (columns u, v, w).
    pub fn from_position_rotation(position: Vector3<f64>, rotation: &Matrix3<f64>) -> Self {
        Self {
            position,
            angles: euler_from_rotation(rotation),
        }
    }

    /// `base_from_platform` rotation `R = Rot(z,γ) Rot(y,β) Rot(x,α)`.
    pub fn rotation(&self) -> Matrix3<f64> {
        rotation_from_euler(&self.angles)
    }

    /// Whether every component is finite.
    /// `x … y … z … mm, α …° β …° γ …°` with `decimals` places: how messages and panels
    /// show a pose to people (degrees, not the radians of the files).
    pub fn describe(&self, decimals: usize) -> String {
        let (p, a) = (self.position, self.angles);
        format!(
            "x {:.d$} y {:.d$} z {:.d$} mm, α {:.d$}° β {:.d$}° γ {:.d$}°",
            p.x,
            p.y,
            p.z,
            a.x.to_degrees(),
            a.y.to_degrees(),
            a.z.to_degrees(),
            d = decimals
        )
    }

    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }

    /// Where a point given in the platform frame (mm) is in the base frame: `p + R·point`.
    pub fn point_in_base(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.position + self.rotation() * point
    }

    /// The pose of the pivot frame, `base_from_platform · platform_from_pivot` with
    /// `platform_from_pivot` the translation by `pivot` (platform frame, mm): the pivot's
    /// position in the base frame and the platform's orientation (the angles unchanged).
    pub fn pivot_frame(&self, pivot: &Vector3<f64>) -> Pose {
        Pose {
            position: self.point_in_base(pivot),
            angles: self.angles,
        }
    }

    /// The platform pose whose pivot frame is `frame` (inverse of [`Pose::pivot_frame`]):
    /// `base_from_platform = frame · platform_from_pivot⁻¹`, i.e. the same orientation and
    /// `p = p_frame − R·pivot`. With a zero pivot it is `frame` itself, bit for bit.
    pub fn from_pivot_frame(frame: &Pose, pivot: &Vector3<f64>) -> Pose {
        Pose {
            position: frame.position - frame.rotation() * pivot,
            angles: frame.angles,
        }
    }

    /// The platform pose after a jog increment about a pivot point.
    ///
    /// `pivot` is a point fixed to the platform (platform frame, mm; PI's `SPI`), `rotation`
    /// a rotation vector (axis × angle, rad) about an axis through the pivot and
    /// `translation` a move of the pivot (mm), both expressed in `axes`: the base frame's
    /// (`R' = exp([ω]×) R`, pivot moved by `t`) or the platform's own at the pivot
    /// (`R' = R exp([ω]×)`, pivot moved by `R t`, `R` before the increment). The new
    /// position is then `p' = c' − R'·pivot` with `c'` the pivot's new place in the base
    /// frame, so a pure rotation leaves the pivot where it was (to rounding: `R'` is taken
    /// back from the Euler angles stored, so the pose reproduces `c'` as it will be
    /// evaluated). A pure translation keeps the angles bit for bit.
    pub fn jogged_about(
        &self,
        pivot: &Vector3<f64>,
        axes: Axes,
        translation: &Vector3<f64>,
        rotation: &Vector3<f64>,
    ) -> Pose {
        let r = self.rotation();
        let turn = *Rotation3::new(*rotation).matrix();
        let (moved, turned) = match axes {
            Axes::Base => (*translation, turn * r),
            Axes::Platform => (r * translation, r * turn),
        };
        if *rotation == Vector3::zeros() {
            // Nothing turns: no round trip through a matrix, so the angles stay exact.
            return Pose {
                position: self.position + moved,
                angles: self.angles,
            };
        }
        let centre = self.point_in_base(pivot) + moved;
        let angles = euler_from_rotation(&turned);
        Pose {
            position: centre - rotation_from_euler(&angles) * pivot,
            angles,
        }
    }
}

/// The axes a jog increment is given in: the base frame's or the platform's own (the
/// tool's, when the pivot is the tool point).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axes {
    #[default]
    Base,
    Platform,
}

impl Axes {
    /// The name sessions store.
    pub fn name(self) -> &'static str {
        match self {
            Axes::Base => "base",
            Axes::Platform => "platform",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "base" => Some(Axes::Base),
            "platform" => Some(Axes::Platform),
            _ => None,
        }
    }
}

/// `R = Rot(z,γ) Rot(y,β) Rot(x,α)` written out, as in the paper's Eq. 1 matrix.
pub fn rotation_from_euler(angles: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = angles.x.sin_cos();
    let (sb, cb) = angles.y.sin_cos();
    let (sg, cg) = angles.z.sin_cos();
    Matrix3::new(
        cg * cb,
        cg * sb * sa - sg * ca,
        cg * sb * ca + sg * sa,
        sg * cb,
        sg * sb * sa + cg * ca,
        sg * sb * ca - cg * sa,
        -sb,
        cb * sa,
        cb * ca,
    )
}

/// Inverse of [`rotation_from_euler`]: `β = −asin(r31)`, `α = atan2(r32, r33)`,
/// `γ = atan2(r21, r11)` (docs/MODEL.md). `r31` is clamped so a matrix that is orthonormal only to
/// rounding does not produce NaN.
pub fn euler_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let beta = -r[(2, 0)].clamp(-1.0, 1.0).asin();
    let alpha = r[(2, 1)].atan2(r[(2, 2)]);
    let gamma = r[(1, 0)].atan2(r[(0, 0)]);
    Vector3::new(alpha, beta, gamma)
}

/// `[∂R/∂α, ∂R/∂β, ∂R/∂γ]`, the three matrices the paper lists under Eq. 9.
pub fn rotation_derivatives(angles: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    let (sa, ca) = angles.x.sin_cos();
    let (sb, cb) = angles.y.sin_cos();
    let (sg, cg) = angles.z.sin_cos();
    let d_alpha = Matrix3::new(
        0.0,
        cg * sb * ca + sg * sa,
        -cg * sb * sa + sg * ca,
        0.0,
        sg * sb * ca - cg * sa,
        -sg * sb * sa - cg * ca,
        0.0,
        cb * ca,
        -cb * sa,
    );
    let d_beta = Matrix3::new(
        -cg * sb,
        cg * cb * sa,
        cg * cb * ca,
        -sg * sb,
        sg * cb * sa,
        sg * cb * ca,
        -cb,
        -sb * sa,
        -sb * ca,
    );
    let d_gamma = Matrix3::new(
        -sg * cb,
        -sg * sb * sa - cg * ca,
        -sg * sb * ca + cg * sa,
        cg * cb,
        cg * sb * sa - sg * ca,
        cg * sb * ca + sg * sa,
        0.0,
        0.0,
        0.0,
    );
    [d_alpha, d_beta, d_gamma]
}

/// `E(α,β,γ)` with `ω = E [α̇ β̇ γ̇]ᵀ`: the base-frame angular velocity produced by Euler-angle
/// rates. Its columns are the x axis after the β and γ rotations, the y axis after γ, and z.
/// This is the map docs/MODEL.md warns the paper leaves out (it takes `E = I`).
pub fn angular_velocity_from_euler_rates(angles: &Vector3<f64>) -> Matrix3<f64> {
    let (sb, cb) = angles.y.sin_cos();
    let (sg, cg) = angles.z.sin_cos();
    Matrix3::new(cg * cb, -sg, 0.0, sg * cb, cg, 0.0, -sb, 0.0, 1.0)
}

/// Rotation angle of `aᵀ b` (rad): the angle error measure of docs/FORMATS.md.
pub fn rotation_angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    log_rotation(&(a.transpose() * b)).norm()
}

/// Small rotation vector `ω` with `b ≈ exp([ω]×) a`, expressed in the base frame.
pub fn rotation_vector_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Vector3<f64> {
    log_rotation(&(b * a.transpose()))
}

/// The rotation vector (axis × angle) of a rotation matrix.
///
/// The angle is taken as `atan2(sin θ, cos θ)` from the skew and trace parts together:
/// `acos((tr R − 1)/2)` alone, which nalgebra's `angle()` uses, loses half the digits near
/// zero (1e-8 rad resolution), exactly where calibration residuals live.
pub fn log_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let skew = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let sin = skew.norm();
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let angle = sin.atan2(cos);
    if sin > 1e-6 {
        skew * (angle / sin)
    } else if cos > 0.0 {
        // θ/sin θ = 1 + θ²/6 + …, and θ ≈ sin θ here.
        skew * (1.0 + sin * sin / 6.0)
    } else {
        // Near a half turn the skew part vanishes; nalgebra's axis extraction is exact enough.
        Rotation3::from_matrix_unchecked(*r).scaled_axis()
    }
}

/// How far a matrix is from a proper rotation: max |RᵀR − I| entry, and its determinant.
pub fn orthonormality_error(r: &Matrix3<f64>) -> (f64, f64) {
    let e = (r.transpose() * r - Matrix3::identity()).abs().max();
    (e, r.determinant())
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn euler_round_trip() {
        let a = Vector3::new(0.1, -0.2, 0.3);
        let r = rotation_from_euler(&a);
        assert_relative_eq!(euler_from_rotation(&r), a, epsilon = 1e-14);
        let composed = Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3)
            * Rotation3::from_axis_angle(&Vector3::y_axis(), -0.2)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.1);
        assert_relative_eq!(r, *composed.matrix(), epsilon = 1e-14);
    }

    #[test]
    fn log_rotation_keeps_small_angles() {
        for angle in [1e-12, 3e-9, 1e-5, 0.3, 2.0, 3.1] {
            let w = Vector3::new(0.3, -0.5, 0.8).normalize() * angle;
            let r = *Rotation3::new(w).matrix();
            assert_relative_eq!(log_rotation(&r), w, max_relative = 1e-9, epsilon = 1e-20);
        }
    }

    /// Poses, pivots and increments spread over a hexapod's range: tilts to 30°, pivots a
    /// few hundred mm from the platform origin.
    fn jog_cases() -> Vec<(Pose, Vector3<f64>, Vector3<f64>)> {
        let mut cases = Vec::new();
        for (i, pose) in [
            Pose::new(0.0, 0.0, 100.0, 0.0, 0.0, 0.0),
            Pose::new(12.0, -7.5, 96.0, 0.2, -0.3, 0.5),
            Pose::new(-30.0, 40.0, 250.0, -0.5, 0.45, -2.9),
            Pose::new(3.0, 2.0, 1000.0, 0.01, 1.2, 3.0),
        ]
        .into_iter()
        .enumerate()
        {
            for pivot in [
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(30.0, -20.0, 15.0),
                Vector3::new(-250.0, 400.0, 800.0),
            ] {
                for w in [
                    Vector3::x() * 5f64.to_radians(),
                    Vector3::y() * (-0.001f64).to_radians(),
                    Vector3::z() * 45f64.to_radians(),
                    Vector3::new(0.1, -0.2, 0.3 + i as f64 * 0.01),
                ] {
                    cases.push((pose, pivot, w));
                }
            }
        }
        cases
    }

    #[test]
    fn jogging_about_a_pivot_keeps_it_fixed_in_the_base_frame() {
        let mut worst: f64 = 0.0;
        for axes in [Axes::Base, Axes::Platform] {
            for (pose, pivot, w) in jog_cases() {
                let before = pose.point_in_base(&pivot);
                // Many small steps as well as one large one: errors must not build up.
                let mut p = pose;
                for _ in 0..100 {
                    p = p.jogged_about(&pivot, axes, &Vector3::zeros(), &(w * 0.01));
                    worst = worst.max((p.point_in_base(&pivot) - before).norm());
                }
                let once = pose.jogged_about(&pivot, axes, &Vector3::zeros(), &w);
                worst = worst.max((once.point_in_base(&pivot) - before).norm());
                // The platform did turn, by the increment, about the chosen axes.
                let expected = match axes {
                    Axes::Base => *Rotation3::new(w).matrix() * pose.rotation(),
                    Axes::Platform => pose.rotation() * *Rotation3::new(w).matrix(),
                };
                assert_relative_eq!(once.rotation(), expected, epsilon = 1e-12);
            }
        }
        eprintln!("pivot drift under rotation increments: at most {worst:.2e} mm");
        assert!(worst < 1e-9, "the pivot moved {worst} mm");
    }

    #[test]
    fn euler_increments_are_turns_about_the_right_axes() {
        // α is applied first (innermost): a turn about the platform's x axis; γ last: a turn
        // about the base z axis. Jogging about the platform origin shows both.
        let pose = Pose::new(1.0, 2.0, 100.0, 0.2, -0.3, 0.5);
        let o = Vector3::zeros();
        let a = pose.jogged_about(&o, Axes::Platform, &o, &(Vector3::x() * 0.1));
        assert_relative_eq!(a.angles, Vector3::new(0.3, -0.3, 0.5), epsilon = 1e-14);
        let g = pose.jogged_about(&o, Axes::Base, &o, &(Vector3::z() * 0.1));
        assert_relative_eq!(g.angles, Vector3::new(0.2, -0.3, 0.6), epsilon = 1e-14);
        assert_eq!(a.position, pose.position);
    }

    #[test]
    fn translations_move_the_pivot_along_the_chosen_axes() {
        let pose = Pose::new(1.0, 2.0, 100.0, 0.2, -0.3, 0.5);
        let pivot = Vector3::new(30.0, -20.0, 15.0);
        let t = Vector3::new(1.0, 0.0, 0.0);
        let base = pose.jogged_about(&pivot, Axes::Base, &t, &Vector3::zeros());
        assert_eq!(base.angles, pose.angles);
        assert_eq!(base.position, pose.position + t);
        let tool = pose.jogged_about(&pivot, Axes::Platform, &t, &Vector3::zeros());
        assert_relative_eq!(
            tool.position - pose.position,
            pose.rotation() * t,
            epsilon = 1e-14
        );
    }

    #[test]
    fn the_pivot_frame_round_trips() {
        let pose = Pose::new(12.0, -7.5, 96.0, 0.2, -0.3, 0.5);
        let pivot = Vector3::new(-250.0, 400.0, 800.0);
        let frame = pose.pivot_frame(&pivot);
        assert_eq!(frame.angles, pose.angles);
        assert_relative_eq!(frame.position, pose.point_in_base(&pivot));
        let back = Pose::from_pivot_frame(&frame, &pivot);
        assert_relative_eq!(back.position, pose.position, epsilon = 1e-12);
        assert_eq!(Pose::from_pivot_frame(&pose, &Vector3::zeros()), pose);
    }

    #[test]
    fn angular_velocity_map_matches_finite_difference() {
        let a = Vector3::new(0.2, 0.3, -0.4);
        let e = angular_velocity_from_euler_rates(&a);
        let r = rotation_from_euler(&a);
        for k in 0..3 {
            let h = 1e-7;
            let mut ah = a;
            ah[k] += h;
            let w = rotation_vector_between(&r, &rotation_from_euler(&ah)) / h;
            assert_relative_eq!(w, e.column(k).into_owned(), epsilon = 1e-6);
        }
    }
}
