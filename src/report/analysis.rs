//! The sections on the analyses made beside the calibration: repeatability (ISO 9283), pose
//! accuracy after deployment (ISO 9283), clearance at a pose with its worst-case map, and the
//! plan of the next calibration.

use std::fmt::Write as _;

use super::markup::{AFTER, BEFORE, plain_table, table};
use super::page::Page;
use super::svg::{self, esc};
use crate::analysis::clearance::Slice;
use crate::calib::{PARAMETERS, params};
use crate::present::analyses;

pub fn repeatability(out: &mut String, page: &Page<'_>) {
    let Some((src, results)) = &page.analyses.repeatability else {
        return;
    };
    let _ = write!(
        out,
        "<h2 id=\"repeatability\">Repeatability (ISO 9283)</h2><p>{} poses from {}; RP = l̄ + 3·S_l, per axis 3 × the sample standard deviation.</p>",
        results.len(),
        esc(src)
    );
    let shown =
        analyses::repeatability(results).only(&["n", "RP", "3σ x", "3σ y", "3σ z", "barycentre"]);
    table(out, &shown, &[]);
    if let Some(first) = results.first() {
        let axis = |k: usize| {
            first
                .deviations
                .iter()
                .map(|d| d[k] * 1e3)
                .collect::<Vec<_>>()
        };
        out.push_str(&svg::histogram(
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

/// Pose accuracy of commanded targets (docs/FORMATS.md, "Accuracy after deployment"): what
/// the deployed robot does where it is sent, beside how well it repeats. A point
/// measurement's table has no angle columns (they would all be blank).
pub fn accuracy(out: &mut String, page: &Page<'_>) {
    let Some((src, a)) = page.analyses.accuracy else {
        return;
    };
    let _ = write!(
        out,
        "<h2 id=\"accuracy\">Pose accuracy (ISO 9283)</h2><p>{} targets measured in {} rows of {}; AP is the distance from the commanded position to the barycentre of the measured ones, AP x, y, z its components, AP a, b, c the mean measured angle minus the commanded one, and RP (three or more cycles) as for repeatability.</p>",
        a.poses.len(),
        a.rows,
        esc(src)
    );
    let mut names = vec!["n", "AP", "AP x", "AP y", "AP z"];
    if a.has_angles() {
        names.extend(["AP a", "AP b", "AP c"]);
    }
    names.extend(["RP", "target"]);
    let shown = analyses::accuracy(a).only(&names);
    // The commanded pose is a sentence, aligned left.
    let target = shown.columns.len() - 1;
    table(out, &shown, &[target]);
    let _ = write!(
        out,
        "<p><b>{}</b>.</p>",
        esc(&analyses::accuracy_summary(a))
    );
}

pub fn clearance(out: &mut String, page: &Page<'_>) {
    let Some(c) = page.analyses.clearance else {
        return;
    };
    let p = c.pose;
    let _ = write!(
        out,
        "<h2 id=\"clearance\">Clearance</h2><p>At {}: leg clearance δ = ΔB + 2ΔU, the leg length anywhere in ±δ/2, platform error δX = J⁻¹ δl.</p>",
        p.describe(3)
    );
    // The paragraph above defines δ, so the table takes the short name.
    table(out, &analyses::clearance_legs(c).short_names(), &[]);
    let _ = write!(
        out,
        "<p>{}.<br><b>{}</b>.</p>",
        esc(&c.axes_text()),
        esc(&c.corners_text())
    );
    if let Some(m) = page.analyses.map {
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
        out.push_str(&svg::heat_map(&svg::HeatMap {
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

pub fn plan(out: &mut String, page: &Page<'_>) {
    let Some(p) = page.analyses.plan else { return };
    let _ = write!(
        out,
        "<h2 id=\"plan\">Calibration plan</h2><p>{} poses chosen from {} candidates (D-optimal exchange, {} exchanges), against a random choice of the same size. Predicted errors are 1σ of the identified model's position.</p>",
        p.targets.len(),
        p.candidates,
        p.exchanges
    );
    table(out, &analyses::plan_quality(p), &[]);
    let labels: Vec<String> = (0..PARAMETERS).map(params::parameter_name).collect();
    out.push_str(&svg::bars(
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
        None,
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
    plain_table(
        out,
        &[
            "pose", "x (mm)", "y (mm)", "z (mm)", "α (°)", "β (°)", "γ (°)",
        ],
        &rows,
    );
}
