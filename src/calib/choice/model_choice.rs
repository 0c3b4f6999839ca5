//! The result of `--model auto` ([`ModelChoice`]): the candidates' scores and the one chosen,
//! and what every front end shows of it: the table ([`ChoiceTable`]), the sentence on why,
//! the hint beside a plain run and the flag to run next.

use super::rule::{CandidateScore, lowest};
use crate::calib::cross::CrossValidation;
use crate::calib::identify::{Identification, IdentifyOptions};
use crate::calib::setup::ModelParts;
use crate::measurement::PoseId;

/// The result of [`super::choose_model`].
#[derive(Debug, Clone)]
pub struct ModelChoice {
    /// K, the folds every candidate was cross-validated with.
    pub folds: usize,
    /// Every candidate of [`super::candidates()`], in its order.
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
    /// ([`crate::calib::run::ModelCheck`]) chose other parts than the run's: that the held-out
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
