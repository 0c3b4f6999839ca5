//! Identification of the 42 parameters from measured poses (Sec. 1.3, Fig. 3, Eq. 13–14),
//! and of the parts real set-ups add (leg scale and quadratic terms, each session's
//! instrument frame, the target on the platform: [`super::setup`]).
//!
//! Two residual formulations share one solver:
//! - **fk-loop** (the paper's): for each pose, forward kinematics of the current model from the
//!   recorded commanded legs, residual = measured − model pose, Jacobian `Q⁻¹M` (Eq. 12);
//!   iterating is Gauss–Newton on the forward-kinematics residual.
//! - **ik-residual**: `(l_cmd + δl_i) − |p + R a_i − b_i|` at the measured pose; no forward
//!   kinematics, and each leg's 7 parameters decouple.
//!
//! The solver is Levenberg–Marquardt on a rank-revealing SVD (QR first, so a tall problem of
//! thousands of poses costs `O(m n²)` and its memory is the Jacobian itself). Rows are
//! weighted by the inverse square root of the residual's covariance: the random part of a
//! measurement is the legs' clearance (and the CMM's noise), and a pose error is those leg
//! errors seen through the pose's Jacobian, so `Σ_X = J⁻¹ Σ_l J⁻ᵀ + Σ_CMM`. With that weight
//! the fk-loop residual is, to first order, the ik-residual one, and both estimates are the
//! same best linear unbiased estimate.
//!
//! With frames or a tool, the instruments are registered first (frames and tool fitted to
//! the nominal joints: the "before" of such a set-up), the rigid motions of the joints the
//! frames and tool absorb are projected out (the gauge), and what is undetermined is judged
//! on each parameter's own scale and the noise the fit actually shows. `--robust` re-weights
//! poses by Huber's rule until the weights settle.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector3, Vector6};

use super::error_model::pose_sensitivity;
use super::params::{PARAMETERS, base_joint_index, leg_offset_index, platform_joint_index};
use super::setup::{
    Layout, ModelParts, SessionFrames, left_jacobian, machine_size, platform_from_measured,
    rigid_fit, target_from_platform_motion, target_pose,
};
use crate::measurement::{MeasuredKind, Measurement, PoseId};
use crate::model::pose::{angular_velocity_from_euler_rates, rotation_vector_between};
use crate::model::{FkFailure, FkOptions, LEGS, Pose, Robot, Tool};

/// Fewest poses that give at least as many equations as parameters (Eq. 13).
pub const MIN_POSES: usize = 7;

/// Residual formulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The paper's loop: forward kinematics from the recorded commanded legs.
    #[default]
    FkLoop,
    /// Inverse-kinematics residual at the measured poses.
    IkResidual,
}

impl Method {
    pub fn name(&self) -> &'static str {
        match self {
            Method::FkLoop => "fk-loop",
            Method::IkResidual => "ik-residual",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "fk-loop" => Some(Method::FkLoop),
            "ik-residual" => Some(Method::IkResidual),
            _ => None,
        }
    }
}

/// How residual rows are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weighting {
    /// Inverse square root of each pose's residual covariance from [`NoiseModel`].
    #[default]
    Covariance,
    /// Angle rows times the platform joint radius, every row divided by the leg noise: the
    /// simple unit-balancing weight MODEL.md mentions, kept for comparison.
    Radius,
}

impl Weighting {
    pub fn name(&self) -> &'static str {
        match self {
            Weighting::Covariance => "covariance",
            Weighting::Radius => "radius",
        }
    }
}

/// The random errors of one measurement, as standard deviations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Leg-length noise (mm): the clearance band `δ` uniform over ±δ/2 has σ = δ/√12.
    pub leg_mm: f64,
    /// CMM position noise per axis (mm).
    pub cmm_position_mm: f64,
    /// CMM orientation noise per axis (rad).
    pub cmm_angle_rad: f64,
}

impl Default for NoiseModel {
    /// The paper's machine: 8.3–9.9 µm leg clearance (9.1 µm mid band), a 0.6 µm CMM, and an
    /// orientation error of 0.6 µm over a 40 mm plate.
    fn default() -> Self {
        Self {
            leg_mm: 0.0091 / 12f64.sqrt(),
            cmm_position_mm: 0.0006,
            cmm_angle_rad: 0.0006 / 40.0,
        }
    }
}

/// Settings of [`identify`].
#[derive(Debug, Clone, Copy)]
pub struct IdentifyOptions {
    pub method: Method,
    pub weighting: Weighting,
    pub noise: NoiseModel,
    /// Most Levenberg–Marquardt steps.
    pub max_iterations: usize,
    /// Singular values below `rcond · σ_max` are numerically zero.
    pub rcond: f64,
    /// A parameter combination whose predicted standard deviation (with the noise the fit
    /// shows, a-posteriori) exceeds this fraction of the scale on which it matters (the
    /// machine's size for a joint, see [`Layout::effect_scale`]) is called undetermined and
    /// left at its starting value rather than fitted to noise.
    pub max_relative_std: f64,
    pub fk: FkOptions,
    /// The optional model parts (`--model`).
    pub parts: ModelParts,
    /// Huber re-weighting of poses (`--robust`).
    pub robust: bool,
    /// K-fold cross-validation by pose (`--cross-validate K`), done by
    /// [`super::CalibrationRun`]; `identify` itself ignores it.
    pub folds: Option<usize>,
}

/// Huber's constant: a pose whose standardized residual exceeds it is down-weighted.
pub const HUBER_K: f64 = 2.0;

/// Standardized residual above which a pose is listed as an outlier (FORMATS.md).
pub const OUTLIER_LIMIT: f64 = 3.0;

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            method: Method::FkLoop,
            weighting: Weighting::Covariance,
            noise: NoiseModel::default(),
            max_iterations: 50,
            rcond: 1e-10,
            max_relative_std: 0.01,
            fk: FkOptions::default(),
            parts: ModelParts::default(),
            robust: false,
            folds: None,
        }
    }
}

/// Why identification could not run or finish.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibError {
    #[error(
        "identification needs at least {needed} poses ({rows} equations each for {parameters} parameters), found {found}"
    )]
    TooFewPoses {
        found: usize,
        needed: usize,
        rows: usize,
        parameters: usize,
    },
    #[error("forward kinematics did not converge for pose {pose}{}: {reason}", line_note(*.line))]
    ForwardKinematics {
        pose: PoseId,
        /// Line of the measurement in its file (0 when not from a file).
        line: usize,
        reason: FkFailure,
    },
    #[error("pose {pose} is singular: its Jacobian cannot be inverted")]
    SingularPose { pose: PoseId },
    #[error("the residuals are not finite numbers (check the input for extreme values)")]
    NonFinite,
    #[error("identification was cancelled")]
    Cancelled,
    #[error(
        "the ik-residual method needs measured frames (position and orientation); point measurements are identified with the fk-loop method"
    )]
    PointsNeedFkLoop,
    #[error(
        "pose {pose}{} is a point measurement among frames (or the other way round): one data set holds one kind",
        line_note(*.line)
    )]
    MixedKinds { pose: PoseId, line: usize },
    #[error(
        "cross-validation needs between 2 and the number of poses ({poses}) folds, found {folds}"
    )]
    Folds { folds: usize, poses: usize },
    #[error(
        "the nominal robot misses the measurements by {rms_mm:.0} mm rms, more than the machine's size ({size_mm:.0} mm): they are in an instrument's own frame, which only a model with base-frame can fit"
    )]
    NotInBaseFrame { rms_mm: f64, size_mm: f64 },
    #[error(
        "choosing the model by {folds}-fold cross-validation leaves {train} of the {poses} poses to fit each fold, fewer than the {needed} the paper's model needs: measure more poses, or name the model parts"
    )]
    TooFewToChoose {
        folds: usize,
        poses: usize,
        train: usize,
        needed: usize,
    },
}

