//! The move command that brings the robot to each pose before it is probed (docs/FORMATS.md,
//! "Live measurement"): one template filled in and run the same way by `hexcal measure` and by
//! the window's Measure tab, so both move a robot alike and say the same when a move fails.

use std::process::{Command, ExitStatus, Stdio};
use std::time::Duration;

use crate::measurement::PoseId;
use crate::model::LEGS;

/// The move command with `{pose}` and `{l1}` … `{l6}` filled in; the legs in round-trip digits
/// (mm), so a controller reads back the very lengths the model predicted for.
pub fn move_line(template: &str, id: &PoseId, legs: &[f64; LEGS]) -> String {
    let mut s = template.replace("{pose}", &id.to_string());
    for (i, l) in legs.iter().enumerate() {
        s = s.replace(&format!("{{l{}}}", i + 1), &format!("{l}"));
    }
    s
}

/// Why a move did not end with the robot at the pose.
#[derive(Debug, thiserror::Error)]
pub enum MoveError {
    #[error("cannot run the move command '{line}': {error}")]
    Spawn { line: String, error: std::io::Error },
    #[error("the move command '{line}' failed ({status}); the poses measured so far are kept")]
    Failed { line: String, status: ExitStatus },
    #[error("the move command '{line}' was stopped (Abort)")]
    Stopped { line: String },
    #[error("the move command '{line}': cannot wait for it: {error}")]
    Wait { line: String, error: std::io::Error },
}

/// Runs `line` through `sh -c` to its end, with no standard input (a move is not a dialogue),
/// or kills it as soon as `stop()` says so.
pub fn run_move_command(line: &str, stop: &dyn Fn() -> bool) -> Result<(), MoveError> {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(line)
        .stdin(Stdio::null())
        .spawn()
        .map_err(|error| MoveError::Spawn {
            line: line.into(),
            error,
        })?;
    loop {
        match child.try_wait() {
            Ok(Some(status)) if status.success() => return Ok(()),
            Ok(Some(status)) => {
                return Err(MoveError::Failed {
                    line: line.into(),
                    status,
                });
            }
            Ok(None) if stop() => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(MoveError::Stopped { line: line.into() });
            }
            // A child's exit cannot be waited on together with a stop flag: look at both every
            // few milliseconds (on a worker thread, never a window's).
            Ok(None) => std::thread::sleep(Duration::from_millis(10)),
            Err(error) => {
                return Err(MoveError::Wait {
                    line: line.into(),
                    error,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_move_command_gets_the_pose_and_round_trip_legs() {
        let legs = [300.0, 0.1 + 0.2, 301.5, 302.0, 303.0, 304.0];
        assert_eq!(
            move_line("mv {pose} {l1},{l2},{l6}", &PoseId::parse("7"), &legs),
            "mv 7 300,0.30000000000000004,304"
        );
    }

    #[test]
    fn a_failing_or_stopped_move_says_so() {
        assert!(run_move_command("true", &|| false).is_ok());
        let e = run_move_command("exit 3", &|| false).unwrap_err();
        assert!(matches!(e, MoveError::Failed { .. }), "{e}");
        assert!(e.to_string().contains("'exit 3' failed"), "{e}");
        let e = run_move_command("sleep 5", &|| true).unwrap_err();
        assert!(matches!(e, MoveError::Stopped { .. }), "{e}");
    }
}
