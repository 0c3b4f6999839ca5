//! The analyses made beside a calibration as tables every front end renders: the
//! repeatability of each pose (ISO 9283), the pose accuracy of commanded targets (ISO 9283),
//! the legs' clearance at a pose and the quality of a calibration plan. The command
//! line, the report and the Analysis tab each show some of the columns, with these names,
//! units and digits.

use super::table::{Cell, Column, Row, Table};
use super::units::{DEGREE, MM, MRAD, Number, PLAIN, UM, Unit};
use crate::analysis::accuracy::Accuracy;
use crate::analysis::clearance::ClearanceAtPose;
use crate::analysis::plan::{DesignQuality, Plan, part_groups};
use crate::analysis::repeatability::Repeatability;
use crate::model::LEGS;

/// Per pose: n, RP = l̄ + 3·S_l, 3σ per axis, l̄ and S_l (µm to 0.001), the barycentre (mm
/// to 0.0001). A result without a pose column is labelled `–`.
pub fn repeatability(results: &[Repeatability]) -> Table {
    let um = repeatability_figure;
    Table {
        columns: vec![
            Column::new("pose", None),
            Column::new("n", None),
            Column::new("RP", Some(UM)),
            Column::new("3σ x", Some(UM)),
            Column::new("3σ y", Some(UM)),
            Column::new("3σ z", Some(UM)),
            Column::new("l̄", Some(UM)),
            Column::new("S_l", Some(UM)),
            Column::new("barycentre", Some(MM)),
        ],
        rows: results
            .iter()
            .map(|r| {
                let b = r.barycentre;
                Row::new(
                    r.pose
                        .as_ref()
                        .map_or_else(|| "–".into(), |p| p.to_string()),
                    vec![
                        Cell::Text(r.n.to_string()),
                        um(r.rp_mm),
                        um(r.axis_mm[0]),
                        um(r.axis_mm[1]),
                        um(r.axis_mm[2]),
                        um(r.mean_distance_mm),
                        um(r.std_distance_mm),
                        Cell::Text(format!("{:.4}, {:.4}, {:.4}", b.x, b.y, b.z)),
                    ],
                )
            })
            .collect(),
    }
}

/// A figure of the repeatability table (RP, 3σ, l̄, S_l), µm to 0.001.
pub fn repeatability_figure(mm: f64) -> Cell {
    Cell::Number(Number::new(mm, UM, 3))
}

/// A leg's clearance δ = ΔB + 2ΔU, µm to 0.001.
pub fn leg_clearance(mm: f64) -> Cell {
    Cell::Number(Number::new(mm, UM, 3))
}

fn clearance_columns() -> Vec<Column> {
    vec![
        Column::new("leg", None),
        Column::new("δ = ΔB+2ΔU", Some(UM)).short("δ"),
        Column::new("φ", Some(DEGREE)),
        Column::new("δ·|sin φ|", Some(UM)),
    ]
}

/// The short headings of [`clearance_legs`]' columns after the leg's, with their units:
/// for a layout that shows them before (or without) a pose to compute them at.
pub fn clearance_legs_headings() -> Vec<String> {
    clearance_columns()
        .iter()
        .skip(1)
        .map(|c| Column::new(c.short_name(), c.unit).heading())
        .collect()
}

/// Per leg: its clearance δ and the part across the platform plane, δ·|sin φ| (µm to
/// 0.001), and its angle φ to that plane (degrees to 0.01).
pub fn clearance_legs(at: &ClearanceAtPose) -> Table {
    Table {
        columns: clearance_columns(),
        rows: (0..LEGS)
            .map(|i| {
                Row::new(
                    (i + 1).to_string(),
                    vec![
                        leg_clearance(at.leg_clearance_mm[i]),
                        Cell::Number(Number::new(at.leg_angles_rad[i], DEGREE, 2)),
                        Cell::Number(Number::new(at.vertical_mm[i], UM, 3)),
                    ],
                )
            })
            .collect(),
    }
}

