//! The one skip rule of the tests that need something from the machine (a GPU adapter, an X
//! display, a C++ compiler, LinuxCNC): without it they print `SKIPPED <what>: <why>` on the
//! terminal and pass, so a laptop without Vulkan can run `cargo test`; under CI (`CI` set and
//! not `false` or `0`, as `.ci/run` sets it) the same lack fails the test, since CI provides
//! them all.

use std::io::Write as _;

/// Whether the tests run under CI.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0")
}

/// Says that `what` cannot run here, and why; panics under CI.
pub fn skip(what: &str, why: &str) {
    if in_ci() {
        panic!("CI must run {what}, but {why}");
    }
    // Straight to the terminal: the harness hides a passing test's output.
    let _ = writeln!(std::io::stderr(), "SKIPPED {what}: {why}");
}

/// The value, or `None` after [`skip`] when it could not be made.
pub fn or_skip<T, E: std::fmt::Display>(what: &str, made: Result<T, E>) -> Option<T> {
    match made {
        Ok(v) => Some(v),
        Err(e) => {
            skip(what, &e.to_string());
            None
        }
    }
}
