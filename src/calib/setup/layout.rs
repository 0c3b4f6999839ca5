//! The parameter vector the solver sees ([`Layout`]): the paper's 42 first (their indices
//! those of `ΔS`), then the leg scales, the quadratic terms, each session's frame and the
//! tool; each column's name, [`Unit`] and effect scale, the vector read from and written to
//! a robot and its frames, and the gauge directions (rigid motions the data cannot see)
//! with a basis of their complement.

use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3};

use super::frames::SessionFrames;
use super::parts::ModelParts;
use crate::calib::params::{self, PARAMETERS, base_joint_index, platform_joint_index};
use crate::measurement::{MeasuredKind, Measurement};
use crate::model::{LEGS, Pose, Robot, Tool};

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
            Param::Joint(j) => params::parameter_name(*j),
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
        let joints = params::to_vector(robot);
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
        let mut out = params::with_vector(robot, &v.rows(0, PARAMETERS).into_owned());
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
