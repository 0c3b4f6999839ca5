//! The one-standard-error rule (docs/FORMATS.md, "Model choice") on the candidates' scores:
//! a candidate's figures from its folds ([`Scores`]), its outcome ([`CandidateScore`]), the
//! lowest score and the fewest parameters within one standard error of it.

use crate::calib::identify::CalibError;
use crate::calib::setup::ModelParts;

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
}
