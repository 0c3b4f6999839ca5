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

use std::fmt::Write as _;
use std::ops::Range;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::error::FileError;
use super::text::read_text;
use crate::controller::linuxcnc::{DeployedJoint, Deployment, Genhex, LinearUnits};
use crate::model::{LEGS, Robot};

/// A config file larger than this is no config (and is not read into memory).
const MAX_CONFIG_BYTES: u64 = 8 << 20;
/// The genhexkins joint groups and their coordinates, in the order of its pins.
const GROUPS: [&str; 2] = ["base", "platform"];
const AXES: [&str; 3] = ["x", "y", "z"];

/// One `KEY = VALUE` of an INI file.
#[derive(Debug, Clone)]
struct IniEntry {
    section: String,
    key: String,
    value: String,
    line: usize,
    /// The value's bytes in the file's text.
    span: Range<usize>,
}

/// One `setp PIN VALUE` of a HAL file.
#[derive(Debug, Clone)]
struct Setp {
    /// Index into [`LinuxCncConfig::hal`].
    file: usize,
    line: usize,
    pin: String,
    value: String,
    span: Range<usize>,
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
    entries: Vec<IniEntry>,
    setps: Vec<Setp>,
}

/// The INI key `[section]key`, as messages write it.
fn ini_key(section: &str, key: &str) -> String {
    format!("[{section}]{key}")
}

