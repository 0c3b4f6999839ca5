//! What every CSV format of `io` shares: a table read by header name in any order (`#`
//! comments skipped, extra columns ignored, each bad cell named by file, line and column),
//! the column names, the measured orientation's columns (a rotation matrix, angles or a
//! quaternion, each checked) and the leg lengths' checks, and the writers' cells (shortest
//! round-trip floats, quoted text).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

use crate::io::error::FileError;
use crate::io::text::{LineCursor, parse_finite, read_text};
use crate::measurement::{MeasuredKind, PoseId};
use crate::model::pose::orthonormality_error;
use crate::model::{LEGS, Pose};

/// Largest `|RᵀR − I|` entry accepted in a measured rotation matrix. Six-decimal exports
/// round each entry by up to 5e-7, so the tolerance sits just above that.
pub const ORTHONORMAL_TOLERANCE: f64 = 2e-6;

pub(super) const LEG_COLUMNS: [&str; 6] = ["l1", "l2", "l3", "l4", "l5", "l6"];

pub(crate) const CMD_COLUMNS: [&str; 6] = [
    "cmd_x",
    "cmd_y",
    "cmd_z",
    "cmd_alpha",
    "cmd_beta",
    "cmd_gamma",
];

pub(super) const POSE_COLUMNS: [&str; 6] = ["x", "y", "z", "alpha", "beta", "gamma"];

const ANGLE_COLUMNS: [&str; 3] = ["alpha", "beta", "gamma"];

pub(crate) const ROTATION_COLUMNS: [&str; 9] = [
    "r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33",
];

/// A measured orientation as a Hamilton quaternion, found by name (so `qx,qy,qz,qw` reads
/// the same).
pub(crate) const QUATERNION_COLUMNS: [&str; 4] = ["qw", "qx", "qy", "qz"];

/// Largest `|‖q‖ − 1|` of a measured quaternion read without a warning (it is normalised
/// either way). Motion-capture exports of six decimals are off by about 1e-6; a norm off by
/// more than 1e-3 is more than rounding (a column mixed up, a scale), worth telling.
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

/// Header names that say "orientation" in a way hexcal does not read (scalar-first or -last
/// is ambiguous for `q0..q3`; roll/pitch/yaw and `rx, ry, rz` have no agreed order or
/// meaning): without a known orientation in the file, reading it as points would drop the
/// orientation without a word, so it is refused instead.
const UNKNOWN_ORIENTATION_COLUMNS: [&str; 15] = [
    "q0", "q1", "q2", "q3", "q4", "qr", "qi", "qj", "qk", "roll", "pitch", "yaw", "rx", "ry", "rz",
];

/// Every way of giving the measured orientation, for messages.
const ORIENTATION_EXPECTED: &str = "expected all of r11..r33, all of alpha, beta, gamma or all of qw, qx, qy, qz for a measured frame, or none of them (x, y, z alone) for a point measurement";

/// The measured orientation's columns of a measurement file (docs/FORMATS.md, "Measurement
/// CSV"). When a file holds more than one complete kind, the first of this order is read
/// (the matrix, then the angles, then the quaternion), as files were read before
/// quaternions were accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MeasuredColumns {
    /// `x, y, z` alone.
    Point,
    /// `r11..r33`.
    Matrix,
    /// `alpha, beta, gamma`.
    Angles,
    /// `qw, qx, qy, qz`.
    Quaternion,
}

impl MeasuredColumns {
    pub(crate) fn kind(self) -> MeasuredKind {
        match self {
            Self::Point => MeasuredKind::Point,
            _ => MeasuredKind::Frame,
        }
    }
}

/// `column 'a'` or `columns 'a', 'b'`.
fn columns_phrase(names: &[&str]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("'{n}'")).collect();
    let plural = if names.len() == 1 { "" } else { "s" };
    format!("column{plural} {}", quoted.join(", "))
}

/// The lines whose quaternion was far from unit norm, as one warning, or none.
pub(crate) fn quaternion_norm_warning(path: &Path, off: &[(usize, f64)]) -> Option<String> {
    if off.is_empty() {
        return None;
    }
    let lines: Vec<String> = off
        .iter()
        .map(|(line, norm)| format!("line {line} (‖q‖ = {norm:.6})"))
        .collect();
    Some(format!(
        "{}: quaternion qw, qx, qy, qz far from unit norm (|‖q‖ − 1| > {QUATERNION_NORM_TOLERANCE:e}), normalised on read: {}",
        path.display(),
        lines.join(", ")
    ))
}

