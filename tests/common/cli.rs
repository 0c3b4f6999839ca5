//! The real `hexcal` binary run in a temporary directory, and the checks on what it prints:
//! the failure contract of docs/FORMATS.md (one `error:` line, the last, after informational
//! lines only, no panic, nothing written) and success.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The binary under test, to be given arguments, a directory and pipes.
pub fn command() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hexcal"))
}

/// Runs `hexcal ARGS` in `dir`.
pub fn hexcal(dir: &Path, args: &[&str]) -> Output {
    command()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hexcal")
}

/// Where a message is: `file:line:` at its start (the colon keeps line 5 from matching 50).
pub fn at(file: &str, line: usize) -> String {
    format!("{}:", place(file, line))
}

/// A line a message cites, `file:line` (1-based), as in "dup.csv:18 and dup.csv:86".
pub fn place(file: &str, line: usize) -> String {
    format!("{file}:{line}")
}

pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh temporary directory the binary runs in, with relative paths, so messages name
/// the files as the user typed them.
pub struct Sandbox {
    dir: tempfile::TempDir,
}

impl Sandbox {
    /// An empty sandbox.
    pub fn new() -> Self {
        Self {
            dir: tempfile::tempdir().expect("temporary directory"),
        }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    pub fn write(&self, name: &str, contents: impl AsRef<[u8]>) {
        std::fs::write(self.path(name), contents).expect("write fixture");
    }

    pub fn read(&self, name: &str) -> Vec<u8> {
        std::fs::read(self.path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    pub fn read_string(&self, name: &str) -> String {
        String::from_utf8(self.read(name)).expect("UTF-8 output")
    }

    pub fn exists(&self, name: &str) -> bool {
        self.path(name).exists()
    }

    /// `hexcal ARGS` in the sandbox.
    pub fn run(&self, args: &[&str]) -> Output {
        hexcal(self.dir.path(), args)
    }

    /// No temporary file of the atomic writer is left anywhere in the sandbox.
    pub fn assert_no_temporary_files(&self) {
        let mut dirs = vec![self.dir.path().to_path_buf()];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).expect("list sandbox") {
                let entry = entry.expect("entry");
                if entry.file_type().expect("file type").is_dir() {
                    dirs.push(entry.path());
                }
                let name = entry.file_name().to_string_lossy().into_owned();
                assert!(
                    !(name.starts_with(".hexcal-") || name.ends_with(".tmp")),
                    "a temporary output file was left behind: {name}"
                );
            }
        }
    }
}

/// Checks the failure contract and returns the `error:` line: a non-zero exit, no panic,
/// exactly one `error:` line on stderr and that the last, every line before it starting
/// with one of `informational` but none with `wrote ` (nothing may be written before the
/// error). Every needle must occur in the error line.
pub fn assert_one_error(out: &Output, informational: &[&str], needles: &[&str]) -> String {
    let stderr = text(&out.stderr);
    assert!(
        !out.status.success(),
        "expected a failure, got {:?}\nstderr:\n{stderr}",
        out.status
    );
    assert!(!stderr.contains("panicked"), "panic:\n{stderr}");
    assert!(
        !stderr.contains("RUST_BACKTRACE"),
        "looks like a panic:\n{stderr}"
    );
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    let errors: Vec<&&str> = lines.iter().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(
        errors.len(),
        1,
        "expected exactly one error line:\n{stderr}"
    );
    let error = *errors[0];
    assert_eq!(
        lines.last(),
        Some(&error),
        "the error must be the last line:\n{stderr}"
    );
    for l in &lines[..lines.len() - 1] {
        assert!(
            informational.iter().any(|p| l.starts_with(p)),
            "unexpected line before the error: {l:?}\nstderr:\n{stderr}"
        );
        assert!(
            !l.starts_with("wrote "),
            "something was written before the error: {l:?}"
        );
    }
    for n in needles {
        assert!(
            error.contains(n),
            "the error line does not contain {n:?}:\n{error}"
        );
    }
    error.to_string()
}

/// A zero exit and no panic on stderr.
pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "expected success, got {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        text(&out.stdout),
        text(&out.stderr)
    );
    assert!(!text(&out.stderr).contains("panicked"));
}