/// The 36 genhexkins geometry pins, in the order of [`Genhex`]'s arrays.
fn pins() -> Vec<(usize, usize, usize, String)> {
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

fn read_config_text(path: &Path, what: &str) -> Result<String, FileError> {
    if let Ok(meta) = std::fs::metadata(path)
        && meta.len() > MAX_CONFIG_BYTES
    {
        return Err(FileError::new(
            path,
            format!(
                "is {} bytes; {what} is at most {MAX_CONFIG_BYTES} bytes",
                meta.len()
            ),
        ));
    }
    read_text(path, what)
}

/// The lines of `text` with the byte offset where each starts, numbered from 1.
fn lines_with_offsets(text: &str) -> impl Iterator<Item = (usize, usize, &str)> {
    let mut offset = 0;
    text.split_inclusive('\n').enumerate().map(move |(i, raw)| {
        let start = offset;
        offset += raw.len();
        (i + 1, start, raw.trim_end_matches(['\n', '\r']))
    })
}

fn parse_ini(text: &str) -> Vec<IniEntry> {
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

fn parse_setps(file: usize, text: &str) -> Vec<Setp> {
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

impl LinuxCncConfig {
    fn entry(&self, section: &str, key: &str) -> Option<&IniEntry> {
        self.entries
            .iter()
            .find(|e| e.section == section && e.key == key)
    }

    fn ini_error(&self, section: &str, key: &str, line: Option<usize>, msg: String) -> FileError {
        FileError::new(&self.ini.path, msg)
            .field(format!("key '{}'", ini_key(section, key)))
            .at_line_opt(line)
    }

    fn ini_number(&self, section: &str, key: &str) -> Result<Option<f64>, FileError> {
        let Some(e) = self.entry(section, key) else {
            return Ok(None);
        };
        match e.value.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(self.ini_error(
                section,
                key,
                Some(e.line),
                format!("expected a number, found '{}'", e.value),
            )),
        }
    }

    /// `[TRAJ]LINEAR_UNITS`: the machine's length unit.
    pub fn units(&self) -> Result<LinearUnits, FileError> {
        let Some(e) = self.entry("TRAJ", "LINEAR_UNITS") else {
            return Err(self.ini_error(
                "TRAJ",
                "LINEAR_UNITS",
                None,
                "missing; the machine's length unit (mm, inch, cm, m or mm per unit) is needed to read its numbers".into(),
            ));
        };
        LinearUnits::parse(&e.value).ok_or_else(|| {
            self.ini_error(
                "TRAJ",
                "LINEAR_UNITS",
                Some(e.line),
                format!(
                    "unknown unit '{}'; expected mm, inch, cm, m or a number of mm per unit",
                    e.value
                ),
            )
        })
    }

    /// The value of a `setp` pin, an `[SECTION]KEY` value read in the INI.
    fn setp_value(&self, s: &Setp) -> Result<f64, FileError> {
        let file = &self.hal[s.file];
        if let Some((section, key)) = ini_reference(&s.value) {
            let v = self.ini_number(section, key)?.ok_or_else(|| {
                FileError::new(
                    &file.path,
                    format!(
                        "setp {} takes {}, which the INI does not have",
                        s.pin, s.value
                    ),
                )
                .at_line(s.line)
            })?;
            return Ok(v);
        }
        match s.value.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(FileError::new(
                &file.path,
                format!("setp {}: expected a number, found '{}'", s.pin, s.value),
            )
            .at_line(s.line)),
        }
    }

    /// The last `setp` of each genhexkins geometry pin (the last one wins in HAL).
    fn geometry_setps(&self) -> Vec<Option<&Setp>> {
        pins()
            .iter()
            .map(|(_, _, _, pin)| self.setps.iter().rev().find(|s| &s.pin == pin))
            .collect()
    }

    /// genhexkins' geometry and home as this config gives them.
    pub fn genhex(&self) -> Result<Genhex, FileError> {
        let units = self.units()?;
        let setps = self.geometry_setps();
        let missing: Vec<String> = pins()
            .iter()
            .zip(&setps)
            .filter(|(_, s)| s.is_none())
            .map(|((_, _, _, pin), _)| pin.clone())
            .collect();
        if !missing.is_empty() {
            let read: Vec<String> = self
                .hal
                .iter()
                .map(|f| f.name.display().to_string())
                .collect();
            return Err(FileError::new(
                &self.ini.path,
                format!(
                    "no setp for {} of the 36 genhexkins pins: {} (HAL files read: {}{})",
                    missing.len(),
                    missing.join(", "),
                    if read.is_empty() {
                        "none".to_string()
                    } else {
                        read.join(", ")
                    },
                    if self.not_read.is_empty() {
                        String::new()
                    } else {
                        format!("; not read: {}", self.not_read.join(", "))
                    }
                ),
            ));
        }
        let mut joints = [[[0.0; 3]; LEGS]; 2];
        for ((g, n, a, _), s) in pins().into_iter().zip(setps.into_iter().flatten()) {
            joints[g][n][a] = self.setp_value(s)?;
        }
        let home = self.traj_home()?;
        Ok(Genhex {
            units,
            base_joints: joints[0],
            platform_joints: joints[1],
            home,
        })
    }

    /// `[TRAJ]HOME`: x y z a b c, missing trailing numbers 0 as LinuxCNC reads them.
    fn traj_home(&self) -> Result<[f64; 6], FileError> {
        let Some(e) = self.entry("TRAJ", "HOME") else {
            return Err(self.ini_error(
                "TRAJ",
                "HOME",
                None,
                "missing; genhexkins starts its forward kinematics from the home pose, and from all zeros it fails".into(),
            ));
        };
        let mut home = [0.0; 6];
        let words: Vec<&str> = e.value.split_whitespace().collect();
        if words.len() > 6 {
            return Err(self.ini_error(
                "TRAJ",
                "HOME",
                Some(e.line),
                format!(
                    "expected at most 6 numbers (x y z a b c), found {}",
                    words.len()
                ),
            ));
        }
        for (i, w) in words.iter().enumerate() {
            home[i] = match w.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => {
                    return Err(self.ini_error(
                        "TRAJ",
                        "HOME",
                        Some(e.line),
                        format!("expected numbers (x y z a b c), found '{w}'"),
                    ));
                }
            };
        }
        Ok(home)
    }

    /// The robot this config describes (mm, rad), its stroke from the joints' limits where
    /// they are one, else `stroke_mm`, else refused saying so. The second value lists what a
    /// user should know (a HOME_OFFSET the kinematics do not give at home).
    pub fn robot(&self, stroke_mm: Option<(f64, f64)>) -> Result<(Robot, Vec<String>), FileError> {
        let genhex = self.genhex()?;
        let name = self
            .entry("EMC", "MACHINE")
            .map_or_else(|| "LinuxCNC hexapod".to_string(), |e| e.value.clone());
        let nominal = genhex.robot(&name, (0.0, 1.0));
        let struts = nominal.inverse_kinematics(&nominal.home);
        let k = genhex.units.mm_per_unit;
        let stroke = match stroke_mm {
            Some(s) => s,
            None => self.stroke_of_limits(k, &struts)?,
        };
        let mut robot = nominal;
        robot.leg_min = stroke.0;
        robot.leg_max = stroke.1;
        // One line for all joints: a config's HOME_OFFSETs are often one rounded value.
        let mut off = Vec::new();
        for (i, strut) in struts.iter().enumerate() {
            if let Some(offset) = self.ini_number(&format!("JOINT_{i}"), "HOME_OFFSET")? {
                let diff = offset * k - strut;
                if diff.abs() > 1e-3 {
                    off.push((i, diff));
                }
            }
        }
        let mut notes = Vec::new();
        if !off.is_empty() {
            let (lo, hi) = off
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, d)| {
                    (lo.min(*d), hi.max(*d))
                });
            let joints: Vec<String> = off.iter().map(|(i, _)| i.to_string()).collect();
            notes.push(format!(
                "[JOINT_n]HOME_OFFSET of joints {} are {lo:+.4} to {hi:+.4} mm from the strut lengths at [TRAJ]HOME",
                joints.join(", ")
            ));
        }
        Ok((robot, notes))
    }

    /// The common stroke of the six joints' `MIN_LIMIT`/`MAX_LIMIT` (mm), when they are one:
    /// positive strut lengths, the minimum below the maximum, the maximum below ten times the
    /// longest strut at home (LinuxCNC's sample has ±1000, which says "no limit").
    fn stroke_of_limits(&self, k: f64, struts: &[f64; LEGS]) -> Result<(f64, f64), FileError> {
        let longest = struts.iter().copied().fold(0.0, f64::max);
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..LEGS {
            let section = format!("JOINT_{i}");
            let min = self.ini_number(&section, "MIN_LIMIT")?;
            let max = self.ini_number(&section, "MAX_LIMIT")?;
            let (Some(min), Some(max)) = (min, max) else {
                let key = if min.is_none() {
                    "MIN_LIMIT"
                } else {
                    "MAX_LIMIT"
                };
                return Err(self.ini_error(
                    &section,
                    key,
                    None,
                    "missing, so the config gives no stroke; give --stroke MIN:MAX (mm, joint to joint)".into(),
                ));
            };
            let (min_mm, max_mm) = (min * k, max * k);
            let why = if min_mm <= 0.0 {
                Some(("MIN_LIMIT", min, "a strut length must be positive"))
            } else if max_mm <= min_mm {
                Some(("MAX_LIMIT", max, "it must be above MIN_LIMIT"))
            } else if max_mm > 10.0 * longest {
                Some((
                    "MAX_LIMIT",
                    max,
                    "it is more than ten times the longest strut at home",
                ))
            } else {
                None
            };
            if let Some((key, value, reason)) = why {
                let line = self.entry(&section, key).map(|e| e.line);
                return Err(self.ini_error(
                    &section,
                    key,
                    line,
                    format!(
                        "{value} is no stroke ({reason}); give --stroke MIN:MAX (mm, joint to joint)"
                    ),
                ));
            }
            lo = lo.max(min_mm);
            hi = hi.min(max_mm);
        }
        if lo >= hi {
            return Err(FileError::new(
                &self.ini.path,
                "the joints' limits have no stroke in common; give --stroke MIN:MAX (mm, joint to joint)",
            ));
        }
        Ok((lo, hi))
    }

    /// `[JOINT_n]HOME_OFFSET` of every joint as mm, when all six have one.
    pub fn home_offsets_mm(&self) -> Result<Option<[f64; LEGS]>, FileError> {
        let k = self.units()?.mm_per_unit;
        let mut out = [0.0; LEGS];
        for (i, o) in out.iter_mut().enumerate() {
            match self.ini_number(&format!("JOINT_{i}"), "HOME_OFFSET")? {
                Some(x) => *o = x * k,
                None => return Ok(None),
            }
        }
        Ok(Some(out))
    }
}