impl CalibError {
    /// The paper's count: 7 frames for 42 parameters.
    pub fn too_few(found: usize) -> Self {
        CalibError::TooFewPoses {
            found,
            needed: MIN_POSES,
            rows: 6,
            parameters: PARAMETERS,
        }
    }
}

fn line_note(line: usize) -> String {
    if line > 0 {
        format!(" (line {line})")
    } else {
        String::new()
    }
}

/// A parameter combination the data cannot determine: a right singular vector of the
/// weighted Jacobian with a negligible singular value.
#[derive(Debug, Clone, PartialEq)]
pub struct Combination {
    pub singular_value: f64,
    /// Predicted standard deviation of the combination in millimetres of effect (see
    /// [`Layout::effect_scale`]), infinite for a null direction.
    pub std_mm: f64,
    /// `(parameter name, coefficient)`, largest first, coefficients of magnitude ≥ 0.1.
    pub terms: Vec<(String, f64)>,
}

impl Combination {
    /// E.g. `0.71·δl1 − 0.70·b1.z`.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for (n, (name, c)) in self.terms.iter().enumerate() {
            if n == 0 {
                s.push_str(&format!("{c:.2}·{name}"));
            } else {
                let sign = if *c < 0.0 { '−' } else { '+' };
                s.push_str(&format!(" {} {:.2}·{}", sign, c.abs(), name));
            }
        }
        s
    }
}

/// A pose the noise model does not explain (FORMATS.md, `outliers`).
#[derive(Debug, Clone, PartialEq)]
pub struct Outlier {
    pub id: PoseId,
    /// Its Huber weight in the final fit (1 without `--robust`).
    pub weight: f64,
    /// `‖w‖ / √d` with the a-priori noise model.
    pub standardized_residual: f64,
}

/// The instruments registered to a model: what is left once the frames and the tool are
/// fitted to it (the "before" of a set-up with frames or a tool).
#[derive(Debug, Clone, PartialEq)]
pub struct Registered {
    /// The model with its tool as fitted.
    pub robot: Robot,
    pub frames: SessionFrames,
}

/// Result of [`identify`].
#[derive(Debug, Clone)]
pub struct Identification {
    pub method: Method,
    pub weighting: Weighting,
    /// What was fitted: the parameter vector's columns.
    pub layout: Layout,
    /// The identified model: the starting robot with its parameters replaced.
    pub robot: Robot,
    /// Each session's identified instrument frame (empty without `base-frame`).
    pub frames: SessionFrames,
    /// The nominal model with only the frames and tool fitted, when the model has either.
    pub registered: Option<Registered>,
    pub converged: bool,
    /// Accepted Levenberg–Marquardt steps (each a round of the paper's loop).
    pub iterations: usize,
    /// Weighted cost `½‖W r‖²` at the start and after each accepted step.
    pub cost_history: Vec<f64>,
    pub poses: usize,
    /// Singular values of the weighted, scaled Jacobian at the solution, largest first.
    pub singular_values: Vec<f64>,
    /// `σ_max / σ_min` over all (infinite when some are zero).
    pub condition_number: f64,
    /// Number of determined parameter combinations.
    pub rank: usize,
    /// Directions fixed by the gauge (rigid motions absorbed by the frames and the tool).
    pub gauge: usize,
    /// A-posteriori standard deviation of each parameter, in the layout's order and units.
    pub std_dev: DVector<f64>,
    /// A-posteriori variance factor `2·cost / (m − rank)`: ≈ 1 when the noise model is right.
    pub variance_factor: f64,
    pub undetermined: Vec<Combination>,
    /// Per pose, `‖w‖ / √d` at the solution with the a-priori noise model.
    pub standardized_residuals: Vec<f64>,
    /// Per pose, the Huber weight of the final fit (all 1 without `--robust`).
    pub robust_weights: Vec<f64>,
    /// Poses whose standardized residual exceeds [`OUTLIER_LIMIT`].
    pub outliers: Vec<Outlier>,
}

/// `L⁻¹` with `Σ = L Lᵀ`: multiplying a residual by it gives unit covariance.
fn whitening(cov: Matrix6<f64>) -> Option<Matrix6<f64>> {
    let l = cov.cholesky()?.l();
    l.try_inverse()
}

/// The whitening of a point's 3 rows, in the top-left block of a 6×6 (zero elsewhere), so
/// that points and frames share one per-pose type.
fn whitening_top3(cov: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    let c3: Matrix3<f64> = cov.fixed_view::<3, 3>(0, 0).into_owned();
    let w3 = c3.cholesky()?.l().try_inverse()?;
    let mut w = Matrix6::zeros();
    w.fixed_view_mut::<3, 3>(0, 0).copy_from(&w3);
    Some(w)
}

fn cmm_covariance(noise: &NoiseModel) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for k in 0..3 {
        s[(k, k)] = noise.cmm_position_mm.powi(2);
        s[(3 + k, 3 + k)] = noise.cmm_angle_rad.powi(2);
    }
    s
}

/// Pose residual `[Δp; Δω]` (measured − model), Δω the base-frame rotation vector.
fn pose_residual(measured: &Pose, model: &Pose) -> Vector6<f64> {
    let dp = measured.position - model.position;
    let dw = rotation_vector_between(&model.rotation(), &measured.rotation());
    Vector6::new(dp.x, dp.y, dp.z, dw.x, dw.y, dw.z)
}

/// The measured data with its model: residuals and Jacobian over a [`Layout`], whitened.
pub(crate) struct Problem<'a> {
    data: &'a [Measurement],
    method: Method,
    layout: &'a Layout,
    /// The model the parameter vector is applied to (its other fields are kept).
    base_robot: Robot,
    base_frames: SessionFrames,
    /// Whether frames apply (the layout fits them, or they were given).
    use_frames: bool,
    /// Per-pose whitening (top-left 3×3 for points), and the robust weight's square root.
    weights: Vec<Matrix6<f64>>,
    robust: Vec<f64>,
    /// Forward kinematics warm starts, when not started at the measured frame.
    warm: Option<Vec<Pose>>,
    offsets: Vec<usize>,
    rows: usize,
    fk: FkOptions,
    /// At the vector being evaluated: the angular velocity per unit change of each fitted
    /// session frame's and of the tool's rotation vector (their left Jacobians).
    frame_rates: Vec<Matrix3<f64>>,
    tool_rate: Matrix3<f64>,
}

