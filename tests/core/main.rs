//! The model core without a window: kinematics, identification, the file formats and their
//! fuzzing, CMM features and QIF, planning, the real set-ups, the README's library example and
//! the architecture rules over `src/`.
//!
//! One test crate of five (core, cli, live, ui, gpu), so that `cargo test` links the library
//! five times; each file of this folder is a module, and `tests/common` is shared by all.

#[path = "../common/mod.rs"]
mod common;

mod architecture;
mod cmm;
mod fuzz_parsers;
mod identification;
mod io_formats;
mod kinematics;
mod library_example;
mod measured_orientation;
mod plan;
mod qif;
mod real_setups;
