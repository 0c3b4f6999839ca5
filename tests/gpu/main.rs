//! What needs a GPU adapter or a display (`common::skip`: skipped on a developer's machine
//! without them, a failure under CI): the renderer against its reference image, and the real
//! window under X.
//!
//! One test crate of five (core, cli, live, ui, gpu), so that `cargo test` links the library
//! five times; each file of this folder is a module, and `tests/common` is shared by all.
#![cfg(feature = "gui")]

#[path = "../common/mod.rs"]
mod common;

mod render;
mod window;