/// One pose's residual rows and, when asked, its Jacobian rows (weighted), before copying.
struct PoseRows {
    r: Vector6<f64>,
    a: Option<DMatrix<f64>>,
}

impl<'a> Problem<'a> {
    pub(crate) fn new(
        data: &'a [Measurement],
        method: Method,
        layout: &'a Layout,
        base: (&Robot, &SessionFrames),
        use_frames: bool,
        fk: FkOptions,
    ) -> Self {
        let mut offsets = Vec::with_capacity(data.len());
        let mut rows = 0;
        for m in data {
            offsets.push(rows);
            rows += m.kind.rows();
        }
        // The paper's case starts forward kinematics at the measured frame, as it always
        // did; anything measured elsewhere starts from the nominal solution and then from
        // the last one.
        let legacy = !use_frames && base.0.tool.is_none() && !layout.parts.tool;
        let all_frames = data.iter().all(|m| m.kind == MeasuredKind::Frame);
        let warm = if legacy && all_frames {
            None
        } else {
            Some(
                data.iter()
                    .map(|m| {
                        let fk = base.0.forward_kinematics_commanded(&m.commanded_legs);
                        if fk.converged { fk.pose } else { base.0.home }
                    })
                    .collect(),
            )
        };
        Self {
            data,
            method,
            layout,
            base_robot: base.0.clone(),
            base_frames: base.1.clone(),
            use_frames,
            weights: vec![Matrix6::identity(); data.len()],
            robust: vec![1.0; data.len()],
            warm,
            offsets,
            rows,
            fk,
            frame_rates: vec![Matrix3::identity(); layout.sessions.len()],
            tool_rate: Matrix3::identity(),
        }
    }

    fn model(&self, x: &DVector<f64>) -> (Robot, SessionFrames) {
        self.layout.apply(&self.base_robot, &self.base_frames, x)
    }

