//! The targets CSV (`pose,x,y,z,alpha,beta,gamma`, optionally a `session` last): poses to
//! reach, read and written.

use std::fmt::Write as _;
use std::path::Path;

use super::table::{POSE_COLUMNS, Table, join};
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::measurement::PoseId;
use crate::model::Pose;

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
