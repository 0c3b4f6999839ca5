//! The measurement set-up around the robot (docs/MODEL.md, "Beyond the paper"; docs/FORMATS.md,
//! "Identification of real set-ups"): which parts of the model are identified, the pose of
//! the base frame in each session's instrument frame (`meas_from_base`), the target on the
//! platform (`platform_from_target`, the robot's [`Tool`]), and the layout of the parameter
//! vector the solver sees. A measured pose is
//! `meas_from_base · base_from_platform(legs) · platform_from_target`.
//!
//! The paper's set-up (a CMM probing the base plate, the platform frame measured, no tool) is
//! the case with no frames and no tool, and every function here then computes exactly what
//! the 42-parameter code did, so old files give the same bytes.
//!
//! The file is over 700 lines with its unit tests, which stay beside the private items they
//! check; the code itself is under.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, SymmetricEigen, Vector3};

use super::params::{PARAMETERS, base_joint_index, platform_joint_index};
use crate::measurement::{MeasuredKind, Measurement};
use crate::model::pose::rotation_vector_between;
use crate::model::{LEGS, Pose, Robot, Tool};

/// The optional parts of the model `identify --model` names; `joints` (the paper's 42) is
/// always in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ModelParts {
    /// `leg_scale`: one conversion (scale) error per leg.
    pub scale: bool,
    /// `leg_quadratic`: one quadratic term per leg.
    pub quadratic: bool,
    /// `base-frame`: the instrument's frame per session.
    pub base_frame: bool,
    /// `tool`: the measured target on the platform.
    pub tool: bool,
}

/// The names `--model` takes, with the sentence the window shows beside each.
pub const PART_NAMES: [(&str, &str); 5] = [
    (
        "joints",
        "the paper's 42: leg offsets, base and platform joint centres (always fitted)",
    ),
    (
        "scale",
        "one conversion factor per leg: screw lead, encoder or spool counts per mm",
    ),
    (
        "quadratic",
        "one smooth nonlinearity per leg, growing with the square of the travel",
    ),
    (
        "base-frame",
        "where each session's instrument (tracker, motion capture) sat relative to the base",
    ),
    (
        "tool",
        "where the measured reflector, marker or frame sits on the platform",
    ),
];

/// Why a `--model` list is no model ([`ModelParts::parse`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModelPartsError {
    #[error(
        "unknown model part '{0}'; expected a comma-separated list of joints, scale, quadratic, base-frame, tool"
    )]
    Unknown(String),
    #[error("the model must include 'joints' (the paper's 42 parameters), e.g. joints,scale")]
    NoJoints,
}

impl ModelParts {
    /// Every part on.
    pub const ALL: ModelParts = ModelParts {
        scale: true,
        quadratic: true,
        base_frame: true,
        tool: true,
    };

    /// Parses `joints[,scale][,quadratic][,base-frame][,tool]` (any order).
    pub fn parse(s: &str) -> Result<Self, ModelPartsError> {
        let mut parts = ModelParts::default();
        let mut joints = false;
        for name in s.split(',').map(str::trim) {
            match name {
                "joints" => joints = true,
                "scale" => parts.scale = true,
                "quadratic" => parts.quadratic = true,
                "base-frame" => parts.base_frame = true,
                "tool" => parts.tool = true,
                other => return Err(ModelPartsError::Unknown(other.to_string())),
            }
        }
        if !joints {
            return Err(ModelPartsError::NoJoints);
        }
        Ok(parts)
    }

    /// The parts as `--model` and the JSON's `"model"` name them, `joints` first.
    pub fn names(&self) -> Vec<&'static str> {
        let mut out = vec!["joints"];
        let flags = [self.scale, self.quadratic, self.base_frame, self.tool];
        for (on, (name, _)) in flags.iter().zip(PART_NAMES.iter().skip(1)) {
            if *on {
                out.push(name);
            }
        }
        out
    }

    /// Whether this is the paper's model alone.
    pub fn is_joints_only(&self) -> bool {
        *self == ModelParts::default()
    }

    /// Whether the instruments have to be registered (frames or tool fitted).
    pub fn registers(&self) -> bool {
        self.base_frame || self.tool
    }
}

