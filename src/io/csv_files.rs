//! The CSV formats of docs/FORMATS.md: measurements, targets, legs and forward-kinematics poses.
//!
//! Readers find columns by header name in any order, skip `#` comment lines and ignore extra
//! columns; each bad cell is reported with its file, line and column. Writers use Rust's
//! shortest round-trip float formatting so numbers parse back to the same `f64`.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::atomic::write_atomic;
use super::error::FileError;
use super::text::{LineCursor, parse_finite, read_text};
use crate::measurement::{DEFAULT_SESSION, MeasuredKind, Measurement, PoseId};
use crate::model::pose::orthonormality_error;
use crate::model::{FkResult, LEGS, Pose, Robot};

/// Largest `|RᵀR − I|` entry accepted in a measured rotation matrix. Six-decimal exports
/// round each entry by up to 5e-7, so the tolerance sits just above that.
pub const ORTHONORMAL_TOLERANCE: f64 = 2e-6;

const LEG_COLUMNS: [&str; 6] = ["l1", "l2", "l3", "l4", "l5", "l6"];
pub(crate) const CMD_COLUMNS: [&str; 6] = [
    "cmd_x",
    "cmd_y",
    "cmd_z",
    "cmd_alpha",
    "cmd_beta",
    "cmd_gamma",
];
const POSE_COLUMNS: [&str; 6] = ["x", "y", "z", "alpha", "beta", "gamma"];
const ANGLE_COLUMNS: [&str; 3] = ["alpha", "beta", "gamma"];
pub(crate) const ROTATION_COLUMNS: [&str; 9] = [
    "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
];

/// A CSV table with its header indexed by name.
pub(crate) struct Table<'a> {
    path: &'a Path,
    columns: HashMap<String, usize>,
    /// Line of the header row (after any leading comments).
    pub(crate) header_line: usize,
    pub(crate) rows: Vec<(usize, csv::StringRecord)>,
}

impl<'a> Table<'a> {
    fn read(path: &'a Path, what: &str) -> Result<Self, FileError> {
        let text = read_text(path, what)?;
        Self::parse(path, &text, what)
    }

    pub(crate) fn parse(path: &'a Path, text: &str, what: &str) -> Result<Self, FileError> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(false)
            .has_headers(true)
            .from_reader(text.as_bytes());
        let headers = reader
            .headers()
            .map_err(|e| csv_error(path, text, e, what))?
            .clone();
        let header_line = headers
            .position()
            .map(|p| record_line(text, p.byte() as usize));
        let mut columns = HashMap::new();
        for (i, h) in headers.iter().enumerate() {
            let name = h.trim().to_ascii_lowercase();
            if columns.insert(name.clone(), i).is_some() {
                return Err(FileError::new(path, "the header names this column twice")
                    .field(format!("column '{name}'"))
                    .at_line_opt(header_line));
            }
        }
        let mut rows = Vec::new();
        let mut cursor = LineCursor::new(text);
        for rec in reader.records() {
            let rec = rec.map_err(|e| csv_error(path, text, e, what))?;
            // csv counts lines without the comment lines; byte offsets are exact.
            let line = rec
                .position()
                .map_or(0, |p| cursor.record_line(p.byte() as usize));
            rows.push((line, rec));
        }
        if rows.is_empty() {
            return Err(FileError::new(
                path,
                format!("the file has a header but no data rows, expected {what}"),
            ));
        }
        Ok(Self {
            path,
            columns,
            header_line: header_line.unwrap_or(1),
            rows,
        })
    }

    pub(crate) fn has(&self, name: &str) -> bool {
        self.columns.contains_key(name)
    }

    pub(crate) fn has_all(&self, names: &[&str]) -> bool {
        names.iter().all(|n| self.has(n))
    }

    /// The first of `names` missing from the header, as an error.
    pub(crate) fn require(&self, names: &[&str], expected: &str) -> Result<(), FileError> {
        match names.iter().find(|n| !self.has(n)) {
            None => Ok(()),
            Some(n) => Err(FileError::new(
                self.path,
                format!("missing from the header; expected {expected}"),
            )
            .field(format!("column '{n}'"))
            .at_line(self.header_line)),
        }
    }

