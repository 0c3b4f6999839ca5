//! The calibration report: one self-contained HTML page (inline CSS and SVG, no script, no
//! external file) with the robot, the data, the errors before and after calibration and on
//! the validation set, per-pose charts, the parameter table with standard deviations, and,
//! when given, repeatability, clearance (with a worst-case map) and a calibration plan;
//! with the run's details, the model beyond the paper's (`model`) and cross-validation.
//! Building the page is pure; `io::write_atomic` writes it.

mod model;
pub mod svg;

use std::fmt::Write as _;

use crate::analysis::clearance::{ClearanceAtPose, ClearanceMap, Slice};
use crate::analysis::plan::Plan;
use crate::analysis::repeatability::Repeatability;
use crate::calib::{
    CalibrationRun, CrossValidation, Identification, IdentifyOptions, ModelChoice, PARAMETERS,
    PoseError, params, summarize,
};
use crate::model::{LEGS, Robot};

use svg::esc;

/// Everything the report shows; the optional parts make optional sections.
pub struct ReportInput<'a> {
    pub title: String,
    pub robot: &'a Robot,
    pub robot_source: String,
    pub measurements_source: String,
    pub before: &'a [PoseError],
    pub identification: Option<&'a Identification>,
    pub after: Option<&'a [PoseError]>,
    pub validation_source: Option<String>,
    pub validation_before: Option<&'a [PoseError]>,
    pub validation_after: Option<&'a [PoseError]>,
    pub repeatability: Option<(String, &'a [Repeatability])>,
    pub clearance: Option<&'a ClearanceAtPose>,
    pub map: Option<&'a ClearanceMap>,
    pub plan: Option<&'a Plan>,
}

/// What the calibration run adds to its identification: the options it was made with (the
/// model's parts, `--robust`, the noise model), the held-out predictions and the notes.
/// Apart from [`ReportInput`] so that a caller without a run still builds the page.
#[derive(Debug, Clone, Copy)]
pub struct RunDetails<'a> {
    pub options: &'a IdentifyOptions,
    pub cross_validation: Option<&'a CrossValidation>,
    pub notes: &'a [String],
    /// How `--model auto` chose the parts, when it did.
    pub model_choice: Option<&'a ModelChoice>,
}

impl<'a> RunDetails<'a> {
    pub fn of(run: &'a CalibrationRun) -> Self {
        Self {
            options: &run.options,
            cross_validation: run.cross_validation.as_ref(),
            notes: &run.notes,
            model_choice: run.model_choice.as_ref(),
        }
    }
}

/// The id of the section on the model beyond the paper's, present only when the run did
/// more than the paper's plain fit (so not in [`SECTIONS`]).
pub const MODEL_SECTION: &str = "model";

/// Section ids, in order; a test checks each is present when its data is.
pub const SECTIONS: [&str; 9] = [
    "robot",
    "data",
    "errors",
    "per-pose",
    "parameters",
    "singular-values",
    "repeatability",
    "clearance",
    "plan",
];

const BEFORE: &str = "#e08c3c";
const AFTER: &str = "#3a9bd5";
const HELD_OUT: &str = "#8e6bbf";

const STYLE: &str = "body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:980px;margin:24px auto;padding:0 16px;color:#222}\
h1{font-size:24px;margin-bottom:4px}h2{font-size:19px;margin-top:32px;border-bottom:1px solid #ddd;padding-bottom:4px}\
table{border-collapse:collapse;margin:8px 0;font-size:13px}td,th{border:1px solid #ddd;padding:3px 8px;text-align:right}\
th{background:#f4f4f4}td:first-child,th:first-child{text-align:left}.note{color:#666;font-size:13px}\
.big{font-size:20px;font-weight:bold}.card{display:inline-block;border:1px solid #ddd;border-radius:6px;padding:8px 14px;margin:4px 8px 4px 0}\
svg{max-width:100%;height:auto;margin:6px 0}";

