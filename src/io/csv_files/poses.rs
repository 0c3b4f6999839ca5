//! The poses CSV of forward kinematics (`pose,x..gamma,converged,iterations`), written.

use std::fmt::Write as _;
use std::path::Path;

use super::table::join;
use crate::io::atomic::write_atomic;
use crate::io::error::FileError;
use crate::measurement::PoseId;
use crate::model::FkResult;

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
