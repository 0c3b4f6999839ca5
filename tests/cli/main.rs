//! The command line as a user runs it: the real binary in a sandbox (`common::cli`), its
//! outputs, its refusals of bad input (one error naming the file, line and what was expected),
//! its help pages and the HTML report.
//!
//! One test crate of five (core, cli, live, ui, gpu), so that `cargo test` links the library
//! five times; each file of this folder is a module, and `tests/common` is shared by all.

#[path = "../common/mod.rs"]
mod common;

mod accuracy;
mod analysis;
mod bad_input;
mod controller;
mod features;
mod help;
mod ik;
mod readme;
mod real_setups;
mod report;
