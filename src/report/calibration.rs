//! The sections on the calibration: the headline figures, the robot, the data, the error
//! table, the per-pose charts, the identified parameters, the singular values and the cost.
//! Every figure and sentence of the run comes from `present`; these only lay them out.

use std::fmt::Write as _;

use super::markup::{self, colour, note, plain_table, table};
use super::page::Page;
use super::svg::{self, esc};
use crate::calib::summarize;
use crate::model::LEGS;
use crate::present::units::UM;
use crate::present::{Number, PoseFigure, data_sentence, error_table};

/// Bar charts of a per-pose figure, in its unit, on its logarithmic axis when it has one.
fn pose_chart(out: &mut String, f: &PoseFigure<'_>) {
    let series: Vec<(&str, &str, Vec<f64>)> = f
        .series
        .iter()
        .map(|s| (s.kind.name(), colour(s.kind), s.values(f.unit)))
        .collect();
    let log = f.log.then(|| f.log_floor());
    out.push_str(&svg::bars(
        f.title,
        &f.labels(),
        &series,
        f.unit.symbol,
        log,
    ));
}

fn card(out: &mut String, label: &str, n: &Number) {
    let _ = write!(
        out,
        "<div class=\"card\">{label}<div class=\"big\">{}</div></div>",
        n.with_unit()
    );
}

/// The headline figures: the worst position error before, after, on the validation set,
/// held out, and the repeatability.
pub fn headline(out: &mut String, page: &Page<'_>) {
    out.push_str("<div>");
    match page.run() {
        Some(run) => {
            for (label, n) in run.headline() {
                card(out, label, &n);
            }
        }
        None => card(
            out,
            "worst position error before",
            &page
                .error_scale()
                .position(summarize(page.before()).max_position_mm),
        ),
    }
    if let Some((_, r)) = &page.analyses.repeatability {
        let worst = r.iter().map(|r| r.rp_mm).fold(0.0, f64::max);
        card(out, "repeatability RP", &Number::new(worst, UM, 2));
    }
    out.push_str("</div>");
}

/// The robot: its name, file, stroke and home, and the joints and leg offsets.
pub fn robot(out: &mut String, page: &Page<'_>) {
    let r = page.robot;
    let _ = write!(
        out,
        "<h2 id=\"robot\">Robot</h2><p>'{}' from {}; stroke {}–{} mm (joint to joint), home z {:.3} mm.</p>",
        esc(&r.name),
        esc(page.robot_source()),
        r.leg_min,
        r.leg_max,
        r.home.position.z
    );
    let rows: Vec<Vec<String>> = (0..LEGS)
        .map(|i| {
            let b = r.base_joints[i];
            let a = r.platform_joints[i];
            vec![
                (i + 1).to_string(),
                format!("{:.4}, {:.4}, {:.4}", b.x, b.y, b.z),
                format!("{:.4}, {:.4}, {:.4}", a.x, a.y, a.z),
                format!("{:.4}", r.leg_offsets[i]),
            ]
        })
        .collect();
    plain_table(
        out,
        &[
            "leg",
            "base joint b (mm)",
            "platform joint a (mm)",
            "leg offset δl (mm)",
        ],
        &rows,
    );
}

/// Where the poses came from.
pub fn data(out: &mut String, page: &Page<'_>) {
    out.push_str("<h2 id=\"data\">Data</h2>");
    markup::p(
        out,
        &data_sentence(
            page.before().len(),
            "calibration",
            page.measurements_source(),
        ),
    );
    if let Some(v) = page.run().and_then(|r| r.run.validation.as_ref()) {
        markup::p(out, &data_sentence(v.before.len(), "validation", &v.source));
    }
}

/// The error table, and how the fit went.
pub fn errors(out: &mut String, page: &Page<'_>) {
    out.push_str("<h2 id=\"errors\">Errors before and after calibration</h2>");
    let Some(run) = page.run() else {
        let before = summarize(page.before());
        table(out, &error_table([("before".into(), None, before)]), &[]);
        return;
    };
    table(out, &run.errors(), &[]);
    note(out, &run.fit_note());
    if let (Some(_), Some(before)) = (page.beyond_the_paper(), run.registered_before()) {
        note(out, before.note);
    }
}

/// Position error per pose, on the calibration set and the validation set.
pub fn per_pose(out: &mut String, page: &Page<'_>) {
    out.push_str("<h2 id=\"per-pose\">Per pose</h2>");
    match page.run() {
        Some(run) => {
            pose_chart(out, &run.calibration_figure());
            if let Some(f) = run.validation_figure() {
                pose_chart(out, &f);
            }
        }
        None => pose_chart(out, &PoseFigure::before(page.before())),
    }
}

/// The paper's 42 as identified, nominal beside them.
pub fn parameters(out: &mut String, page: &Page<'_>) {
    let Some(run) = page.run() else { return };
    out.push_str("<h2 id=\"parameters\">Identified parameters</h2>");
    table(out, &run.parameters(), &[]);
    if page.beyond_the_paper().is_some()
        && let Some(n) = run.other_parameters_note()
    {
        note(out, &n);
    }
}

/// The singular values of the identification and its cost per iteration.
pub fn singular_values(out: &mut String, page: &Page<'_>) {
    let Some(run) = page.run() else { return };
    out.push_str("<h2 id=\"singular-values\">Singular values and cost</h2>");
    for c in [run.singular_values(), run.cost()] {
        out.push_str(&svg::line(c.title, &c.points, c.x_label, c.y_label, c.log));
    }
}