    fn frame<'f>(&self, frames: &'f SessionFrames, m: &Measurement) -> Option<&'f Pose> {
        if self.use_frames {
            frames.get(&m.session)
        } else {
            None
        }
    }

    /// The platform pose of row `j` (base frame) for `robot`.
    fn platform(&mut self, robot: &Robot, j: usize) -> Result<Pose, CalibError> {
        let m = &self.data[j];
        let legs = robot.geometric_from_commanded(&m.commanded_legs);
        // Started at the measured pose (or the last solution): within the calibration
        // error of the answer, on the same assembly mode as the model's home.
        let start = self.warm.as_ref().map_or(m.measured, |w| w[j]);
        let fk = robot.forward_kinematics_from(&legs, &start, &self.fk);
        if fk.converged {
            if let Some(w) = self.warm.as_mut() {
                w[j] = fk.pose;
            }
            Ok(fk.pose)
        } else {
            Err(CalibError::ForwardKinematics {
                pose: m.id.clone(),
                line: m.line,
                reason: fk.failure.unwrap_or(FkFailure::IterationLimit),
            })
        }
    }

    pub(crate) fn evaluate(
        &mut self,
        x: &DVector<f64>,
        jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), CalibError> {
        let (robot, frames) = self.model(x);
        self.frame_rates = (0..self.layout.sessions.len())
            .map(|s| {
                self.layout.frame_index(s).map_or(Matrix3::identity(), |k| {
                    left_jacobian(&Layout::rotation_offset(x, k))
                })
            })
            .collect();
        if let Some(k) = self
            .layout
            .tool_index()
            .filter(|_| self.layout.tool_len == 6)
        {
            self.tool_rate = left_jacobian(&Layout::rotation_offset(x, k));
        }
        let n = self.layout.len();
        let mut r = DVector::zeros(self.rows);
        let mut a = jacobian.then(|| DMatrix::zeros(self.rows, n));
        for j in 0..self.data.len() {
            let rows = match self.method {
                Method::FkLoop => self.fk_rows(&robot, &frames, j, jacobian)?,
                Method::IkResidual => self.ik_rows(&robot, &frames, j, jacobian),
            };
            let d = self.data[j].kind.rows();
            let off = self.offsets[j];
            let h = self.robust[j];
            for row in 0..d {
                r[off + row] = if h == 1.0 {
                    rows.r[row]
                } else {
                    rows.r[row] * h
                };
            }
            if let (Some(a), Some(block)) = (a.as_mut(), rows.a) {
                let mut view = a.view_mut((off, 0), (d, n));
                if h == 1.0 {
                    view.copy_from(&block.rows(0, d));
                } else {
                    view.copy_from(&(block.rows(0, d) * h));
                }
            }
        }
        Ok((r, a))
    }

    fn residual(&mut self, x: &DVector<f64>) -> Result<DVector<f64>, CalibError> {
        Ok(self.evaluate(x, false)?.0)
    }

    /// The fk-loop rows of pose `j`: measured − `meas_from_base · FK(legs) · tool`.
    fn fk_rows(
        &mut self,
        robot: &Robot,
        frames: &SessionFrames,
        j: usize,
        jacobian: bool,
    ) -> Result<PoseRows, CalibError> {
        let x_pose = self.platform(robot, j)?;
        let m = &self.data[j];
        let frame = self.frame(frames, m);
        let tool = robot.tool.as_ref();
        let predicted = target_pose(frame, &x_pose, tool);
        let w = self.weights[j];
        let r = w * pose_residual(&m.measured, &predicted);
        if !jacobian {
            return Ok(PoseRows { r, a: None });
        }
        let g = pose_sensitivity(robot, &x_pose)
            .ok_or(CalibError::SingularPose { pose: m.id.clone() })?;
        // Euler-angle derivatives → base-frame rotation derivatives, then onto the target
        // seen by the instrument; the residual is measured − model, hence the minus.
        let e = euler_to_rotation_rows(&x_pose);
        let wd = match target_from_platform_motion(frame, &x_pose, tool) {
            None => w * e,
            Some(t) => w * t * e,
        };
        let joints = -wd * g;
        let n = self.layout.len();
        let mut a = DMatrix::zeros(6, n);
        a.view_mut((0, 0), (6, PARAMETERS)).copy_from(&joints);
        self.leg_model_columns(robot, m, &mut a, |row, leg| joints[(row, leg)]);
        let rm = frame.map_or(Matrix3::identity(), |f| f.rotation());
        if let Some((s, fi)) = self.session_column(m) {
            // predicted = pm + Rm q: ∂/∂pm = I, ∂/∂ωm = −[Rm q]× J(ωm) (position),
            // J(ωm) (rotation), J the rotation vector's left Jacobian.
            let f = frame.copied().unwrap_or_default();
            let em = self.frame_rates[s];
            let lever = predicted.position - f.position;
            let mut d = Matrix6::zeros();
            d.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            d.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&(-lever.cross_matrix() * em));
            d.fixed_view_mut::<3, 3>(3, 3).copy_from(&em);
            a.view_mut((0, fi), (6, 6)).copy_from(&(-(w * d)));
        }
        if let Some(ti) = self.layout.tool_index() {
            let rr = rm * x_pose.rotation();
            let mut d = DMatrix::zeros(6, self.layout.tool_len);
            d.view_mut((0, 0), (3, 3)).copy_from(&rr);
            if self.layout.tool_len == 6 {
                d.view_mut((3, 3), (3, 3)).copy_from(&(rr * self.tool_rate));
            }
            let wm = DMatrix::from_column_slice(6, 6, w.as_slice());
            a.view_mut((0, ti), (6, self.layout.tool_len))
                .copy_from(&(-(wm * d)));
        }
        Ok(PoseRows { r, a: Some(a) })
    }

    /// The ik-residual rows of pose `j`: `l(c) − |p + R a_i − b_i|` at the platform pose
    /// the measured frame implies.
    fn ik_rows(
        &mut self,
        robot: &Robot,
        frames: &SessionFrames,
        j: usize,
        jacobian: bool,
    ) -> PoseRows {
        let m = &self.data[j];
        let frame = self.frame(frames, m);
        let tool = robot.tool.as_ref();
        let xb = platform_from_measured(frame, &m.measured, tool);
        let legs = robot.leg_vectors(&xb);
        let real = robot.geometric_from_commanded(&m.commanded_legs);
        let res = Vector6::from_fn(|i, _| real[i] - legs[i].norm());
        let w = self.weights[j];
        let r = w * res;
        if !jacobian {
            return PoseRows { r, a: None };
        }
        let rot = xb.rotation();
        let mut block = nalgebra::SMatrix::<f64, 6, PARAMETERS>::zeros();
        for i in 0..LEGS {
            let u = legs[i] / legs[i].norm();
            let ur = u.transpose() * rot;
            block[(i, leg_offset_index(i))] = 1.0;
            for k in 0..3 {
                block[(i, base_joint_index(i, k))] = u[k];
                block[(i, platform_joint_index(i, k))] = -ur[k];
            }
        }
        let n = self.layout.len();
        let mut a = DMatrix::zeros(6, n);
        let joints = w * block;
        a.view_mut((0, 0), (6, PARAMETERS)).copy_from(&joints);
        self.leg_model_columns(robot, m, &mut a, |row, leg| w[(row, leg)]);
        let fi = self.session_column(m);
        let ti = self.layout.tool_index();
        if fi.is_some() || ti.is_some() {
            // The residual moves with the platform pose as −J [δp; δω]; the frame and the
            // tool move the pose the measurement implies.
            let wj = -(w * robot.jacobian(&xb));
            let rx = rot;
            if let Some((s, fi)) = fi {
                let f = frame.copied().unwrap_or_default();
                let rmt = f.rotation().transpose();
                let em = self.frame_rates[s];
                let o = f.rotation() * xb.position;
                let mut d = Matrix6::zeros();
                d.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-rmt));
                d.fixed_view_mut::<3, 3>(0, 3)
                    .copy_from(&(rmt * o.cross_matrix() * em));
                d.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-rmt * em));
                a.view_mut((0, fi), (6, 6)).copy_from(&(wj * d));
            }
            if let Some(ti) = ti {
                let len = self.layout.tool_len;
                let mut d = nalgebra::SMatrix::<f64, 6, 6>::zeros();
                d.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-rx));
                if let Some(Tool::Frame(t)) = tool {
                    let et = self.tool_rate;
                    d.fixed_view_mut::<3, 3>(0, 3)
                        .copy_from(&(-rx * t.position.cross_matrix() * et));
                    d.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-rx * et));
                }
                let cols = wj * d;
                a.view_mut((0, ti), (6, len))
                    .copy_from(&cols.columns(0, len));
            }
        }
        PoseRows { r, a: Some(a) }
    }

    /// The scale and quadratic columns: leg `i`'s offset column times `c − r` and
    /// `(c − r)²` (MODEL.md, "Beyond the paper").
    fn leg_model_columns(
        &self,
        robot: &Robot,
        m: &Measurement,
        a: &mut DMatrix<f64>,
        offset_column: impl Fn(usize, usize) -> f64,
    ) {
        if !(self.layout.parts.scale || self.layout.parts.quadratic) {
            return;
        }
        let (u, u2) = robot.leg_model_derivatives(&m.commanded_legs);
        for leg in 0..LEGS {
            for row in 0..6 {
                let c = offset_column(row, leg);
                if let Some(k) = self.layout.scale_index(leg) {
                    a[(row, k)] = c * u[leg];
                }
                if let Some(k) = self.layout.quadratic_index(leg) {
                    a[(row, k)] = c * u2[leg];
                }
            }
        }
    }

    /// The layout's index of `m`'s session and the first column of its frame, when frames
    /// are fitted.
    fn session_column(&self, m: &Measurement) -> Option<(usize, usize)> {
        let s = self.layout.sessions.iter().position(|s| *s == m.session)?;
        Some((s, self.layout.frame_index(s)?))
    }

    /// Per-pose whitening at the model `x`, from the noise model (FORMATS.md: a priori).
    pub(crate) fn set_weights(
        &mut self,
        x: &DVector<f64>,
        options: &IdentifyOptions,
    ) -> Result<(), CalibError> {
        let (robot, frames) = self.model(x);
        let noise = options.noise;
        let leg_var = noise.leg_mm.powi(2);
        let cmm = cmm_covariance(&noise);
        let mut weights = Vec::with_capacity(self.data.len());
        for j in 0..self.data.len() {
            let m = &self.data[j];
            let singular = || CalibError::SingularPose { pose: m.id.clone() };
            let frame = self.frame(&frames, m);
            let tool = robot.tool.as_ref();
            let point = m.kind == MeasuredKind::Point;
            // Where the platform was: the measured frame itself in the paper's case.
            let at = if point {
                self.platform(&robot, j)?
            } else {
                platform_from_measured(frame, &m.measured, tool)
            };
            let w = match options.weighting {
                Weighting::Radius => {
                    let s = robot.platform_radius();
                    let mut w = Matrix6::identity() / noise.leg_mm;
                    if options.method == Method::FkLoop {
                        for k in 3..6 {
                            w[(k, k)] = if point { 0.0 } else { w[(k, k)] * s };
                        }
                    }
                    w
                }
                Weighting::Covariance => {
                    let jac = robot.jacobian(&at);
                    match options.method {
                        Method::FkLoop => {
                            let ji = jac.try_inverse().ok_or_else(singular)?;
                            let cov = match target_from_platform_motion(frame, &at, tool) {
                                None => ji * ji.transpose() * leg_var + cmm,
                                Some(t) => {
                                    t * (ji * ji.transpose() * leg_var) * t.transpose() + cmm
                                }
                            };
                            if point {
                                whitening_top3(&cov).ok_or_else(singular)?
                            } else {
                                whitening(cov).ok_or_else(singular)?
                            }
                        }
                        Method::IkResidual => {
                            let inst = match instrument_to_platform(frame, &m.measured, tool) {
                                None => cmm,
                                Some(g) => g * cmm * g.transpose(),
                            };
                            whitening(Matrix6::identity() * leg_var + jac * inst * jac.transpose())
                                .ok_or_else(singular)?
                        }
                    }
                }
            };
            weights.push(w);
        }
        self.weights = weights;
        Ok(())
    }

    /// `‖w‖ / √d` of each pose at the fit, with the a-priori weights (no robust factor).
    fn standardized(&self, fit: &LmFit) -> Vec<f64> {
        // The fit's own residual, its robust factor taken out: no forward kinematics again.
        self.data
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let d = m.kind.rows();
                let h = self.robust[j];
                let norm = fit.residual.rows(self.offsets[j], d).norm();
                let norm = if h == 1.0 { norm } else { norm / h };
                norm / (d as f64).sqrt()
            })
            .collect()
    }
}

