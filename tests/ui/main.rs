//! The window's state and panels driven through egui_kittest (`common::ui`): the workbench,
//! the analysis tabs, documents and sessions, the import wizard, the real set-ups and the
//! Measure tab.
//!
//! One test crate of five (core, cli, live, ui, gpu), so that `cargo test` links the library
//! five times; each file of this folder is a module, and `tests/common` is shared by all.
#![cfg(feature = "gui")]

#[path = "../common/mod.rs"]
mod common;

mod accuracy;
mod analysis;
mod controller;
mod document;
mod import;
mod jog;
mod measure;
mod real_setups;
mod workbench;
