//! The move command that brings the robot to each pose before it is probed (docs/FORMATS.md,
//! "Live measurement", "Move commands take values, never code"): one template, checked once
//! and filled in and run the same way by `hexcal measure` and by the window's Measure tab, so
//! both move a robot alike and say the same when a move fails.
//!
//! A plan is data and may come from someone else: its values never reach the shell as code.
//! Each placeholder becomes one shell word (a value of safe characters as it is, any other
//! single-quoted), a placeholder the template itself puts inside quotes is refused (the
//! quoting would be undone), and the same values are in the command's environment
//! (`HEXCAL_POSE`, `HEXCAL_L1` … `HEXCAL_L6`, and for target poses `HEXCAL_X` … `HEXCAL_C`).

use std::process::{Command, ExitStatus, Stdio};
use std::time::Duration;

use crate::measurement::PoseId;
use crate::model::{LEGS, Pose};

/// A value of the move command: what a placeholder names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placeholder {
    Pose,
    /// Commanded leg 0..6 (mm).
    Leg(usize),
    /// A target pose's coordinate 0..6: x, y, z (mm), a, b, c (degrees, about x, y, z).
    Target(usize),
}

const TARGET_NAMES: [&str; 6] = ["x", "y", "z", "a", "b", "c"];

impl Placeholder {
    fn parse(name: &str) -> Option<Placeholder> {
        if name == "pose" {
            return Some(Placeholder::Pose);
        }
        if let Some(k) = TARGET_NAMES.iter().position(|t| *t == name) {
            return Some(Placeholder::Target(k));
        }
        let n: usize = name.strip_prefix('l')?.parse().ok()?;
        (1..=LEGS).contains(&n).then_some(Placeholder::Leg(n - 1))
    }

    /// `{pose}`, `{l1}`, `{x}`.
    pub fn text(self) -> String {
        match self {
            Placeholder::Pose => "{pose}".into(),
            Placeholder::Leg(i) => format!("{{l{}}}", i + 1),
            Placeholder::Target(k) => format!("{{{}}}", TARGET_NAMES[k]),
        }
    }

    /// The environment variable that carries the same value.
    pub fn variable(self) -> String {
        match self {
            Placeholder::Pose => "HEXCAL_POSE".into(),
            Placeholder::Leg(i) => format!("HEXCAL_L{}", i + 1),
            Placeholder::Target(k) => format!("HEXCAL_{}", TARGET_NAMES[k].to_uppercase()),
        }
    }
}

/// What the move command is given for one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveValues {
    pub id: PoseId,
    /// The commanded legs (mm).
    pub legs: [f64; LEGS],
    /// The target pose, for a plan of target poses.
    pub target: Option<Pose>,
}

impl MoveValues {
    /// The value's text: the legs and the target's position in round-trip digits (mm), so
    /// a controller reads back the very lengths the model predicted for; the angles in
    /// degrees, the words of an MDI `G0`.
    fn value(&self, p: Placeholder) -> Option<String> {
        Some(match p {
            Placeholder::Pose => self.id.to_string(),
            Placeholder::Leg(i) => format!("{}", self.legs[i]),
            Placeholder::Target(k) => {
                let t = self.target?.to_array()[k];
                format!("{}", if k < 3 { t } else { t.to_degrees() })
            }
        })
    }

    /// Every value with its variable: the pose, the legs and, for a target, its six
    /// coordinates.
    pub fn environment(&self) -> Vec<(String, String)> {
        let mut all = vec![Placeholder::Pose];
        all.extend((0..LEGS).map(Placeholder::Leg));
        all.extend((0..6).map(Placeholder::Target));
        all.into_iter()
            .filter_map(|p| Some((p.variable(), self.value(p)?)))
            .collect()
    }
}

/// `value` as one shell word the shell cannot read as code: as it is when it is made only
/// of characters no shell treats specially (as Python's `shlex.quote` decides), else
/// single-quoted with each `'` written `'\''`.
pub fn shell_word(value: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "@%+=:,./_-".contains(c);
    if !value.is_empty() && value.chars().all(safe) {
        value.to_string()
    } else {
        format!("'{}'", value.replace('\'', r"'\''"))
    }
}