    pub(crate) fn cell<'r>(&self, rec: &'r csv::StringRecord, name: &str) -> &'r str {
        self.columns
            .get(name)
            .and_then(|&i| rec.get(i))
            .unwrap_or("")
    }

    fn number(&self, line: usize, rec: &csv::StringRecord, name: &str) -> Result<f64, FileError> {
        parse_finite(self.cell(rec, name)).map_err(|m| {
            FileError::new(self.path, m.to_string())
                .field(format!("column '{name}'"))
                .at_line(line)
        })
    }

    pub(crate) fn numbers<const N: usize>(
        &self,
        line: usize,
        rec: &csv::StringRecord,
        names: &[&str; N],
    ) -> Result<[f64; N], FileError> {
        let mut out = [0.0; N];
        for (o, n) in out.iter_mut().zip(names.iter()) {
            *o = self.number(line, rec, n)?;
        }
        Ok(out)
    }

    /// Pose ids of every row, refusing duplicates.
    /// What a measurement file measured: a frame when the header has any rotation column
    /// (`r11..r33` or `alpha, beta, gamma`), a point (`x, y, z` alone, docs/FORMATS.md, point
    /// measurements) when it has none; a partial set is a damaged file, refused naming the
    /// first missing column.
    pub(crate) fn measured_kind(&self) -> Result<MeasuredKind, FileError> {
        let any_matrix = ROTATION_COLUMNS.iter().any(|c| self.has(c));
        let any_angle = ANGLE_COLUMNS.iter().any(|c| self.has(c));
        if !(any_matrix || any_angle) {
            return Ok(MeasuredKind::Point);
        }
        if self.has_all(&ROTATION_COLUMNS) {
            return Ok(MeasuredKind::Frame);
        }
        if any_matrix || !any_angle {
            self.require(
                &ROTATION_COLUMNS,
                "a measured rotation r11..r33 (or alpha, beta, gamma)",
            )?;
        } else {
            self.require(
                &ANGLE_COLUMNS,
                "measured angles alpha, beta, gamma (or r11..r33)",
            )?;
        }
        Ok(MeasuredKind::Frame)
    }

    /// The measured pose of a row of a measurement file of `kind`: `x, y, z` and the rotation
    /// `r11..r33` (checked to be one) or the angles; a point's angles are zero and unused.
    pub(crate) fn measured_pose(
        &self,
        line: usize,
        rec: &csv::StringRecord,
        kind: MeasuredKind,
    ) -> Result<Pose, FileError> {
        let position = Vector3::from(self.numbers(line, rec, &["x", "y", "z"])?);
        if kind == MeasuredKind::Point {
            return Ok(Pose {
                position,
                angles: Vector3::zeros(),
            });
        }
        if !self.has_all(&ROTATION_COLUMNS) {
            return Ok(Pose {
                position,
                angles: Vector3::from(self.numbers(line, rec, &ANGLE_COLUMNS)?),
            });
        }
        let m = Matrix3::from_row_slice(&self.numbers(line, rec, &ROTATION_COLUMNS)?);
        let (err, det) = orthonormality_error(&m);
        if err > ORTHONORMAL_TOLERANCE || det <= 0.0 {
            return Err(FileError::new(
                self.path,
                format!(
                    "the rotation matrix is not a rotation: max |RᵀR − I| = {err:.2e} (tolerance {ORTHONORMAL_TOLERANCE:e}), det = {det:.6}"
                ),
            )
            .field("columns 'r11'..'r33'")
            .at_line(line));
        }
        Ok(Pose::from_position_rotation(position, &m))
    }

    pub(crate) fn pose_ids(&self) -> Result<Vec<PoseId>, FileError> {
        self.require(&["pose"], "a 'pose' id column")?;
        let mut seen: HashMap<PoseId, usize> = HashMap::new();
        let mut out = Vec::with_capacity(self.rows.len());
        for (line, rec) in &self.rows {
            let raw = self.cell(rec, "pose");
            if raw.is_empty() {
                return Err(
                    FileError::new(self.path, "expected a pose id, found an empty cell")
                        .field("column 'pose'")
                        .at_line(*line),
                );
            }
            let id = PoseId::parse(raw);
            if let Some(first) = seen.insert(id.clone(), *line) {
                return Err(FileError::new(
                    self.path,
                    format!(
                        "duplicate pose id '{raw}': pose {id} is already on line {first}; ids must be unique"
                    ),
                )
                .field("column 'pose'")
                .at_line(*line));
            }
            out.push(id);
        }
        Ok(out)
    }
}

/// Line of the record that csv reports at byte `offset` (for one-off lookups).
fn record_line(text: &str, offset: usize) -> usize {
    LineCursor::new(text).record_line(offset)
}

fn csv_error(path: &Path, text: &str, e: csv::Error, what: &str) -> FileError {
    let line = e.position().map(|p| record_line(text, p.byte() as usize));
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("expected {expected_len} fields like the header, found {len}"),
        csv::ErrorKind::Utf8 { .. } => format!("not UTF-8 text, expected {what}"),
        _ => format!("cannot read {what}: {e}"),
    };
    FileError::new(path, message).at_line_opt(line)
}

