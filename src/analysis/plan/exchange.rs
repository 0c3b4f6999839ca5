//! The Fedorov exchange both planners run, said once: each slot of the design in turn is
//! given to the candidate that adds most information to the other slots,
//! `log det(I + A_c F₋ᵢ⁻¹ A_cᵀ)`, sweep after sweep until no exchange helps (or the sweeps
//! run out). What a candidate's rows are and how its gain is computed stays with each
//! planner ([`Design`]): the paper's fixed-size rows with `L⁻ᵀ` made once a slot, or the
//! identification's rows of any set-up in the session of the slot.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{Dim, Matrix, StorageMut};
use rayon::prelude::*;

use crate::analysis::AnalysisError;

/// A planner's candidates as the exchange sees them.
pub(super) trait Design: Sync {
    /// What the gain of every candidate for one slot is computed from (the factor of the
    /// other slots' information), made once per slot.
    type Slot: Sync;

    /// The number of candidates, `0..candidates()`.
    fn candidates(&self) -> usize;

    /// The information of `design` without its slot `slot`, ready for [`Design::gain`];
    /// `None` when it cannot be factored, and the slot is left as it is.
    fn without(&self, design: &[usize], slot: usize) -> Option<Self::Slot>;

    /// `log det(I + A_c F₋ᵢ⁻¹ A_cᵀ)` of candidate `candidate` put in slot `slot`.
    fn gain(&self, without: &Self::Slot, candidate: usize, slot: usize) -> f64;

    /// `log det F` of the whole `design`.
    fn log_det(&self, design: &[usize]) -> f64;
}

/// The exchange's outcome: the design (candidate indices by slot), `log det F` after each
/// sweep (after the start's), and how many exchanges were made.
pub(super) struct Exchanged {
    pub design: Vec<usize>,
    pub history: Vec<f64>,
    pub exchanges: usize,
}

/// The exchange from the design `0..n` (the first `n` candidates, which are in random
/// order), whose `log det` is `start`. `progress(sweep, log_det)` after each sweep; `cancel`
/// stops it.
pub(super) fn exchange(
    d: &impl Design,
    n: usize,
    start: f64,
    max_sweeps: usize,
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, f64) + Sync),
) -> Result<Exchanged, AnalysisError> {
    let mut design: Vec<usize> = (0..n).collect();
    let mut history = vec![start];
    let mut exchanges = 0;
    for sweep in 0..max_sweeps {
        let mut changed = false;
        for slot in 0..n {
            if cancel.load(Ordering::Relaxed) {
                return Err(AnalysisError::Cancelled);
            }
            let Some(without) = d.without(&design, slot) else {
                continue;
            };
            let current = d.gain(&without, design[slot], slot);
            let (best, best_gain) = (0..d.candidates())
                .into_par_iter()
                .filter(|i| !design.contains(i))
                .map(|i| (i, d.gain(&without, i, slot)))
                .reduce(
                    || (usize::MAX, f64::NEG_INFINITY),
                    |a, b| {
                        if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                            b
                        } else {
                            a
                        }
                    },
                );
            if best != usize::MAX && best_gain > current + 1e-9 {
                design[slot] = best;
                exchanges += 1;
                changed = true;
            }
        }
        let ld = d.log_det(&design);
        history.push(ld);
        progress(sweep + 1, ld);
        if !changed {
            break;
        }
    }
    Ok(Exchanged {
        design,
        history,
        exchanges,
    })
}

/// Adds `1e-9` of the mean diagonal to the diagonal of `f`: keeps a design that is
/// rank-deficient without one of its poses factorable.
pub(super) fn ridge<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(f: &mut Matrix<f64, R, C, S>) {
    let n = f.nrows();
    // Summed as nalgebra's trace sums, so the paper's plans keep their last digit.
    let mut t = 0.0;
    for k in 0..n {
        t += f[(k, k)];
    }
    let t = t / n as f64;
    for k in 0..n {
        f[(k, k)] += 1e-9 * t.max(1e-300);
    }
}
