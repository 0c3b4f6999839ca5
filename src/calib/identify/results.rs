//! What an identification gives: the identified model and frames, the solver's figures
//! (singular values, rank, gauge, a-posteriori standard deviations and variance factor),
//! the combinations the data cannot determine, and the poses the noise model does not
//! explain; and how they are read off the solver's last decomposition.

use nalgebra::{DVector, Matrix3, Vector3};

use super::options::{IdentifyOptions, Method, Weighting};
use super::solver::{LmFit, Solver};
use crate::calib::setup::{Layout, SessionFrames, left_jacobian};
use crate::measurement::PoseId;
use crate::model::pose::angular_velocity_from_euler_rates;
use crate::model::{Robot, Tool};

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

/// A pose the noise model does not explain (docs/FORMATS.md, `outliers`).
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

/// Result of [`super::identify`].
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
    /// Poses whose standardized residual exceeds [`super::OUTLIER_LIMIT`].
    pub outliers: Vec<Outlier>,
}

/// The [`Identification`] of a fit: parameter standard deviations from the determined
/// singular directions (scaled by the variance factor), the undetermined ones named by their
/// largest terms. The caller fills in what only the whole run knows (poses, registration,
/// residuals, outliers, gauge).
pub(super) fn report(
    robot: Robot,
    frames: SessionFrames,
    layout: &Layout,
    fit: &LmFit,
    solver: &Solver<'_>,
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
        let mut d = solver.parameter_step(dec.v.column(c).into_owned());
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
            let v = match solver.basis {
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