fn table(out: &mut String, head: &[&str], rows: &[Vec<String>]) {
    out.push_str("<table><tr>");
    for h in head {
        let _ = write!(out, "<th>{}</th>", esc(h));
    }
    out.push_str("</tr>");
    for r in rows {
        out.push_str("<tr>");
        for c in r {
            let _ = write!(out, "<td>{}</td>", esc(c));
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>");
}

fn um(mm: f64) -> String {
    format!("{:.2}", mm * 1e3)
}

fn mrad(rad: Option<f64>) -> String {
    rad.map(|r| format!("{:.4}", r * 1e3)).unwrap_or_default()
}

/// The report page, without a run's details.
pub fn html(input: &ReportInput<'_>) -> String {
    html_with_run(input, None)
}

/// The report page; with `run`, also the model beyond the paper's and cross-validation
/// when the run had them.
pub fn html_with_run(input: &ReportInput<'_>, run: Option<&RunDetails<'_>>) -> String {
    let cv = run.and_then(|r| r.cross_validation);
    let model_section = match (input.identification, run) {
        (Some(id), Some(run)) if model::shown(id, run) => Some((id, run)),
        _ => None,
    };
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>{STYLE}</style></head><body><h1>{t}</h1><p class=\"note\">Written by hexcal {v}. Units: µm and mrad in tables and charts, mm and rad in the files{m}.</p>",
        t = esc(&input.title),
        v = env!("CARGO_PKG_VERSION"),
        m = if model_section.is_some() {
            "; the Model section's parameters in %, ppm/mm, mm and degrees, as each column says"
        } else {
            ""
        }
    );

    // Headline numbers.
    let before = summarize(input.before);
    s.push_str("<div>");
    let _ = write!(
        s,
        "<div class=\"card\">worst position error before<div class=\"big\">{} µm</div></div>",
        um(before.max_position_mm)
    );
    if let Some(a) = input.after {
        let after = summarize(a);
        let _ = write!(
            s,
            "<div class=\"card\">after calibration<div class=\"big\">{} µm</div></div>",
            um(after.max_position_mm)
        );
    }
    if let Some(v) = input.validation_after {
        let _ = write!(
            s,
            "<div class=\"card\">on the validation set<div class=\"big\">{} µm</div></div>",
            um(summarize(v).max_position_mm)
        );
    }
    if let Some(cv) = cv {
        let _ = write!(
            s,
            "<div class=\"card\">cross-validated (held out)<div class=\"big\">{} µm</div></div>",
            um(cv.summary().max_position_mm)
        );
    }
    if let Some((_, r)) = &input.repeatability {
        let worst = r.iter().map(|r| r.rp_mm).fold(0.0, f64::max);
        let _ = write!(
            s,
            "<div class=\"card\">repeatability RP<div class=\"big\">{} µm</div></div>",
            um(worst)
        );
    }
    s.push_str("</div>");

    // Robot.
    let r = input.robot;
    let _ = write!(
        s,
        "<h2 id=\"robot\">Robot</h2><p>'{}' from {}; stroke {}–{} mm (joint to joint), home z {:.3} mm.</p>",
        esc(&r.name),
        esc(&input.robot_source),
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
    table(
        &mut s,
        &[
            "leg",
            "base joint b (mm)",
            "platform joint a (mm)",
            "leg offset δl (mm)",
        ],
        &rows,
    );

    // Data.
    let _ = write!(
        s,
        "<h2 id=\"data\">Data</h2><p>{} calibration poses from {}.</p>",
        input.before.len(),
        esc(&input.measurements_source)
    );
    if let (Some(src), Some(v)) = (&input.validation_source, input.validation_before) {
        let _ = write!(s, "<p>{} validation poses from {}.</p>", v.len(), esc(src));
    }

    // Errors.
    s.push_str("<h2 id=\"errors\">Errors before and after calibration</h2>");
    let mut rows = Vec::new();
    let mut row = |name: &str, e: &[PoseError]| {
        let m = summarize(e);
        rows.push(vec![
            name.to_string(),
            um(m.max_position_mm),
            um(m.rms_position_mm),
            mrad(m.max_angle_rad),
            mrad(m.rms_angle_rad),
        ]);
    };
    row("before", input.before);
    if let Some(a) = input.after {
        row("after", a);
    }
    if let Some(v) = input.validation_before {
        row("validation before", v);
    }
    if let Some(v) = input.validation_after {
        row("validation after", v);
    }
    let cv_label = cv.map(|cv| format!("cross-validated, held out ({} folds)", cv.folds));
    if let (Some(cv), Some(label)) = (cv, &cv_label) {
        row(label, &cv.errors);
    }
    table(
        &mut s,
        &[
            "",
            "max position (µm)",
            "rms position (µm)",
            "max angle (mrad)",
            "rms angle (mrad)",
        ],
        &rows,
    );
    if let Some(id) = input.identification {
        let _ = write!(
            s,
            "<p class=\"note\">{} method, {} in {} iterations; rank {}/{}, condition number {}, variance factor {:.3}.</p>",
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
        );
        if model_section.is_some() && id.registered.is_some() {
            s.push_str("<p class=\"note\">“Before” is the nominal robot with only the instruments registered (see Model).</p>");
        }
    }

    // Per-pose charts.
    s.push_str("<h2 id=\"per-pose\">Per pose</h2>");
    let labels: Vec<String> = input.before.iter().map(|e| e.id.to_string()).collect();
    let mut series = vec![(
        "before",
        BEFORE,
        input
            .before
            .iter()
            .map(|e| e.position_mm * 1e3)
            .collect::<Vec<_>>(),
    )];
    if let Some(a) = input.after {
        series.push((
            "after",
            AFTER,
            a.iter().map(|e| e.position_mm * 1e3).collect(),
        ));
    }
    if let Some(cv) = cv {
        series.push((
            "held out",
            HELD_OUT,
            cv.errors.iter().map(|e| e.position_mm * 1e3).collect(),
        ));
    }
    s.push_str(&svg::bars(
        "Position error per calibration pose",
        &labels,
        &series,
        "µm",
    ));
    if let (Some(vb), Some(va)) = (input.validation_before, input.validation_after) {
        let labels: Vec<String> = vb.iter().map(|e| e.id.to_string()).collect();
        s.push_str(&svg::bars(
            "Position error per validation pose",
            &labels,
            &[
                (
                    "before",
                    BEFORE,
                    vb.iter().map(|e| e.position_mm * 1e3).collect(),
                ),
                (
                    "after",
                    AFTER,
                    va.iter().map(|e| e.position_mm * 1e3).collect(),
                ),
            ],
            "µm",
        ));
    }

    if let Some((id, run)) = model_section {
        let points = input.before.iter().all(|e| e.angle_rad.is_none());
        model::section(&mut s, input.robot, id, run, input.after, points);
    }

    // Parameters.
    if let Some(id) = input.identification {
        s.push_str("<h2 id=\"parameters\">Identified parameters</h2>");
        let nominal = params::to_vector(input.robot);
        let identified = params::to_vector(&id.robot);
        let rows: Vec<Vec<String>> = (0..PARAMETERS)
            .map(|k| {
                vec![
                    params::parameter_name(k),
                    format!("{:.4}", nominal[k]),
                    format!("{:.4}", identified[k]),
                    format!("{:+.2}", (identified[k] - nominal[k]) * 1e3),
                    format!("{:.2}", id.std_dev[k] * 1e3),
                ]
            })
            .collect();
        table(
            &mut s,
            &[
                "parameter",
                "nominal (mm)",
                "identified (mm)",
                "change (µm)",
                "σ (µm)",
            ],
            &rows,
        );
        if model_section.is_some() && id.layout.len() > PARAMETERS {
            let _ = write!(
                s,
                "<p class=\"note\">The other {} parameters ({}) are in the Model section.</p>",
                id.layout.len() - PARAMETERS,
                id.layout.parts.names()[1..].join(", ")
            );
        }
        s.push_str("<h2 id=\"singular-values\">Singular values and cost</h2>");
        let sv: Vec<(f64, f64)> = id
            .singular_values
            .iter()
            .enumerate()
            .map(|(k, v)| ((k + 1) as f64, *v))
            .collect();
        s.push_str(&svg::line(
            "Singular values of the weighted identification Jacobian",
            &sv,
            "index",
            "singular value",
            true,
        ));
        let cost: Vec<(f64, f64)> = id
            .cost_history
            .iter()
            .enumerate()
            .map(|(k, c)| (k as f64, *c))
            .collect();
        s.push_str(&svg::line(
            "Cost per iteration",
            &cost,
            "iteration",
            "cost",
            true,
        ));
    }

    // Repeatability.
    if let Some((src, results)) = &input.repeatability {
        let _ = write!(
            s,
            "<h2 id=\"repeatability\">Repeatability (ISO 9283)</h2><p>{} poses from {}; RP = l̄ + 3·S_l, per axis 3 × the sample standard deviation.</p>",
            results.len(),
            esc(src)
        );
        let rows: Vec<Vec<String>> = results
            .iter()
            .map(|r| {
                vec![
                    r.pose
                        .as_ref()
                        .map_or_else(|| "–".into(), |p| p.to_string()),
                    r.n.to_string(),
                    format!("{:.3}", r.rp_mm * 1e3),
                    format!("{:.3}", r.axis_mm[0] * 1e3),
                    format!("{:.3}", r.axis_mm[1] * 1e3),
                    format!("{:.3}", r.axis_mm[2] * 1e3),
                    format!(
                        "{:.4}, {:.4}, {:.4}",
                        r.barycentre.x, r.barycentre.y, r.barycentre.z
                    ),
                ]
            })
            .collect();
        table(
            &mut s,
            &[
                "pose",
                "n",
                "RP (µm)",
                "3σ x (µm)",
                "3σ y (µm)",
                "3σ z (µm)",
                "barycentre (mm)",
            ],
            &rows,
        );
        if let Some(first) = results.first() {
            let axis = |k: usize| {
                first
                    .deviations
                    .iter()
                    .map(|d| d[k] * 1e3)
                    .collect::<Vec<_>>()
            };
            s.push_str(&svg::histogram(
                &format!(
                    "Deviations from the barycentre, pose {}",
                    first
                        .pose
                        .as_ref()
                        .map_or_else(|| "–".into(), |p| p.to_string())
                ),
                &[
                    ("x", "#d9534f", axis(0)),
                    ("y", "#5cb85c", axis(1)),
                    ("z", "#428bca", axis(2)),
                ],
                31,
                "µm",
            ));
        }
    }

    // Clearance.
    if let Some(c) = input.clearance {
        let p = c.pose;
        let _ = write!(
            s,
            "<h2 id=\"clearance\">Clearance</h2><p>At {}: leg clearance δ = ΔB + 2ΔU, the leg length anywhere in ±δ/2, platform error δX = J⁻¹ δl.</p>",
            p.describe(3)
        );
        let rows: Vec<Vec<String>> = (0..LEGS)
            .map(|i| {
                vec![
                    (i + 1).to_string(),
                    format!("{:.3}", c.leg_clearance_mm[i] * 1e3),
                    format!("{:.2}", c.leg_angles_rad[i].to_degrees()),
                    format!("{:.3}", c.vertical_mm[i] * 1e3),
                ]
            })
            .collect();
        table(&mut s, &["leg", "δ (µm)", "φ (°)", "δ·|sin φ| (µm)"], &rows);
        let _ = write!(
            s,
            "<p>{}.<br><b>{}</b>.</p>",
            esc(&c.axes_text()),
            esc(&c.corners_text())
        );
        if let Some(m) = input.map {
            let (labels, scale) = match m.slice {
                Slice::Height { .. } => (("x (mm)", "y (mm)"), 1.0),
                Slice::Tilt { .. } => (("α (°)", "β (°)"), 180.0 / std::f64::consts::PI),
            };
            let title = match m.slice {
                Slice::Height { z_mm, .. } => {
                    format!("Worst-case platform position error over x, y at z {z_mm:.1} mm")
                }
                Slice::Tilt { .. } => "Worst-case platform position error over α, β".into(),
            };
            s.push_str(&svg::heat_map(&svg::HeatMap {
                title: &title,
                n: m.n,
                values: &m.values,
                x_range: (m.range[0].0 * scale, m.range[0].1 * scale),
                y_range: (m.range[1].0 * scale, m.range[1].1 * scale),
                axis_labels: labels,
                scale: 1e3,
                unit: "µm",
            }));
        }
    }

    // Plan.
    if let Some(p) = input.plan {
        let _ = write!(
            s,
            "<h2 id=\"plan\">Calibration plan</h2><p>{} poses chosen from {} candidates (D-optimal exchange, {} exchanges), against a random choice of the same size. Predicted errors are 1σ of the identified model's position.</p>",
            p.targets.len(),
            p.candidates,
            p.exchanges
        );
        let row = |name: &str, q: &crate::analysis::plan::DesignQuality| {
            vec![
                name.to_string(),
                format!("{:.2}", q.log_det),
                format!("{:.3}", q.noise_amplification),
                format!("{:.2}", q.std_dev.iter().copied().fold(0.0, f64::max) * 1e3),
                format!("{:.2}", q.worst_position_mm * 1e3),
                format!("{:.2}", q.rms_position_mm * 1e3),
            ]
        };
        table(
            &mut s,
            &[
                "design",
                "log det F",
                "noise amplification σ_min²/σ_max",
                "max σ (µm)",
                "predicted worst (µm)",
                "predicted rms (µm)",
            ],
            &[row("planned", &p.quality), row("random", &p.random_quality)],
        );
        let labels: Vec<String> = (0..PARAMETERS).map(params::parameter_name).collect();
        s.push_str(&svg::bars(
            "Predicted parameter standard deviation",
            &labels,
            &[
                (
                    "planned",
                    AFTER,
                    p.quality.std_dev.iter().map(|v| v * 1e3).collect(),
                ),
                (
                    "random",
                    BEFORE,
                    p.random_quality.std_dev.iter().map(|v| v * 1e3).collect(),
                ),
            ],
            "µm",
        ));
        let rows: Vec<Vec<String>> = p
            .targets
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let a = t.to_array();
                vec![
                    (i + 1).to_string(),
                    format!("{:.3}", a[0]),
                    format!("{:.3}", a[1]),
                    format!("{:.3}", a[2]),
                    format!("{:.3}", a[3].to_degrees()),
                    format!("{:.3}", a[4].to_degrees()),
                    format!("{:.3}", a[5].to_degrees()),
                ]
            })
            .collect();
        table(
            &mut s,
            &[
                "pose", "x (mm)", "y (mm)", "z (mm)", "α (°)", "β (°)", "γ (°)",
            ],
            &rows,
        );
    }
    s.push_str("</body></html>\n");
    s
}
