//! The paper's set-up, a CMM in the base frame measuring the platform frame, planned on the
//! 42 parameters with fixed-size matrices: each candidate contributes the six whitened rows
//! `A_c` of the fk-loop identification (`calib::whitened_sensitivity`), 6 × 42. This is the
//! code plans were always made with, kept apart from the general one so that the paper's
//! plans stay what they were to the last digit.

use std::sync::atomic::AtomicBool;

use nalgebra::{DMatrix, SMatrix};
use rayon::prelude::*;

use super::design::{
    DesignQuality, Plan, PlanOptions, candidates, check_counts, too_few_candidates,
};
use super::exchange::{Design, Exchanged, exchange, ridge};
use crate::analysis::AnalysisError;
use crate::calib::PARAMETERS;
use crate::calib::error_model::{ParameterMatrix, pose_sensitivity};
use crate::calib::identify::{euler_to_rotation_rows, whitened_sensitivity};
use crate::calib::setup::Layout;
use crate::measurement::DEFAULT_SESSION;
use crate::model::{Pose, Robot};

type Information = SMatrix<f64, PARAMETERS, PARAMETERS>;

fn information(rows: &[&ParameterMatrix]) -> Information {
    let mut f = Information::zeros();
    for a in rows {
        f += a.transpose() * *a;
    }
    f
}

/// `log det` of a symmetric positive definite matrix; `-inf` when it is not.
fn log_det(f: &Information) -> f64 {
    match f.cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// What adding the rows `a` to a design with information `F` gains:
/// `log det(I + a F⁻¹ aᵀ)`. `u = L⁻ᵀ` for `F = L Lᵀ`, made once for all the candidates of
/// a slot, so that `B = L⁻¹ aᵀ` is sums down `u`'s columns (`L⁻¹` is lower triangular: row
/// `r` has `r + 1` terms) instead of a triangular solve per candidate (that solve was 70 %
/// of a plan's time). Column `k` of `a` (its six rows' entry for parameter `k`) is six
/// adjacent numbers, so row `r` of `B` is `Σₖ u[k, r] a[:, k]`, six sums side by side.
fn gain(u: &Information, a: &ParameterMatrix) -> f64 {
    let (u, a) = (u.as_slice(), a.as_slice());
    let mut b = SMatrix::<f64, 6, PARAMETERS>::zeros();
    for (r, mut br) in b.column_iter_mut().enumerate() {
        let mut s = [0.0; 6];
        let ur = &u[r * PARAMETERS..=r * PARAMETERS + r];
        for (&w, ak) in ur.iter().zip(a.chunks_exact(6)) {
            for (si, x) in s.iter_mut().zip(ak) {
                *si += w * x;
            }
        }
        br.copy_from_slice(&s);
    }
    // b is Bᵀ (6 × 42): I + Bᵀ B is I + b bᵀ.
    let g = nalgebra::Matrix6::identity() + b * b.transpose();
    match g.cholesky() {
        Some(c) => 2.0 * c.l().diagonal().iter().map(|d| d.ln()).sum::<f64>(),
        None => f64::NEG_INFINITY,
    }
}

/// The quality of the design `rows` (whitened), predicted on `check` poses of `robot`.
pub fn quality(robot: &Robot, rows: &[&ParameterMatrix], check: &[Pose]) -> DesignQuality {
    let f = information(rows);
    let mut stacked = DMatrix::zeros(6 * rows.len(), PARAMETERS);
    for (j, a) in rows.iter().enumerate() {
        stacked.view_mut((6 * j, 0), (6, PARAMETERS)).copy_from(*a);
    }
    let mut sv: Vec<f64> = stacked.singular_values().iter().copied().collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    let (smax, smin) = (
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
    );
    let cov = f.try_inverse();
    let std_dev = match &cov {
        Some(c) => (0..PARAMETERS).map(|k| c[(k, k)].max(0.0).sqrt()).collect(),
        None => vec![f64::INFINITY; PARAMETERS],
    };
    let (mut worst, mut ss, mut n) = (0.0f64, 0.0, 0usize);
    if let Some(c) = &cov {
        for p in check {
            let Some(g) = pose_sensitivity(robot, p) else {
                continue;
            };
            let a = euler_to_rotation_rows(p) * g;
            let pos = a.fixed_rows::<3>(0);
            let var = (pos * c * pos.transpose()).trace().max(0.0);
            worst = worst.max(var.sqrt());
            ss += var;
            n += 1;
        }
    }
    DesignQuality {
        log_det: log_det(&f),
        std_dev,
        parts_std_dev: Vec::new(),
        noise_amplification: if smax > 0.0 { smin * smin / smax } else { 0.0 },
        singular_values: sv,
        worst_position_mm: if cov.is_some() { worst } else { f64::INFINITY },
        rms_position_mm: if n > 0 {
            (ss / n as f64).sqrt()
        } else {
            f64::INFINITY
        },
    }
}

/// The paper's candidates for the exchange: each one's six whitened rows.
struct PaperRows<'a>(&'a [(Pose, ParameterMatrix)]);

