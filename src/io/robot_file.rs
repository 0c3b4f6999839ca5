//! The robot file (TOML, docs/FORMATS.md "Robot file"): nominal and identified models alike.
//!
//! Keys are extracted one by one rather than through a derived struct so that every message
//! names the key and its line. Unknown keys are kept in [`RobotDocument::extra`] and written
//! back, so a calibrated robot file keeps whatever the user's tools put in the original.

use std::path::Path;

use nalgebra::Vector3;

use super::atomic::write_atomic;
use super::error::FileError;
use super::text::comment_block;
use super::text::key_line;
use super::toml_file::{parse_toml_table, read_toml_text};
use crate::model::{LEGS, Pose, Robot, Tool};

const KNOWN_KEYS: [&str; 12] = [
    "name",
    "units",
    "base_joints",
    "platform_joints",
    "leg_offsets",
    "leg_min",
    "leg_max",
    "home",
    "leg_scale",
    "leg_quadratic",
    "leg_reference",
    "tool",
];

/// A robot together with the keys of its file that hexcal does not use.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDocument {
    pub robot: Robot,
    pub extra: toml::Table,
}

/// Reads and checks a robot file.
pub fn read_robot(path: &Path) -> Result<RobotDocument, FileError> {
    let text = read_toml_text(path, "robot file")?;
    parse_robot(&text, path)
}

/// Parses robot-file text; `path` is only used in messages.
pub fn parse_robot(text: &str, path: &Path) -> Result<RobotDocument, FileError> {
    let table = parse_toml_table(text, path, "robot file")?;
    let keys = Keys {
        table: &table,
        text,
        path,
    };
    keys.check_units()?;
    let name = keys.name()?;
    let base_joints = keys.joints("base_joints")?;
    let platform_joints = keys.joints("platform_joints")?;
    let leg_offsets = keys.per_leg("leg_offsets")?.unwrap_or([0.0; LEGS]);
    let leg_scale = keys.per_leg("leg_scale")?.unwrap_or([0.0; LEGS]);
    if let Some(i) = leg_scale.iter().position(|s| *s <= -1.0) {
        return Err(keys.err(
            "leg_scale",
            format!(
                "leg {}: expected a scale above −1 (the leg must lengthen when commanded longer), found {}",
                i + 1,
                leg_scale[i]
            ),
        ));
    }
    let leg_quadratic = keys.per_leg("leg_quadratic")?.unwrap_or([0.0; LEGS]);
    let leg_reference = keys.per_leg("leg_reference")?;
    let tool = keys.tool()?;
    let (leg_min, leg_max) = keys.stroke()?;
    let home = keys.numbers("home", keys.get("home")?, 6)?;
    let robot = Robot {
        name,
        base_joints,
        platform_joints,
        leg_offsets,
        leg_min,
        leg_max,
        home: Pose::from_array(std::array::from_fn(|i| home[i])),
        leg_scale,
        leg_quadratic,
        leg_reference,
        tool,
    };
    keys.check_home(&robot)?;
    let extra = table
        .iter()
        .filter(|(k, _)| !KNOWN_KEYS.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    Ok(RobotDocument { robot, extra })
}

/// A robot file's table with its text and path: each key read and checked, an error naming
/// the key and its line.
struct Keys<'a> {
    table: &'a toml::Table,
    text: &'a str,
    path: &'a Path,
}