/// `[SECTION]KEY` in a HAL value: the INI key it names.
fn ini_reference(value: &str) -> Option<(&str, &str)> {
    let rest = value.strip_prefix('[')?;
    let (section, key) = rest.split_once(']')?;
    (!section.is_empty() && !key.is_empty()).then_some((section, key))
}

/// The INI keys a deployment sets, in the order they are written: (section, key, value).
fn deployed_keys(d: &Deployment) -> Vec<(String, String, String)> {
    let u = &d.genhex.units;
    let k = u.mm_per_unit;
    let mut out = vec![
        ("KINS".into(), "KINEMATICS".into(), "genhexkins".into()),
        ("KINS".into(), "JOINTS".into(), LEGS.to_string()),
    ];
    let h = d.genhex.home;
    let home: Vec<String> = h[..3]
        .iter()
        .map(|x| u.write(x * k))
        .chain(h[3..].iter().map(|a| format!("{a}")))
        .collect();
    out.push(("TRAJ".into(), "HOME".into(), home.join(" ")));
    for (i, j) in d.joints.iter().enumerate() {
        let s = format!("JOINT_{i}");
        let w = |x: f64| u.write(x * k);
        out.push((s.clone(), "HOME_OFFSET".into(), w(j.home)));
        out.push((s.clone(), "HOME".into(), w(j.home)));
        out.push((s.clone(), "MIN_LIMIT".into(), w(j.min_limit)));
        out.push((s.clone(), "MAX_LIMIT".into(), w(j.max_limit)));
        out.push((s.clone(), "COMP_FILE".into(), comp_file_name(i)));
        out.push((s, "COMP_FILE_TYPE".into(), "1".into()));
    }
    out
}

