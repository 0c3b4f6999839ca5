//! The report's "Model" section, shown only when the run did more than the paper's plain
//! fit (so that the paper's reports stay as they were): the model choice, the parts fitted
//! and why each matters, the gauge, what "before" means, the noise model, robust weights,
//! cross-validation, the legs, frames and tool, the outliers, what the data could not
//! determine, and the run's notes. Every sentence and figure comes from `present`.

use std::fmt::Write as _;

use super::markup::{note, p, paragraph, table, text_table};
use super::page::Page;
use super::svg::esc;
use crate::present::Presentation;

/// The section's id (not in `SECTIONS`: not every page has it).
pub const MODEL_SECTION: &str = "model";

pub fn section(out: &mut String, page: &Page<'_>) {
    let Some(run) = page.beyond_the_paper() else {
        return;
    };
    let _ = write!(out, "<h2 id=\"{MODEL_SECTION}\">Model</h2>");
    model_choice(out, &run);
    p(out, &run.fitted_sentence());
    table(out, &run.parts(), &[2, 3]);
    if let Some(n) = run.not_fitted() {
        p(out, &n);
    }
    if let Some(g) = run.gauge() {
        p(out, &g.explanation());
    }
    if let Some(b) = run.registered_before() {
        p(out, b.paragraph);
    }
    p(out, &run.noise_paragraph());
    if let Some(r) = run.robust_paragraph() {
        p(out, &r);
    }
    if let Some(cv) = run.cross_validation_paragraph() {
        p(out, &cv);
    }
    if let Some(legs) = run.legs() {
        out.push_str("<h3>Legs: scale and nonlinearity</h3>");
        p(out, &legs.intro);
        table(out, &legs.table, &[]);
        if let Some(f) = &legs.flagged {
            paragraph(out, f);
        }
        if let Some(n) = legs.file_note {
            note(out, n);
        }
    }
    if let Some((intro, frames)) = run.frames() {
        out.push_str("<h3>Instrument frames and tool</h3>");
        p(out, &intro);
        table(out, &frames, &[]);
    }
    if let Some(o) = run.outlier_report() {
        out.push_str("<h3>Outliers</h3>");
        p(out, &o.intro);
        table(out, &o.table, &[]);
        if let Some(l) = &o.listed {
            note(out, l);
        }
        paragraph(out, &o.verdict);
    }
    let undetermined = run.undetermined_items();
    if !undetermined.is_empty() {
        out.push_str("<h3>Undetermined</h3><p>The data cannot determine these combinations of parameters (their predicted σ is large against the scale on which they matter); each is left at its nominal value.</p><ul>");
        for u in &undetermined {
            let _ = write!(out, "<li>{}</li>", esc(u));
        }
        out.push_str("</ul>");
    }
    let notes = run.notes();
    if !notes.is_empty() {
        out.push_str("<h3>Notes</h3><ul>");
        for n in notes {
            let _ = write!(out, "<li>{}</li>", esc(n));
        }
        out.push_str("</ul>");
    }
}

/// How `--model auto` chose the parts: the rule, the choice's sentence, and its table of
/// candidates with the chosen row highlighted.
fn model_choice(out: &mut String, run: &Presentation<'_>) {
    let (Some(choice), Some(rule)) = (&run.run.model_choice, run.choice_explanation()) else {
        return;
    };
    out.push_str("<h3>Model choice</h3>");
    p(out, &rule);
    let _ = write!(out, "<p><b>{}</b></p>", esc(&choice.sentence()));
    let t = choice.table();
    let rows: Vec<(bool, Vec<String>)> = t
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| (i == t.chosen, r.clone()))
        .collect();
    let last = t.head.len().saturating_sub(1);
    text_table(out, &t.head, &rows, &[0, last]);
}
