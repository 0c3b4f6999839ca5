//! The solver: Levenberg–Marquardt on a rank-revealing SVD (ARCHITECTURE.md, "QR before
//! SVD", "Rank decisions"). The weighted Jacobian `A` is taken into the solver's
//! coordinates `A D B` (each column's effect scale `D`, the gauge-free basis `B`), reduced
//! by Householder QR and only its square factor decomposed, `R = U Σ Vᵀ`; a step is
//! `−Σ_k v_k σ_k/(σ_k² + λ) u_kᵀ Qᵀ r` over the determined combinations `k`, the others
//! left at their starting values (truncated SVD).

use nalgebra::{DMatrix, DVector};

use super::options::{CalibError, IdentifyOptions};
use super::problem::Problem;

/// SVD of the weighted Jacobian through its QR factor: `A = Q R`, `R = U Σ Vᵀ`.
pub(super) struct Decomposition {
    /// `Uᵀ Qᵀ r`: the residual in the left singular basis.
    pub(super) g: DVector<f64>,
    /// The singular values, largest first.
    pub(super) sigma: DVector<f64>,
    /// The right singular vectors, in `sigma`'s order.
    pub(super) v: DMatrix<f64>,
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
pub(super) struct LmFit {
    pub(super) x: DVector<f64>,
    /// The weighted residual at `x` (with the robust weights it was fitted with).
    pub(super) residual: DVector<f64>,
    /// Weighted cost `½‖W r‖²` at the start and after each accepted step.
    pub(super) cost_history: Vec<f64>,
    pub(super) iterations: usize,
    pub(super) converged: bool,
    /// The decomposition at `x` (or at the last step's start, when that step changed nothing
    /// that matters).
    pub(super) dec: Decomposition,
    pub(super) rank: usize,
    /// A-posteriori variance factor `2·cost / (m − rank)` (of the inliers with `robust`).
    pub(super) variance_factor: f64,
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

/// A Levenberg–Marquardt fit's settings, the same for every start it is run from: the
/// solver's coordinates and the rank rule.
pub(super) struct Solver<'a> {
    /// `B`: the directions the fit may move (the gauge-free basis, the registration's
    /// columns); `None`: every column.
    pub(super) basis: Option<&'a DMatrix<f64>>,
    /// `D`: each column's effect scale (`Layout::solver_scale`).
    pub(super) scale: &'a DVector<f64>,
    /// A combination whose predicted σ (mm of effect) exceeds this is undetermined.
    pub(super) threshold: f64,
    /// The predicted σ's factor: 1 for the a-priori noise, √variance factor once the fit
    /// has shown more noise than that.
    pub(super) noise_factor: f64,
    /// Most Levenberg–Marquardt steps.
    pub(super) max_iterations: usize,
    /// Singular values below `rcond · σ_max` are numerically zero.
    pub(super) rcond: f64,
}

impl<'a> Solver<'a> {
    /// The solver of `options` in the coordinates `D B`, judging on the a-priori noise.
    pub(super) fn new(
        basis: Option<&'a DMatrix<f64>>,
        scale: &'a DVector<f64>,
        threshold: f64,
        options: &IdentifyOptions,
    ) -> Self {
        Self {
            basis,
            scale,
            threshold,
            noise_factor: 1.0,
            max_iterations: options.max_iterations,
            rcond: options.rcond,
        }
    }

    /// The combinations determined among singular values `sigma` when the predicted σ are
    /// multiplied by `noise_factor`.
    pub(super) fn rank(&self, sigma: &DVector<f64>, noise_factor: f64) -> usize {
        rank_of(sigma, self.rcond, self.threshold, noise_factor)
    }

    /// A step in the solver's coordinates as a step of the parameters: `D B δz`.
    pub(super) fn parameter_step(&self, z: DVector<f64>) -> DVector<f64> {
        parameter_step(z, self.scale, self.basis)
    }

    /// Levenberg–Marquardt on `problem` from `x0`, reporting `(iteration, cost)` to
    /// `progress` after each accepted step (`false` cancels).
    pub(super) fn fit(
        &self,
        problem: &mut Problem<'_>,
        x0: DVector<f64>,
        progress: &mut dyn FnMut(usize, f64) -> bool,
    ) -> Result<LmFit, CalibError> {
        let (basis, scale) = (self.basis, self.scale);
        let rows = problem.rows();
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
            let rank = self.rank(&dec.sigma, self.noise_factor);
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
            if iterations >= self.max_iterations {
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
}