/// The instrument's frame in each session: `meas_from_base`, fitted or given.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SessionFrames {
    /// `(session, meas_from_base)` in order of first appearance in the data.
    pub frames: Vec<(String, Pose)>,
}

impl SessionFrames {
    /// No frames: every session measures in the base frame.
    pub fn none() -> Self {
        Self::default()
    }

    /// Identity frames for each session of `data`.
    pub fn identity_for(data: &[Measurement]) -> Self {
        Self {
            frames: crate::measurement::sessions(data)
                .into_iter()
                .map(|s| (s, Pose::default()))
                .collect(),
        }
    }

    pub fn get(&self, session: &str) -> Option<&Pose> {
        self.frames
            .iter()
            .find(|(s, _)| s == session)
            .map(|(_, p)| p)
    }

    pub fn index(&self, session: &str) -> Option<usize> {
        self.frames.iter().position(|(s, _)| s == session)
    }

    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

/// What a robot, its tool and the session frames predict for a measured row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predicted {
    /// The platform in the base frame (`base_from_platform`), from forward kinematics.
    pub platform: Pose,
    /// What the instrument should have measured, in its own frame (for a point target only
    /// the position means anything).
    pub measured: Pose,
}

/// The target in the instrument frame for platform `x`: `meas_from_base · x · tool`, or `x`
/// itself (untouched, so that the paper's case is computed exactly as before).
pub fn target_pose(frame: Option<&Pose>, x: &Pose, tool: Option<&Tool>) -> Pose {
    let with_tool = match tool {
        None => *x,
        Some(t) => {
            let r = x.rotation();
            Pose::from_position_rotation(x.position + r * t.position(), &(r * t.rotation()))
        }
    };
    match frame {
        None => with_tool,
        Some(m) => {
            let rm = m.rotation();
            Pose::from_position_rotation(
                m.position + rm * with_tool.position,
                &(rm * with_tool.rotation()),
            )
        }
    }
}

/// The platform in the base frame that would show `measured` to the instrument:
/// `meas_from_base⁻¹ · measured · tool⁻¹` (frames only).
pub fn platform_from_measured(frame: Option<&Pose>, measured: &Pose, tool: Option<&Tool>) -> Pose {
    let in_base = match frame {
        None => *measured,
        Some(m) => {
            let rmt = m.rotation().transpose();
            Pose::from_position_rotation(
                rmt * (measured.position - m.position),
                &(rmt * measured.rotation()),
            )
        }
    };
    match tool {
        None => in_base,
        Some(t) => {
            let r = in_base.rotation() * t.rotation().transpose();
            Pose::from_position_rotation(in_base.position - r * t.position(), &r)
        }
    }
}

/// Residual `measured − predicted`: `[Δp; Δω]` (Δω the instrument-frame rotation vector)
/// for a frame, `Δp` alone for a point.
pub fn target_residual(kind: MeasuredKind, measured: &Pose, predicted: &Pose) -> DVector<f64> {
    let dp = measured.position - predicted.position;
    match kind {
        MeasuredKind::Point => DVector::from_column_slice(dp.as_slice()),
        MeasuredKind::Frame => {
            let dw = rotation_vector_between(&predicted.rotation(), &measured.rotation());
            DVector::from_column_slice(&[dp.x, dp.y, dp.z, dw.x, dw.y, dw.z])
        }
    }
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    v.cross_matrix()
}

/// How a small motion of the platform `[δp; δω]` (base frame) moves the measured target
/// `[δp; δω]` (instrument frame): `[Rm, −Rm [R t]×; 0, Rm]`. `None` when it is the identity.
pub fn target_from_platform_motion(
    frame: Option<&Pose>,
    platform: &Pose,
    tool: Option<&Tool>,
) -> Option<Matrix6<f64>> {
    if frame.is_none() && tool.is_none() {
        return None;
    }
    let rm = frame.map_or(Matrix3::identity(), |m| m.rotation());
    let lever = tool.map_or(Vector3::zeros(), |t| platform.rotation() * t.position());
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 0).copy_from(&rm);
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(-rm * skew(&lever)));
    a.fixed_view_mut::<3, 3>(3, 3).copy_from(&rm);
    Some(a)
}

