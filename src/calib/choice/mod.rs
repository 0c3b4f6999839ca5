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
//! One thing a file: what `--model` asks for ([`ModelRequest`], here), the [`candidates`](mod@candidates)
//! and their parameter counts, the [`rule`] (scores, the one-standard-error choice), the
//! [`search`] that fits them ([`choose_model`]), the `tally` of its parallel fits, and
//! the result with its table and sentence ([`model_choice`]). Every public item is
//! re-exported here, so `calib::choice::…` names all of them.

pub mod candidates;
pub mod model_choice;
pub mod rule;
pub mod search;
mod tally;

use super::setup::{ModelParts, ModelPartsError};

pub use candidates::{candidates, parameters};
pub use model_choice::{ChoiceTable, ModelChoice};
pub use rule::{CandidateScore, Scores, lowest, one_standard_error};
pub use search::choose_model;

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

#[cfg(test)]
mod tests {
    use super::*;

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
