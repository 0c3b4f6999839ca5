//! The measurement CSV (docs/FORMATS.md, "Measurements"): commanded legs or a commanded pose,
//! the measured frame or point, an optional session; read against the nominal robot (a
//! commanded pose becomes legs, legs outside the stroke a warning) and written back.

use std::fmt::Write as _;
use std::path::Path;

use super::super::text::comment_block;
use super::table::{CMD_COLUMNS, LEG_COLUMNS, Table, join, positive_legs, quaternion_norm_warning};
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::io::text::read_text;
use crate::measurement::{DEFAULT_SESSION, MeasuredKind, Measurement};
use crate::model::{Pose, Robot};

/// Measurements read from a file, with warnings that do not stop identification.
#[derive(Debug, Clone)]
pub struct MeasurementFile {
    pub measurements: Vec<Measurement>,
    /// E.g. commanded legs outside the stroke, naming the poses, or quaternions far from unit
    /// norm, naming the lines.
    pub warnings: Vec<String>,
}

/// Reads a measurement CSV. `robot` is the nominal model: it turns `cmd_*` commanded poses
/// into commanded legs (`IK(cmd) − δl`, what its controller would have sent) and gives the
/// stroke that commanded legs are checked against.
pub fn read_measurements(path: &Path, robot: &Robot) -> Result<MeasurementFile, FileError> {
    let text = read_text(path, MEASUREMENT_CSV)?;
    parse_measurements(&text, path, robot)
}

const MEASUREMENT_CSV: &str = "a measurement CSV (pose, l1..l6, x, y, z, r11..r33)";

/// [`read_measurements`] on text already in memory; `path` is only used in messages.
pub fn parse_measurements(
    text: &str,
    path: &Path,
    robot: &Robot,
) -> Result<MeasurementFile, FileError> {
    if text.trim().is_empty() {
        return Err(FileError::new(
            path,
            format!("the file is empty, expected {MEASUREMENT_CSV}"),
        ));
    }
    let t = Table::parse(path, text, MEASUREMENT_CSV)?;
    let ids = t.pose_ids()?;
    let use_legs = t.has_all(&LEG_COLUMNS);
    if LEG_COLUMNS.iter().any(|c| t.has(c)) && !use_legs {
        // Some leg columns but not all: a damaged file, not a request to use cmd_*.
        t.require(&LEG_COLUMNS, "all of the commanded legs l1..l6")?;
    }
    if !use_legs {
        t.require(
            &CMD_COLUMNS,
            "commanded legs l1..l6 or a commanded pose cmd_x..cmd_gamma",
        )?;
    }
    t.require(&["x", "y", "z"], "the measured position x, y, z")?;
    let columns = t.measured_columns()?;
    let kind = columns.kind();

    let mut measurements = Vec::with_capacity(t.rows.len());
    let mut outside = Vec::new();
    let mut off_norm = Vec::new();
    for ((line, rec), id) in t.rows.iter().zip(ids) {
        let line = *line;
        let commanded_legs = if use_legs {
            t.numbers(line, rec, &LEG_COLUMNS)?
        } else {
            let cmd = Pose::from_array(t.numbers(line, rec, &CMD_COLUMNS)?);
            robot.commanded_legs(&cmd)
        };
        positive_legs(path, line, &commanded_legs)?;
        let measured = t.measured_pose(line, rec, columns, &mut off_norm)?;
        let real = robot.geometric_from_commanded(&commanded_legs);
        if !robot.legs_outside_stroke(&real).is_empty() {
            outside.push(format!("{id} (line {line})"));
        }
        let session = match t.cell(rec, "session").trim() {
            "" => DEFAULT_SESSION.to_string(),
            s => s.to_string(),
        };
        measurements.push(Measurement {
            id,
            commanded_legs,
            measured,
            kind,
            session,
            line,
        });
    }
    let mut warnings = Vec::new();
    if !outside.is_empty() {
        warnings.push(format!(
            "{}: commanded legs outside the stroke {}–{} mm for pose {}",
            path.display(),
            robot.leg_min,
            robot.leg_max,
            outside.join(", ")
        ));
    }
    warnings.extend(quaternion_norm_warning(path, &off_norm));
    Ok(MeasurementFile {
        measurements,
        warnings,
    })
}

/// Writes a measurement CSV: commanded legs, measured position and rotation matrix by rows
/// (position only for point measurements), the commanded pose (`cmd_*`) when known, for
/// people reading the file, and the `session` column when there is more than the default.
pub fn write_measurements(
    path: &Path,
    rows: &[(Measurement, Option<Pose>)],
    comment: &str,
) -> Result<(), FileError> {
    let mut s = comment_block(comment);
    let with_cmd = rows.iter().all(|(_, c)| c.is_some());
    let points = !rows.is_empty() && rows.iter().all(|(m, _)| m.kind == MeasuredKind::Point);
    let with_session = rows.iter().any(|(m, _)| m.session != DEFAULT_SESSION);
    s.push_str("pose,l1,l2,l3,l4,l5,l6,x,y,z");
    if !points {
        s.push_str(",r11,r12,r13,r21,r22,r23,r31,r32,r33");
    }
    if with_cmd {
        s.push_str(",cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma");
    }
    if with_session {
        s.push_str(",session");
    }
    s.push('\n');
    for (m, cmd) in rows {
        let p = m.measured.position;
        let _ = write!(
            s,
            "{},{},{}",
            m.id,
            join(&m.commanded_legs),
            join(&[p.x, p.y, p.z]),
        );
        if !points {
            let r = m.measured.rotation();
            let rot: Vec<f64> = (0..3)
                .flat_map(|i| (0..3).map(move |j| r[(i, j)]))
                .collect();
            let _ = write!(s, ",{}", join(&rot));
        }
        if let (true, Some(c)) = (with_cmd, cmd) {
            let _ = write!(s, ",{}", join(&c.to_array()));
        }
        if with_session {
            let _ = write!(s, ",{}", m.session);
        }
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}