impl Keys<'_> {
    fn err(&self, key: &str, msg: String) -> FileError {
        FileError::new(self.path, msg)
            .field(format!("key '{key}'"))
            .at_line_opt(key_line(self.text, key))
    }

    fn get(&self, key: &str) -> Result<&toml::Value, FileError> {
        self.table
            .get(key)
            .ok_or_else(|| self.err(key, "missing; every robot file needs it".into()))
    }

    fn number(&self, key: &str, v: &toml::Value) -> Result<f64, FileError> {
        let x = match v {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(
                    key,
                    format!("expected a number, found {}", other.type_str()),
                ));
            }
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(key, format!("expected a finite number, found {x}")))
        }
    }

    fn numbers(&self, key: &str, v: &toml::Value, n: usize) -> Result<Vec<f64>, FileError> {
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                key,
                format!("expected an array of {n} numbers, found {}", v.type_str()),
            )
        })?;
        if arr.len() != n {
            return Err(self.err(key, format!("expected {n} numbers, found {}", arr.len())));
        }
        arr.iter().map(|x| self.number(key, x)).collect()
    }

    /// Six joint centres `[[x, y, z], …]`.
    fn joints(&self, key: &str) -> Result<[Vector3<f64>; LEGS], FileError> {
        let v = self.get(key)?;
        let rows = v.as_array().ok_or_else(|| {
            self.err(
                key,
                format!("expected {LEGS} rows of [x, y, z], found {}", v.type_str()),
            )
        })?;
        if rows.len() != LEGS {
            return Err(self.err(
                key,
                format!(
                    "expected {LEGS} joints (rows of [x, y, z]), found {}",
                    rows.len()
                ),
            ));
        }
        let mut out = [Vector3::zeros(); LEGS];
        for (i, row) in rows.iter().enumerate() {
            let xyz = self.numbers(key, row, 3).map_err(|e| FileError {
                message: format!("joint {}: {}", i + 1, e.message),
                ..e
            })?;
            out[i] = Vector3::new(xyz[0], xyz[1], xyz[2]);
        }
        Ok(out)
    }

    /// An optional key of one number per leg.
    fn per_leg(&self, key: &str) -> Result<Option<[f64; LEGS]>, FileError> {
        self.table
            .get(key)
            .map(|v| {
                self.numbers(key, v, LEGS)
                    .map(|n| std::array::from_fn(|i| n[i]))
            })
            .transpose()
    }

    /// `units`, when given, is `"mm"`.
    fn check_units(&self) -> Result<(), FileError> {
        let Some(units) = self.table.get("units") else {
            return Ok(());
        };
        match units.as_str() {
            Some("mm") => Ok(()),
            Some(other) => Err(self.err(
                "units",
                format!("only \"mm\" is accepted, found \"{other}\""),
            )),
            None => Err(self.err(
                "units",
                format!("expected \"mm\", found {}", units.type_str()),
            )),
        }
    }

    fn name(&self) -> Result<String, FileError> {
        Ok(match self.table.get("name") {
            None => String::new(),
            Some(v) => v
                .as_str()
                .ok_or_else(|| self.err("name", format!("expected text, found {}", v.type_str())))?
                .to_string(),
        })
    }

    /// `tool`: three numbers a point target, six a frame.
    fn tool(&self) -> Result<Option<Tool>, FileError> {
        let Some(v) = self.table.get("tool") else {
            return Ok(None);
        };
        let len = v.as_array().map_or(0, |a| a.len());
        let n = self
            .numbers("tool", v, if len == 6 { 6 } else { 3 })
            .map_err(|e| FileError {
                message: format!(
                    "{} (tool is [x, y, z] for a point target or [x, y, z, α, β, γ] for a frame)",
                    e.message
                ),
                ..e
            })?;
        Ok(Some(if n.len() == 6 {
            Tool::Frame(Pose::from_array(std::array::from_fn(|i| n[i])))
        } else {
            Tool::Point(Vector3::new(n[0], n[1], n[2]))
        }))
    }

    /// `leg_min` and `leg_max`, with `0 < leg_min < leg_max`.
    fn stroke(&self) -> Result<(f64, f64), FileError> {
        let leg_min = self.number("leg_min", self.get("leg_min")?)?;
        let leg_max = self.number("leg_max", self.get("leg_max")?)?;
        if leg_min <= 0.0 || leg_min >= leg_max {
            return Err(self.err(
                "leg_max",
                format!(
                    "expected 0 < leg_min < leg_max, found leg_min = {leg_min}, leg_max = {leg_max}"
                ),
            ));
        }
        Ok((leg_min, leg_max))
    }

    /// The home pose is no singularity of the joints and gives finite legs.
    fn check_home(&self, robot: &Robot) -> Result<(), FileError> {
        let home_legs = robot.inverse_kinematics(&robot.home);
        if robot.jacobian(&robot.home).determinant().abs() < 1e-9 {
            return Err(self.err(
                "home",
                "the home pose is singular for these joints (check base_joints and platform_joints)"
                    .into(),
            ));
        }
        if home_legs.iter().any(|l| !l.is_finite()) {
            return Err(self.err("home", "the home pose gives non-finite leg lengths".into()));
        }
        Ok(())
    }
}