/// The set-up a plan was made for, in one line (the command line prints it above the
/// quality table, the Analysis tab under its button): the instrument, its sessions, the
/// model parts and their count, the noise, and the target: a point or, as a robot file
/// writes it, a frame (`x,y,z,α,β,γ (mm, rad)`).
pub fn plan_setup(p: &Plan) -> String {
    let s = &p.setup;
    let tool = match s.tool {
        None => "the platform's origin".to_string(),
        Some(t) => {
            let v = t.to_vec();
            let numbers: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
            format!(
                "{} (mm{})",
                numbers.join(","),
                if v.len() == 6 { ", rad" } else { "" }
            )
        }
    };
    format!(
        "instrument {}, {} session{}{}, model {}: {} parameters, {} of them in the gauge; noise σ {} µm per axis; target at {tool}",
        s.instrument.name(),
        s.sessions,
        if s.sessions == 1 { "" } else { "s" },
        if s.sessions > 1 { " in turn" } else { "" },
        s.parts.names().join(","),
        p.layout.len(),
        p.gauge,
        p.noise.position_noise_mm * 1e3,
    )
}

/// A design's quality, the planned poses against a random choice of as many: log det F (to
/// 0.01), the noise amplification index σ_min²/σ_max (to 0.001), the largest predicted σ
/// of the 42 and the predicted 1σ position error, worst and rms over the check poses (µm
/// to 0.001).
pub fn plan_quality(p: &Plan) -> Table {
    let um = |mm: f64| Cell::Number(Number::new(mm, UM, 3));
    let row = |name: &str, q: &DesignQuality| {
        Row::new(
            name,
            vec![
                Cell::Number(Number::new(q.log_det, PLAIN, 2)),
                Cell::Number(Number::new(q.noise_amplification, PLAIN, 3)),
                um(q.std_dev.iter().copied().fold(0.0, f64::max)),
                um(q.worst_position_mm),
                um(q.rms_position_mm),
            ],
        )
    };
    Table {
        columns: vec![
            Column::new("design", None),
            Column::new("log det F", None).short("log det"),
            Column::new("noise amplification σ_min²/σ_max", None).short("NAI"),
            Column::new("max σ", Some(UM)),
            Column::new("predicted worst", Some(UM)).short("pred. worst"),
            Column::new("predicted rms", Some(UM)).short("pred. rms"),
        ],
        rows: vec![row("planned", &p.quality), row("random", &p.random_quality)],
    }
}

/// The largest predicted σ of each part beyond the 42 (leg scales, quadratic terms, frames,
/// tool), planned and random, each in its row's unit (to 0.001); none when the plan fits the
/// 42 alone.
pub fn plan_parts(p: &Plan) -> Option<Table> {
    let groups = part_groups(&p.layout);
    if groups.is_empty() {
        return None;
    }
    let n = |v: f64| Cell::Number(Number::new(v, PLAIN, 3));
    Some(Table {
        columns: vec![
            Column::new("max σ of the other parts", None),
            Column::new("planned", None),
            Column::new("random", None),
        ],
        rows: groups
            .iter()
            .map(|g| {
                Row::new(
                    format!("{} ({})", g.name, g.unit),
                    vec![n(g.max(&p.quality)), n(g.max(&p.random_quality))],
                )
            })
            .collect(),
    })
}

/// A figure of the per-pose checks of frames built from CMM features (flatness, the holes'
/// offsets from the plane, the marker distance's deviation, the base's drift), µm to 0.001:
/// `hexcal frames` and the import wizard show them alike.
pub fn check_figure(mm: f64) -> Cell {
    Cell::Number(Number::new(mm, UM, 3))
}

/// The unit and digits of an accuracy table's lengths: µm (to 0.001) when its largest length
/// is below 1 mm, as a deployed precision robot's errors are, else mm (to 0.0001), so that a
/// robot missing by centimetres does not print five-digit micrometres.
pub fn accuracy_length(a: &Accuracy) -> (Unit, usize) {
    let largest = a
        .poses
        .iter()
        .flat_map(|p| {
            p.ap_axis_mm
                .iter()
                .map(|v| v.abs())
                .chain([p.ap_mm, p.rp_mm.unwrap_or(0.0)])
        })
        .fold(0.0, f64::max);
    if largest < 1.0 { (UM, 3) } else { (MM, 4) }
}

/// The figures of [`accuracy`]'s table that the command line and the window show (the
/// commanded pose, a long text, is left to the report and the JSON).
pub const ACCURACY_FIGURES: [&str; 9] = [
    "n", "AP", "AP x", "AP y", "AP z", "AP a", "AP b", "AP c", "RP",
];

