//! The measurement CSV of poses commanded as targets (docs/FORMATS.md, "Measurement CSV" and
//! "Accuracy after deployment"): per row its `pose` id, the commanded pose `cmd_x …
//! cmd_gamma` and the measured frame (`x, y, z` and `r11..r33`, `alpha, beta, gamma` or `qw,
//! qx, qy, qz`) or point (`x, y, z` alone), as `hexcal measure` writes for a plan of target poses. Leg
//! columns are ignored: accuracy compares where the robot was sent with where it went, so
//! it needs no robot model and reads no legs.
//!
//! The table itself is read by `csv_files`' reader (header by name, `#` comments, each bad
//! cell named by file, line and column).

use std::path::Path;

use super::csv_files::table::{CMD_COLUMNS, Table, quaternion_norm_warning};
use super::error::FileError;
use super::text::read_text;
use crate::analysis::accuracy::CommandedMeasurement;
use crate::model::Pose;

const WHAT: &str = "a measurement CSV of commanded target poses (pose, cmd_x … cmd_gamma, x, y, z[, r11..r33 or alpha, beta, gamma])";

/// The rows of a measurement CSV of commanded target poses, with warnings that do not stop
/// the analysis (quaternions far from unit norm, naming the lines).
#[derive(Debug, Clone)]
pub struct CommandedPoses {
    pub rows: Vec<CommandedMeasurement>,
    pub warnings: Vec<String>,
}

/// Reads every row of a measurement CSV of commanded target poses, in file order: its id, its
/// commanded pose and what was measured. A file without all six `cmd_*` columns (legs alone
/// say nothing of the target they were meant for) is refused with one message naming them.
pub fn read_commanded_poses(path: &Path) -> Result<CommandedPoses, FileError> {
    let text = read_text(path, WHAT)?;
    parse_commanded_poses(&text, path)
}