/// The compensation file of joint `i`.
pub fn comp_file_name(i: usize) -> String {
    format!("joint-{i}.comp")
}

/// The 36 `setp` values of a deployment, in [`pins`]' order.
fn setp_values(d: &Deployment) -> Vec<String> {
    let u = &d.genhex.units;
    let k = u.mm_per_unit;
    pins()
        .iter()
        .map(|(g, n, a, _)| {
            let joints = if *g == 0 {
                &d.genhex.base_joints
            } else {
                &d.genhex.platform_joints
            };
            u.write(joints[*n][*a] * k)
        })
        .collect()
}

/// `DIR/genhexkins.hal`: the 36 `setp` lines, nothing that loads a module.
pub fn genhexkins_hal(d: &Deployment, source: &str) -> String {
    let mut s = format!(
        "# genhexkins geometry ({}), written by hexcal {} from {source}.\n# Load it after the HAL file that loads [KINS]KINEMATICS.\n",
        d.genhex.units.name,
        env!("CARGO_PKG_VERSION")
    );
    for ((_, n, a, pin), value) in pins().iter().zip(setp_values(d)) {
        if *a == 0 && *n == 0 {
            s.push('\n');
        }
        let _ = writeln!(s, "setp {pin} {value}");
    }
    s
}

/// `DIR/hexcal.ini`: the INI keys hexcal sets, by section.
pub fn hexcal_ini(d: &Deployment, source: &str) -> String {
    let mut s = format!(
        "# The INI keys of a genhexkins config that hexcal {} sets, from {source}\n# ({}; angles in degrees). Merge them into the machine's INI.\n",
        env!("CARGO_PKG_VERSION"),
        d.genhex.units.name
    );
    let mut section = String::new();
    for (sec, key, value) in deployed_keys(d) {
        if sec != section {
            let _ = write!(s, "\n[{sec}]\n");
            section = sec;
        }
        let _ = writeln!(s, "{key} = {value}");
    }
    s
}

