//! The report's "Model" section (MODEL.md, "Beyond the paper"; FORMATS.md, "Identification
//! of real set-ups"): which parts were fitted and why each matters, the gauge, what "before"
//! means, the noise model the fit was weighted with, what the extra parameters came to in
//! the units people read them in (scale in %, quadratic in ppm/mm, frames and tool in mm
//! and degrees), the poses the noise model does not explain, what the data could not
//! determine, cross-validation, how `--model auto` chose the parts, and the run's notes. Shown only when the run did more than
//! the paper's plain fit, so that the paper's reports stay as they were.

use std::fmt::Write as _;

use super::{RunDetails, svg::esc, table, um};
use crate::calib::identify::{HUBER_K, OUTLIER_LIMIT};
use crate::calib::setup::{PART_NAMES, Param, Unit};
use crate::calib::{Identification, ModelChoice, PoseError, summarize};
use crate::model::{LEGS, Robot, Tool};

/// A leg scale this many standard deviations from its nominal value is flagged.
const SCALE_FLAG_SIGMAS: f64 = 3.0;

/// At most this many outliers are listed (worst first); when more poses than that are
/// outliers, the noise model rather than the poses is the finding.
const MAX_OUTLIER_ROWS: usize = 25;

/// Why each part matters, beside `PART_NAMES`'s sentence of what it is.
const WHY: [(&str, &str); 5] = [
    (
        "joints",
        "errors of the joint centres and leg offsets move the platform at every pose; they are what the kinematics is computed from",
    ),
    (
        "scale",
        "a conversion error grows with the travel from the reference length: small near mid stroke, largest at the ends of the stroke",
    ),
    (
        "quadratic",
        "a smooth nonlinearity (a lead error, a spool winding over itself) that a scale cannot follow, growing with the square of the travel",
    ),
    (
        "base-frame",
        "the instrument measures in its own frame; without it that frame's offset would be forced onto the joints and they would be wrong for any other set-up",
    ),
    (
        "tool",
        "the measured target is not the platform origin; without it the target's offset would be taken for joint errors",
    ),
];

/// Whether the run did anything the paper's plain fit does not: then the section is shown.
pub(super) fn shown(id: &Identification, run: &RunDetails<'_>) -> bool {
    !id.layout.parts.is_joints_only()
        || run.options.robust
        || run.cross_validation.is_some()
        || !id.outliers.is_empty()
        || !id.undetermined.is_empty()
        || !run.notes.is_empty()
}

/// Digits after the point so that a standard deviation shows two significant digits (the
/// usual way to state an uncertainty), the value to the same place.
fn decimals(sigma: f64) -> usize {
    if sigma.is_finite() && sigma > 0.0 {
        (1.0 - sigma.log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        4
    }
}

fn fixed(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "–".into()
    }
}

