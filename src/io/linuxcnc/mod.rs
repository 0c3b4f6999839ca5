//! LinuxCNC configs (docs/FORMATS.md, "Deploy to LinuxCNC"): reading a machine's INI and the
//! HAL files it names for genhexkins' numbers, and writing a deployment, alone or as a copy
//! of the user's config in which only those numbers changed.
//!
//! A config is the user's work, often hand-edited for years: the copy changes the value
//! text of the keys and `setp` lines hexcal owns and nothing else, byte for byte, and
//! leaves a value whose number is already right as it was written. Values are located
//! while reading (file, line, byte range), so an edit is a splice, never a re-rendering.
//! LinuxCNC's INI is `[SECTION]` headers, `KEY = VALUE` lines and `#` or `;` comments; a HAL
//! file's `setp PIN VALUE` may give `[SECTION]KEY` as the value, which is read (and
//! changed) in the INI.
//!
//! One thing a file: [`config`] (the files read, each value's span), [`machine`] (what
//! the config says of the machine), [`deployment`] (the deployment's files) and [`copy`]
//! (the config's copy with only hexcal's values changed). Every public item is re-exported
//! here, so `io::linuxcnc::…` names all of them.

pub mod config;
pub mod copy;
pub mod deployment;
pub mod machine;

pub use config::{ConfigFile, LinuxCncConfig, read_linuxcnc_config};
pub use deployment::{
    comp_file, comp_file_name, deployment_files, genhexkins_hal, hexcal_ini, readme, write_files,
};

#[cfg(test)]
mod tests;
