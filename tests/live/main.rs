//! Live measurement over I++ DME: the client against NIST's own server (built with g++,
//! `common::skip` when there is none), the protocol against our simulated CMM and its
//! recorded sessions, `hexcal measure` end to end, and LinuxCNC itself running deployed
//! calibrations (the whole loop: measure, identify, deploy, measure again).
//!
//! One test crate of five (core, cli, live, ui, gpu), so that `cargo test` links the library
//! five times; each file of this folder is a module, and `tests/common` is shared by all.

#[path = "../common/mod.rs"]
mod common;

mod deploy_loop;
mod hostile;
mod linuxcnc;
mod measure;
mod nist;
mod server;
