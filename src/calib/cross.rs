//! Cross-validation (docs/FORMATS.md, `--cross-validate K`) and the evaluation of a set measured
//! in sessions the calibration did not see. K-fold by pose: the pose at row `i` (from 0, in
//! file order) is in fold `i mod K`, and each fold is predicted by the model identified
//! without it, so a user with no separate validation file still learns the real accuracy.

use super::identify::{
    CalibError, Identification, IdentifyOptions, identify_with_progress, register_frames,
};
use super::metrics::{ErrorSummary, PoseError, pose_errors_in, summarize};
use super::setup::SessionFrames;
use crate::measurement::{Measurement, sessions};
use crate::model::Robot;

/// The held-out predictions of a K-fold cross-validation.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossValidation {
    pub folds: usize,
    /// Each pose's error predicted by the model fitted without its fold, in file order.
    pub errors: Vec<PoseError>,
    /// What had to be done beyond the plain folds (frames refitted alone), for the report.
    pub notes: Vec<String>,
}

impl CrossValidation {
    pub fn summary(&self) -> ErrorSummary {
        summarize(&self.errors)
    }
}

/// Errors of `data` under an identified model: with each session's identified frame, and
/// for a session the identification did not see, a frame fitted alone to its poses (said in
/// the returned notes, naming `what`).
pub fn errors_under(
    robot: &Robot,
    frames: &SessionFrames,
    fits_frames: bool,
    data: &[Measurement],
    options: &IdentifyOptions,
    what: &str,
) -> Result<(Vec<PoseError>, Vec<String>), CalibError> {
    let mut frames = frames.clone();
    let mut notes = Vec::new();
    if fits_frames {
        let missing: Vec<String> = sessions(data)
            .into_iter()
            .filter(|s| frames.get(s).is_none())
            .collect();
        if !missing.is_empty() {
            let rows: Vec<Measurement> = data
                .iter()
                .filter(|m| missing.contains(&m.session))
                .cloned()
                .collect();
            let fitted = register_frames(robot, &rows, options)?;
            for s in &missing {
                notes.push(format!(
                    "{what}: session '{s}' was not in the calibration set, so its frame was fitted alone to its {} poses",
                    rows.iter().filter(|m| m.session == *s).count()
                ));
            }
            frames.frames.extend(fitted.frames);
        }
    }
    Ok((pose_errors_in(robot, &frames, data)?, notes))
}

/// The errors `id` leaves on `data`.
pub fn errors_after(
    id: &Identification,
    data: &[Measurement],
    options: &IdentifyOptions,
    what: &str,
) -> Result<(Vec<PoseError>, Vec<String>), CalibError> {
    errors_under(
        &id.robot,
        &id.frames,
        id.layout.parts.base_frame,
        data,
        options,
        what,
    )
}

/// K-fold cross-validation of identifying `start` from `data` with `options`;
/// `progress(fold, folds)` returns false to cancel.
pub fn cross_validate(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    folds: usize,
    progress: &mut dyn FnMut(usize, usize) -> bool,
) -> Result<CrossValidation, CalibError> {
    check_folds(folds, data.len())?;
    let mut held_out = Vec::with_capacity(folds);
    for fold in 0..folds {
        if !progress(fold, folds) {
            return Err(CalibError::Cancelled);
        }
        held_out.push(hold_out(start, data, options, folds, fold, &mut |_, _| {
            true
        })?);
    }
    Ok(assemble(folds, data.len(), held_out))
}

/// Refuses a fold count the data cannot be split into.
pub(crate) fn check_folds(folds: usize, poses: usize) -> Result<(), CalibError> {
    if folds < 2 || folds > poses {
        return Err(CalibError::Folds { folds, poses });
    }
    Ok(())
}

/// One fold's held-out predictions: the rows of the data in the fold (file order) and their
/// errors under the model identified without them.
#[derive(Debug, Clone)]
pub(crate) struct HeldOut {
    pub rows: Vec<usize>,
    pub errors: Vec<PoseError>,
    pub notes: Vec<String>,
}

/// Fold `fold` of `folds` (the rows `i` with `i mod folds == fold`), predicted by the model
/// identified from the other rows; `progress` as [`identify_with_progress`]'s. Each fold is
/// independent of the others, so that the model choice can run them side by side and still
/// get exactly what [`cross_validate`] gets.
pub(crate) fn hold_out(
    start: &Robot,
    data: &[Measurement],
    options: &IdentifyOptions,
    folds: usize,
    fold: usize,
    progress: &mut dyn FnMut(usize, f64) -> bool,
) -> Result<HeldOut, CalibError> {
    let (train, test): (Vec<_>, Vec<_>) = data
        .iter()
        .enumerate()
        .partition(|(i, _)| i % folds != fold);
    let train: Vec<Measurement> = train.into_iter().map(|(_, m)| m.clone()).collect();
    let rows: Vec<usize> = test.iter().map(|(i, _)| *i).collect();
    let test: Vec<Measurement> = test.into_iter().map(|(_, m)| m.clone()).collect();
    let id = identify_with_progress(start, &train, options, progress)?;
    let (errors, notes) = errors_after(&id, &test, options, &format!("fold {}", fold + 1))?;
    Ok(HeldOut {
        rows,
        errors,
        notes,
    })
}

/// The cross-validation of `poses` poses from its folds, in fold order.
pub(crate) fn assemble(folds: usize, poses: usize, held_out: Vec<HeldOut>) -> CrossValidation {
    let mut errors: Vec<Option<PoseError>> = vec![None; poses];
    let mut notes = Vec::new();
    for h in held_out {
        notes.extend(h.notes);
        for (i, e) in h.rows.into_iter().zip(h.errors) {
            errors[i] = Some(e);
        }
    }
    CrossValidation {
        folds,
        errors: errors.into_iter().flatten().collect(),
        notes,
    }
}