/// Refuses a leg length that is not positive, naming its column.
fn positive_legs(path: &Path, line: usize, legs: &[f64; LEGS]) -> Result<(), FileError> {
    match legs.iter().position(|l| *l <= 0.0) {
        None => Ok(()),
        Some(i) => Err(FileError::new(
            path,
            format!("expected a positive leg length (mm), found {}", legs[i]),
        )
        .field(format!("column '{}'", LEG_COLUMNS[i]))
        .at_line(line)),
    }
}

/// Measurements read from a file, with warnings that do not stop identification.
#[derive(Debug, Clone)]
pub struct MeasurementFile {
    pub measurements: Vec<Measurement>,
    /// E.g. commanded legs outside the stroke, naming the poses.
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
    let kind = t.measured_kind()?;

    let mut measurements = Vec::with_capacity(t.rows.len());
    let mut outside = Vec::new();
    for ((line, rec), id) in t.rows.iter().zip(ids) {
        let line = *line;
        let commanded_legs = if use_legs {
            t.numbers(line, rec, &LEG_COLUMNS)?
        } else {
            let cmd = Pose::from_array(t.numbers(line, rec, &CMD_COLUMNS)?);
            robot.commanded_legs(&cmd)
        };
        positive_legs(path, line, &commanded_legs)?;
        let measured = t.measured_pose(line, rec, kind)?;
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
    Ok(MeasurementFile {
        measurements,
        warnings,
    })
}

/// Reads a targets CSV (`pose,x,y,z,alpha,beta,gamma`).
pub fn read_targets(path: &Path) -> Result<Vec<(PoseId, Pose)>, FileError> {
    let t = Table::read(path, "a targets CSV (pose, x, y, z, alpha, beta, gamma)")?;
    let ids = t.pose_ids()?;
    t.require(&POSE_COLUMNS, "pose, x, y, z, alpha, beta, gamma")?;
    t.rows
        .iter()
        .zip(ids)
        .map(|((line, rec), id)| Ok((id, Pose::from_array(t.numbers(*line, rec, &POSE_COLUMNS)?))))
        .collect()
}

/// One row of a points CSV: the pose it repeats (if the file says), the cycle and the
/// position reached, with its line.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRow {
    pub pose: Option<PoseId>,
    pub cycle: String,
    pub point: nalgebra::Vector3<f64>,
    pub line: usize,
}

/// Reads a points CSV (`cycle,x,y,z`, optional `pose`): repeated positions for ISO 9283.
pub fn read_points(path: &Path) -> Result<Vec<PointRow>, FileError> {
    let text = read_text(path, "a points CSV (cycle, x, y, z[, pose])")?;
    parse_points(&text, path)
}

pub fn parse_points(text: &str, path: &Path) -> Result<Vec<PointRow>, FileError> {
    let t = Table::parse(path, text, "a points CSV (cycle, x, y, z[, pose])")?;
    t.require(&["cycle", "x", "y", "z"], "cycle, x, y, z[, pose]")?;
    let with_pose = t.has("pose");
    t.rows
        .iter()
        .map(|(line, rec)| {
            let [x, y, z] = t.numbers(*line, rec, &["x", "y", "z"])?;
            let pose = if with_pose {
                let raw = t.cell(rec, "pose");
                if raw.is_empty() {
                    return Err(
                        FileError::new(path, "expected a pose id, found an empty cell")
                            .field("column 'pose'")
                            .at_line(*line),
                    );
                }
                Some(PoseId::parse(raw))
            } else {
                None
            };
            Ok(PointRow {
                pose,
                cycle: t.cell(rec, "cycle").to_string(),
                point: nalgebra::Vector3::new(x, y, z),
                line: *line,
            })
        })
        .collect()
}

/// Writes a points CSV (`pose,cycle,x,y,z`).
pub fn write_points(
    path: &Path,
    rows: &[(PoseId, usize, nalgebra::Vector3<f64>)],
) -> Result<(), FileError> {
    let mut s = String::from("pose,cycle,x,y,z\n");
    for (pose, cycle, p) in rows {
        let _ = writeln!(s, "{pose},{cycle},{}", join(&[p.x, p.y, p.z]));
    }
    write_atomic(path, s.as_bytes())
}

/// Writes a correction table: `pose,x,y,z,alpha,beta,gamma,l1..l6,dl1..dl6`.
pub fn write_correction_table(
    path: &Path,
    rows: &[crate::analysis::table::TableRow],
    comment: &str,
) -> Result<(), FileError> {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    s.push_str("pose,x,y,z,alpha,beta,gamma,l1,l2,l3,l4,l5,l6,dl1,dl2,dl3,dl4,dl5,dl6\n");
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{},{},{}",
            i + 1,
            join(&r.target.to_array()),
            join(&r.legs),
            join(&r.correction)
        );
    }
    write_atomic(path, s.as_bytes())
}