/// Why a move command template cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TemplateError {
    #[error(
        "the move command: {placeholder} at column {column} stands inside quotes or after a \
         backslash; write it bare (hexcal gives each value as one quoted word)"
    )]
    Quoted { placeholder: String, column: usize },
    #[error(
        "the move command: {placeholder} at column {column} is a target pose's value, but the \
         plan gives legs; use {{pose}} and {{l1}} … {{l6}}"
    )]
    NoTarget { placeholder: String, column: usize },
    #[error("the move command: its quotes are not closed (a {quote} is open at its end)")]
    Unclosed { quote: char },
}

#[derive(Debug, Clone, PartialEq)]
enum Part {
    Text(String),
    Value(Placeholder),
}

/// A move command template, checked: its placeholders stand bare, and each names a value
/// the plan has.
#[derive(Debug, Clone, PartialEq)]
pub struct MoveTemplate {
    parts: Vec<Part>,
}

/// Where a shell reading the template is at a character.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Quoting {
    Bare,
    Single,
    Double,
}

impl MoveTemplate {
    /// Reads `template`. `targets`: the plan gives target poses, so `{x}` … `{c}` have
    /// values. A `{name}` that is no placeholder (`${VAR}`, `{a,b}`) is the shell's.
    pub fn parse(template: &str, targets: bool) -> Result<MoveTemplate, TemplateError> {
        let mut parts = Vec::new();
        let mut text = String::new();
        let mut quoting = Quoting::Bare;
        let mut escaped = false;
        let mut previous: Option<char> = None;
        let mut rest = template;
        let mut column = 0;
        while let Some(c) = rest.chars().next() {
            column += 1;
            if c == '{'
                && previous != Some('$')
                && let Some(close) = rest.find('}')
                && let Some(p) = Placeholder::parse(&rest[1..close])
            {
                if quoting != Quoting::Bare || escaped {
                    return Err(TemplateError::Quoted {
                        placeholder: p.text(),
                        column,
                    });
                }
                if matches!(p, Placeholder::Target(_)) && !targets {
                    return Err(TemplateError::NoTarget {
                        placeholder: p.text(),
                        column,
                    });
                }
                parts.push(Part::Text(std::mem::take(&mut text)));
                parts.push(Part::Value(p));
                column += rest[1..=close].chars().count();
                rest = &rest[close + 1..];
                previous = Some('}');
                continue;
            }
            // A backslash quotes the next character outside single quotes.
            if escaped {
                escaped = false;
            } else {
                match (quoting, c) {
                    (Quoting::Single, '\'') => quoting = Quoting::Bare,
                    (Quoting::Single, _) => {}
                    (_, '\\') => escaped = true,
                    (Quoting::Bare, '\'') => quoting = Quoting::Single,
                    (Quoting::Bare, '"') => quoting = Quoting::Double,
                    (Quoting::Double, '"') => quoting = Quoting::Bare,
                    _ => {}
                }
            }
            text.push(c);
            previous = Some(c);
            rest = &rest[c.len_utf8()..];
        }
        match quoting {
            Quoting::Single => return Err(TemplateError::Unclosed { quote: '\'' }),
            Quoting::Double => return Err(TemplateError::Unclosed { quote: '"' }),
            Quoting::Bare => {}
        }
        parts.push(Part::Text(text));
        parts.retain(|p| !matches!(p, Part::Text(t) if t.is_empty()));
        Ok(MoveTemplate { parts })
    }

    /// Whether the command is given the target pose (`{x}` … `{c}`): the controller then
    /// chooses the path, for LinuxCNC's `G0` and pose controllers the straight line in pose
    /// space ([`super::plan::check_straight_moves`]).
    pub fn commands_pose(&self) -> bool {
        self.parts
            .iter()
            .any(|p| matches!(p, Part::Value(Placeholder::Target(_))))
    }

    /// The command line for `values`, each placeholder one shell word.
    pub fn line(&self, values: &MoveValues) -> String {
        self.parts
            .iter()
            .map(|p| match p {
                Part::Text(t) => t.clone(),
                Part::Value(p) => shell_word(&values.value(*p).unwrap_or_default()),
            })
            .collect()
    }

