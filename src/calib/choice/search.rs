//! The search of `--model auto` ([`choose_model`]): every candidate fitted to all poses, then
//! in K folds, side by side on rayon's threads; the folds put together per candidate, the
//! robust fit's outliers left out of every score, and the one-standard-error rule applied.

use std::sync::atomic::{AtomicBool, Ordering};

use super::candidates::{candidates, parameters};
use super::model_choice::ModelChoice;
use super::rule::{CandidateScore, Scores, one_standard_error};
use super::tally::Tally;
use crate::calib::cross::{
    CrossValidation, HeldOut, assemble, check_folds, errors_after, hold_out,
};
use crate::calib::identify::{
    CalibError, Identification, IdentifyOptions, identify_with_progress, poses_needed,
};
use crate::calib::metrics::{PoseError, pose_errors};
use crate::calib::setup::{ModelParts, machine_size};
use crate::measurement::{Measurement, PoseId};
use crate::model::Robot;

/// A full fit and the errors it leaves on every pose.
type Full = (Identification, Vec<PoseError>);

/// A full fit, its errors and its cross-validation.
type Fitted = (Identification, Vec<PoseError>, CrossValidation);

fn full_fit(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    cancel: &AtomicBool,
) -> Result<Full, CalibError> {
    let mut going = |_: usize, _: f64| !cancel.load(Ordering::Relaxed);
    if !going(0, 0.0) {
        return Err(CalibError::Cancelled);
    }
    let id = identify_with_progress(start, data, options, &mut going)?;
    let (errors, _) = errors_after(&id, data, options, "the model choice")?;
    Ok((id, errors))
}

fn fold_fit(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    (folds, fold): (usize, usize),
    cancel: &AtomicBool,
) -> Result<HeldOut, CalibError> {
    let mut going = |_: usize, _: f64| !cancel.load(Ordering::Relaxed);
    if !going(0, 0.0) {
        return Err(CalibError::Cancelled);
    }
    hold_out(start, data, options, folds, fold, &mut going)
}