/// Units of a parameter, for tables and for the scale it is judged on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Mm,
    Rad,
    /// Dimensionless (a leg scale): shown in ppm.
    Ratio,
    /// 1/mm (a quadratic leg term).
    PerMm,
}

/// What a column of the parameter vector is.
#[derive(Debug, Clone, PartialEq)]
pub enum Param {
    /// One of the paper's 42, by its `ΔS` index.
    Joint(usize),
    Scale(usize),
    Quadratic(usize),
    /// Component `k` (x y z α β γ) of session `s`'s frame.
    Frame(usize, usize),
    /// Component `k` of the tool (x y z, then α β γ for a frame).
    Tool(usize),
}

/// The parameter vector: the paper's 42 first (so their indices are those of `ΔS`), then
/// the scales, the quadratic terms, each session's frame and the tool.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    pub parts: ModelParts,
    /// Sessions with a fitted frame (empty without `base-frame`).
    pub sessions: Vec<String>,
    /// 0 without `tool`, 3 for a point target, 6 for a frame.
    pub tool_len: usize,
    params: Vec<Param>,
}

const AXES: [&str; 6] = ["x", "y", "z", "α", "β", "γ"];

impl Layout {
    pub fn new(parts: ModelParts, sessions: Vec<String>, tool_len: usize) -> Self {
        let mut params: Vec<Param> = (0..PARAMETERS).map(Param::Joint).collect();
        if parts.scale {
            params.extend((0..LEGS).map(Param::Scale));
        }
        if parts.quadratic {
            params.extend((0..LEGS).map(Param::Quadratic));
        }
        let sessions = if parts.base_frame { sessions } else { vec![] };
        for s in 0..sessions.len() {
            params.extend((0..6).map(|k| Param::Frame(s, k)));
        }
        let tool_len = if parts.tool { tool_len } else { 0 };
        params.extend((0..tool_len).map(Param::Tool));
        Self {
            parts,
            sessions,
            tool_len,
            params,
        }
    }

    /// The layout identification fits for `parts` on `data`: a frame for each session of the
    /// data, and a tool of 3 numbers for point measurements, 6 for frames.
    pub fn for_data(parts: ModelParts, data: &[Measurement]) -> Self {
        let kind = data.first().map_or(MeasuredKind::Frame, |m| m.kind);
        let tool_len = if parts.tool { kind.rows() } else { 0 };
        Self::new(parts, crate::measurement::sessions(data), tool_len)
    }

    /// The paper's 42 alone.
    pub fn joints_only() -> Self {
        Self::new(ModelParts::default(), vec![], 0)
    }

    pub fn len(&self) -> usize {
        self.params.len()
    }

    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    pub fn params(&self) -> &[Param] {
        &self.params
    }

    // The columns come in a fixed order (see `new`), so each part's first column is a sum:
    // these run once per pose and leg in the solver, where a search would cost.
    fn after_quadratic(&self) -> usize {
        PARAMETERS + LEGS * (usize::from(self.parts.scale) + usize::from(self.parts.quadratic))
    }

    pub fn scale_index(&self, leg: usize) -> Option<usize> {
        self.parts.scale.then_some(PARAMETERS + leg)
    }

    pub fn quadratic_index(&self, leg: usize) -> Option<usize> {
        self.parts
            .quadratic
            .then_some(PARAMETERS + LEGS * usize::from(self.parts.scale) + leg)
    }

    pub fn frame_index(&self, session: usize) -> Option<usize> {
        (session < self.sessions.len()).then(|| self.after_quadratic() + 6 * session)
    }

    pub fn tool_index(&self) -> Option<usize> {
        (self.tool_len > 0).then(|| self.after_quadratic() + 6 * self.sessions.len())
    }

