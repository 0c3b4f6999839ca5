//! Helpers shared by the five test crates, each taking it in from its main.rs with
//! `#[path = "../common/mod.rs"] mod common;`: [`fixtures`] names the files the tests read
//! (the demo robot, the Jugglebot's data, bytes that are no format); [`cli`] runs the real
//! binary in a sandbox and checks what it prints; [`html`] reads the report's tables back; [`proxy`] is a hostile I++ DME peer;
//! [`strategies`] are the shared proptest strategies;
//! [`linuxcnc`] runs LinuxCNC itself headless with hexcal's driver;
//! [`ui`] drives the window through egui_kittest; [`skip`] is the one rule for tests that
//! need a GPU, a display, a C++ compiler or LinuxCNC. No test crate uses every helper.
#![allow(dead_code)]

pub mod cli;
pub mod fixtures;
pub mod html;
pub mod linuxcnc;
pub mod proxy;
pub mod skip;
pub mod strategies;
#[cfg(feature = "gui")]
pub mod ui;
