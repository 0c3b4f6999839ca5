//! The legs CSV (`pose,l1..l6`): commanded leg lengths, read (each positive) and written.

use std::fmt::Write as _;
use std::path::Path;

use super::table::{LEG_COLUMNS, Table, join, positive_legs};
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::measurement::PoseId;
use crate::model::LEGS;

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

/// Writes a legs CSV of commanded lengths.
pub fn write_legs(path: &Path, legs: &[(PoseId, [f64; LEGS])]) -> Result<(), FileError> {
    let mut s = String::from("pose,l1,l2,l3,l4,l5,l6\n");
    for (id, l) in legs {
        let _ = writeln!(s, "{id},{}", join(l));
    }
    write_atomic(path, s.as_bytes())
}