/// [`read_commanded_poses`] on text already in memory; `path` is only used in messages.
pub fn parse_commanded_poses(text: &str, path: &Path) -> Result<CommandedPoses, FileError> {
    if text.trim().is_empty() {
        return Err(FileError::new(
            path,
            format!("the file is empty, expected {WHAT}"),
        ));
    }
    let t = Table::parse(path, text, WHAT)?;
    let ids = t.pose_ids()?;
    let missing: Vec<&str> = CMD_COLUMNS.iter().copied().filter(|c| !t.has(c)).collect();
    if !missing.is_empty() {
        return Err(FileError::new(
            path,
            format!(
                "missing from the header ({}); accuracy needs the commanded pose cmd_x … cmd_gamma of every row, as `hexcal measure` writes for a plan of target poses",
                missing.join(", ")
            ),
        )
        .field("columns 'cmd_x' … 'cmd_gamma'")
        .at_line(t.header_line));
    }
    t.require(&["x", "y", "z"], "the measured position x, y, z")?;
    let columns = t.measured_columns()?;
    let kind = columns.kind();
    let mut off_norm = Vec::new();
    let rows = t
        .rows
        .iter()
        .zip(ids)
        .map(|((line, rec), id)| {
            let line = *line;
            let commanded = Pose::from_array(t.numbers(line, rec, &CMD_COLUMNS)?);
            let measured = t.measured_pose(line, rec, columns, &mut off_norm)?;
            Ok(CommandedMeasurement {
                id,
                commanded,
                measured,
                kind,
                line,
            })
        })
        .collect::<Result<Vec<_>, FileError>>()?;
    Ok(CommandedPoses {
        rows,
        warnings: quaternion_norm_warning(path, &off_norm)
            .into_iter()
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::measurement::MeasuredKind;

    fn parse(text: &str) -> Result<Vec<CommandedMeasurement>, FileError> {
        parse_commanded_poses(text, Path::new("m.csv")).map(|f| f.rows)
    }

    #[test]
    fn frames_points_and_ignored_legs() {
        let rows = parse(
            "# a comment\n\
             pose,l1,l2,l3,l4,l5,l6,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z,alpha,beta,gamma\n\
             1,1,1,1,1,1,1,0,0,100,0,0,0.5,0.1,0,100,0.001,0,0.5\n",
        )
        .unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].line, 3);
        assert_eq!(rows[0].kind, MeasuredKind::Frame);
        assert_eq!(rows[0].commanded, Pose::new(0.0, 0.0, 100.0, 0.0, 0.0, 0.5));
        assert_eq!(
            rows[0].measured,
            Pose::new(0.1, 0.0, 100.0, 0.001, 0.0, 0.5)
        );

        let rows = parse(
            "pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z\n1,0,0,100,0,0,0,1,2,3\n",
        )
        .unwrap();
        assert_eq!(rows[0].kind, MeasuredKind::Point);
        assert_eq!(rows[0].measured.position, Vector3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn a_rotation_matrix_is_read_as_poses_are() {
        let r = Pose::new(0.0, 0.0, 0.0, 0.01, -0.02, 0.03).rotation();
        let cells: Vec<String> = (0..3)
            .flat_map(|i| (0..3).map(move |j| format!("{}", r[(i, j)])))
            .collect();
        let text = format!(
            "pose,x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma\n\
             7,1,2,3,{},0,0,100,0,0,0\n",
            cells.join(",")
        );
        let rows = parse(&text).unwrap();
        let a = rows[0].measured.angles;
        assert!((a - Vector3::new(0.01, -0.02, 0.03)).norm() < 1e-12, "{a}");
        // Not a rotation: refused at its line and columns.
        let bad = text.replacen(",1,2,3,", ",1,2,3,2", 1);
        let e = parse(&bad).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.to_string().contains("not a rotation"), "{e}");
    }

    #[test]
    fn a_file_without_the_commanded_pose_is_refused_naming_the_columns() {
        let e =
            parse("# legs only\npose,l1,l2,l3,l4,l5,l6,x,y,z\n1,1,1,1,1,1,1,0,0,0\n").unwrap_err();
        assert_eq!(e.line, Some(2));
        let msg = e.to_string();
        assert!(
            msg.starts_with("m.csv:2: columns 'cmd_x' … 'cmd_gamma'"),
            "{msg}"
        );
        assert!(
            msg.contains("cmd_x, cmd_y, cmd_z, cmd_alpha, cmd_beta, cmd_gamma"),
            "{msg}"
        );
        // One of them missing: named among the missing.
        let e = parse("pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_gamma,x,y,z\n1,0,0,0,0,0,0,0,0\n")
            .unwrap_err();
        assert!(e.to_string().contains("(cmd_beta)"), "{e}");
    }

    #[test]
    fn bad_cells_partial_rotations_and_empty_files_are_refused() {
        let head = "pose,cmd_x,cmd_y,cmd_z,cmd_alpha,cmd_beta,cmd_gamma,x,y,z";
        let e = parse(&format!(
            "{head}\n1,0,0,100,0,0,0,0,0,100\n2,0,0,100,0,nan,0,0,0,1\n"
        ))
        .unwrap_err();
        assert_eq!(
            (e.line, e.field.as_deref()),
            (Some(3), Some("column 'cmd_beta'"))
        );
        let e = parse(&format!("{head},alpha,beta\n1,0,0,100,0,0,0,0,0,100,0,0\n")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("columns 'alpha', 'beta'"));
        assert!(e.message.contains("missing column 'gamma'"), "{e}");
        let e = parse(&format!("{head},r11\n1,0,0,100,0,0,0,0,0,100,1\n")).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("column 'r11'"));
        assert!(e.message.contains("'r12'"), "{e}");
        assert!(parse(" \n").unwrap_err().to_string().contains("empty"));
        let e = parse(&format!(
            "{head}\n1,0,0,100,0,0,0,0,0,100\n1,0,0,100,0,0,0,0,0,1\n"
        ))
        .unwrap_err();
        assert!(e.to_string().contains("duplicate pose id"), "{e}");
    }
}
