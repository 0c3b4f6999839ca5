//! The run in sentences: how the fit went, its rank and conditioning, what the data could
//! not determine, the model and the held-out errors, the outliers, where the figures come
//! from, and the headline figures of the report. The summary (the command line, the window)
//! takes the short lines, the report its sentences; both are here, so a wording or a unit
//! changes in one place.

use super::run::Presentation;
use super::units::{ErrorScale, MM, Number, PLAIN};
use crate::calib::identify::HUBER_K;

/// Where a set of figures comes from: `calibrated on measurements.csv (13 poses)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Source<'a> {
    /// `calibrated on`, `validated on`, `robot:`.
    pub lead: &'static str,
    /// The file or other origin, as the run names it.
    pub source: &'a str,
    pub poses: Option<usize>,
}

impl Source<'_> {
    /// The sentence with `name` for the source: the whole of it, or a file name where the
    /// column is narrow.
    pub fn sentence(&self, name: &str) -> String {
        match self.poses {
            Some(n) => format!("{} {name} ({n} poses)", self.lead),
            None => format!("{} {name}", self.lead),
        }
    }
}

/// "13 calibration poses from measurements.csv.": the report's Data section, with or
/// without a run.
pub fn data_sentence(poses: usize, role: &str, source: &str) -> String {
    format!("{poses} {role} poses from {source}.")
}

/// The report's note on its units, under the title: the errors in `scale`'s units.
pub fn units_note(scale: &ErrorScale, model_section: bool) -> String {
    format!(
        "Units: {} and {} in tables and charts, {} and rad in the files{}.",
        scale.position.symbol,
        scale.angle.symbol,
        MM.symbol,
        if model_section {
            "; the Model section's parameters in ppm, ppm/mm, mm and degrees, as each column says"
        } else {
            ""
        }
    )
}

impl<'a> Presentation<'a> {
    /// "Identification: 13 poses, method fk-loop, covariance weighting, converged in 4
    /// iterations".
    pub fn identification_line(&self) -> String {
        let id = self.id();
        format!(
            "Identification: {} poses, method {}, {} weighting, {} in {} iterations",
            id.poses,
            id.method.name(),
            id.weighting.name(),
            if id.converged {
                "converged"
            } else {
                "NOT converged"
            },
            id.iterations
        )
    }

    /// "fk-loop · 13 poses · converged in 4 iterations · 2.1 ms": a status line.
    pub fn status_line(&self) -> String {
        let id = self.id();
        format!(
            "{} · {} poses · {} in {} iterations · {:.1} ms",
            id.method.name(),
            id.poses,
            if id.converged {
                "converged"
            } else {
                "not converged"
            },
            id.iterations,
            self.run.elapsed_ms
        )
    }

    /// "cost per iteration: 1.2e3 → 4.5e0".
    pub fn cost_line(&self) -> String {
        let costs: Vec<String> = self
            .id()
            .cost_history
            .iter()
            .map(|c| format!("{c:.4e}"))
            .collect();
        format!("cost per iteration: {}", costs.join(" → "))
    }

    /// Rank, conditioning, the singular values' range and the variance factor.
    pub fn rank_line(&self) -> String {
        let id = self.id();
        let sv = &id.singular_values;
        format!(
            "rank {}/{}, condition number {:.4e}, singular values {:.4e} … {:.4e}, variance factor {:.3}",
            id.rank,
            sv.len(),
            id.condition_number,
            sv.first().copied().unwrap_or(0.0),
            sv.last().copied().unwrap_or(0.0),
            id.variance_factor
        )
    }

    /// The report's note under its error table: method, convergence, rank, conditioning and
    /// variance factor.
    pub fn fit_note(&self) -> String {
        let id = self.id();
        format!(
            "{} method, {} in {} iterations; rank {}/{}, condition number {}, variance factor {:.3}.",
            id.method.name(),
            if id.converged {
                "converged"
            } else {
                "did not converge"
            },
            id.iterations,
            id.rank,
            id.singular_values.len(),
            if id.condition_number.is_finite() {
                format!("{:.3e}", id.condition_number)
            } else {
                "infinite".into()
            },
            id.variance_factor
        )
    }

    /// One line per combination the data cannot determine.
    pub fn undetermined_lines(&self) -> Vec<String> {
        self.id()
            .undetermined
            .iter()
            .map(|c| {
                format!(
                    "the data cannot determine {} (predicted σ {}); it is left at its nominal value",
                    c.describe(),
                    if c.std_mm.is_finite() {
                        format!("{:.3e} {}", c.std_mm, MM.symbol)
                    } else {
                        "infinite".into()
                    }
                )
            })
            .collect()
    }

