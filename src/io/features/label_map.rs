//! The label map (TOML, `role = "pattern"`) that says which feature labels play which role:
//! its reader, which names an unknown role's key and line, and its writer.

use std::fmt::Write as _;
use std::path::Path;

use crate::cmm::Role;
use crate::cmm::assemble::LabelMap;
use crate::io::error::FileError;
use crate::io::text::comment_block;
use crate::io::toml_file::{parse_toml_table, read_toml_text};

/// A label map as TOML, in role order, that [`parse_label_map`] reads back.
pub fn label_map_to_toml(map: &LabelMap, comment: &str) -> String {
    let mut s = comment_block(comment);
    for (role, pattern) in &map.patterns {
        let _ = writeln!(
            s,
            "{} = {}",
            role.name(),
            toml::Value::String(pattern.clone())
        );
    }
    s
}

/// Writes a label map atomically.
pub fn write_label_map(path: &Path, map: &LabelMap, comment: &str) -> Result<(), FileError> {
    crate::io::atomic::write_atomic(path, label_map_to_toml(map, comment).as_bytes())
}

/// Reads a label map (TOML: role = "pattern"). Roles not given keep their default (the
/// role name); an unknown key is an error naming it.
pub fn read_label_map(path: &Path) -> Result<LabelMap, FileError> {
    let text = read_toml_text(path, "label map")?;
    parse_label_map(&text, path)
}

pub fn parse_label_map(text: &str, path: &Path) -> Result<LabelMap, FileError> {
    let table = parse_toml_table(text, path, "label map")?;
    let mut map = LabelMap::default();
    for (key, value) in &table {
        let line = text
            .lines()
            .position(|l| l.trim_start().starts_with(key.as_str()))
            .map(|i| i + 1);
        let Some(role) = Role::parse(key) else {
            let roles: Vec<&str> = Role::ALL.iter().map(|r| r.name()).collect();
            return Err(FileError::new(
                path,
                format!("unknown role, expected one of {}", roles.join(", ")),
            )
            .field(format!("key '{key}'"))
            .at_line_opt(line));
        };
        let Some(pattern) = value.as_str() else {
            return Err(FileError::new(
                path,
                format!(
                    "expected a label pattern in quotes, found {}",
                    value.type_str()
                ),
            )
            .field(format!("key '{key}'"))
            .at_line_opt(line));
        };
        if pattern.trim().is_empty() {
            return Err(FileError::new(path, "the pattern is empty")
                .field(format!("key '{key}'"))
                .at_line_opt(line));
        }
        map.patterns.insert(role, pattern.to_string());
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn label_maps_name_unknown_roles() {
        let m = parse_label_map(
            "base_plane = \"GRUND_EBENE*\"\nplatform_center = \"PL{pose}_MITTE\"\n",
            Path::new("m.toml"),
        )
        .unwrap();
        assert_eq!(m.patterns[&Role::BasePlane], "GRUND_EBENE*");
        assert_eq!(m.patterns[&Role::BaseCenter], "base_center");
        let e = parse_label_map("base_plan = \"X\"\n", Path::new("m.toml")).unwrap_err();
        assert!(
            e.to_string().contains("key 'base_plan'") && e.to_string().starts_with("m.toml:1:"),
            "{e}"
        );
    }
}