/// `DIR/joint-n.comp`: `position forward_trim reverse_trim`, ascending, no header (LinuxCNC
/// stops reading at the first line that is not three numbers).
pub fn comp_file(j: &DeployedJoint, units: &LinearUnits) -> String {
    let k = units.mm_per_unit;
    let mut s = String::with_capacity(j.comp.len() * 48);
    for (l, t) in &j.comp {
        let (l, t) = (units.write(l * k), units.write(t * k));
        let _ = writeln!(s, "{l} {t} {t}");
    }
    s
}

/// `DIR/README.txt`: what each file is, where it goes, and what genhexkins cannot take.
pub fn readme(d: &Deployment, source: &str, copied: Option<&str>) -> String {
    let mut s = format!(
        "hexcal {} deployed {source} to LinuxCNC's genhexkins ({} units).\n\n",
        env!("CARGO_PKG_VERSION"),
        d.genhex.units.name
    );
    s.push_str(
        "genhexkins.hal  the 36 setp lines of the calibrated joints. Put them in place of the\n                genhexkins.base/platform setp lines of your HAL file (after the file that\n                loads [KINS]KINEMATICS).\n\
         hexcal.ini      [KINS], [TRAJ]HOME and each [JOINT_n] HOME_OFFSET, HOME, MIN_LIMIT,\n                MAX_LIMIT, COMP_FILE, COMP_FILE_TYPE. Merge them into your INI.\n\
         joint-n.comp    per joint, a type-1 compensation table (strut length, trim, trim): the\n                trim LinuxCNC adds to the motor command so that the motor goes to the\n                reading the calibrated leg model (offset, scale, quadratic term) needs.\n                Keep them beside the INI (COMP_FILE is relative to it).\n\n",
    );
    if let Some(ini) = copied {
        let _ = writeln!(
            s,
            "{ini} and its HAL files: a copy of your config with only those values changed; every\nother line is as it was. Run it from this folder.\n"
        );
    }
    let _ = writeln!(
        s,
        "The home switch: each joint is given its calibrated strut length when the actuator reads\nits home value (mm): {}.\nThe table's interpolation error is {:.3e} mm at most.\n",
        d.home_readings.map(|h| format!("{h}")).join(", "),
        d.interpolation_error_mm
    );
    s.push_str("What genhexkins cannot take:\n");
    for n in &d.not_taken {
        let _ = writeln!(s, "- {n}");
    }
    s
}

/// One change to a file's text: replace `span` by `text` (an empty span inserts).
struct Edit {
    span: Range<usize>,
    text: String,
}

fn apply(text: &str, mut edits: Vec<Edit>) -> String {
    edits.sort_by_key(|e| e.span.start);
    let mut out = String::with_capacity(text.len() + 256);
    let mut at = 0;
    for e in edits {
        out.push_str(&text[at..e.span.start]);
        out.push_str(&e.text);
        at = e.span.end;
    }
    out.push_str(&text[at..]);
    out
}

/// Whether `old` (as written in the config) is already `new`: the same text, or the same
/// number, so a value that is right keeps its digits and spacing.
fn same_value(old: &str, new: &str) -> bool {
    if old == new {
        return true;
    }
    let nums = |s: &str| -> Option<Vec<f64>> {
        s.split_whitespace()
            .map(|w| w.parse::<f64>().ok())
            .collect()
    };
    matches!((nums(old), nums(new)), (Some(a), Some(b)) if a == b)
}

impl LinuxCncConfig {
    /// The end of the last line of `section` that holds something, where a new key goes;
    /// `None` when the INI has no such section.
    fn section_end(&self, section: &str) -> Option<usize> {
        let mut current = String::new();
        let mut end = None;
        for (_, start, raw) in lines_with_offsets(&self.ini.text) {
            let t = raw.trim();
            if let Some(rest) = t.strip_prefix('[')
                && let Some(close) = rest.find(']')
            {
                current = rest[..close].trim().to_string();
                if current == section {
                    end = Some(start + raw.len());
                }
                continue;
            }
            if current == section && !t.is_empty() {
                end = Some(start + raw.len());
            }
        }
        end
    }

