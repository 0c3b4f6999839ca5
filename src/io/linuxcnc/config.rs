//! A LinuxCNC config as read ([`LinuxCncConfig`]): the INI's `KEY = VALUE` entries and the
//! `setp` lines of the HAL files it names that are in its folder, each with its file, line
//! and the byte span of its value, so that a copy can change a value by a splice.

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::io::error::FileError;
use crate::io::text::read_text;
use crate::model::LEGS;

/// A config file larger than this is no config (and is not read into memory).
const MAX_CONFIG_BYTES: u64 = 8 << 20;

/// The genhexkins joint groups and their coordinates, in the order of its pins.
const GROUPS: [&str; 2] = ["base", "platform"];

const AXES: [&str; 3] = ["x", "y", "z"];

/// One `KEY = VALUE` of an INI file.
#[derive(Debug, Clone)]
pub(super) struct IniEntry {
    pub(super) section: String,
    pub(super) key: String,
    pub(super) value: String,
    pub(super) line: usize,
    /// The value's bytes in the file's text.
    pub(super) span: Range<usize>,
}

/// One `setp PIN VALUE` of a HAL file.
#[derive(Debug, Clone)]
pub(super) struct Setp {
    /// Index into [`LinuxCncConfig::hal`].
    pub(super) file: usize,
    pub(super) line: usize,
    pub(super) pin: String,
    pub(super) value: String,
    pub(super) span: Range<usize>,
}

/// A file of a config: where it is, its name relative to the INI's folder, its text.
#[derive(Debug, Clone)]
pub struct ConfigFile {
    pub path: PathBuf,
    /// The name the INI gives it (relative to the INI's folder), or the INI's own file name.
    pub name: PathBuf,
    pub text: String,
}

/// A LinuxCNC config as read: the INI and the HAL files it names that are in its folder.
#[derive(Debug, Clone)]
pub struct LinuxCncConfig {
    pub ini: ConfigFile,
    pub hal: Vec<ConfigFile>,
    /// HAL files the INI names that are not in its folder (LinuxCNC's library, others).
    pub not_read: Vec<String>,
    pub(super) entries: Vec<IniEntry>,
    pub(super) setps: Vec<Setp>,
}

/// The INI key `[section]key`, as messages write it.
pub(super) fn ini_key(section: &str, key: &str) -> String {
    format!("[{section}]{key}")
}

/// The 36 genhexkins geometry pins, in the order of [`Genhex`]'s arrays.
pub(super) fn pins() -> Vec<(usize, usize, usize, String)> {
    let mut out = Vec::new();
    for (g, group) in GROUPS.iter().enumerate() {
        for n in 0..LEGS {
            for (a, axis) in AXES.iter().enumerate() {
                out.push((g, n, a, format!("genhexkins.{group}.{n}.{axis}")));
            }
        }
    }
    out
}

/// `[SECTION]KEY` in a HAL value: the INI key it names.
pub(super) fn ini_reference(value: &str) -> Option<(&str, &str)> {
    let rest = value.strip_prefix('[')?;
    let (section, key) = rest.split_once(']')?;
    (!section.is_empty() && !key.is_empty()).then_some((section, key))
}

pub(super) fn read_config_text(path: &Path, what: &str) -> Result<String, FileError> {
    let size = std::fs::metadata(path).map_or(0, |m| m.len());
    if size > MAX_CONFIG_BYTES {
        return Err(FileError::new(
            path,
            format!("is {size} bytes; {what} is at most {MAX_CONFIG_BYTES} bytes"),
        ));
    }
    read_text(path, what)
}

/// The lines of `text` with the byte offset where each starts, numbered from 1.
pub(super) fn lines_with_offsets(text: &str) -> impl Iterator<Item = (usize, usize, &str)> {
    let mut offset = 0;
    text.split_inclusive('\n').enumerate().map(move |(i, raw)| {
        let start = offset;
        offset += raw.len();
        (i + 1, start, raw.trim_end_matches(['\n', '\r']))
    })
}

pub(super) fn parse_ini(text: &str) -> Vec<IniEntry> {
    let mut section = String::new();
    let mut out = Vec::new();
    for (line, start, raw) in lines_with_offsets(text) {
        let t = raw.trim_start();
        if t.is_empty() || t.starts_with('#') || t.starts_with(';') {
            continue;
        }
        if let Some(rest) = t.strip_prefix('[') {
            if let Some(end) = rest.find(']') {
                section = rest[..end].trim().to_string();
            }
            continue;
        }
        let Some(eq) = raw.find('=') else { continue };
        let key = raw[..eq].trim().to_string();
        let after = &raw[eq + 1..];
        let value = after.trim();
        let lead = after.len() - after.trim_start().len();
        let begin = start + eq + 1 + lead;
        out.push(IniEntry {
            section: section.clone(),
            key,
            value: value.to_string(),
            line,
            span: begin..begin + value.len(),
        });
    }
    out
}

pub(super) fn parse_setps(file: usize, text: &str) -> Vec<Setp> {
    let mut out = Vec::new();
    for (line, start, raw) in lines_with_offsets(text) {
        let code = raw.split('#').next().unwrap_or("");
        let mut words = Vec::new();
        let mut rest = code;
        let mut at = 0;
        while let Some(i) = rest.find(|c: char| !c.is_whitespace()) {
            let word_start = at + i;
            let len = rest[i..]
                .find(char::is_whitespace)
                .unwrap_or(rest.len() - i);
            words.push((word_start, &code[word_start..word_start + len]));
            at = word_start + len;
            rest = &code[at..];
        }
        if let [(_, "setp"), (_, pin), (v_at, value)] = words.as_slice() {
            out.push(Setp {
                file,
                line,
                pin: pin.to_string(),
                value: value.to_string(),
                span: start + v_at..start + v_at + value.len(),
            });
        }
    }
    out
}

/// Reads a LinuxCNC config: the INI at `ini` and the HAL files of its `[HAL]HALFILE` and
/// `POSTGUI_HALFILE` keys that are in its folder (LinuxCNC's `LIB:` files are not the
/// machine's own and are left alone).
pub fn read_linuxcnc_config(ini: &Path) -> Result<LinuxCncConfig, FileError> {
    let text = read_config_text(ini, "a LinuxCNC INI file")?;
    let entries = parse_ini(&text);
    let dir = ini.parent().unwrap_or(Path::new("."));
    let mut hal = Vec::new();
    let mut not_read = Vec::new();
    let mut setps = Vec::new();
    for e in entries
        .iter()
        .filter(|e| e.section == "HAL" && (e.key == "HALFILE" || e.key == "POSTGUI_HALFILE"))
    {
        let Some(name) = e.value.split_whitespace().next() else {
            continue;
        };
        let relative = Path::new(name);
        let path = dir.join(relative);
        let inside = !name.starts_with("LIB:")
            && relative.is_relative()
            && !relative
                .components()
                .any(|c| matches!(c, std::path::Component::ParentDir));
        if !inside || !path.is_file() {
            not_read.push(name.to_string());
            continue;
        }
        let text = read_config_text(&path, "a HAL file")?;
        setps.extend(parse_setps(hal.len(), &text));
        hal.push(ConfigFile {
            path,
            name: relative.to_path_buf(),
            text,
        });
    }
    Ok(LinuxCncConfig {
        ini: ConfigFile {
            path: ini.to_path_buf(),
            name: PathBuf::from(ini.file_name().unwrap_or_default()),
            text,
        },
        hal,
        not_read,
        entries,
        setps,
    })
}