/// A CSV table with its header indexed by name.
pub(crate) struct Table<'a> {
    path: &'a Path,
    columns: HashMap<String, usize>,
    /// Line of the header row (after any leading comments).
    pub(crate) header_line: usize,
    pub(crate) rows: Vec<(usize, csv::StringRecord)>,
}

impl<'a> Table<'a> {
    pub(super) fn read(path: &'a Path, what: &str) -> Result<Self, FileError> {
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

    /// What a measurement file measured (docs/FORMATS.md, point measurements when `x, y, z`
    /// come alone). An orientation partly there (some of `r11..r33`, of the angles or of the
    /// quaternion) or of a kind not read (`q0`, `roll`, …) is refused naming the columns
    /// found, never read as points, which would drop the orientation without a word.
    pub(crate) fn measured_columns(&self) -> Result<MeasuredColumns, FileError> {
        let kinds: [(&[&str], MeasuredColumns, &str); 3] = [
            (&ROTATION_COLUMNS, MeasuredColumns::Matrix, "r11..r33"),
            (
                &ANGLE_COLUMNS,
                MeasuredColumns::Angles,
                "alpha, beta, gamma",
            ),
            (
                &QUATERNION_COLUMNS,
                MeasuredColumns::Quaternion,
                "qw, qx, qy, qz",
            ),
        ];
        for (names, columns, set) in kinds {
            let (present, missing): (Vec<&str>, Vec<&str>) =
                names.iter().copied().partition(|c| self.has(c));
            if missing.is_empty() {
                return Ok(columns);
            }
            if !present.is_empty() {
                return Err(FileError::new(
                    self.path,
                    format!(
                        "the measured orientation is only partly there (of {set}, missing {}); {ORIENTATION_EXPECTED}",
                        columns_phrase(&missing)
                    ),
                )
                .field(columns_phrase(&present))
                .at_line(self.header_line));
            }
        }
        let unknown: Vec<&str> = UNKNOWN_ORIENTATION_COLUMNS
            .iter()
            .copied()
            .filter(|c| self.has(c))
            .collect();
        if !unknown.is_empty() {
            return Err(FileError::new(
                self.path,
                format!(
                    "these look like a measured orientation of a kind hexcal does not read; {ORIENTATION_EXPECTED} (rename or drop these columns)"
                ),
            )
            .field(columns_phrase(&unknown))
            .at_line(self.header_line));
        }
        Ok(MeasuredColumns::Point)
    }

    /// The measured pose of a row of a measurement file with `columns`: `x, y, z` and the
    /// rotation `r11..r33` (checked to be one), the angles, or the quaternion (normalised; a
    /// norm far from 1 is added to `off_norm` with its line, a zero one refused); a point's
    /// angles are zero and unused.
    pub(crate) fn measured_pose(
        &self,
        line: usize,
        rec: &csv::StringRecord,
        columns: MeasuredColumns,
        off_norm: &mut Vec<(usize, f64)>,
    ) -> Result<Pose, FileError> {
        let position = Vector3::from(self.numbers(line, rec, &["x", "y", "z"])?);
        match columns {
            MeasuredColumns::Point => Ok(Pose {
                position,
                angles: Vector3::zeros(),
            }),
            MeasuredColumns::Angles => Ok(Pose {
                position,
                angles: Vector3::from(self.numbers(line, rec, &ANGLE_COLUMNS)?),
            }),
            MeasuredColumns::Matrix => {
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
            MeasuredColumns::Quaternion => {
                let [w, x, y, z] = self.numbers(line, rec, &QUATERNION_COLUMNS)?;
                let q = Quaternion::new(w, x, y, z);
                let norm = q.norm();
                // Finite cells can still overflow the norm (1e200 each).
                if norm == 0.0 || !norm.is_finite() {
                    return Err(FileError::new(
                        self.path,
                        format!(
                            "the quaternion has norm {norm}, not a rotation; expected a unit quaternion (w first by name, Hamilton)"
                        ),
                    )
                    .field(columns_phrase(&QUATERNION_COLUMNS))
                    .at_line(line));
                }
                if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
                    off_norm.push((line, norm));
                }
                // Hamilton, active: R·v rotates v, so R is base_from_platform's rotation,
                // the same matrix r11..r33 would hold.
                let r = UnitQuaternion::from_quaternion(q).to_rotation_matrix();
                Ok(Pose::from_position_rotation(position, r.matrix()))
            }
        }
    }

    /// Pose ids of every row, refusing duplicates.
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
pub(super) fn positive_legs(path: &Path, line: usize, legs: &[f64; LEGS]) -> Result<(), FileError> {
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

pub(super) fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A text cell as one CSV field: quoted when it holds a comma, a quote or a line end.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