    /// Name of column `k`: `δl1`, `b1.x`, `s1`, `q1`, `frame[default].α`, `tool.x`.
    pub fn name(&self, k: usize) -> String {
        match &self.params[k] {
            Param::Joint(j) => super::params::parameter_name(*j),
            Param::Scale(i) => format!("s{}", i + 1),
            Param::Quadratic(i) => format!("q{}", i + 1),
            Param::Frame(s, c) => format!("frame[{}].{}", self.sessions[*s], AXES[*c]),
            Param::Tool(c) => format!("tool.{}", AXES[*c]),
        }
    }

    pub fn unit(&self, k: usize) -> Unit {
        match &self.params[k] {
            Param::Joint(_) => Unit::Mm,
            Param::Scale(_) => Unit::Ratio,
            Param::Quadratic(_) => Unit::PerMm,
            Param::Frame(_, c) | Param::Tool(c) => {
                if *c < 3 {
                    Unit::Mm
                } else {
                    Unit::Rad
                }
            }
        }
    }

    /// Millimetres of effect on the machine per unit of each parameter (1 for a length): an
    /// angle moves a point at the machine's size, a scale or quadratic term moves the leg at
    /// the end of its stroke. Dividing by it puts all columns on one scale, so that "small
    /// against the scale on which the parameter matters" is one threshold (docs/MODEL.md, "Noise
    /// decides what is determined").
    pub fn effect_scale(&self, robot: &Robot) -> DVector<f64> {
        let size = machine_size(robot);
        let half_stroke = 0.5 * (robot.leg_max - robot.leg_min);
        DVector::from_iterator(
            self.len(),
            (0..self.len()).map(|k| match self.unit(k) {
                Unit::Mm => 1.0,
                Unit::Rad => size,
                Unit::Ratio => half_stroke,
                Unit::PerMm => half_stroke * half_stroke,
            }),
        )
    }

    /// Units of each parameter per millimetre of effect, `1 / effect_scale`: the solver's
    /// coordinate for a parameter is its effect in mm, so that one threshold judges all.
    pub fn solver_scale(&self, robot: &Robot) -> DVector<f64> {
        self.effect_scale(robot).map(|e| 1.0 / e)
    }

    /// The model's parameters as one vector.
    pub fn to_vector(&self, robot: &Robot, frames: &SessionFrames) -> DVector<f64> {
        let joints = super::params::to_vector(robot);
        let tool = robot.tool.map(|t| t.to_vec()).unwrap_or_default();
        DVector::from_iterator(
            self.len(),
            self.params.iter().map(|p| match p {
                Param::Joint(j) => joints[*j],
                Param::Scale(i) => robot.leg_scale[*i],
                Param::Quadratic(i) => robot.leg_quadratic[*i],
                Param::Frame(s, c) => frames
                    .get(&self.sessions[*s])
                    .map_or(0.0, |f| f.to_array()[*c]),
                Param::Tool(c) => tool.get(*c).copied().unwrap_or(0.0),
            }),
        )
    }

    /// The solver's vector at `robot` and `frames`: [`Self::to_vector`], but each rotation
    /// of a frame or a tool is a rotation vector relative to the one it has now, so zero
    /// here. Euler angles would lose a direction wherever an instrument stands at β = ±90°;
    /// a rotation vector about the current rotation never does.
    pub fn solver_vector(&self, robot: &Robot, frames: &SessionFrames) -> DVector<f64> {
        let mut v = self.to_vector(robot, frames);
        for (k, p) in self.params.iter().enumerate() {
            if matches!(p, Param::Frame(_, c) | Param::Tool(c) if *c >= 3) {
                v[k] = 0.0;
            }
        }
        v
    }

