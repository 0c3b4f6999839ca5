//! What a LinuxCNC config says of the machine: its length unit, genhexkins' geometry and
//! home ([`Genhex`]), the robot it describes with its stroke from the joints' limits, and the
//! joints' home offsets; each missing or bad value refused naming its key or pin.

use super::config::{IniEntry, LinuxCncConfig, Setp, ini_key, ini_reference, pins};
use crate::controller::linuxcnc::{Genhex, LinearUnits};
use crate::io::error::FileError;
use crate::model::{LEGS, Robot};

impl LinuxCncConfig {
    pub(super) fn entry(&self, section: &str, key: &str) -> Option<&IniEntry> {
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
    pub(super) fn geometry_setps(&self) -> Vec<Option<&Setp>> {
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
