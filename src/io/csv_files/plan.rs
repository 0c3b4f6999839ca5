//! The plan CSV (`pose` and `l1..l6`, or `cmd_*`, or a targets CSV's `x..gamma`) that
//! `hexcal frames` and `hexcal measure` read, and the measurement CSV written from a plan and
//! its measured frames (whole, or row by row for `--resume`).

use std::fmt::Write as _;
use std::path::Path;

use super::super::text::comment_block;
use super::table::{CMD_COLUMNS, LEG_COLUMNS, POSE_COLUMNS, Table, csv_field, join, positive_legs};
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::measurement::PoseId;
use crate::model::{LEGS, Pose};

/// What a plan row commands: recorded leg lengths, or a pose for the nominal controller;
/// a pose measured from a plan of target poses has both, the legs the model commanded for
/// its target (docs/FORMATS.md, "Live measurement").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Commanded {
    Legs([f64; LEGS]),
    Pose(Pose),
    Target { legs: [f64; LEGS], target: Pose },
}

/// The commanded columns of a measurement CSV written from a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanColumns {
    /// `l1 … l6`.
    Legs,
    /// `cmd_x … cmd_gamma`.
    Pose,
    /// `l1 … l6` then `cmd_x … cmd_gamma`: a plan of target poses, measured.
    LegsAndTarget,
}

impl PlanColumns {
    /// The columns that hold every row of `rows`.
    pub fn of(rows: &[(PoseId, Commanded, Pose)]) -> PlanColumns {
        if !rows.is_empty()
            && rows
                .iter()
                .all(|(_, c, _)| matches!(c, Commanded::Target { .. }))
        {
            PlanColumns::LegsAndTarget
        } else if rows
            .iter()
            .all(|(_, c, _)| !matches!(c, Commanded::Pose(_)))
        {
            PlanColumns::Legs
        } else {
            PlanColumns::Pose
        }
    }
}

/// One row of a plan: its line in the file, its pose id and what it commands.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRow {
    pub line: usize,
    pub id: PoseId,
    pub commanded: Commanded,
}

/// Reads a plan (`pose` and `l1..l6`, or the `cmd_*` columns, or a targets CSV's
/// `x..gamma`), as `hexcal frames` joins it to the features by pose id.
pub fn read_plan(path: &Path) -> Result<Vec<(PoseId, Commanded)>, FileError> {
    Ok(read_plan_rows(path)?
        .into_iter()
        .map(|r| (r.id, r.commanded))
        .collect())
}

/// [`read_plan`] with each row's line, for messages that name it (`hexcal measure`'s check
/// of the whole plan before the first move).
pub fn read_plan_rows(path: &Path) -> Result<Vec<PlanRow>, FileError> {
    let t = Table::read(
        path,
        "a plan CSV (pose, l1..l6 or cmd_x..cmd_gamma, or a targets CSV)",
    )?;
    let ids = t.pose_ids()?;
    let legs = t.has_all(&LEG_COLUMNS);
    // A targets CSV (`hexcal plan`'s, `compensate --poses`'s) is a plan of target poses as
    // it stands: its x..gamma are what to command when no cmd_* columns say otherwise.
    let pose_columns = if !legs && !t.has_all(&CMD_COLUMNS) && t.has_all(&POSE_COLUMNS) {
        &POSE_COLUMNS
    } else {
        &CMD_COLUMNS
    };
    if !legs {
        if LEG_COLUMNS.iter().any(|c| t.has(c)) {
            t.require(&LEG_COLUMNS, "all of the commanded legs l1..l6")?;
        }
        t.require(
            pose_columns,
            "commanded legs l1..l6 or a commanded pose cmd_x..cmd_gamma (or x..gamma)",
        )?;
    }
    t.rows
        .iter()
        .zip(ids)
        .map(|((line, rec), id)| {
            let commanded = if legs {
                let l = t.numbers(*line, rec, &LEG_COLUMNS)?;
                positive_legs(path, *line, &l)?;
                Commanded::Legs(l)
            } else {
                Commanded::Pose(Pose::from_array(t.numbers(*line, rec, pose_columns)?))
            };
            Ok(PlanRow {
                line: *line,
                id,
                commanded,
            })
        })
        .collect()
}

/// Writes a measurement CSV from plan rows and measured frames: `l1..l6` when the plan
/// gave legs, `cmd_*` when it gave poses.
pub fn write_measured_plan(
    path: &Path,
    rows: &[(PoseId, Commanded, Pose)],
    comment: &str,
) -> Result<(), FileError> {
    write_atomic(path, measured_plan_csv(rows, comment).as_bytes())
}

/// The text [`write_measured_plan`] writes.
pub fn measured_plan_csv(rows: &[(PoseId, Commanded, Pose)], comment: &str) -> String {
    let mut s = comment_block(comment);
    let columns = PlanColumns::of(rows);
    s.push_str(measured_plan_header(columns));
    s.push('\n');
    s.push_str(&measured_plan_rows(rows, columns));
    s
}

/// The header line of a measurement CSV written from a plan (no line end).
pub fn measured_plan_header(columns: PlanColumns) -> &'static str {
    match columns {
        PlanColumns::Legs => "pose,l1,l2,l3,l4,l5,l6,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33",
        PlanColumns::Pose => {
            "pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33"
        }
        PlanColumns::LegsAndTarget => {
            "pose,l1,l2,l3,l4,l5,l6,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33"
        }
    }
}

/// The rows of [`measured_plan_csv`] under `columns`' header, each ending its line (what
/// `--resume` appends).
pub fn measured_plan_rows(rows: &[(PoseId, Commanded, Pose)], columns: PlanColumns) -> String {
    let mut s = String::new();
    for (id, c, m) in rows {
        let cmd = match (c, columns) {
            (Commanded::Legs(l) | Commanded::Target { legs: l, .. }, PlanColumns::Legs) => join(l),
            (Commanded::Target { legs, target }, PlanColumns::LegsAndTarget) => {
                format!("{},{}", join(legs), join(&target.to_array()))
            }
            (Commanded::Pose(p) | Commanded::Target { target: p, .. }, _) => join(&p.to_array()),
            // A row without the columns' commands is not written under them (PlanColumns::of
            // never mixes them).
            (Commanded::Legs(l), _) => join(l),
        };
        let r = m.rotation();
        let rot: Vec<f64> = (0..3)
            .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
            .collect();
        let p = m.position;
        let _ = writeln!(
            s,
            "{},{cmd},{},{}",
            csv_field(&id.to_string()),
            join(&[p.x, p.y, p.z]),
            join(&rot)
        );
    }
    s
}
