//! The model choice of `--model auto` (docs/FORMATS.md, "Identification of real set-ups", **Model
//! choice**): which of the model's parts the data can use. A part the data do not need still
//! lowers the fitted error a little, so the fit itself cannot judge; poses the model did not
//! see can. Each candidate set of parts is cross-validated with the run's K folds, the
//! held-out position rms taken per fold, and the rule is the usual one-standard-error rule:
//! the candidate with the fewest parameters whose mean fold rms is within one standard error
//! of the lowest. The run then goes on with the chosen parts as if they had been given
//! ([`super::CalibrationRun::run_with_choice`]), and every front end shows the same table
//! ([`ModelChoice::table`]) and the same sentence ([`ModelChoice::sentence`]). Pure nalgebra
//! f64 and rayon; no I/O.
//!
//! The file is over 700 lines with its unit tests, which stay beside the private items they
//! check; the code itself is under.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use rayon::prelude::*;

use super::cross::{CrossValidation, HeldOut, assemble, check_folds, errors_after, hold_out};
use super::identify::{
    CalibError, Identification, IdentifyOptions, identify_with_progress, poses_needed,
};
use super::metrics::{PoseError, pose_errors};
use super::setup::{Layout, ModelParts, ModelPartsError, machine_size};
use crate::measurement::{DEFAULT_SESSION, MeasuredKind, Measurement, PoseId, sessions};
use crate::model::Robot;

/// The rule's name in the JSON (`"model_selection": {"rule": ...}`).
pub const RULE: &str = "cv-one-standard-error";

/// Folds of `--model auto` when `--cross-validate` does not say (docs/FORMATS.md).
pub const DEFAULT_FOLDS: usize = 5;

/// Why a `--model` value is neither parts nor `auto` ([`ModelRequest::parse`]): the parts'
/// own reason, with `auto` offered.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ModelRequestError {
    #[error("{0} (or auto, to choose them by cross-validation)")]
    Parts(ModelPartsError),
}

/// What `--model` asks for: the parts named, or `auto`, the choice made here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelRequest {
    Parts(ModelParts),
    Auto,
}

impl ModelRequest {
    /// `auto`, or what [`ModelParts::parse`] takes.
    pub fn parse(s: &str) -> Result<Self, ModelRequestError> {
        if s.trim() == "auto" {
            return Ok(ModelRequest::Auto);
        }
        ModelParts::parse(s)
            .map(ModelRequest::Parts)
            .map_err(ModelRequestError::Parts)
    }
}

/// The folds of `--model auto` for `poses` poses when none were asked for: the default, or
/// one pose a fold when there are fewer poses than that.
pub fn default_folds(poses: usize) -> usize {
    DEFAULT_FOLDS.min(poses)
}

/// The candidates for `data` (docs/FORMATS.md, "Model choice"): `joints` always, `scale`, and
/// `quadratic` only with `scale`; `base-frame` and `tool`, each alone and together, only
/// when the data are points or carry a session column (a session other than `default`, the
/// key of a file without the column). A CMM's frames are in the base frame already, with no
/// target to place: frames and a tool would only add gauge directions there.
pub fn candidates(data: &[Measurement]) -> Vec<ModelParts> {
    let points = data.first().is_some_and(|m| m.kind == MeasuredKind::Point);
    let instruments = points || sessions(data).iter().any(|s| s != DEFAULT_SESSION);
    let legs = [(false, false), (true, false), (true, true)];
    let setups: &[(bool, bool)] = if instruments {
        &[(false, false), (true, false), (false, true), (true, true)]
    } else {
        &[(false, false)]
    };
    setups
        .iter()
        .flat_map(|&(base_frame, tool)| {
            legs.iter().map(move |&(scale, quadratic)| ModelParts {
                scale,
                quadratic,
                base_frame,
                tool,
            })
        })
        .collect()
}

/// The parameters a candidate fits on `data`: the columns of its [`Layout`] less the gauge
/// directions its frames and tool fix, i.e. the count the solver works in (the `n` of
/// "rank r/n"). A frame or tool the joints could have absorbed thus costs nothing it does
/// not add.
pub fn parameters(start: &Robot, parts: ModelParts, data: &[Measurement]) -> usize {
    Layout::for_data(parts, data).free_len(start)
}