    /// The config with `d`'s values: (name relative to the INI's folder, text) of the INI and
    /// of each HAL file, only the owned values changed (added where missing).
    pub fn updated(&self, d: &Deployment) -> Vec<(PathBuf, String)> {
        let mut ini_edits: Vec<Edit> = Vec::new();
        let mut hal_edits: Vec<Vec<Edit>> = self.hal.iter().map(|_| Vec::new()).collect();
        let newline = if self.ini.text.contains("\r\n") {
            "\r\n"
        } else {
            "\n"
        };
        let mut keys = deployed_keys(d);
        // A setp that takes an INI key is deployed by changing that key.
        let setps = self.geometry_setps();
        let mut missing_setps = Vec::new();
        for (((_, _, _, pin), s), value) in pins().iter().zip(&setps).zip(setp_values(d)) {
            match s {
                Some(s) => match ini_reference(&s.value) {
                    Some((section, key)) => keys.push((section.into(), key.into(), value)),
                    None if !same_value(&s.value, &value) => hal_edits[s.file].push(Edit {
                        span: s.span.clone(),
                        text: value,
                    }),
                    None => {}
                },
                None => missing_setps.push(format!("setp {pin} {value}")),
            }
        }
        let mut appended: Vec<(String, Vec<String>)> = Vec::new();
        for (section, key, value) in keys {
            match self.entry(&section, &key) {
                Some(e) if same_value(&e.value, &value) => {}
                Some(e) => ini_edits.push(Edit {
                    span: e.span.clone(),
                    text: value,
                }),
                None => match self.section_end(&section) {
                    Some(end) => ini_edits.push(Edit {
                        span: end..end,
                        text: format!("{newline}{key} = {value}"),
                    }),
                    None => match appended.iter_mut().find(|(s, _)| *s == section) {
                        Some((_, lines)) => lines.push(format!("{key} = {value}")),
                        None => appended.push((section, vec![format!("{key} = {value}")])),
                    },
                },
            }
        }
        if !missing_setps.is_empty() {
            match self.hal.len().checked_sub(1) {
                Some(last) => {
                    let text = &self.hal[last].text;
                    let lead = if text.is_empty() || text.ends_with('\n') {
                        ""
                    } else {
                        "\n"
                    };
                    hal_edits[last].push(Edit {
                        span: text.len()..text.len(),
                        text: format!(
                            "{lead}# genhexkins geometry added by hexcal\n{}\n",
                            missing_setps.join("\n")
                        ),
                    });
                }
                // No HAL file of the config's own: the deployment's genhexkins.hal, beside
                // the copy, is named in [HAL].
                None => appended.push(("HAL".into(), vec!["HALFILE = genhexkins.hal".into()])),
            }
        }
        let mut ini = apply(&self.ini.text, ini_edits);
        for (section, lines) in appended {
            if !ini.is_empty() && !ini.ends_with('\n') {
                ini.push_str(newline);
            }
            let _ = write!(ini, "{newline}[{section}]{newline}");
            for l in lines {
                let _ = write!(ini, "{l}{newline}");
            }
        }
        let mut out = vec![(self.ini.name.clone(), ini)];
        for (f, edits) in self.hal.iter().zip(hal_edits) {
            out.push((f.name.clone(), apply(&f.text, edits)));
        }
        out
    }
}