    /// "model: joints, scale (robust: Huber weights, k = 2)", when the run is more than the
    /// paper's plain fit of the 42.
    pub fn model_line(&self) -> Option<String> {
        let parts = self.id().layout.parts;
        let robust = self.run.options.robust;
        (!parts.is_joints_only() || robust).then(|| {
            format!(
                "model: {}{}",
                self.model_names().join(", "),
                if robust {
                    format!(" (robust: Huber weights, k = {HUBER_K})")
                } else {
                    String::new()
                }
            )
        })
    }

    /// "cross-validation (4 folds): held-out poses 12.34 µm rms, 45.67 µm max position error".
    pub fn cross_validation_line(&self) -> Option<String> {
        let cv = self.run.cross_validation.as_ref()?;
        let s = cv.summary();
        Some(format!(
            "cross-validation ({} folds): held-out poses {} rms, {} max position error",
            cv.folds,
            self.error_scale().position(s.rms_position_mm).with_unit(),
            self.error_scale().position(s.max_position_mm).with_unit()
        ))
    }

    /// What the outliers say, in one line: with most poses beyond 3σ, that the noise model is
    /// too small and what it would take; else how many there are and what to do (the table
    /// of [`Self::outliers`] follows it). None without outliers.
    pub fn outliers_line(&self) -> Option<String> {
        let id = self.id();
        if id.outliers.is_empty() {
            return None;
        }
        Some(if self.noise_too_small() {
            format!(
                "{} of {} poses have residuals beyond 3 standard deviations of the noise model: the variance factor is {}, the residuals {}× what --cmm-noise, --angle-noise and --leg-clearance explain; is the instrument's noise nearer {}?",
                id.outliers.len(),
                id.poses,
                Number::new(id.variance_factor, PLAIN, 1).text(),
                Number::new(id.variance_factor.sqrt(), PLAIN, 1).text(),
                self.suggested_noise().with_unit()
            )
        } else {
            format!(
                "{} poses have residuals beyond 3 standard deviations of the noise model ({}):",
                id.outliers.len(),
                if self.run.options.robust {
                    "down-weighted"
                } else {
                    "use --robust to down-weight them, or re-measure them"
                }
            )
        })
    }

    /// The summary's line above the candidates of `--model auto`: the rule it chose by.
    pub fn choice_line(&self) -> Option<String> {
        let choice = self.run.model_choice.as_ref()?;
        Some(format!(
            "model choice (--model auto, {} folds): the fewest parameters within one standard error of the lowest cross-validated rms",
            choice.folds
        ))
    }

    /// [`Self::suggested_noise_mm`] as it is shown.
    pub fn suggested_noise(&self) -> Number {
        Number::new(self.suggested_noise_mm(), MM, 4)
    }

    /// The run's notes (a frame fitted alone, …), each once.
    pub fn notes(&self) -> Vec<&'a str> {
        let mut seen: Vec<&str> = Vec::new();
        for n in &self.run.notes {
            if !seen.contains(&n.as_str()) {
                seen.push(n);
            }
        }
        seen
    }

    /// Where the figures come from: the calibration set, the validation set, the robot.
    pub fn sources(&self) -> Vec<Source<'a>> {
        let run = self.run;
        let mut s = vec![Source {
            lead: "calibrated on",
            source: &run.calibration.source,
            poses: Some(run.calibration.before.len()),
        }];
        if let Some(v) = &run.validation {
            s.push(Source {
                lead: "validated on",
                source: &v.source,
                poses: Some(v.before.len()),
            });
        }
        s.push(Source {
            lead: "robot:",
            source: &run.robot_source,
            poses: None,
        });
        s
    }

    /// The sentence beside a validation set that calibration made worse.
    pub fn validation_warning(&self) -> Option<String> {
        self.run.validation_warning()
    }

    /// The report's headline figures: the worst position error before, after, on the
    /// validation set and held out.
    pub fn headline(&self) -> Vec<(&'static str, Number)> {
        let run = self.run;
        let scale = self.error_scale();
        let worst = |mm: f64| scale.position(mm);
        let mut cards = vec![
            (
                "worst position error before",
                worst(run.calibration.summary_before().max_position_mm),
            ),
            (
                "after calibration",
                worst(run.calibration.summary_after().max_position_mm),
            ),
        ];
        if let Some(v) = &run.validation {
            cards.push((
                "on the validation set",
                worst(v.summary_after().max_position_mm),
            ));
        }
        if let Some(cv) = &run.cross_validation {
            cards.push((
                "cross-validated (held out)",
                worst(cv.summary().max_position_mm),
            ));
        }
        cards
    }

    /// "The other 12 parameters (scale, quadratic) are in the Model section.", for a layout
    /// that puts the paper's 42 apart from the rest.
    pub fn other_parameters_note(&self) -> Option<String> {
        let layout = &self.id().layout;
        (layout.len() > crate::calib::PARAMETERS).then(|| {
            format!(
                "The other {} parameters ({}) are in the Model section.",
                layout.len() - crate::calib::PARAMETERS,
                layout.parts.names()[1..].join(", ")
            )
        })
    }
}
