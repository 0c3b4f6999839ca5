//! The correction tables `hexcal table` writes: commanded legs and their corrections over a
//! grid of poses, or (`--poses`) the pose to command for each target.

use std::fmt::Write as _;
use std::path::Path;

use super::super::text::comment_block;
use super::table::join;
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;

/// Writes a correction table: `pose,x,y,z,alpha,beta,gamma,l1..l6,dl1..dl6`.
pub fn write_correction_table(
    path: &Path,
    rows: &[crate::analysis::table::TableRow],
    comment: &str,
) -> Result<(), FileError> {
    let mut s = comment_block(comment);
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
    let mut s = comment_block(comment);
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