/// Writes `table --poses` (docs/FORMATS.md, "Controllers that take poses"): the target's
/// `x … gamma`, then `cmd_x … cmd_gamma`, the pose to command.
pub fn write_pose_table(
    path: &Path,
    rows: &[crate::analysis::table::PoseTableRow],
    comment: &str,
) -> Result<(), FileError> {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
    s.push_str("pose,x,y,z,alpha,beta,gamma,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma\n");
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(
            s,
            "{},{},{}",
            i + 1,
            join(&r.target.to_array()),
            join(&r.command.to_array())
        );
    }
    write_atomic(path, s.as_bytes())
}

/// Reads a legs CSV (`pose,l1..l6`).
pub fn read_legs(path: &Path) -> Result<Vec<(PoseId, [f64; LEGS])>, FileError> {
    let t = Table::read(path, "a legs CSV (pose, l1..l6)")?;
    let ids = t.pose_ids()?;
    t.require(&LEG_COLUMNS, "pose, l1..l6")?;
    t.rows
        .iter()
        .zip(ids)
        .map(|((line, rec), id)| {
            let legs = t.numbers(*line, rec, &LEG_COLUMNS)?;
            positive_legs(path, *line, &legs)?;
            Ok((id, legs))
        })
        .collect()
}

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes a targets CSV.
pub fn write_targets(path: &Path, targets: &[(PoseId, Pose)]) -> Result<(), FileError> {
    let mut s = String::from("pose,x,y,z,alpha,beta,gamma\n");
    for (id, p) in targets {
        let _ = writeln!(s, "{id},{}", join(&p.to_array()));
    }
    write_atomic(path, s.as_bytes())
}

/// Writes a targets CSV with the instrument's session of each target last
/// (`pose,x,y,z,alpha,beta,gamma,session`, docs/FORMATS.md `hexcal plan`); readers of targets
/// ignore the column, so the file serves them as it is.
pub fn write_session_targets(
    path: &Path,
    targets: &[(PoseId, Pose, String)],
) -> Result<(), FileError> {
    if let Some((id, _, session)) = targets
        .iter()
        .find(|(_, _, s)| s.is_empty() || s.contains([',', '"', '\n', '\r']))
    {
        return Err(FileError::new(
            path,
            format!(
                "pose {id}: the session name '{session}' cannot be a CSV cell (empty, or with a comma, quote or line break)"
            ),
        ));
    }
    let mut s = String::from("pose,x,y,z,alpha,beta,gamma,session\n");
    for (id, p, session) in targets {
        let _ = writeln!(s, "{id},{},{session}", join(&p.to_array()));
    }
    write_atomic(path, s.as_bytes())
}

/// Writes a legs CSV of commanded lengths.
pub fn write_legs(path: &Path, legs: &[(PoseId, [f64; LEGS])]) -> Result<(), FileError> {
    let mut s = String::from("pose,l1,l2,l3,l4,l5,l6\n");
    for (id, l) in legs {
        let _ = writeln!(s, "{id},{}", join(l));
    }
    write_atomic(path, s.as_bytes())
}

/// Writes the poses CSV of forward kinematics. A row that did not converge has `nan` in
/// place of the pose, so no tool can mistake the last iterate for an answer.
pub fn write_poses(path: &Path, poses: &[(PoseId, FkResult)]) -> Result<(), FileError> {
    let mut s = String::from("pose,x,y,z,alpha,beta,gamma,converged,iterations\n");
    for (id, fk) in poses {
        let values = if fk.converged {
            join(&fk.pose.to_array())
        } else {
            ["nan"; 6].join(",")
        };
        let _ = writeln!(s, "{id},{values},{},{}", fk.converged, fk.iterations);
    }
    write_atomic(path, s.as_bytes())
}

/// Writes a measurement CSV: commanded legs, measured position and rotation matrix by rows
/// (position only for point measurements), the commanded pose (`cmd_*`) when known, for
/// people reading the file, and the `session` column when there is more than the default.
pub fn write_measurements(
    path: &Path,
    rows: &[(Measurement, Option<Pose>)],
    comment: &str,
) -> Result<(), FileError> {
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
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
    let mut s = String::new();
    for line in comment.lines() {
        let _ = writeln!(s, "# {line}");
    }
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

/// A text cell as one CSV field: quoted when it holds a comma, a quote or a line end.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