/// A candidate's figures (mm): the fit on every pose, and the held-out rms of each fold.
#[derive(Debug, Clone, PartialEq)]
pub struct Scores {
    /// rms position error of the full fit over the scored poses.
    pub fit_rms_position_mm: f64,
    /// Each fold's held-out position rms, fold by fold (a fold whose poses were all left
    /// out as outliers has none and is not here).
    pub fold_rms_position_mm: Vec<f64>,
    /// The score: the mean of the folds' rms.
    pub cv_rms_position_mm: f64,
    /// The sample standard deviation of the folds' rms over √K.
    pub cv_standard_error_mm: f64,
}

impl Scores {
    /// The score and its standard error from the folds' rms.
    pub fn from_folds(fit_rms_position_mm: f64, fold_rms_position_mm: Vec<f64>) -> Self {
        let k = fold_rms_position_mm.len() as f64;
        let mean = fold_rms_position_mm.iter().sum::<f64>() / k.max(1.0);
        let se = if fold_rms_position_mm.len() < 2 {
            0.0
        } else {
            let var = fold_rms_position_mm
                .iter()
                .map(|r| (r - mean).powi(2))
                .sum::<f64>()
                / (k - 1.0);
            (var / k).sqrt()
        };
        Self {
            fit_rms_position_mm,
            fold_rms_position_mm,
            cv_rms_position_mm: mean,
            cv_standard_error_mm: se,
        }
    }
}

/// One candidate: its parts, its parameter count and its scores, or why it could not be
/// fitted (on all the poses or on one fold's training set).
#[derive(Debug, Clone, PartialEq)]
pub struct CandidateScore {
    pub parts: ModelParts,
    pub parameters: usize,
    pub outcome: Result<Scores, CalibError>,
}

impl CandidateScore {
    pub fn scores(&self) -> Option<&Scores> {
        self.outcome.as_ref().ok()
    }

    /// The parts as `--model` takes them (`joints,scale`), so that a run can be repeated
    /// with the candidate named.
    pub fn name(&self) -> String {
        self.parts.names().join(",")
    }
}

/// The candidate with the lowest score (ties: the first), among those that could be fitted.
pub fn lowest(candidates: &[CandidateScore]) -> Option<usize> {
    candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.scores().map(|s| (i, s.cv_rms_position_mm)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// The one-standard-error rule (docs/FORMATS.md, "Model choice"): of the candidates whose score
/// is within one standard error (the lowest one's) of the lowest score, the one with the
/// fewest parameters; among as few parameters, the lower score; `None` when no candidate
/// could be fitted.
pub fn one_standard_error(candidates: &[CandidateScore]) -> Option<usize> {
    let best = candidates[lowest(candidates)?].scores()?;
    let limit = best.cv_rms_position_mm + best.cv_standard_error_mm;
    candidates
        .iter()
        .enumerate()
        .filter_map(|(i, c)| c.scores().map(|s| (i, c.parameters, s.cv_rms_position_mm)))
        .filter(|(_, _, score)| *score <= limit)
        .min_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)))
        .map(|(i, _, _)| i)
}

/// The result of [`choose_model`].
#[derive(Debug, Clone)]
pub struct ModelChoice {
    /// K, the folds every candidate was cross-validated with.
    pub folds: usize,
    /// Every candidate of [`candidates`], in its order.
    pub candidates: Vec<CandidateScore>,
    /// The index of the chosen candidate.
    pub chosen: usize,
    /// With `--robust`, the poses no score counts: those the richest candidate's robust fit
    /// lists as outliers (docs/FORMATS.md: "the rms is taken over the held-out poses that are
    /// not outliers").
    pub excluded: Vec<PoseId>,
    /// The chosen candidate's full fit and cross-validation, which the run goes on with
    /// instead of computing them again.
    pub(crate) fit: Option<(Identification, CrossValidation)>,
}

/// A table of the candidates for a front end to lay out: column heads with their units,
/// one row of cells per candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct ChoiceTable {
    pub head: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// The chosen candidate's row.
    pub chosen: usize,
}

impl ModelChoice {
    /// The chosen parts.
    pub fn parts(&self) -> ModelParts {
        self.candidates[self.chosen].parts
    }

    /// `base` for the run that goes on with the chosen parts and the choice's folds.
    pub fn options(&self, base: &IdentifyOptions) -> IdentifyOptions {
        IdentifyOptions {
            parts: self.parts(),
            folds: Some(self.folds),
            ..*base
        }
    }

