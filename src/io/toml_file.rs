//! The opening every TOML reader shares (the robot file, the probe set-up, the label map):
//! the file read with [`read_text`]'s checks, then parsed into a table, a syntax error
//! placed at its `file:line`. Said once so the three readers' messages cannot drift apart.

use std::path::Path;

use super::error::FileError;
use super::text::{line_of_offset, read_text};

/// Reads `path` as the text of a TOML file holding `what` (e.g. "robot file"): a missing,
/// empty or binary file is reported as "cannot read a {what} (TOML): …".
pub fn read_toml_text(path: &Path, what: &str) -> Result<String, FileError> {
    read_text(path, &format!("a {what} (TOML)"))
}

/// Parses `text` as a TOML table; a syntax error becomes "not a valid TOML {what}: …" at the
/// line where the parser stopped. `path` is only used in messages.
pub fn parse_toml_table(text: &str, path: &Path, what: &str) -> Result<toml::Table, FileError> {
    toml::from_str(text).map_err(|e: toml::de::Error| {
        let line = e.span().map(|s| line_of_offset(text, s.start));
        FileError::new(
            path,
            format!("not a valid TOML {what}: {}", e.message().trim()),
        )
        .at_line_opt(line)
    })
}
