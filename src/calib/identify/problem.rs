//! The measured data with its model: the residual rows of each pose and their Jacobian over
//! a [`Layout`]'s columns, whitened. Two formulations share them:
//! - **fk-loop** (the paper's, Fig. 3): forward kinematics of the current model from the
//!   recorded commanded legs, residual = measured − `meas_from_base · FK(legs) · tool`,
//!   Jacobian `−W E Q⁻¹M` (Eq. 12) and the frame's, tool's and legs' columns;
//! - **ik-residual**: `(l_cmd + δl_i) − |p + R a_i − b_i|` at the platform pose the measured
//!   frame implies (Eq. 1); no forward kinematics.

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector6};

use super::options::{CalibError, IdentifyOptions, Method};
use super::weights::{PoseWeighting, euler_to_rotation_rows};
use crate::calib::error_model::pose_sensitivity;
use crate::calib::params::{PARAMETERS, base_joint_index, leg_offset_index, platform_joint_index};
use crate::calib::setup::{
    Layout, SessionFrames, left_jacobian, platform_from_measured, target_from_platform_motion,
    target_pose,
};
use crate::measurement::{MeasuredKind, Measurement};
use crate::model::pose::rotation_vector_between;
use crate::model::{FkFailure, FkOptions, LEGS, Pose, Robot, Tool};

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

    /// The robot and frames of the parameter vector `x`.
    pub(super) fn model(&self, x: &DVector<f64>) -> (Robot, SessionFrames) {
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

    pub(super) fn residual(&mut self, x: &DVector<f64>) -> Result<DVector<f64>, CalibError> {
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
    /// `(c − r)²` (docs/MODEL.md, "Beyond the paper").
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

    /// Per-pose whitening at the model `x`, from the noise model (docs/FORMATS.md: a priori).
    pub(crate) fn set_weights(
        &mut self,
        x: &DVector<f64>,
        options: &IdentifyOptions,
    ) -> Result<(), CalibError> {
        let (robot, frames) = self.model(x);
        let weighting = PoseWeighting::new(options);
        let mut weights = Vec::with_capacity(self.data.len());
        for j in 0..self.data.len() {
            let m = &self.data[j];
            let frame = self.frame(&frames, m);
            let point = m.kind == MeasuredKind::Point;
            // Where the platform was: the measured frame itself in the paper's case.
            let at = if point {
                self.platform(&robot, j)?
            } else {
                platform_from_measured(frame, &m.measured, robot.tool.as_ref())
            };
            let w = weighting
                .pose(&robot, &at, frame, &m.measured, point)
                .ok_or_else(|| CalibError::SingularPose { pose: m.id.clone() })?;
            weights.push(w);
        }
        self.weights = weights;
        Ok(())
    }

    /// `‖w‖ / √d` of each pose at a fit whose weighted residual is `residual`, with the
    /// a-priori weights (no robust factor).
    pub(super) fn standardized(&self, residual: &DVector<f64>) -> Vec<f64> {
        // The fit's own residual, its robust factor taken out: no forward kinematics again.
        self.data
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let d = m.kind.rows();
                let h = self.robust[j];
                let norm = residual.rows(self.offsets[j], d).norm();
                let norm = if h == 1.0 { norm } else { norm / h };
                norm / (d as f64).sqrt()
            })
            .collect()
    }

    /// Residual rows in all.
    pub(super) fn rows(&self) -> usize {
        self.rows
    }

    /// The Huber weights of the poses (`--robust`): each pose's rows are multiplied by the
    /// weight's square root, so that its share of the cost is the weight times its own.
    pub(super) fn set_robust_weights(&mut self, weights: &[f64]) {
        self.robust = weights.iter().map(|h| h.sqrt()).collect();
    }

    /// The variance factor of the poses a robust fit kept at full weight: `Σ ‖w r‖² / (m − rank)`
    /// over them, `residual` the fit's. `None` when they leave no degrees of freedom.
    pub(super) fn inlier_variance_factor(
        &self,
        residual: &DVector<f64>,
        rank: usize,
        weights: &[f64],
    ) -> Option<f64> {
        let r = residual;
        let (mut sum, mut rows) = (0.0, 0usize);
        for (j, m) in self.data.iter().enumerate() {
            if weights[j] == 1.0 {
                let d = m.kind.rows();
                sum += r.rows(self.offsets[j], d).norm_squared();
                rows += d;
            }
        }
        (rows > rank).then(|| sum / (rows - rank) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calib::setup::ModelParts;
    use crate::sim::tracker::{ToolChoice, TrackerOptions, simulate_tracker_experiment};
    use nalgebra::Vector3;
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