/// `n` significant digits without trailing zeros: the noise options as the user typed
/// them (0.3, 0.0006), and what is derived from them to a sensible precision.
fn sig(v: f64, n: i32) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let d = (n - 1 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let t = format!("{v:.d$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// `value ± σ` to the σ's precision.
fn with_sigma(v: f64, sigma: f64) -> String {
    let d = decimals(sigma);
    format!("{} ± {}", fixed(v, d), fixed(sigma, d))
}

/// A parameter's factor from the layout's units (mm, rad, ratio, 1/mm) to the page's.
fn shown_unit(u: Unit) -> f64 {
    match u {
        Unit::Mm => 1.0,
        Unit::Rad => 180.0 / std::f64::consts::PI,
        Unit::Ratio => 100.0,
        Unit::PerMm => 1e6,
    }
}

fn legs_list(legs: &[usize]) -> String {
    let names: Vec<String> = legs.iter().map(|i| (i + 1).to_string()).collect();
    names.join(", ")
}

/// The section. `after` is the calibration set's errors under the identified model (for
/// the outliers' errors), `points` whether the data are point measurements.
pub(super) fn section(
    s: &mut String,
    nominal: &Robot,
    id: &Identification,
    run: &RunDetails<'_>,
    after: Option<&[PoseError]>,
    points: bool,
) {
    let layout = &id.layout;
    let parts = layout.parts;
    s.push_str("<h2 id=\"model\">Model</h2>");
    if let Some(choice) = run.model_choice {
        model_choice(s, choice);
    }

    // What was fitted, and why each part is there.
    let fitted = parts.names();
    let count = |name: &str| -> usize {
        layout
            .params()
            .iter()
            .filter(|p| {
                matches!(
                    (name, p),
                    ("joints", Param::Joint(_))
                        | ("scale", Param::Scale(_))
                        | ("quadratic", Param::Quadratic(_))
                        | ("base-frame", Param::Frame(..))
                        | ("tool", Param::Tool(_))
                )
            })
            .count()
    };
    let _ = write!(
        s,
        "<p>Fitted by the {} method with {} weighting: {} ({} parameters{}).</p>",
        id.method.name(),
        id.weighting.name(),
        esc(&fitted.join(", ")),
        layout.len(),
        if id.gauge > 0 {
            format!(", {} directions of them fixed by the gauge", id.gauge)
        } else {
            String::new()
        }
    );
    let rows: Vec<(bool, Vec<String>)> = PART_NAMES
        .iter()
        .filter(|(name, _)| fitted.contains(name))
        .map(|(name, what)| {
            let why = WHY.iter().find(|(n, _)| n == name).map_or("", |(_, w)| *w);
            let extra = match *name {
                "base-frame" => format!(
                    " ({} session{})",
                    layout.sessions.len(),
                    if layout.sessions.len() == 1 { "" } else { "s" }
                ),
                "tool" if layout.tool_len == 3 => " (a point: x y z)".into(),
                "tool" => " (a frame: x y z α β γ)".into(),
                _ => String::new(),
            };
            let row = vec![
                name.to_string(),
                format!("{}{extra}", count(name)),
                what.to_string(),
                why.to_string(),
            ];
            (false, row)
        })
        .collect();
    styled_table(
        s,
        &["part", "parameters", "what it is", "why it matters"],
        &rows,
        &[2, 3],
    );
    let mut not_fitted = Vec::new();
    if !parts.scale && !parts.quadratic {
        not_fitted.push(if nominal.has_leg_nonlinearity() {
            "scale and quadratic (kept as the robot file gives them)"
        } else {
            "scale and quadratic (each leg is its command plus an offset, as in the paper)"
        });
    } else if !parts.scale {
        not_fitted.push("scale (kept as the robot file gives it)");
    } else if !parts.quadratic {
        not_fitted.push("quadratic (kept as the robot file gives it)");
    }
    if !parts.base_frame {
        not_fitted.push("base-frame (the instrument's frame is taken to be the base frame)");
    }
    if !parts.tool {
        not_fitted.push(if nominal.tool.is_some() {
            "tool (kept as the robot file gives it)"
        } else {
            "tool (the platform frame itself is what was measured)"
        });
    }
    if !not_fitted.is_empty() {
        let _ = write!(s, "<p>Not fitted: {}.</p>", esc(&not_fitted.join("; ")));
    }
    if id.gauge > 0 {
        let (joints, absorbers) = match (parts.base_frame, parts.tool) {
            (true, true) => ("base and platform joints", "session frames and the tool"),
            (true, false) => ("base joints", "session frames"),
            _ => ("platform joints", "tool"),
        };
        let _ = write!(
            s,
            "<p>Gauge: moving all the {joints} rigidly while the {absorbers} move the opposite way predicts the same measurements, so no data can fix those {} directions. They are kept at the nominal robot (the joint corrections are the smallest that explain the data), and they are not reported as undetermined: they are a choice of datum, not an error.</p>",
            id.gauge
        );
    }
    if id.registered.is_some() {
        s.push_str("<p>“Before” in the error table is the nominal joints and legs with only the instruments registered (the frames and the tool fitted to the nominal robot): the error left once the instrument is set up, before anything about the robot is calibrated.</p>");
    }

    // The noise model the rows were weighted with, and whether the residuals agree.
    let noise = &run.options.noise;
    let angle = if points {
        String::new()
    } else {
        format!(
            ", orientation σ {} mrad per axis",
            sig(noise.cmm_angle_rad * 1e3, 4)
        )
    };
    let _ = write!(
        s,
        "<p>Noise model (a priori; --cmm-noise, --angle-noise, --leg-clearance): instrument position σ {} mm per axis{angle}; leg clearance band {} mm (σ {} mm). The variance factor is {} (about 1 when the noise model is right; the residuals are {}× what it explains).</p>",
        sig(noise.cmm_position_mm, 4),
        sig(noise.leg_mm * 12f64.sqrt(), 4),
        sig(noise.leg_mm, 3),
        fixed(id.variance_factor, 3),
        fixed(id.variance_factor.sqrt(), 2),
    );
    if run.options.robust {
        let down = id.robust_weights.iter().filter(|w| **w < 1.0).count();
        let _ = write!(
            s,
            "<p>Robust fit: each pose weighted by Huber's rule (weight 1 up to a standardized residual of k = {HUBER_K}, k/r above), re-weighted until the weights settled; {down} of {} poses carry a weight below 1.</p>",
            id.poses
        );
    }
    if let Some(cv) = run.cross_validation {
        let held = cv.summary();
        let _ = write!(
            s,
            "<p>Cross-validation: {} folds by pose (the pose in row i, counted from 0, is in fold i mod {}); each fold is predicted by the model identified without it. Held out: {} µm rms, {} µm max position error.",
            cv.folds,
            cv.folds,
            um(held.rms_position_mm),
            um(held.max_position_mm)
        );
        if let Some(a) = after {
            let fitted_rms = summarize(a).rms_position_mm;
            if fitted_rms > 0.0 {
                let ratio = held.rms_position_mm / fitted_rms;
                if ratio > 1.5 {
                    let _ = write!(
                        s,
                        " That is {ratio:.1}× the fitted rms: the model follows the poses it was fitted to better than it predicts new ones (too many parameters for the data, or poses that do not repeat), so expect the held-out figure, not “after”."
                    );
                } else {
                    let _ = write!(
                        s,
                        " That is {ratio:.2}× the fitted rms: the model predicts poses it did not see about as well as those it was fitted to."
                    );
                }
            }
        }
        s.push_str("</p>");
    }

    legs_table(s, nominal, id);
    frames_table(s, nominal, id);
    outliers(s, id, run, after);
    if !id.undetermined.is_empty() {
        s.push_str("<h3>Undetermined</h3><p>The data cannot determine these combinations of parameters (their predicted σ is large against the scale on which they matter); each is left at its nominal value.</p><ul>");
        for c in &id.undetermined {
            let _ = write!(
                s,
                "<li>{} (predicted σ {})</li>",
                esc(&c.describe()),
                if c.std_mm.is_finite() {
                    format!("{} mm of effect", sig(c.std_mm, 3))
                } else {
                    "infinite".into()
                }
            );
        }
        s.push_str("</ul>");
    }
    if !run.notes.is_empty() {
        s.push_str("<h3>Notes</h3><ul>");
        // The run notes a frame fitted alone once per model it evaluates (before and
        // after); once is what the reader needs.
        let mut seen: Vec<&String> = Vec::new();
        for n in run.notes {
            if !seen.contains(&n) {
                seen.push(n);
                let _ = write!(s, "<li>{}</li>", esc(n));
            }
        }
        s.push_str("</ul>");
    }
}

/// How `--model auto` chose the parts: the library's sentence and table of candidates, the
/// chosen row highlighted, the figures and the reason for a candidate that could not be
/// fitted as the command line prints them.
fn model_choice(s: &mut String, choice: &ModelChoice) {
    let table = choice.table();
    let _ = write!(
        s,
        "<h3>Model choice</h3><p>The parts were chosen by --model auto: each candidate fitted to every pose and cross-validated in {} folds (the pose in row i, counted from 0, in fold i mod {}); its score is the mean of the folds' held-out position rms, its standard error their sample standard deviation over √{}; the candidate chosen is the one with the fewest parameters whose score is within one standard error of the lowest.{}</p><p><b>{}</b></p>",
        choice.folds,
        choice.folds,
        choice.folds,
        if choice.excluded.is_empty() {
            String::new()
        } else {
            format!(
                " Left out of every figure as outliers of the robust fit: pose{} {}.",
                if choice.excluded.len() == 1 { "" } else { "s" },
                esc(&choice
                    .excluded
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(", "))
            )
        },
        esc(&choice.sentence())
    );
    let head: Vec<&str> = table.head.iter().map(String::as_str).collect();
    let last = head.len().saturating_sub(1);
    let rows: Vec<(bool, Vec<String>)> = table
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| (i == table.chosen, r.clone()))
        .collect();
    styled_table(s, &head, &rows, &[0, last]);
}

/// Per leg: scale and quadratic term with σ, and the length error they make at the ends of
/// the stroke, which is where a user feels them.
fn legs_table(s: &mut String, nominal: &Robot, id: &Identification) {
    let layout = &id.layout;
    let (scale, quadratic) = (layout.parts.scale, layout.parts.quadratic);
    if !scale && !quadratic {
        return;
    }
    let reference = id.robot.leg_reference_lengths();
    let _ = write!(
        s,
        "<h3>Legs: scale and nonlinearity</h3><p>Real joint-to-joint length l = c + δl + s·(c − r) + q·(c − r)² for commanded c about the reference r (mid stroke unless the robot file sets leg_reference). Scale s in % (−1 %: the leg travels 1 mm less than commanded per 100 mm of commanded travel from r), quadratic q in ppm/mm; the last columns are s·(c − r) + q·(c − r)² at c = leg_min ({} mm) and leg_max ({} mm). Legs whose scale is more than {SCALE_FLAG_SIGMAS:.0}σ from nominal are highlighted.</p>",
        nominal.leg_min, nominal.leg_max
    );
    let mut head = vec!["leg", "reference r (mm)"];
    if scale {
        head.extend(["scale s (%)", "σ (%)", "|s − nominal| / σ"]);
    }
    if quadratic {
        head.extend(["quadratic q (ppm/mm)", "σ (ppm/mm)"]);
    }
    head.extend([
        "length error at leg_min (mm)",
        "length error at leg_max (mm)",
    ]);
    let mut flagged = Vec::new();
    let mut rows = Vec::new();
    for (i, r) in reference.iter().enumerate() {
        let mut row = vec![(i + 1).to_string(), format!("{r:.3}")];
        let mut flag = None;
        if let Some(k) = layout.scale_index(i) {
            let f = shown_unit(Unit::Ratio);
            let (v, sigma) = (id.robot.leg_scale[i] * f, id.std_dev[k] * f);
            let change = (id.robot.leg_scale[i] - nominal.leg_scale[i]) * f;
            let d = decimals(sigma);
            let ratio = if sigma > 0.0 {
                change.abs() / sigma
            } else {
                f64::NAN
            };
            flag = (ratio > SCALE_FLAG_SIGMAS).then_some(ratio);
            row.extend([fixed(v, d), fixed(sigma, d), fixed(ratio, 2)]);
        }
        if let Some(k) = layout.quadratic_index(i) {
            let f = shown_unit(Unit::PerMm);
            let (v, sigma) = (id.robot.leg_quadratic[i] * f, id.std_dev[k] * f);
            let d = decimals(sigma);
            row.extend([fixed(v, d), fixed(sigma, d)]);
        }
        for c in [nominal.leg_min, nominal.leg_max] {
            let t = c - r;
            let e = id.robot.leg_scale[i] * t + id.robot.leg_quadratic[i] * t * t;
            row.push(fixed(e, 4));
        }
        if let Some(ratio) = flag {
            flagged.push((i, ratio));
        }
        rows.push((flag.is_some(), row));
    }
    styled_table(s, &head, &rows, &[]);
    let change = |i: usize| (id.robot.leg_scale[i] - nominal.leg_scale[i]).abs();
    if let Some(&(worst, ratio)) = flagged
        .iter()
        .max_by(|a, b| change(a.0).total_cmp(&change(b.0)))
    {
        let legs: Vec<usize> = flagged.iter().map(|(i, _)| *i).collect();
        let t = nominal.leg_max - reference[worst];
        let _ = write!(
            s,
            "<p><b>Scale beyond {SCALE_FLAG_SIGMAS:.0}σ on leg{} {}</b>: the conversion from command to length differs from nominal by more than the data's uncertainty explains. The largest, leg {}'s {} % ({}σ), makes {} mm at leg_max: check the screw lead, encoder counts per mm or spool diameter its controller uses.</p>",
            if legs.len() == 1 { "" } else { "s" },
            legs_list(&legs),
            worst + 1,
            fixed(id.robot.leg_scale[worst] * 100.0, 2),
            fixed(ratio, 0),
            fixed(id.robot.leg_scale[worst] * t, 3)
        );
    }
    if (0..LEGS).any(|i| nominal.leg_scale[i] != 0.0 || nominal.leg_quadratic[i] != 0.0) {
        s.push_str("<p class=\"note\">The robot file already had leg_scale or leg_quadratic values; the table shows the identified totals, and “|s − nominal| / σ” the change from the file.</p>");
    }
}

/// Each session's frame and the tool, as `value ± σ` in mm and degrees.
fn frames_table(s: &mut String, nominal: &Robot, id: &Identification) {
    let layout = &id.layout;
    if !layout.parts.base_frame && !layout.parts.tool {
        return;
    }
    s.push_str("<h3>Instrument frames and tool</h3><p>Each session's frame is the pose of the base in the instrument's frame (meas_from_base); the tool is the measured target in the platform frame (platform_from_target); x y z α β γ as in the files, positions in mm and angles in degrees, each ± its σ.</p>");
    let mut rows = Vec::new();
    let cells = |start: usize, len: usize| -> Vec<String> {
        let f = layout.to_vector(&id.robot, &id.frames);
        (0..6)
            .map(|c| {
                if c < len {
                    let k = start + c;
                    let u = shown_unit(layout.unit(k));
                    with_sigma(f[k] * u, id.std_dev[k] * u)
                } else {
                    String::new()
                }
            })
            .collect()
    };
    for (n, session) in layout.sessions.iter().enumerate() {
        if let Some(k) = layout.frame_index(n) {
            let mut row = vec![format!("frame '{session}'")];
            row.extend(cells(k, 6));
            rows.push(row);
        }
    }
    if let Some(k) = layout.tool_index() {
        if let Some(t) = &nominal.tool {
            let v = t.to_vec();
            let mut row = vec!["tool, nominal (robot file)".to_string()];
            row.extend((0..6).map(|c| match v.get(c) {
                Some(x) if c < 3 => format!("{x:.4}"),
                Some(x) => format!("{:.4}", x.to_degrees()),
                None => String::new(),
            }));
            rows.push(row);
        }
        let mut row = vec![match id.robot.tool {
            Some(Tool::Point(_)) => "tool (a point), identified".to_string(),
            _ => "tool, identified".to_string(),
        }];
        row.extend(cells(k, layout.tool_len));
        rows.push(row);
    }
    table(
        s,
        &["", "x (mm)", "y (mm)", "z (mm)", "α (°)", "β (°)", "γ (°)"],
        &rows,
    );
}

/// The poses beyond the noise model, worst first, and what their number says.
fn outliers(
    s: &mut String,
    id: &Identification,
    run: &RunDetails<'_>,
    after: Option<&[PoseError]>,
) {
    if id.outliers.is_empty() {
        return;
    }
    let n = id.outliers.len();
    let _ = write!(
        s,
        "<h3>Outliers</h3><p>{n} of {} poses {} a standardized residual beyond {OUTLIER_LIMIT:.0} (‖w‖/√d: the residuals whitened by the a-priori noise model, d = 3 rows for a point, 6 for a frame){}.</p>",
        id.poses,
        if n == 1 { "has" } else { "have" },
        match (run.options.robust, n) {
            (true, 1) => "; the robust fit down-weighted it",
            (true, _) => "; the robust fit down-weighted them",
            (false, 1) => "; it was not down-weighted (--robust would)",
            (false, _) => "; they were not down-weighted (--robust would)",
        }
    );
    let mut list: Vec<_> = id.outliers.iter().collect();
    list.sort_by(|a, b| b.standardized_residual.total_cmp(&a.standardized_residual));
    let rows: Vec<Vec<String>> = list
        .iter()
        .take(MAX_OUTLIER_ROWS)
        .map(|o| {
            let error = after
                .and_then(|a| a.iter().find(|e| e.id == o.id))
                .map_or_else(String::new, |e| um(e.position_mm));
            vec![
                o.id.to_string(),
                format!("{:.2}", o.standardized_residual),
                format!("{:.3}", o.weight),
                error,
            ]
        })
        .collect();
    table(
        s,
        &[
            "pose",
            "standardized residual (σ)",
            "weight (0–1)",
            "position error after (µm)",
        ],
        &rows,
    );
    if n > MAX_OUTLIER_ROWS {
        let _ = write!(
            s,
            "<p class=\"note\">The {MAX_OUTLIER_ROWS} largest of {n} are listed.</p>"
        );
    }
    if 2 * n > id.poses || id.variance_factor > 9.0 {
        let _ = write!(
            s,
            "<p><b>The noise model is too small.</b> With {n} of {} poses outliers and a variance factor of {}, the poses are not bad: the instrument or the legs are noisier than assumed. Give their real noise (--cmm-noise, --angle-noise, --leg-clearance) rather than down-weighting or re-measuring; a large variance factor with most poses outliers means exactly that.</p>",
            id.poses,
            fixed(id.variance_factor, 1)
        );
    } else {
        let _ = write!(
            s,
            "<p>Most poses agree with the noise model, so {} the model cannot explain (an occluded marker, a loose reflector, a pose that slipped): re-measure {}{}.</p>",
            if n == 1 {
                "this is the pose"
            } else {
                "these few are the poses"
            },
            if n == 1 { "it" } else { "them" },
            if run.options.robust {
                ""
            } else {
                ", or down-weight with --robust"
            }
        );
    }
}

/// A table whose flagged rows are highlighted and whose `text` columns (sentences, not
/// numbers) are aligned left.
fn styled_table(out: &mut String, head: &[&str], rows: &[(bool, Vec<String>)], text: &[usize]) {
    out.push_str("<table><tr>");
    for h in head {
        let _ = write!(out, "<th>{}</th>", esc(h));
    }
    out.push_str("</tr>");
    for (flag, r) in rows {
        // Inline, so that pages without the section keep the stylesheet they had.
        out.push_str(if *flag {
            "<tr style=\"background:#fde2e1;font-weight:bold\">"
        } else {
            "<tr>"
        });
        for (k, c) in r.iter().enumerate() {
            if text.contains(&k) {
                let _ = write!(out, "<td style=\"text-align:left\">{}</td>", esc(c));
            } else {
                let _ = write!(out, "<td>{}</td>", esc(c));
            }
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>");
}