    /// `robot` and `frames` with the parameters of this layout replaced by the solver's
    /// vector `v` (see [`Self::solver_vector`]: rotations of frames and tool are rotation
    /// vectors applied on the left of the ones `frames` and `robot` have).
    pub fn apply(
        &self,
        robot: &Robot,
        frames: &SessionFrames,
        v: &DVector<f64>,
    ) -> (Robot, SessionFrames) {
        let mut out = super::params::with_vector(robot, &v.rows(0, PARAMETERS).into_owned());
        let mut frames = frames.clone();
        for (k, p) in self.params.iter().enumerate() {
            match p {
                Param::Scale(i) => out.leg_scale[*i] = v[k],
                Param::Quadratic(i) => out.leg_quadratic[*i] = v[k],
                _ => {}
            }
        }
        for (s, session) in self.sessions.iter().enumerate() {
            let Some(k) = self.frame_index(s) else {
                continue;
            };
            let i = match frames.index(session) {
                Some(i) => i,
                None => {
                    frames.frames.push((session.clone(), Pose::default()));
                    frames.frames.len() - 1
                }
            };
            frames.frames[i].1 = moved(&frames.frames[i].1, v, k);
        }
        if let Some(k) = self.tool_index() {
            let old = robot.tool.unwrap_or(Tool::Point(Vector3::zeros()));
            out.tool = Some(if self.tool_len == 6 {
                let base = match old {
                    Tool::Frame(f) => f,
                    Tool::Point(p) => Pose {
                        position: p,
                        angles: Vector3::zeros(),
                    },
                };
                Tool::Frame(moved(&base, v, k))
            } else {
                Tool::Point(Vector3::new(v[k], v[k + 1], v[k + 2]))
            });
        }
        (out, frames)
    }

    /// The rotation vectors of the solver's vector `v` for the frame or tool starting at
    /// column `k`.
    pub fn rotation_offset(v: &DVector<f64>, k: usize) -> Vector3<f64> {
        Vector3::new(v[k + 3], v[k + 4], v[k + 5])
    }

    /// Directions of the joint coordinates no measurement can tell from the frames or the
    /// tool (docs/FORMATS.md): with `base-frame`, all base joints moved rigidly (3 translations, 3
    /// rotations about the base origin); with `tool`, likewise the platform joints. Taken at
    /// the nominal joints, as columns of unit length over the whole parameter vector.
    pub fn gauge_directions(&self, nominal: &Robot) -> Vec<DVector<f64>> {
        let mut out = Vec::new();
        let mut rigid = |joints: &[Vector3<f64>; LEGS], index: fn(usize, usize) -> usize| {
            for axis in 0..3 {
                let e = Vector3::ith(axis, 1.0);
                let mut t = DVector::zeros(self.len());
                let mut r = DVector::zeros(self.len());
                for (i, j) in joints.iter().enumerate() {
                    t[index(i, axis)] = 1.0;
                    let w = e.cross(j);
                    for c in 0..3 {
                        r[index(i, c)] = w[c];
                    }
                }
                out.push(t);
                out.push(r);
            }
        };
        if self.parts.base_frame && !self.sessions.is_empty() {
            rigid(&nominal.base_joints, base_joint_index);
        }
        if self.parts.tool && self.tool_len > 0 {
            rigid(&nominal.platform_joints, platform_joint_index);
        }
        out
    }

    /// The parameters a fit can determine: the columns less the gauge directions (as many
    /// as [`Self::gauge_free_basis`] has columns), the count the solver works in.
    pub fn free_len(&self, nominal: &Robot) -> usize {
        self.gauge_free_basis(nominal)
            .map_or(self.len(), |b| b.ncols())
    }

    /// An orthonormal basis (columns) of the parameter space without the gauge directions,
    /// or `None` when there are none.
    pub fn gauge_free_basis(&self, nominal: &Robot) -> Option<DMatrix<f64>> {
        let dirs = self.gauge_directions(nominal);
        if dirs.is_empty() {
            return None;
        }
        let n = self.len();
        let g = DMatrix::from_columns(&dirs);
        // P = I − G (GᵀG)⁻¹ Gᵀ projects onto the complement; its unit eigenvectors are a basis.
        let gtg = g.transpose() * &g;
        let inv = gtg.try_inverse()?;
        let p = DMatrix::identity(n, n) - &g * inv * g.transpose();
        let eig = SymmetricEigen::new(p);
        let cols: Vec<DVector<f64>> = (0..n)
            .filter(|&k| eig.eigenvalues[k] > 0.5)
            .map(|k| eig.eigenvectors.column(k).into_owned())
            .collect();
        Some(DMatrix::from_columns(&cols))
    }
}