    /// The candidate with the lowest score.
    pub fn lowest(&self) -> usize {
        lowest(&self.candidates).unwrap_or(self.chosen)
    }

    /// µm below 0.1 mm, mm above, from the lowest score: one unit for the whole table.
    fn unit(&self) -> (f64, usize, &'static str) {
        let best = self.candidates[self.lowest()]
            .scores()
            .map_or(0.0, |s| s.cv_rms_position_mm);
        if best < 0.1 {
            (1e3, 2, "µm")
        } else {
            (1.0, 3, "mm")
        }
    }

    /// The table's unit, for a front end that draws the same figures: (factor from mm, name).
    pub fn display_unit(&self) -> (f64, &'static str) {
        let (f, _, unit) = self.unit();
        (f, unit)
    }

    fn length(&self, mm: f64) -> String {
        let (f, d, _) = self.unit();
        format!("{:.d$}", mm * f)
    }

    /// The table of candidates (docs/FORMATS.md, "Model choice"): parts, parameters, fit rms,
    /// cross-validated rms ± its standard error, and a note (chosen, lowest, or why it could
    /// not be fitted).
    pub fn table(&self) -> ChoiceTable {
        let (_, _, unit) = self.unit();
        let lowest = self.lowest();
        let rows = self
            .candidates
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let (fit, cv, note) = match &c.outcome {
                    Ok(s) => (
                        self.length(s.fit_rms_position_mm),
                        format!(
                            "{} ± {}",
                            self.length(s.cv_rms_position_mm),
                            self.length(s.cv_standard_error_mm)
                        ),
                        match (i == self.chosen, i == lowest) {
                            (true, true) => "chosen (lowest)".to_string(),
                            (true, false) => "chosen".to_string(),
                            (false, true) => "lowest".to_string(),
                            (false, false) => String::new(),
                        },
                    ),
                    Err(e) => ("–".into(), "–".into(), format!("not fittable: {e}")),
                };
                vec![c.name(), c.parameters.to_string(), fit, cv, note]
            })
            .collect();
        ChoiceTable {
            head: vec![
                "model".into(),
                "parameters".into(),
                format!("fit rms ({unit})"),
                format!("cross-validated rms ± standard error ({unit})"),
                String::new(),
            ],
            rows,
            chosen: self.chosen,
        }
    }

    /// One sentence on the choice and why, with the figures and their unit.
    pub fn sentence(&self) -> String {
        let (_, _, unit) = self.unit();
        let chosen = &self.candidates[self.chosen];
        let lowest = &self.candidates[self.lowest()];
        let (Some(c), Some(b)) = (chosen.scores(), lowest.scores()) else {
            return format!(
                "Chose {} ({} parameters).",
                chosen.name(),
                chosen.parameters
            );
        };
        let head = format!(
            "Chose {} ({} parameters) by {}-fold cross-validation",
            chosen.name(),
            chosen.parameters,
            self.folds
        );
        if self.chosen != self.lowest() {
            let more = lowest.parameters - chosen.parameters;
            let extra: Vec<&str> = lowest
                .parts
                .names()
                .into_iter()
                .filter(|n| !chosen.parts.names().contains(n))
                .collect();
            let gain = if !extra.is_empty()
                && chosen
                    .parts
                    .names()
                    .iter()
                    .all(|n| lowest.parts.names().contains(n))
            {
                format!("adding {} gains nothing", extra.join(" and "))
            } else {
                format!(
                    "with {more} parameter{} more, {} gains nothing",
                    if more == 1 { "" } else { "s" },
                    lowest.name()
                )
            };
            return format!(
                "{head}: its cross-validated rms {} {unit} is within one standard error of the lowest, {} ({} ± {} {unit}); {gain} the folds can see.",
                self.length(c.cv_rms_position_mm),
                lowest.name(),
                self.length(b.cv_rms_position_mm),
                self.length(b.cv_standard_error_mm),
            );
        }
        // The chosen one is the lowest: say how far the best simpler candidate is from it.
        let simpler = self
            .candidates
            .iter()
            .filter(|o| o.parameters < chosen.parameters)
            .filter_map(|o| o.scores().map(|s| (o, s)))
            .min_by(|a, b| a.1.cv_rms_position_mm.total_cmp(&b.1.cv_rms_position_mm));
        match simpler {
            Some((o, s)) => format!(
                "{head}: it has the lowest cross-validated rms, {} ± {} {unit}, and no candidate with fewer parameters comes within one standard error of it (the best of them, {}, has {} {unit}).",
                self.length(c.cv_rms_position_mm),
                self.length(c.cv_standard_error_mm),
                o.name(),
                self.length(s.cv_rms_position_mm),
            ),
            None => format!(
                "{head}: it has the fewest parameters and the lowest cross-validated rms, {} ± {} {unit}; no other part lowers what the folds see.",
                self.length(c.cv_rms_position_mm),
                self.length(c.cv_standard_error_mm),
            ),
        }
    }

    /// The line a front end shows when the comparison behind a plain run
    /// ([`super::run::ModelCheck`]) chose other parts than the run's: that the held-out
    /// poses support them, and the [`Self::sentence`] on why.
    pub fn hint(&self) -> String {
        format!(
            "The held-out poses support other model parts. {}",
            self.sentence()
        )
    }

    /// The flag that identifies with the chosen parts, `--model joints,scale,quadratic`:
    /// what the command line prints to run next (the window ticks them instead).
    pub fn model_flag(&self) -> String {
        format!("--model {}", self.candidates[self.chosen].name())
    }

    /// The chosen candidate's full fit and cross-validation, once.
    pub(crate) fn take_fit(&mut self) -> Option<(Identification, CrossValidation)> {
        self.fit.take()
    }
}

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