/// Per target (ISO 9283): n, AP and its x, y, z parts and RP in [`accuracy_length`]'s unit,
/// the angle parts in mrad (to 0.001), and the commanded pose. A point measurement's angles
/// and the RP of a target measured fewer than three times are blank.
pub fn accuracy(a: &Accuracy) -> Table {
    let (unit, decimals) = accuracy_length(a);
    let len = |mm: f64| Cell::Number(Number::new(mm, unit, decimals));
    let angle =
        |rad: Option<f64>| rad.map_or(Cell::Blank, |r| Cell::Number(Number::new(r, MRAD, 3)));
    Table {
        columns: vec![
            Column::new("pose", None),
            Column::new("n", None),
            Column::new("AP", Some(unit)),
            Column::new("AP x", Some(unit)),
            Column::new("AP y", Some(unit)),
            Column::new("AP z", Some(unit)),
            Column::new("AP a", Some(MRAD)),
            Column::new("AP b", Some(MRAD)),
            Column::new("AP c", Some(MRAD)),
            Column::new("RP", Some(unit)),
            Column::new("target", None),
        ],
        rows: a
            .poses
            .iter()
            .map(|p| {
                let ang = |k: usize| angle(p.ap_angle_rad.map(|v| v[k]));
                Row::new(
                    p.pose.to_string(),
                    vec![
                        Cell::Text(p.n.to_string()),
                        len(p.ap_mm),
                        len(p.ap_axis_mm[0]),
                        len(p.ap_axis_mm[1]),
                        len(p.ap_axis_mm[2]),
                        ang(0),
                        ang(1),
                        ang(2),
                        p.rp_mm.map_or(Cell::Blank, len),
                        Cell::Text(p.commanded.describe(3)),
                    ],
                )
            })
            .collect(),
    }
}

/// The line under the accuracy table: mean and worst AP (in the table's unit) and where the
/// worst is, e.g. `mean AP 1.003 µm, worst AP 2.000 µm at pose 1 (2 targets, 4 rows)`.
pub fn accuracy_summary(a: &Accuracy) -> String {
    let (unit, decimals) = accuracy_length(a);
    let len = |mm: f64| Number::new(mm, unit, decimals).with_unit();
    let at = a
        .worst()
        .map(|w| format!(" at pose {}", w.pose))
        .unwrap_or_default();
    format!(
        "mean AP {}, worst AP {}{at} ({} targets, {} rows)",
        len(a.mean_ap_mm),
        len(a.worst_ap_mm),
        a.poses.len(),
        a.rows
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::accuracy::{CommandedMeasurement, accuracy as accuracy_of};
    use crate::measurement::{MeasuredKind, PoseId};
    use crate::model::Pose;

    fn point(id: &str, cmd_z: f64, z: f64) -> CommandedMeasurement {
        CommandedMeasurement {
            id: PoseId::parse(id),
            commanded: Pose::new(0.0, 0.0, cmd_z, 0.0, 0.0, 0.0),
            measured: Pose::new(0.0, 0.0, z, 0.0, 0.0, 0.0),
            kind: MeasuredKind::Point,
            line: 0,
        }
    }

    #[test]
    fn accuracy_lengths_in_um_below_a_millimetre_else_mm_and_points_blank() {
        let a = accuracy_of(&[point("1", 100.0, 100.002), point("2", 50.0, 50.0)]).unwrap();
        let t = accuracy(&a);
        assert_eq!(t.columns[2].heading(), "AP (µm)");
        assert_eq!(t.cell("1", "AP").map(Cell::text).as_deref(), Some("2.000"));
        assert_eq!(t.cell("1", "AP a"), Some(&Cell::Blank));
        assert_eq!(t.cell("1", "RP"), Some(&Cell::Blank));
        assert_eq!(
            accuracy_summary(&a),
            "mean AP 1.000 µm, worst AP 2.000 µm at pose 1 (2 targets, 2 rows)"
        );
        let a = accuracy_of(&[point("1", 100.0, 101.5)]).unwrap();
        let t = accuracy(&a);
        assert_eq!(t.columns[2].heading(), "AP (mm)");
        assert_eq!(
            t.cell("1", "AP z").map(Cell::text).as_deref(),
            Some("1.5000")
        );
    }
}