impl Design for PaperRows<'_> {
    /// `L⁻ᵀ` of the other slots' information, made once for all the candidates ([`gain`]).
    type Slot = Information;

    fn candidates(&self) -> usize {
        self.0.len()
    }

    fn without(&self, design: &[usize], slot: usize) -> Option<Information> {
        let others: Vec<&ParameterMatrix> = design
            .iter()
            .enumerate()
            .filter(|(k, _)| *k != slot)
            .map(|(_, &i)| &self.0[i].1)
            .collect();
        let mut f = information(&others);
        ridge(&mut f);
        let chol = f.cholesky()?;
        let l_inv = chol.l().solve_lower_triangular(&Information::identity())?;
        Some(l_inv.transpose())
    }

    fn gain(&self, u: &Information, candidate: usize, _slot: usize) -> f64 {
        gain(u, &self.0[candidate].1)
    }

    fn log_det(&self, design: &[usize]) -> f64 {
        let chosen: Vec<&ParameterMatrix> = design.iter().map(|&i| &self.0[i].1).collect();
        log_det(&information(&chosen))
    }
}

/// Plans the paper's set-up (see the module's doc).
pub(super) fn plan_paper(
    robot: &Robot,
    options: &PlanOptions,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Plan, AnalysisError> {
    let n = options.poses;
    check_counts(options)?;
    if n.saturating_mul(6) < PARAMETERS {
        return Err(AnalysisError::Plan(format!(
            "{n} poses give {} equations for the {PARAMETERS} parameters: plan at least 7",
            n * 6
        )));
    }
    let poses = candidates(robot, &options.region, options.candidates, options.seed)?;
    let rows: Vec<(Pose, ParameterMatrix)> = poses
        .par_iter()
        .filter_map(|p| whitened_sensitivity(robot, p, &options.noise).map(|a| (*p, a)))
        .collect();
    if rows.len() < n {
        return Err(too_few_candidates(n, rows.len(), options));
    }
    let check = candidates(
        robot,
        &options.region,
        options.check_poses,
        options.seed.wrapping_add(0x5eed),
    )?;
    // The random design: the first n candidates, which are in random order.
    let random_rows: Vec<&ParameterMatrix> = (0..n).map(|i| &rows[i].1).collect();
    let random_quality = quality(robot, &random_rows, &check);
    let Exchanged {
        design,
        history,
        exchanges,
    } = exchange(
        &PaperRows(&rows),
        n,
        random_quality.log_det,
        options.max_sweeps,
        cancel,
        progress,
    )?;
    let chosen: Vec<&ParameterMatrix> = design.iter().map(|&i| &rows[i].1).collect();
    let quality = quality(robot, &chosen, &check);
    Ok(Plan {
        targets: design.iter().map(|&i| rows[i].0).collect(),
        quality,
        random_targets: (0..n).map(|i| rows[i].0).collect(),
        random_quality,
        history,
        exchanges,
        candidates: rows.len(),
        sessions: vec![DEFAULT_SESSION.to_string(); n],
        layout: Layout::joints_only(),
        gauge: 0,
        setup: options.setup,
        noise: options.noise,
    })
}