/// `base` with the position of `v[k..k+3]` and the rotation `exp(v[k+3..k+6]) · R_base`.
fn moved(base: &Pose, v: &DVector<f64>, k: usize) -> Pose {
    let w = Layout::rotation_offset(v, k);
    let r = if w == Vector3::zeros() {
        base.rotation()
    } else {
        nalgebra::Rotation3::new(w).matrix() * base.rotation()
    };
    Pose::from_position_rotation(Vector3::new(v[k], v[k + 1], v[k + 2]), &r)
}

/// The left Jacobian of SO(3): `d/dε exp(w + ε δ) = [J(w) δ]× exp(w)`, the angular velocity
/// a change of a rotation vector gives.
pub fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let t = w.norm();
    let k = w.cross_matrix();
    if t < 1e-8 {
        return Matrix3::identity() + k * 0.5;
    }
    Matrix3::identity() + k * ((1.0 - t.cos()) / (t * t)) + k * k * ((t - t.sin()) / (t * t * t))
}

/// The robot file's `tool` numbers as a [`Tool`]: six are a frame, fewer a point.
pub fn tool_from_vec(v: &[f64]) -> Tool {
    if v.len() >= 6 {
        Tool::Frame(Pose::from_array(std::array::from_fn(|i| v[i])))
    } else {
        Tool::Point(Vector3::new(
            v.first().copied().unwrap_or(0.0),
            v.get(1).copied().unwrap_or(0.0),
            v.get(2).copied().unwrap_or(0.0),
        ))
    }
}

/// The length on which a joint coordinate matters: the machine's size (its longest leg or
/// its widest joint circle).
pub fn machine_size(robot: &Robot) -> f64 {
    robot
        .leg_max
        .max(robot.base_radius())
        .max(robot.platform_radius())
}