    /// Runs the command for `values` (see [`run_move_command`]).
    pub fn run(&self, values: &MoveValues, stop: &dyn Fn() -> bool) -> Result<(), MoveError> {
        run_move_command(&self.line(values), &values.environment(), stop)
    }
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

/// Runs `line` through `sh -c` to its end, with `environment` added and no standard input
/// (a move is not a dialogue), or kills it as soon as `stop()` says so.
pub fn run_move_command(
    line: &str,
    environment: &[(String, String)],
    stop: &dyn Fn() -> bool,
) -> Result<(), MoveError> {
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(line)
        .envs(environment.iter().map(|(k, v)| (k, v)))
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

    fn values(id: &str) -> MoveValues {
        MoveValues {
            id: PoseId::parse(id),
            legs: [300.0, 0.1 + 0.2, 301.5, 302.0, 303.0, 304.0],
            target: None,
        }
    }

    #[test]
    fn the_move_command_gets_the_pose_and_round_trip_legs() {
        let t = MoveTemplate::parse("mv {pose} {l1},{l2},{l6}", false).unwrap();
        assert_eq!(t.line(&values("7")), "mv 7 300,0.30000000000000004,304");
        let env = values("7").environment();
        assert!(env.contains(&("HEXCAL_POSE".into(), "7".into())));
        assert!(env.contains(&("HEXCAL_L2".into(), "0.30000000000000004".into())));
        assert!(!env.iter().any(|(k, _)| k == "HEXCAL_X"), "{env:?}");
    }

    #[test]
    fn a_target_gives_mm_and_degrees() {
        let mut v = values("t1");
        v.target = Some(Pose::new(
            1.5,
            -2.0,
            250.0,
            0.0,
            std::f64::consts::FRAC_PI_2,
            0.0,
        ));
        let t = MoveTemplate::parse("G0 X{x} Y{y} Z{z} A{a} B{b} C{c}", true).unwrap();
        assert_eq!(t.line(&v), "G0 X1.5 Y-2 Z250 A0 B90 C0");
        assert!(v.environment().contains(&("HEXCAL_B".into(), "90".into())));
        assert!(matches!(
            MoveTemplate::parse("G0 X{x}", false),
            Err(TemplateError::NoTarget { .. })
        ));
    }

    #[test]
    fn a_value_is_one_word_and_the_shell_words_are_left_alone() {
        assert_eq!(shell_word("a b>X"), "'a b>X'");
        assert_eq!(shell_word("1'x"), r"'1'\''x'");
        assert_eq!(shell_word(""), "''");
        let t = MoveTemplate::parse("echo ${HOME} {a,b} {pose}", false).unwrap();
        assert_eq!(t.line(&values("$(x)")), "echo ${HOME} {a,b} '$(x)'");
    }

    #[test]
    fn a_placeholder_inside_quotes_is_refused() {
        for t in [
            "echo '{pose}'",
            "echo \"{l1}\"",
            "echo \\{pose}",
            "echo \"a\\\" {pose}\"",
        ] {
            assert!(
                matches!(
                    MoveTemplate::parse(t, false),
                    Err(TemplateError::Quoted { .. })
                ),
                "{t}"
            );
        }
        assert!(MoveTemplate::parse("echo 'a' {pose} \"b\" \\' {l1}", false).is_ok());
        assert!(matches!(
            MoveTemplate::parse("echo '{pose", false),
            Err(TemplateError::Unclosed { quote: '\'' })
        ));
    }

    #[test]
    fn a_failing_or_stopped_move_says_so() {
        assert!(run_move_command("true", &[], &|| false).is_ok());
        let e = run_move_command("exit 3", &[], &|| false).unwrap_err();
        assert!(matches!(e, MoveError::Failed { .. }), "{e}");
        assert!(e.to_string().contains("'exit 3' failed"), "{e}");
        let e = run_move_command("sleep 5", &[], &|| true).unwrap_err();
        assert!(matches!(e, MoveError::Stopped { .. }), "{e}");
    }

    #[test]
    fn shell_code_in_a_pose_id_runs_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let t = MoveTemplate::parse(
            &format!("echo {{pose}} \"$HEXCAL_POSE\" > '{}'", out.display()),
            false,
        )
        .unwrap();
        for id in ["1;touch X", "$(touch X)", "`touch X`", "1|touch X", "a b>X"] {
            let v = values(id);
            // Run in the temporary folder, where the injected `touch X` would leave its file.
            let line = format!("cd '{}' && {}", dir.path().display(), t.line(&v));
            run_move_command(&line, &v.environment(), &|| false).unwrap();
            assert!(!dir.path().join("X").exists(), "{id} ran code");
            let written = std::fs::read_to_string(&out).unwrap();
            assert_eq!(written, format!("{id} {id}\n"), "{id}");
        }
    }
}