fn vec3(v: &Vector3<f64>) -> toml::Value {
    toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect())
}

/// The robot file text of `robot`, keeping `extra` keys. Numbers round-trip exactly.
pub fn robot_to_toml(robot: &Robot, extra: &toml::Table, comment: &str) -> String {
    use std::fmt::Write;
    let mut s = comment_block(comment);
    let name = toml::Value::String(robot.name.clone());
    let _ = writeln!(s, "name = {name}");
    let _ = writeln!(s, "units = \"mm\"");
    let rows = |joints: &[Vector3<f64>; LEGS]| {
        joints
            .iter()
            .map(|j| format!("  {},", vec3(j)))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let _ = writeln!(s, "base_joints = [\n{}\n]", rows(&robot.base_joints));
    let _ = writeln!(
        s,
        "platform_joints = [\n{}\n]",
        rows(&robot.platform_joints)
    );
    let offsets = toml::Value::Array(
        robot
            .leg_offsets
            .iter()
            .map(|x| toml::Value::Float(*x))
            .collect(),
    );
    let _ = writeln!(s, "leg_offsets = {offsets}");
    let _ = writeln!(s, "leg_min = {}", toml::Value::Float(robot.leg_min));
    let _ = writeln!(s, "leg_max = {}", toml::Value::Float(robot.leg_max));
    let home = toml::Value::Array(
        robot
            .home
            .to_array()
            .iter()
            .map(|x| toml::Value::Float(*x))
            .collect(),
    );
    let _ = writeln!(s, "home = {home}");
    let floats = |v: &[f64]| toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect());
    // Written only when the legs have such terms, so that a robot of the paper's kind is
    // written exactly as before.
    if robot.has_leg_nonlinearity() || robot.leg_reference.is_some() {
        let _ = writeln!(s, "leg_scale = {}", floats(&robot.leg_scale));
        let _ = writeln!(s, "leg_quadratic = {}", floats(&robot.leg_quadratic));
        let _ = writeln!(
            s,
            "leg_reference = {}",
            floats(&robot.leg_reference_lengths())
        );
    }
    if let Some(tool) = &robot.tool {
        let _ = writeln!(s, "tool = {}", floats(&tool.to_vec()));
    }
    if !extra.is_empty() {
        s.push('\n');
        s.push_str(&toml::to_string(extra).unwrap_or_default());
    }
    s
}

/// Writes `robot` as a robot file, atomically.
pub fn write_robot(
    path: &Path,
    robot: &Robot,
    extra: &toml::Table,
    comment: &str,
) -> Result<(), FileError> {
    write_atomic(path, robot_to_toml(robot, extra, comment).as_bytes())
}

/// The optional key of a calibrated robot file that names the robot file it was identified
/// from (docs/FORMATS.md, "Robot file"): the controller's nominal kinematics, and what
/// `deploy` and `compensate --poses` default to.
pub const CALIBRATED_FROM: &str = "calibrated_from";

impl RobotDocument {
    /// The robot file this one was calibrated from, when it names one: relative to the
    /// folder of `path`, this file's own.
    pub fn calibrated_from(&self, path: &Path) -> Option<std::path::PathBuf> {
        let name = self.extra.get(CALIBRATED_FROM)?.as_str()?;
        let named = Path::new(name);
        Some(if named.is_absolute() {
            named.to_path_buf()
        } else {
            path.parent().unwrap_or(Path::new(".")).join(named)
        })
    }
}

/// `extra` with [`CALIBRATED_FROM`] naming `nominal`, for a robot file written to `out`:
/// relative to `out`'s folder when `nominal` lies below it, else absolute, so the name
/// still resolves when the two are moved together.
pub fn naming_nominal(extra: &toml::Table, nominal: &Path, out: &Path) -> toml::Table {
    let absolute = |p: &Path| std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
    let nominal_abs = absolute(nominal);
    let out_dir = absolute(
        out.parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new(".")),
    );
    let name = nominal_abs
        .strip_prefix(&out_dir)
        .map_or_else(|_| nominal_abs.clone(), Path::to_path_buf);
    let mut extra = extra.clone();
    extra.insert(
        CALIBRATED_FROM.into(),
        toml::Value::String(name.to_string_lossy().into_owned()),
    );
    extra
}
