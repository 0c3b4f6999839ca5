//! Helpers shared by the integration tests, each test crate taking it in with `mod common;`:
//! [`cli`] runs the real binary in a sandbox and checks what it prints (tests/bad_input.rs,
//! tests/cli_features.rs); [`ui`] drives the window through egui_kittest (tests/ui.rs,
//! tests/ui_import.rs); [`skip`] is the one rule for tests that need a GPU, a display or a
//! C++ compiler. No test crate uses every helper.
#![allow(dead_code)]

pub mod cli;
pub mod skip;
#[cfg(feature = "gui")]
pub mod ui;