/// How the instrument's noise on the measured target (instrument frame) moves the platform
/// pose it implies (base frame): `[Rmᵀ, Rmᵀ[k]×; 0, Rmᵀ]`, `k` the lever from the platform
/// origin to the target. `None` when it is the identity.
fn instrument_to_platform(
    frame: Option<&Pose>,
    measured: &Pose,
    tool: Option<&Tool>,
) -> Option<Matrix6<f64>> {
    if frame.is_none() && tool.is_none() {
        return None;
    }
    let rmt = frame.map_or(Matrix3::identity(), |f| f.rotation().transpose());
    let k = tool.map_or(Vector3::zeros(), |t| {
        measured.rotation() * t.rotation().transpose() * t.position()
    });
    let mut g = Matrix6::zeros();
    g.fixed_view_mut::<3, 3>(0, 0).copy_from(&rmt);
    g.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&(rmt * k.cross_matrix()));
    g.fixed_view_mut::<3, 3>(3, 3).copy_from(&rmt);
    Some(g)
}

/// The fewest poses that determine `free` parameters with `rows` residual rows each (and
/// never fewer than the paper's [`MIN_POSES`]).
pub fn poses_needed(free: usize, rows: usize) -> usize {
    free.div_ceil(rows).max(MIN_POSES)
}