/// The best rigid motion `(R, t)` with `R a_j + t ≈ b_j` (Kabsch): the first guess of a
/// session's frame from positions alone. `None` for fewer than 3 points or collinear ones.
pub fn rigid_fit(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> Option<Pose> {
    if a.len() < 3 || a.len() != b.len() {
        return None;
    }
    let n = a.len() as f64;
    let ca = a.iter().sum::<Vector3<f64>>() / n;
    let cb = b.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (p, q) in a.iter().zip(b) {
        h += (p - ca) * (q - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    // Collinear points leave a rotation about their line free.
    let sv = svd.singular_values;
    if sv.iter().filter(|s| **s > 1e-9 * sv.max()).count() < 2 {
        return None;
    }
    let mut d = Matrix3::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    let t = cb - r * ca;
    Some(Pose::from_position_rotation(t, &r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn parts_parse_and_name() {
        let p = ModelParts::parse("joints,tool,scale").unwrap();
        assert!(p.scale && p.tool && !p.quadratic && !p.base_frame);
        assert_eq!(p.names(), vec!["joints", "scale", "tool"]);
        assert!(
            ModelParts::parse("scale")
                .unwrap_err()
                .to_string()
                .contains("joints")
        );
        assert!(
            ModelParts::parse("joints,wheels")
                .unwrap_err()
                .to_string()
                .contains("wheels")
        );
        assert!(ModelParts::parse("joints").unwrap().is_joints_only());
    }

    #[test]
    fn target_and_platform_are_inverse() {
        let m = Pose::new(100.0, -50.0, 20.0, 0.1, -0.2, 1.3);
        let x = Pose::new(1.0, 2.0, 300.0, 0.05, 0.02, -0.1);
        let t = Tool::Frame(Pose::new(5.0, -3.0, 40.0, 0.3, 0.0, 0.2));
        let seen = target_pose(Some(&m), &x, Some(&t));
        let back = platform_from_measured(Some(&m), &seen, Some(&t));
        assert_relative_eq!(back.position, x.position, epsilon = 1e-10);
        assert_relative_eq!(back.rotation(), x.rotation(), epsilon = 1e-12);
    }

    #[test]
    fn target_motion_matches_finite_differences() {
        let m = Pose::new(100.0, -50.0, 20.0, 0.1, -0.2, 1.3);
        let x = Pose::new(1.0, 2.0, 300.0, 0.05, 0.02, -0.1);
        let t = Tool::Point(Vector3::new(10.0, 20.0, 30.0));
        let a = target_from_platform_motion(Some(&m), &x, Some(&t)).unwrap();
        let base = target_pose(Some(&m), &x, Some(&t));
        for k in 0..6 {
            let h = 1e-6;
            let mut d = nalgebra::Vector6::zeros();
            d[k] = h;
            let moved = Pose::from_position_rotation(
                x.position + d.fixed_rows::<3>(0),
                &(nalgebra::Rotation3::new(d.fixed_rows::<3>(3).into_owned()).matrix()
                    * x.rotation()),
            );
            let seen = target_pose(Some(&m), &moved, Some(&t));
            let r = target_residual(MeasuredKind::Frame, &seen, &base) / h;
            for row in 0..6 {
                assert_relative_eq!(r[row], a[(row, k)], epsilon = 1e-5, max_relative = 1e-5);
            }
        }
    }

    #[test]
    fn layout_round_trips_and_names() {
        let robot = crate::sspm_robot();
        let layout = Layout::new(ModelParts::ALL, vec!["a".into(), "b".into()], 3);
        assert_eq!(layout.len(), 42 + 6 + 6 + 12 + 3);
        let v = DVector::from_fn(layout.len(), |k, _| 0.001 * k as f64);
        let (r, f) = layout.apply(&robot, &SessionFrames::none(), &v);
        // Positions, legs and joints as given; rotations as rotation vectors about the
        // current ones, so the solver's vector of the result is v with them zero.
        let mut want = v.clone();
        for k in [
            layout.frame_index(0).unwrap(),
            layout.frame_index(1).unwrap(),
        ] {
            for c in 3..6 {
                want[k + c] = 0.0;
            }
        }
        assert!((layout.solver_vector(&r, &f) - want).amax() < 1e-15);
        let frame = f.get("b").unwrap();
        let k = layout.frame_index(1).unwrap();
        let w = Layout::rotation_offset(&v, k);
        assert!(
            (frame.rotation() - *nalgebra::Rotation3::new(w).matrix()).amax() < 1e-15,
            "a frame's rotation is the rotation vector"
        );
        assert_eq!(layout.name(layout.scale_index(0).unwrap()), "s1");
        assert_eq!(
            layout.name(layout.frame_index(1).unwrap() + 3),
            "frame[b].α"
        );
        assert_eq!(layout.name(layout.tool_index().unwrap() + 2), "tool.z");
        let basis = layout.gauge_free_basis(&robot).unwrap();
        assert_eq!(basis.ncols(), layout.len() - 12);
        for d in layout.gauge_directions(&robot) {
            assert!((basis.transpose() * d).amax() < 1e-9);
        }
    }

    #[test]
    fn left_jacobian_matches_finite_differences() {
        for w in [Vector3::new(0.3, -0.2, 0.9), Vector3::new(1e-10, 0.0, 0.0)] {
            let j = left_jacobian(&w);
            let r = *nalgebra::Rotation3::new(w).matrix();
            for c in 0..3 {
                let h = 1e-7;
                let mut wh = w;
                wh[c] += h;
                let d = rotation_vector_between(&r, nalgebra::Rotation3::new(wh).matrix()) / h;
                assert_relative_eq!(d, j.column(c).into_owned(), epsilon = 1e-6);
            }
        }
    }

    #[test]
    fn rigid_fit_recovers_a_motion() {
        let g = Pose::new(30.0, -20.0, 5.0, 0.3, -0.1, 2.0);
        let a: Vec<Vector3<f64>> = (0..6)
            .map(|i| Vector3::new(i as f64 * 10.0, (i * i) as f64, (i % 3) as f64 * 7.0))
            .collect();
        let b: Vec<Vector3<f64>> = a.iter().map(|p| g.position + g.rotation() * p).collect();
        let fit = rigid_fit(&a, &b).unwrap();
        assert_relative_eq!(fit.position, g.position, epsilon = 1e-9);
        assert_relative_eq!(fit.rotation(), g.rotation(), epsilon = 1e-12);
    }
}