/// The files of a deployment: the four kinds of docs/FORMATS.md, and with `config` its
/// updated copy. Names are relative to the output folder.
pub fn deployment_files(
    d: &Deployment,
    source: &str,
    config: Option<&LinuxCncConfig>,
) -> Result<Vec<(PathBuf, String)>, FileError> {
    let mut files = vec![
        (PathBuf::from("genhexkins.hal"), genhexkins_hal(d, source)),
        (PathBuf::from("hexcal.ini"), hexcal_ini(d, source)),
    ];
    for (i, j) in d.joints.iter().enumerate() {
        files.push((
            PathBuf::from(comp_file_name(i)),
            comp_file(j, &d.genhex.units),
        ));
    }
    let copied = config.map(|c| c.ini.name.display().to_string());
    files.push((
        PathBuf::from("README.txt"),
        readme(d, source, copied.as_deref()),
    ));
    if let Some(c) = config {
        let ours: Vec<PathBuf> = files.iter().map(|(n, _)| n.clone()).collect();
        for (name, text) in c.updated(d) {
            if ours.contains(&name) {
                let path = if name == c.ini.name {
                    c.ini.path.clone()
                } else {
                    c.hal
                        .iter()
                        .find(|f| f.name == name)
                        .map_or_else(|| name.clone(), |f| f.path.clone())
                };
                return Err(FileError::new(
                    &path,
                    format!(
                        "has the name of a file hexcal writes beside it ({}); rename it in the config",
                        name.display()
                    ),
                ));
            }
            files.push((name, text));
        }
    }
    Ok(files)
}