fn rms(errors: impl Iterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for e in errors {
        sum += e * e;
        n += 1;
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// Why a model without `base-frame` cannot fit `data` at all, when it cannot: the nominal
/// robot misses the measurements by more than the machine's size, and no joint or leg error
/// is that large, so the data are in an instrument's frame that only `base-frame` fits.
/// Such a fit would not fail quickly: it spends its iterations trying to bend the joints by
/// metres (most of the comparison's time on a tracker's data), to report the miss it started
/// with.
fn not_in_base_frame(start: &Robot, data: &[Measurement]) -> Option<CalibError> {
    let errors = pose_errors(start, data).ok()?;
    let rms_mm = rms(errors.iter().map(|e| e.position_mm))?;
    let size_mm = machine_size(start);
    (rms_mm > size_mm).then_some(CalibError::NotInBaseFrame { rms_mm, size_mm })
}

/// Chooses the model parts for identifying `start` from `data` (docs/FORMATS.md, "Model
/// choice"): every candidate of [`candidates`] fitted to all poses and cross-validated with
/// `folds` folds (`options.parts` and `options.folds` are not used; the rest of `options`,
/// `--robust` among it, is), the fits run side by side on rayon's threads.
/// `progress(done, total)` counts the fits and returns false to cancel. A candidate that
/// cannot be fitted, to all poses or to a fold, is reported so and left out of the rule (its
/// folds are not tried when the full fit already failed); only when none can be fitted is
/// the first one's error returned.
pub fn choose_model(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    folds: usize,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<ModelChoice, CalibError> {
    check_enough_to_choose(start, data, folds)?;
    let list = candidates(data);
    let per_candidate: Vec<IdentifyOptions> = list
        .iter()
        .map(|&parts| IdentifyOptions {
            parts,
            folds: Some(folds),
            ..*options
        })
        .collect();
    let mut tally = Tally {
        done: 0,
        total: list.len() * (folds + 1),
        progress,
        cancel: AtomicBool::new(false),
    };
    tally.skip(0);
    if tally.cancelled() {
        return Err(CalibError::Cancelled);
    }
    let fitted = fit_candidates(start, data, &list, &per_candidate, folds, &mut tally)?;

    let parameter_counts: Vec<usize> = list.iter().map(|&p| parameters(start, p, data)).collect();
    let excluded = if options.robust {
        robust_outliers(&fitted, &parameter_counts, data.len())
    } else {
        Vec::new()
    };
    let kept: Vec<bool> = data.iter().map(|m| !excluded.contains(&m.id)).collect();
    let candidates: Vec<CandidateScore> = list
        .iter()
        .zip(&fitted)
        .zip(&parameter_counts)
        .map(|((&parts, f), &parameters)| CandidateScore {
            parts,
            parameters,
            outcome: f
                .as_ref()
                .map_err(Clone::clone)
                .map(|(_, after, cv)| scores(after, cv, &kept, folds)),
        })
        .collect();
    let Some(chosen) = one_standard_error(&candidates) else {
        return Err(fitted
            .into_iter()
            .find_map(Result::err)
            .unwrap_or(CalibError::Cancelled));
    };
    let fit = fitted
        .into_iter()
        .nth(chosen)
        .and_then(Result::ok)
        .map(|(id, _, cv)| (id, cv));
    Ok(ModelChoice {
        folds,
        candidates,
        chosen,
        excluded,
        fit,
    })
}

/// Whether each fold's training set still has enough poses for the smallest candidate.
fn check_enough_to_choose(
    start: &Robot,
    data: &[Measurement],
    folds: usize,
) -> Result<(), CalibError> {
    check_folds(folds, data.len())?;
    let rows = data.first().map_or(6, |m| m.kind.rows());
    let needed = poses_needed(parameters(start, ModelParts::default(), data), rows);
    let train = data.len() - data.len().div_ceil(folds);
    if train < needed {
        return Err(CalibError::TooFewToChoose {
            folds,
            poses: data.len(),
            train,
            needed,
        });
    }
    Ok(())
}

/// Every candidate's full fit and its folds, or the first error of either; `Err` only when
/// the search was cancelled.
fn fit_candidates(
    start: &Robot,
    data: &[Measurement],
    list: &[ModelParts],
    per_candidate: &[IdentifyOptions],
    folds: usize,
    tally: &mut Tally<'_>,
) -> Result<Vec<Result<Fitted, CalibError>>, CalibError> {
    // The full fits first: a candidate that cannot be fitted to all poses is not fittable,
    // and its folds need not be tried.
    let far = not_in_base_frame(start, data);
    let mut fitted: Vec<Result<Full, CalibError>> = Vec::with_capacity(list.len());
    let mut tried = Vec::new();
    for (c, parts) in list.iter().enumerate() {
        match &far {
            Some(e) if !parts.base_frame => fitted.push(Err(e.clone())),
            _ => {
                fitted.push(Err(CalibError::Cancelled));
                tried.push(c);
            }
        }
    }
    tally.skip((list.len() - tried.len()) * (folds + 1));
    let full = tally.run(&tried, |&c, cancel| {
        full_fit(start, data, &per_candidate[c], cancel)
    });
    for (&c, r) in tried.iter().zip(full) {
        fitted[c] = r;
    }
    if tally.cancelled() {
        return Err(CalibError::Cancelled);
    }
    let jobs: Vec<(usize, usize)> = (0..list.len())
        .filter(|&c| fitted[c].is_ok())
        .flat_map(|c| (0..folds).map(move |f| (c, f)))
        .collect();
    tally.skip(tried.len() * folds - jobs.len());
    let held = tally.run(&jobs, |&(c, f), cancel| {
        fold_fit(start, data, &per_candidate[c], (folds, f), cancel)
    });
    if tally.cancelled() {
        return Err(CalibError::Cancelled);
    }

    // Per candidate: the full fit and its cross-validation, or the first error.
    let mut held = jobs.iter().map(|(c, _)| *c).zip(held).peekable();
    Ok(fitted
        .into_iter()
        .enumerate()
        .map(|(c, full)| {
            let mut parts = Vec::with_capacity(folds);
            let mut error = None;
            while let Some((_, r)) = held.next_if(|(k, _)| *k == c) {
                match r {
                    Ok(h) => parts.push(h),
                    Err(e) => {
                        error.get_or_insert(e);
                    }
                }
            }
            let (id, after) = full?;
            match error {
                Some(e) => Err(e),
                None => Ok((id, after, assemble(folds, data.len(), parts))),
            }
        })
        .collect())
}

/// With --robust, the poses that the richest candidate that could be fitted calls outliers
/// are left out of every candidate's figures: a candidate that explains less must not get to
/// drop the poses it explains badly. When most poses are outliers the noise model is wrong,
/// not the poses, and none is left out.
fn robust_outliers(
    fitted: &[Result<Fitted, CalibError>],
    parameter_counts: &[usize],
    poses: usize,
) -> Vec<PoseId> {
    fitted
        .iter()
        .zip(parameter_counts)
        .filter_map(|(f, n)| f.as_ref().ok().map(|f| (f, n)))
        .max_by_key(|(_, n)| **n)
        .map(|((id, _, _), _)| id.outliers.iter().map(|o| o.id.clone()).collect())
        .filter(|ids: &Vec<PoseId>| 2 * ids.len() <= poses)
        .unwrap_or_default()
}

/// A fitted candidate's figures over the `kept` poses: the full fit's rms and each fold's
/// held-out rms (pose `i` is in fold `i % folds`).
fn scores(after: &[PoseError], cv: &CrossValidation, kept: &[bool], folds: usize) -> Scores {
    let fit = rms(after
        .iter()
        .zip(kept)
        .filter(|(_, k)| **k)
        .map(|(e, _)| e.position_mm));
    let by_fold: Vec<f64> = (0..folds)
        .filter_map(|f| {
            rms(cv
                .errors
                .iter()
                .enumerate()
                .filter(|(i, _)| i % folds == f && kept[*i])
                .map(|(_, e)| e.position_mm))
        })
        .collect();
    Scores::from_folds(fit.unwrap_or(0.0), by_fold)
}