/// Progress of the fits: how many of how many are done, and whether to stop.
struct Tally<'p> {
    done: usize,
    total: usize,
    progress: &'p mut dyn FnMut(usize, usize) -> bool,
    cancel: AtomicBool,
}

impl Tally<'_> {
    /// Counts `n` fits that need not run, and reports.
    fn skip(&mut self, n: usize) {
        self.done += n;
        if !self.cancelled() && !(self.progress)(self.done, self.total) {
            self.cancel.store(true, Ordering::Relaxed);
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// `work` of each of `jobs` on rayon's threads, in order, while this thread reports each
    /// as it ends: `progress` belongs to the caller's thread (a window's job, a terminal) and
    /// need not be Sync.
    fn run<J: Sync, T: Send>(
        &mut self,
        jobs: &[J],
        work: impl Fn(&J, &AtomicBool) -> T + Sync,
    ) -> Vec<T> {
        let (tx, rx) = mpsc::channel::<()>();
        let cancel = &self.cancel;
        std::thread::scope(|scope| {
            let work = &work;
            let worker = scope.spawn(move || {
                let tx = tx;
                jobs.par_iter()
                    .map(|j| {
                        let r = work(j, cancel);
                        // The receiver only goes away once every job has ended.
                        let _ = tx.send(());
                        r
                    })
                    .collect::<Vec<_>>()
            });
            while rx.recv().is_ok() {
                self.done += 1;
                if !cancel.load(Ordering::Relaxed) && !(self.progress)(self.done, self.total) {
                    cancel.store(true, Ordering::Relaxed);
                }
            }
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    }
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
    check_folds(folds, data.len())?;
    let list = candidates(data);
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
    let fitted: Vec<Result<Fitted, CalibError>> = fitted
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
        .collect();

    // With --robust, the poses that the richest candidate that could be fitted calls
    // outliers are left out of every candidate's figures: a candidate that explains less
    // must not get to drop the poses it explains badly. When most poses are outliers the
    // noise model is wrong, not the poses, and none is left out.
    let parameter_counts: Vec<usize> = list.iter().map(|&p| parameters(start, p, data)).collect();
    let excluded: Vec<PoseId> = if options.robust {
        fitted
            .iter()
            .zip(&parameter_counts)
            .filter_map(|(f, n)| f.as_ref().ok().map(|f| (f, n)))
            .max_by_key(|(_, n)| **n)
            .map(|((id, _, _), _)| id.outliers.iter().map(|o| o.id.clone()).collect())
            .filter(|ids: &Vec<PoseId>| 2 * ids.len() <= data.len())
            .unwrap_or_default()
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
            outcome: f.as_ref().map_err(Clone::clone).map(|(_, after, cv)| {
                let fit = rms(after
                    .iter()
                    .zip(&kept)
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
            }),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn candidate(parameters: usize, score: Option<(f64, f64)>) -> CandidateScore {
        CandidateScore {
            parts: ModelParts::default(),
            parameters,
            outcome: match score {
                Some((cv, se)) => Ok(Scores {
                    fit_rms_position_mm: cv * 0.9,
                    fold_rms_position_mm: vec![],
                    cv_rms_position_mm: cv,
                    cv_standard_error_mm: se,
                }),
                None => Err(CalibError::NonFinite),
            },
        }
    }

    #[test]
    fn the_fewest_parameters_within_one_standard_error_of_the_lowest() {
        let c = [
            candidate(42, Some((1.95, 0.08))),
            candidate(48, Some((1.01, 0.05))),
            candidate(54, Some((0.67, 0.03))),
            candidate(60, Some((0.66, 0.03))),
            candidate(66, Some((0.65, 0.03))),
        ];
        // Lowest 0.65 + 0.03 = 0.68: 54, 60 and 66 are within; 54 has the fewest.
        assert_eq!(lowest(&c), Some(4));
        assert_eq!(one_standard_error(&c), Some(2));
        // The limit is the lowest candidate's own standard error, not the others'.
        let c = [
            candidate(42, Some((0.70, 0.20))),
            candidate(54, Some((0.65, 0.01))),
        ];
        assert_eq!(one_standard_error(&c), Some(1));
        // Exactly at the limit counts as within.
        let c = [
            candidate(42, Some((0.75, 0.0))),
            candidate(54, Some((0.5, 0.25))),
        ];
        assert_eq!(one_standard_error(&c), Some(0));
    }

    #[test]
    fn a_tie_in_parameters_goes_to_the_lower_score() {
        // Lowest 0.55 + 0.10: every candidate is within; two have the fewest parameters.
        let c = [
            candidate(57, Some((0.55, 0.10))),
            candidate(45, Some((0.62, 0.05))),
            candidate(45, Some((0.60, 0.05))),
            candidate(54, Some((0.58, 0.05))),
        ];
        assert_eq!(one_standard_error(&c), Some(2));
        // A tie in score too: the first.
        let c = [
            candidate(45, Some((0.60, 0.05))),
            candidate(45, Some((0.60, 0.05))),
        ];
        assert_eq!(one_standard_error(&c), Some(0));
    }

    #[test]
    fn candidates_that_could_not_be_fitted_are_left_out() {
        let c = [
            candidate(42, None),
            candidate(48, Some((1.0, 0.1))),
            candidate(54, Some((0.95, 0.1))),
        ];
        assert_eq!(one_standard_error(&c), Some(1));
        assert_eq!(one_standard_error(&[candidate(42, None)]), None);
    }

    #[test]
    fn the_standard_error_is_the_sample_deviation_over_root_k() {
        let s = Scores::from_folds(0.4, vec![1.0, 2.0, 3.0, 4.0]);
        assert!((s.cv_rms_position_mm - 2.5).abs() < 1e-15);
        // Sample variance 5/3, over K = 4.
        assert!((s.cv_standard_error_mm - (5.0 / 3.0 / 4.0f64).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn frames_and_tool_are_candidates_only_for_instruments() {
        let nominal = crate::sspm_robot();
        let exp =
            crate::sim::simulate_experiment(&nominal, crate::sim::SimOptions::default(), 1, 13, 0)
                .unwrap();
        let mut data = exp.calibration_measurements();
        let c = candidates(&data);
        assert_eq!(c.len(), 3);
        assert!(c.iter().all(|p| !p.registers()));
        assert!(c.iter().all(|p| p.scale || !p.quadratic));
        assert_eq!(parameters(&nominal, c[2], &data), 54);
        data[0].session = "tracker at the door".into();
        let c = candidates(&data);
        assert_eq!(c.len(), 12);
        assert!(c.contains(&ModelParts::ALL));
        // Two sessions' frames (12) less the base joints' rigid motions (6).
        let frames = ModelParts {
            base_frame: true,
            ..Default::default()
        };
        assert_eq!(parameters(&nominal, frames, &data), 48);
    }

    #[test]
    fn auto_or_the_parts() {
        assert_eq!(ModelRequest::parse(" auto"), Ok(ModelRequest::Auto));
        assert_eq!(
            ModelRequest::parse("joints,tool"),
            Ok(ModelRequest::Parts(ModelParts {
                tool: true,
                ..Default::default()
            }))
        );
        let e = ModelRequest::parse("joints,auto").unwrap_err().to_string();
        assert!(e.contains("'auto'") && e.contains("or auto"), "{e}");
    }
}
