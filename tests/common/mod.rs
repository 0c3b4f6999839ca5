//! Helpers shared by the integration tests, each test crate taking it in with `mod common;`:
//! [`cli`] runs the real binary in a sandbox and checks what it prints (tests/cli/bad_input.rs,
//! tests/cli/features.rs); [`ui`] drives the window through egui_kittest (tests/ui/workbench.rs,
//! tests/ui/import.rs); [`skip`] is the one rule for tests that need a GPU, a display or a
//! C++ compiler. No test crate uses every helper.
#![allow(dead_code)]

pub mod cli;
pub mod fixtures;
pub mod skip;
#[cfg(feature = "gui")]
pub mod ui;