/// Writes `files` into `dir` (made if missing), each atomically; returns their paths.
pub fn write_files(dir: &Path, files: &[(PathBuf, String)]) -> Result<Vec<PathBuf>, FileError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| FileError::new(dir, format!("cannot make the folder: {e}")))?;
    let mut out = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| FileError::new(parent, format!("cannot make the folder: {e}")))?;
        }
        write_atomic(&path, text.as_bytes())?;
        out.push(path);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::linuxcnc::deploy;

    fn config(dir: &Path, ini: &str, hal: &str) -> LinuxCncConfig {
        std::fs::write(dir.join("m.ini"), ini).unwrap();
        std::fs::write(dir.join("k.hal"), hal).unwrap();
        read_linuxcnc_config(&dir.join("m.ini")).unwrap()
    }

    fn hal_of(r: &Robot, units: &LinearUnits, reference_first: bool) -> String {
        let g = Genhex::of_robot(r, units.clone());
        let mut s = String::from("loadrt foo\n");
        for (gi, n, a, pin) in pins() {
            let v = if gi == 0 {
                g.base_joints[n][a]
            } else {
                g.platform_joints[n][a]
            };
            if reference_first && gi == 0 && n == 0 && a == 0 {
                let _ = writeln!(s, "setp {pin} [KINS]B0X  # from the INI");
            } else {
                let _ = writeln!(s, "setp   {pin}\t{}", units.write(v * units.mm_per_unit));
            }
        }
        s
    }

    #[test]
    fn a_config_reads_back_the_robot_it_was_written_from() {
        let dir = tempfile::tempdir().unwrap();
        let r = crate::sspm_robot();
        let inch = LinearUnits::inch();
        let b0x = inch.write(r.base_joints[0].x);
        let ini = format!(
            "[EMC]\nMACHINE = test hexapod\n[KINS]\nKINEMATICS = genhexkins\nB0X = {b0x}\n[TRAJ]\nLINEAR_UNITS = inch\nHOME = 0 0 {}\n[HAL]\nHALFILE = LIB:basic_sim.tcl\nHALFILE = k.hal\n",
            inch.write(r.home.position.z)
        );
        let c = config(dir.path(), &ini, &hal_of(&r, &inch, true));
        let (back, notes) = c.robot(Some((r.leg_min, r.leg_max))).unwrap();
        assert!(notes.is_empty(), "{notes:?}");
        assert_eq!(c.not_read, ["LIB:basic_sim.tcl"]);
        assert_eq!(back.name, "test hexapod");
        for i in 0..LEGS {
            assert!((back.base_joints[i] - r.base_joints[i]).norm() < 1e-12);
            assert!((back.platform_joints[i] - r.platform_joints[i]).norm() < 1e-12);
        }
        assert!((back.home.position - r.home.position).norm() < 1e-12);
    }

    #[test]
    fn the_copy_changes_only_the_owned_values() {
        let dir = tempfile::tempdir().unwrap();
        let r = crate::sspm_robot();
        let mm = LinearUnits::mm();
        let ini = "# my machine\r\n[KINS]\r\nKINEMATICS = trivkins\r\nJOINTS = 6\r\n\r\n[TRAJ]\r\nLINEAR_UNITS = mm\r\nHOME = 0 0 100 0 0 0\r\n[JOINT_0]\r\nHOME_OFFSET = 1.0\r\nFERROR = 0.5   \r\n[HAL]\r\nHALFILE = k.hal\r\n";
        let c = config(dir.path(), ini, &hal_of(&r, &mm, false));
        let mut cal = r.clone();
        cal.base_joints[1].y += 0.125;
        let h = r.commanded_legs(&r.home);
        let d = deploy(&cal, h, mm).unwrap();
        let files = c.updated(&d);
        let new_ini = &files[0].1;
        assert!(new_ini.contains("KINEMATICS = genhexkins\r\n"), "{new_ini}");
        assert!(
            new_ini.contains("HOME = 0 0 100 0 0 0\r\n"),
            "kept as written"
        );
        assert!(new_ini.contains("FERROR = 0.5   \r\n"));
        assert!(new_ini.contains("[JOINT_5]\r\nHOME_OFFSET = "), "{new_ini}");
        assert!(new_ini.starts_with("# my machine\r\n[KINS]\r\n"));
        let old_hal: Vec<&str> = c.hal[0].text.lines().collect();
        let new_hal: Vec<&str> = files[1].1.lines().collect();
        let changed: Vec<(&&str, &&str)> = old_hal
            .iter()
            .zip(&new_hal)
            .filter(|(a, b)| a != b)
            .collect();
        assert_eq!(changed.len(), 1, "{changed:?}");
        assert!(changed[0].1.starts_with("setp   genhexkins.base.1.y\t"));
        // Read back, the copy is the calibrated robot.
        for (name, text) in &files {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let again = read_linuxcnc_config(&dir.path().join("m.ini")).unwrap();
        let g = again.genhex().unwrap();
        assert_eq!(g.base_joints[1][1], cal.base_joints[1].y);
        assert_eq!(
            again.home_offsets_mm().unwrap().unwrap()[0],
            d.joints[0].home
        );
    }

    #[test]
    fn a_config_without_its_numbers_is_refused_naming_them() {
        let dir = tempfile::tempdir().unwrap();
        let r = crate::sspm_robot();
        let mm = LinearUnits::mm();
        let hal: String = hal_of(&r, &mm, false)
            .lines()
            .filter(|l| !l.contains("platform.4.z"))
            .map(|l| format!("{l}\n"))
            .collect();
        let ini = "[TRAJ]\nLINEAR_UNITS = mm\nHOME = 0 0 100\n[HAL]\nHALFILE = k.hal\n";
        let e = config(dir.path(), ini, &hal)
            .genhex()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("m.ini")
                && e.contains("genhexkins.platform.4.z")
                && e.contains("1 of the 36"),
            "{e}"
        );
        let e = config(
            dir.path(),
            &ini.replace("= mm", "= furlong"),
            &hal_of(&r, &mm, false),
        )
        .genhex()
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("m.ini:2") && e.contains("[TRAJ]LINEAR_UNITS") && e.contains("furlong"),
            "{e}"
        );
        let limits = "[JOINT_0]\nMIN_LIMIT = -1000\nMAX_LIMIT = 1000\n";
        let c = config(
            dir.path(),
            &format!("{ini}{limits}"),
            &hal_of(&r, &mm, false),
        );
        let e = c.robot(None).unwrap_err().to_string();
        assert!(
            e.contains("m.ini:7") && e.contains("[JOINT_0]MIN_LIMIT") && e.contains("--stroke"),
            "{e}"
        );
    }
}