/// Identifies `start`'s parameters from `data`, reporting `(iteration, cost)` to `progress`
/// after each accepted step; `progress` returning `false` cancels.
pub fn identify_with_progress(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<Identification, CalibError> {
    let kind = data.first().map_or(MeasuredKind::Frame, |m| m.kind);
    if let Some(m) = data.iter().find(|m| m.kind != kind) {
        return Err(CalibError::MixedKinds {
            pose: m.id.clone(),
            line: m.line,
        });
    }
    if kind == MeasuredKind::Point && options.method == Method::IkResidual {
        return Err(CalibError::PointsNeedFkLoop);
    }
    let parts = options.parts;
    let layout = Layout::for_data(parts, data);
    let basis = layout.gauge_free_basis(start);
    let free = basis.as_ref().map_or(layout.len(), |b| b.ncols());
    let rows_per_pose = kind.rows();
    let needed = poses_needed(free, rows_per_pose);
    if data.len() < needed {
        return Err(if parts.is_joints_only() && kind == MeasuredKind::Frame {
            CalibError::too_few(data.len())
        } else {
            CalibError::TooFewPoses {
                found: data.len(),
                needed,
                rows: rows_per_pose,
                parameters: free,
            }
        });
    }

    let mut start_robot = start.clone();
    if parts.tool && start_robot.tool.is_none() {
        start_robot.tool = Some(if kind == MeasuredKind::Point {
            Tool::Point(Vector3::zeros())
        } else {
            Tool::Frame(Pose::default())
        });
    }
    let mut start_frames = if parts.base_frame {
        first_frames(&start_robot, data)
    } else {
        SessionFrames::none()
    };
    let scale = layout.solver_scale(start);
    let threshold = options.max_relative_std * machine_size(start);

    // Register the instruments to the nominal joints first: the "before" of such a set-up,
    // and a start from which the joints' corrections are small.
    let registered = if parts.registers() {
        let (robot, frames) = register(
            data,
            &layout,
            (&start_robot, &start_frames),
            parts.base_frame,
            options,
        )?;
        start_robot = robot.clone();
        start_frames = frames.clone();
        Some(Registered { robot, frames })
    } else {
        None
    };

    let mut problem = Problem::new(
        data,
        options.method,
        &layout,
        (&start_robot, &start_frames),
        parts.base_frame,
        options.fk,
    );
    let x0 = layout.solver_vector(&start_robot, &start_frames);
    problem.set_weights(&x0, options)?;

    // Fit; judge what is determined on the noise the fit shows, and fit again from the start
    // when that changes the verdict (a combination fitted to noise is not kept).
    let mut noise_factor = 1.0;
    let mut offset = 0;
    let mut fit;
    let mut rounds = 0;
    let mut robust_weights = vec![1.0; data.len()];
    loop {
        fit = levenberg_marquardt(
            &mut problem,
            x0.clone(),
            basis.as_ref(),
            &scale,
            threshold,
            noise_factor,
            options,
            &mut |i, c| progress(offset + i, c),
        )?;
        offset += fit.iterations;
        if options.robust {
            // Re-weighted before the noise is judged: a gross pose is not noise the others
            // have, and must not make good directions look undetermined.
            for _ in 0..20 {
                let r = problem.standardized(&fit);
                let new: Vec<f64> = r
                    .iter()
                    .map(|&r| if r <= HUBER_K { 1.0 } else { HUBER_K / r })
                    .collect();
                let change = new
                    .iter()
                    .zip(&robust_weights)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                robust_weights = new;
                problem.robust = robust_weights.iter().map(|h| h.sqrt()).collect();
                let history = fit.cost_history.clone();
                let next = levenberg_marquardt(
                    &mut problem,
                    fit.x.clone(),
                    basis.as_ref(),
                    &scale,
                    threshold,
                    noise_factor,
                    options,
                    &mut |i, c| progress(offset + i, c),
                )?;
                offset += next.iterations;
                fit = LmFit {
                    cost_history: history
                        .into_iter()
                        .chain(next.cost_history.iter().copied().skip(1))
                        .collect(),
                    ..next
                };
                if change < 1e-3 {
                    break;
                }
            }
            // The noise the fit shows is that of the poses it kept whole.
            if let Some(vf) = inlier_variance_factor(&problem, &fit, &robust_weights) {
                fit.variance_factor = vf;
            }
        }
        rounds += 1;
        let factor = fit.variance_factor.max(1.0).sqrt();
        if rounds >= 3 || rank_of(&fit.dec.sigma, options.rcond, threshold, factor) == fit.rank {
            break;
        }
        noise_factor = factor;
    }

    let standardized = problem.standardized(&fit);
    let outliers = data
        .iter()
        .zip(&standardized)
        .zip(&robust_weights)
        .filter(|((_, r), _)| **r > OUTLIER_LIMIT)
        .map(|((m, r), w)| Outlier {
            id: m.id.clone(),
            weight: *w,
            standardized_residual: *r,
        })
        .collect();
    let (robot, frames) = problem.model(&fit.x);
    let mut id = report(
        robot,
        frames,
        &layout,
        &fit,
        basis.as_ref(),
        &scale,
        options,
    );
    id.iterations = offset;
    id.poses = data.len();
    id.registered = registered;
    id.standardized_residuals = standardized;
    id.robust_weights = robust_weights;
    id.outliers = outliers;
    id.gauge = layout.len() - free;
    Ok(id)
}

/// [`identify_with_progress`] without progress reports.
pub fn identify(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<Identification, CalibError> {
    identify_with_progress(start, data, options, &mut |_, _| true)
}

/// Fits only the frames of `data`'s sessions (and nothing else) to `robot`: how a set
/// measured in sessions the calibration did not see is compared with a model.
pub fn register_frames(
    robot: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
) -> Result<SessionFrames, CalibError> {
    let parts = ModelParts {
        base_frame: true,
        ..Default::default()
    };
    let layout = Layout::new(parts, crate::measurement::sessions(data), 0);
    let frames = first_frames(robot, data);
    let options = IdentifyOptions {
        method: Method::FkLoop,
        ..*options
    };
    Ok(register(data, &layout, (robot, &frames), true, &options)?.1)
}

/// Fits only the frame and tool columns of `layout`, the joints and legs held: the
/// registration of the instruments to a model.
fn register(
    data: &[Measurement],
    layout: &Layout,
    (robot, frames): (&Robot, &SessionFrames),
    use_frames: bool,
    options: &IdentifyOptions,
) -> Result<(Robot, SessionFrames), CalibError> {
    let mut problem = Problem::new(
        data,
        options.method,
        layout,
        (robot, frames),
        use_frames,
        options.fk,
    );
    let x0 = layout.solver_vector(robot, frames);
    problem.set_weights(&x0, options)?;
    let fit = levenberg_marquardt(
        &mut problem,
        x0,
        Some(&registration_basis(layout)),
        &layout.solver_scale(robot),
        options.max_relative_std * machine_size(robot),
        1.0,
        options,
        &mut |_, _| true,
    )?;
    Ok(problem.model(&fit.x))
}

/// Columns selecting the frame and tool parameters: the registration fit moves only them.
fn registration_basis(layout: &Layout) -> DMatrix<f64> {
    let cols: Vec<usize> = (PARAMETERS..layout.len())
        .filter(|&k| {
            matches!(
                layout.params()[k],
                super::setup::Param::Frame(..) | super::setup::Param::Tool(_)
            )
        })
        .collect();
    let mut b = DMatrix::zeros(layout.len(), cols.len());
    for (c, &k) in cols.iter().enumerate() {
        b[(k, c)] = 1.0;
    }
    b
}

/// A first guess of each session's frame: the rigid motion that best carries the nominal
/// model's targets onto the measured positions (identity when a session has too few).
fn first_frames(robot: &Robot, data: &[Measurement]) -> SessionFrames {
    let tool_position = robot.tool.map_or(Vector3::zeros(), |t| t.position());
    let mut frames = SessionFrames::identity_for(data);
    for (session, frame) in frames.frames.iter_mut() {
        let (model, measured): (Vec<_>, Vec<_>) = data
            .iter()
            .filter(|m| m.session == *session)
            .filter_map(|m| {
                let fk = robot.forward_kinematics_commanded(&m.commanded_legs);
                fk.converged.then(|| {
                    (
                        fk.pose.position + fk.pose.rotation() * tool_position,
                        m.measured.position,
                    )
                })
            })
            .unzip();
        if let Some(fit) = rigid_fit(&model, &measured) {
            *frame = fit;
        }
    }
    frames
}

/// SVD of the weighted Jacobian through its QR factor: `A = Q R`, `R = U Σ Vᵀ`.
struct Decomposition {
    /// `Uᵀ Qᵀ r`: the residual in the left singular basis.
    g: DVector<f64>,
    sigma: DVector<f64>,
    v: DMatrix<f64>,
}

fn decompose(a: DMatrix<f64>, r: &DVector<f64>) -> Result<Decomposition, CalibError> {
    let n = a.ncols();
    let qr = a.qr();
    let mut qtr = r.clone();
    qr.q_tr_mul(&mut qtr);
    let rmat = qr.r();
    // Only V is formed: with R = UΣVᵀ, Uᵀc = Σ⁻¹Vᵀ(Rᵀc), which saves a quarter of the SVD.
    let rtc = rmat.transpose() * qtr.rows(0, n);
    let svd = rmat.svd(false, true);
    let Some(vt) = svd.v_t else {
        return Err(CalibError::NonFinite);
    };
    // nalgebra's SVD is not sorted; order by decreasing singular value.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
    let sigma = DVector::from_fn(n, |k, _| svd.singular_values[order[k]]);
    let v = DMatrix::from_fn(n, n, |row, k| vt[(order[k], row)]);
    let g = DVector::from_fn(n, |k, _| {
        if sigma[k] > 0.0 {
            v.column(k).dot(&rtc) / sigma[k]
        } else {
            0.0
        }
    });
    if !(sigma.iter().all(|s| s.is_finite()) && g.iter().all(|x| x.is_finite())) {
        return Err(CalibError::NonFinite);
    }
    Ok(Decomposition { g, sigma, v })
}

/// Combinations determined: numerically nonzero, and predicted σ (`noise_factor / s` mm of
/// effect) within `threshold`.
fn rank_of(sigma: &DVector<f64>, rcond: f64, threshold: f64, noise_factor: f64) -> usize {
    let smax = sigma[0];
    sigma
        .iter()
        .take_while(|&&s| s > rcond * smax && noise_factor / s <= threshold)
        .count()
}

/// The outcome of one Levenberg–Marquardt run, in the solver's coordinates.
struct LmFit {
    x: DVector<f64>,
    /// The weighted residual at `x` (with the robust weights it was fitted with).
    residual: DVector<f64>,
    cost_history: Vec<f64>,
    iterations: usize,
    converged: bool,
    dec: Decomposition,
    rank: usize,
    /// A-posteriori variance factor `2·cost / (m − rank)` (of the inliers with `robust`).
    variance_factor: f64,
}

/// The variance factor of the poses a robust fit kept at full weight: `Σ ‖w r‖² / (m − rank)`
/// over them. `None` when they leave no degrees of freedom.
fn inlier_variance_factor(problem: &Problem<'_>, fit: &LmFit, weights: &[f64]) -> Option<f64> {
    let r = &fit.residual;
    let (mut sum, mut rows) = (0.0, 0usize);
    for (j, m) in problem.data.iter().enumerate() {
        if weights[j] == 1.0 {
            let d = m.kind.rows();
            sum += r.rows(problem.offsets[j], d).norm_squared();
            rows += d;
        }
    }
    (rows > fit.rank).then(|| sum / (rows - fit.rank) as f64)
}

/// `A D B`: the Jacobian in the solver's coordinates (scaled, gauge-free); `A` itself when
/// both are trivial, so that the paper's case is computed as it always was.
pub(crate) fn solver_jacobian(
    a: DMatrix<f64>,
    scale: &DVector<f64>,
    basis: Option<&DMatrix<f64>>,
) -> DMatrix<f64> {
    let mut a = a;
    if scale.iter().any(|s| *s != 1.0) {
        for (k, s) in scale.iter().enumerate() {
            if *s != 1.0 {
                a.column_mut(k).scale_mut(*s);
            }
        }
    }
    match basis {
        None => a,
        Some(b) => a * b,
    }
}

/// A step in the solver's coordinates as a step of the parameters: `D B δz`.
fn parameter_step(
    z: DVector<f64>,
    scale: &DVector<f64>,
    basis: Option<&DMatrix<f64>>,
) -> DVector<f64> {
    let mut step = match basis {
        None => z,
        Some(b) => b * z,
    };
    for (k, s) in scale.iter().enumerate() {
        if *s != 1.0 {
            step[k] *= *s;
        }
    }
    step
}

#[allow(clippy::too_many_arguments)]
fn levenberg_marquardt(
    problem: &mut Problem<'_>,
    x0: DVector<f64>,
    basis: Option<&DMatrix<f64>>,
    scale: &DVector<f64>,
    threshold: f64,
    noise_factor: f64,
    options: &IdentifyOptions,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<LmFit, CalibError> {
    let rows = problem.rows;
    let mut x = x0;
    let mut cost_history = Vec::new();
    let mut iterations = 0;
    let mut lambda = 0.0;
    loop {
        let (r, a) = problem.evaluate(&x, true)?;
        let a = a.ok_or(CalibError::NonFinite)?;
        let cost = 0.5 * r.norm_squared();
        if !cost.is_finite() {
            return Err(CalibError::NonFinite);
        }
        if cost_history.is_empty() {
            cost_history.push(cost);
        }
        let dec = decompose(solver_jacobian(a, scale, basis), &r)?;
        let rank = rank_of(&dec.sigma, options.rcond, threshold, noise_factor);
        let n = dec.sigma.len();
        let finish = |x, residual, cost: f64, cost_history, iterations, converged, dec| {
            let dof = rows.saturating_sub(rank);
            let variance_factor = if dof > 0 {
                2.0 * cost / dof as f64
            } else {
                1.0
            };
            Ok(LmFit {
                x,
                residual,
                cost_history,
                iterations,
                converged,
                dec,
                rank,
                variance_factor,
            })
        };
        if iterations >= options.max_iterations {
            return finish(x, r, cost, cost_history, iterations, false, dec);
        }

        // Try the Gauss–Newton step first; raise the damping only when it fails to descend.
        let smax2 = dec.sigma[0].powi(2);
        let mut accepted = None;
        for _attempt in 0..12 {
            let mut z = DVector::zeros(n);
            for k in 0..rank {
                let s = dec.sigma[k];
                let f = s / (s * s + lambda);
                z -= dec.v.column(k) * (f * dec.g[k]);
            }
            let step = parameter_step(z, scale, basis);
            let x_new = &x + &step;
            match problem.residual(&x_new) {
                Ok(r_new) => {
                    let c_new = 0.5 * r_new.norm_squared();
                    if c_new.is_finite() && c_new <= cost {
                        accepted = Some((x_new, r_new, c_new, step.amax()));
                        break;
                    }
                }
                // A trial model whose forward kinematics fails is a step too far.
                Err(CalibError::ForwardKinematics { .. }) => {}
                Err(e) => return Err(e),
            }
            lambda = if lambda == 0.0 {
                1e-6 * smax2
            } else {
                lambda * 10.0
            };
        }
        match accepted {
            Some((x_new, r_new, c_new, step_max)) => {
                iterations += 1;
                x = x_new;
                cost_history.push(c_new);
                lambda = if lambda < 1e-9 * smax2 {
                    0.0
                } else {
                    lambda / 10.0
                };
                if !progress(iterations, c_new) {
                    return Err(CalibError::Cancelled);
                }
                let decrease = cost - c_new;
                if decrease <= 1e-8 * cost + 1e-300 || step_max < 1e-10 {
                    // The step changed nothing that matters: the Jacobian at the new point
                    // equals this one to that precision, so report from this decomposition
                    // rather than factorising again.
                    return finish(x, r_new, c_new, cost_history, iterations, true, dec);
                }
            }
            None => {
                // No damping gives descent: the cost is at its minimum to rounding.
                return finish(x, r, cost, cost_history, iterations, true, dec);
            }
        }
    }
}

fn report(
    robot: Robot,
    frames: SessionFrames,
    layout: &Layout,
    fit: &LmFit,
    basis: Option<&DMatrix<f64>>,
    scale: &DVector<f64>,
    options: &IdentifyOptions,
) -> Identification {
    let dec = &fit.dec;
    let rank = fit.rank;
    let n = layout.len();
    let k = dec.sigma.len();
    let variance_factor = fit.variance_factor;
    // The solver moves a frame's or the tool's rotation by a rotation vector; the results
    // are Euler angles: δθ = E(θ)⁻¹ J(ω) δω for each.
    let mut to_euler: Vec<(usize, Matrix3<f64>)> = Vec::new();
    let mut euler_map = |k: usize, angles: &Vector3<f64>| {
        let j = left_jacobian(&Layout::rotation_offset(&fit.x, k));
        let e = angular_velocity_from_euler_rates(angles)
            .try_inverse()
            .unwrap_or_else(|| Matrix3::from_element(f64::INFINITY));
        to_euler.push((k + 3, e * j));
    };
    for (s, session) in layout.sessions.iter().enumerate() {
        if let (Some(k), Some(f)) = (layout.frame_index(s), frames.get(session)) {
            euler_map(k, &f.angles);
        }
    }
    if let (Some(k), Some(Tool::Frame(t))) = (
        layout.tool_index().filter(|_| layout.tool_len == 6),
        robot.tool.as_ref(),
    ) {
        euler_map(k, &t.angles);
    }
    // A right singular vector in the parameters' own coordinates: D B v.
    let direction = |c: usize| {
        let mut d = parameter_step(dec.v.column(c).into_owned(), scale, basis);
        for (k, m) in &to_euler {
            let w = m * Vector3::new(d[*k], d[k + 1], d[k + 2]);
            d.rows_mut(*k, 3).copy_from(&w);
        }
        d
    };
    let mut var = DVector::<f64>::zeros(n);
    for c in 0..rank {
        let s2 = dec.sigma[c].powi(2);
        let d = direction(c);
        for p in 0..n {
            var[p] += d[p].powi(2) / s2;
        }
    }
    let std_dev = var.map(|v: f64| (v * variance_factor).sqrt());
    let undetermined = (rank..k)
        .map(|c| {
            let s = dec.sigma[c];
            // Coefficients on the columns' common scale, so that a scale and a joint
            // compare.
            let v = match basis {
                None => dec.v.column(c).into_owned(),
                Some(b) => b * dec.v.column(c),
            };
            let mut terms: Vec<(String, f64)> = (0..n)
                .map(|p| (p, v[p]))
                .filter(|(_, c)| c.abs() >= 0.1)
                .map(|(p, c)| (layout.name(p), c))
                .collect();
            terms.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            // A singular vector's sign is arbitrary; make the leading term positive.
            if terms.first().is_some_and(|t| t.1 < 0.0) {
                for t in &mut terms {
                    t.1 = -t.1;
                }
            }
            Combination {
                singular_value: s,
                std_mm: if s > 0.0 { 1.0 / s } else { f64::INFINITY },
                terms,
            }
        })
        .collect();
    let smax = dec.sigma[0];
    let smin = dec.sigma[k - 1];
    Identification {
        method: options.method,
        weighting: options.weighting,
        layout: layout.clone(),
        robot,
        frames,
        registered: None,
        converged: fit.converged,
        iterations: fit.iterations,
        cost_history: fit.cost_history.clone(),
        poses: 0,
        singular_values: dec.sigma.iter().copied().collect(),
        condition_number: if smin > 0.0 {
            smax / smin
        } else {
            f64::INFINITY
        },
        rank,
        gauge: 0,
        std_dev,
        variance_factor,
        undetermined,
        standardized_residuals: vec![],
        robust_weights: vec![],
        outliers: vec![],
    }
}

/// How the pose residual `[Δp; Δω]` at `pose` (commanded legs fixed) moves with the 42
/// parameters, whitened by the pose's covariance under `noise`: the rows the fk-loop
/// identification stacks (Eq. 12 with the covariance weighting). `AᵀA` summed over poses is
/// the information matrix whose inverse is the parameters' covariance. `None` at a
/// singular pose.
pub fn whitened_sensitivity(
    robot: &Robot,
    pose: &Pose,
    noise: &NoiseModel,
) -> Option<crate::calib::error_model::ParameterMatrix> {
    let g = pose_sensitivity(robot, pose)?;
    let w = whitening(pose_covariance(robot, pose, noise)?)?;
    Some(w * euler_to_rotation_rows(pose) * g)
}

/// Maps `[δp; δθ]` (Euler angle changes) to `[δp; δω]` (base-frame rotation vector).
pub fn euler_to_rotation_rows(pose: &Pose) -> Matrix6<f64> {
    let mut d = Matrix6::identity();
    d.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&angular_velocity_from_euler_rates(&pose.angles));
    d
}

/// Rotation covariance is kept in the base frame; exposed for tests of the weighting.
pub fn pose_covariance(robot: &Robot, pose: &Pose, noise: &NoiseModel) -> Option<Matrix6<f64>> {
    let ji = robot.jacobian(pose).try_inverse()?;
    Some(ji * ji.transpose() * noise.leg_mm.powi(2) + cmm_covariance(noise))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::tracker::{ToolChoice, TrackerOptions, simulate_tracker_experiment};
    use proptest::prelude::*;

    /// Every column of the analytic Jacobian against central differences of the residual,
    /// at the true model of noise-free data (where the residual is zero, so Gauss–Newton's
    /// Jacobian is the residual's exact derivative) but reached through rotation vectors
    /// that are not zero, so their left Jacobians are tested too: each part, both methods
    /// where they apply, frames and points, one and two sessions.
    fn check_columns(kind: MeasuredKind, method: Method, sessions: usize, seed: u64) {
        let nominal = crate::sspm_robot();
        let options = TrackerOptions {
            sim: crate::sim::SimOptions::default().noise_free(),
            target: kind,
            sessions,
            tool: ToolChoice::Random,
            scale_error: 1e-3,
            quadratic_error: 1e-4,
            ..Default::default()
        };
        let exp = simulate_tracker_experiment(&nominal, options, seed, 12, 0).unwrap();
        let data = exp.calibration_measurements();
        let layout = Layout::new(
            ModelParts::ALL,
            crate::measurement::sessions(&data),
            kind.rows(),
        );
        let turn = Vector3::new(0.2, -0.1, 0.3);
        let turned = |p: &Pose| {
            Pose::from_position_rotation(
                p.position,
                &(nalgebra::Rotation3::new(turn).matrix() * p.rotation()),
            )
        };
        let mut robot = exp.simulator.truth.clone();
        if let Some(Tool::Frame(t)) = robot.tool {
            robot.tool = Some(Tool::Frame(turned(&t)));
        }
        let mut frames = exp.frames.clone();
        for (_, f) in frames.frames.iter_mut() {
            *f = turned(f);
        }
        let mut x = layout.solver_vector(&robot, &frames);
        let mut rotations: Vec<usize> = (0..layout.sessions.len())
            .filter_map(|s| layout.frame_index(s))
            .collect();
        rotations.extend(layout.tool_index().filter(|_| layout.tool_len == 6));
        for k in rotations {
            x.rows_mut(k + 3, 3).copy_from(&(-turn));
        }
        let mut problem = Problem::new(
            data.as_slice(),
            method,
            &layout,
            (&robot, &frames),
            true,
            FkOptions::default(),
        );
        problem
            .set_weights(&x, &IdentifyOptions::default())
            .unwrap();
        let r0 = problem.residual(&x).unwrap();
        assert!(
            r0.amax() < 1e-3, // whitened by micrometre noise: a nanometre
            "not at the truth: residual {:e}",
            r0.amax()
        );
        let (_, a) = problem.evaluate(&x, true).unwrap();
        let a = a.unwrap();
        let scale = layout.solver_scale(&robot);
        for k in 0..x.len() {
            // Steps of a micrometre of effect: forward kinematics converges to far less.
            let h = 1e-3 * scale[k];
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[k] += h;
            xm[k] -= h;
            let fd = (problem.residual(&xp).unwrap() - problem.residual(&xm).unwrap()) / (2.0 * h);
            let col = a.column(k);
            let err = (&fd - col).amax();
            let size = col.amax().max(fd.amax()).max(1e-12);
            assert!(
                err <= 1e-5 * size + 1e-9,
                "{kind:?} {method:?} {sessions} session(s): column {} off by {err:e} (size {size:e})",
                layout.name(k)
            );
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(6))]

        #[test]
        fn every_column_of_the_jacobian_is_its_finite_difference(seed in 1u64..1000, two in any::<bool>()) {
            let sessions = if two { 2 } else { 1 };
            check_columns(MeasuredKind::Point, Method::FkLoop, sessions, seed);
            check_columns(MeasuredKind::Frame, Method::FkLoop, sessions, seed);
            check_columns(MeasuredKind::Frame, Method::IkResidual, sessions, seed);
        }
    }
}
