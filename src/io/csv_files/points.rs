//! The points CSV (`cycle,x,y,z`, optional `pose`): repeated positions for ISO 9283.

use std::fmt::Write as _;
use std::path::Path;

use super::table::{Table, join};
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::io::text::read_text;
use crate::measurement::PoseId;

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
