//! Files of a live measurement (docs/FORMATS.md, "Live measurement"): the probe set-up TOML
//! (every key optional, the defaults are [`ProbeSetup::default`]) and the robot-state file
//! through which a move command tells the simulated CMM where the legs are (one line
//! `l1,l2,l3,l4,l5,l6`, mm).

use std::path::Path;

use super::error::FileError;
use super::text::{key_line, parse_finite, read_text};
use super::toml_file::{parse_toml_table, read_toml_text};
use crate::cmm::probing::ProbeSetup;
use crate::model::{LEGS, Pose};

/// Reads a probe set-up file.
pub fn read_probe_setup(path: &Path) -> Result<ProbeSetup, FileError> {
    let text = read_toml_text(path, "probe set-up")?;
    parse_probe_setup(&text, path)
}

/// Parses probe set-up text; `path` is only used in messages.
pub fn parse_probe_setup(text: &str, path: &Path) -> Result<ProbeSetup, FileError> {
    let table = parse_toml_table(text, path, "probe set-up")?;
    let err = |key: &str, msg: String| {
        FileError::new(path, msg)
            .field(format!("key '{key}'"))
            .at_line_opt(key_line(text, key))
    };
    let number = |key: &str, v: &toml::Value| -> Result<f64, FileError> {
        match v {
            toml::Value::Float(f) if f.is_finite() => Ok(*f),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(err(
                key,
                format!("expected a number, found {}", other.type_str()),
            )),
        }
    };
    let mut s = ProbeSetup::default();
    for (key, v) in &table {
        let k = key.as_str();
        match k {
            "base_pose" => {
                let arr = v.as_array().filter(|a| a.len() == 6).ok_or_else(|| {
                    err(
                        k,
                        "expected [x, y, z, alpha, beta, gamma] (mm, rad): machine_from_base"
                            .into(),
                    )
                })?;
                let mut p = [0.0; 6];
                for (i, x) in arr.iter().enumerate() {
                    p[i] = number(k, x)?;
                }
                s.base_pose = Pose::from_array(p);
            }
            "park_mm" => {
                let arr = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                    err(
                        k,
                        "expected [x, y, z] (mm): where the probe waits while the robot moves"
                            .into(),
                    )
                })?;
                let mut p = nalgebra::Vector3::zeros();
                for (i, x) in arr.iter().enumerate() {
                    p[i] = number(k, x)?;
                }
                s.park_mm = Some(p);
            }
            "work_volume_mm" => {
                let shape = || {
                    err(
                        k,
                        "expected [[x, y, z], [x, y, z]] (mm): the work volume's lower and upper corners"
                            .into(),
                    )
                };
                let corners = v.as_array().filter(|a| a.len() == 2).ok_or_else(shape)?;
                let mut box_mm = [nalgebra::Vector3::zeros(); 2];
                for (c, corner) in corners.iter().enumerate() {
                    let xyz = corner
                        .as_array()
                        .filter(|a| a.len() == 3)
                        .ok_or_else(shape)?;
                    for (i, x) in xyz.iter().enumerate() {
                        box_mm[c][i] = number(k, x)?;
                    }
                }
                s.work_volume_mm = Some(box_mm);
            }
            "points_per_plane" | "points_per_circle" => {
                let n = v
                    .as_integer()
                    .filter(|n| (0..=10_000).contains(n))
                    .ok_or_else(|| {
                        err(k, format!("expected a whole number of points, found {v}"))
                    })? as usize;
                if k == "points_per_plane" {
                    s.points_per_plane = n;
                } else {
                    s.points_per_circle = n;
                }
            }
            _ => match number_slot(&mut s, k) {
                Some(Slot::Required(slot)) => *slot = number(k, v)?,
                Some(Slot::Optional(slot)) => *slot = Some(number(k, v)?),
                None => {
                    return Err(err(
                        k,
                        format!("unknown key; a probe set-up has {}", SETUP_KEYS.join(", ")),
                    ));
                }
            },
        }
    }
    s.validate().map_err(|e| err(e.key, e.message))?;
    Ok(s)
}

/// Where a key of one number goes in a probe set-up: a value with a default, or one that
/// is absent unless given.
enum Slot<'s> {
    Required(&'s mut f64),
    Optional(&'s mut Option<f64>),
}

/// The slot of a key of one number; `None` for a key that is not one.
fn number_slot<'s>(s: &'s mut ProbeSetup, key: &str) -> Option<Slot<'s>> {
    Some(match key {
        "base_points_radius_mm" => Slot::Required(&mut s.base_points_radius_mm),
        "platform_points_radius_mm" => Slot::Required(&mut s.platform_points_radius_mm),
        "base_marker_mm" => Slot::Required(&mut s.base_marker_mm),
        "platform_marker_mm" => Slot::Required(&mut s.platform_marker_mm),
        "hole_diameter_mm" => Slot::Required(&mut s.hole_diameter_mm),
        "hole_depth_mm" => Slot::Required(&mut s.hole_depth_mm),
        "clearance_mm" => Slot::Required(&mut s.clearance_mm),
        "tip_radius_mm" => Slot::Required(&mut s.tip_radius_mm),
        "max_flatness_mm" => Slot::Required(&mut s.max_flatness_mm),
        "move_speed_mm_s" => Slot::Optional(&mut s.move_speed_mm_s),
        "probe_speed_mm_s" => Slot::Optional(&mut s.probe_speed_mm_s),
        "move_accel_mm_s2" => Slot::Optional(&mut s.move_accel_mm_s2),
        "probe_accel_mm_s2" => Slot::Optional(&mut s.probe_accel_mm_s2),
        "point_tolerance_mm" => Slot::Optional(&mut s.point_tolerance_mm),
        "approach_mm" => Slot::Optional(&mut s.approach_mm),
        _ => return None,
    })
}

/// The keys of a probe set-up, in the order docs/FORMATS.md lists them.
pub const SETUP_KEYS: [&str; 20] = [
    "base_pose",
    "base_points_radius_mm",
    "platform_points_radius_mm",
    "base_marker_mm",
    "platform_marker_mm",
    "hole_diameter_mm",
    "hole_depth_mm",
    "points_per_plane",
    "points_per_circle",
    "clearance_mm",
    "tip_radius_mm",
    "move_speed_mm_s",
    "probe_speed_mm_s",
    "move_accel_mm_s2",
    "probe_accel_mm_s2",
    "approach_mm",
    "park_mm",
    "point_tolerance_mm",
    "max_flatness_mm",
    "work_volume_mm",
];

/// Reads the robot-state file: one line `l1,l2,l3,l4,l5,l6` (mm).
pub fn read_robot_state(path: &Path) -> Result<[f64; LEGS], FileError> {
    let text = read_text(path, "a robot-state file (l1,…,l6 in mm)")?;
    parse_robot_state(&text, path)
}

/// Parses robot-state text; `path` is only used in messages.
pub fn parse_robot_state(text: &str, path: &Path) -> Result<[f64; LEGS], FileError> {
    let (index, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| !l.trim().is_empty())
        .ok_or_else(|| FileError::new(path, "empty; expected one line l1,l2,l3,l4,l5,l6 (mm)"))?;
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != LEGS {
        return Err(FileError::new(
            path,
            format!(
                "expected {LEGS} leg lengths l1,…,l6 (mm), found {} value(s)",
                cells.len()
            ),
        )
        .at_line(index + 1));
    }
    let mut legs = [0.0; LEGS];
    for (i, c) in cells.iter().enumerate() {
        legs[i] = parse_finite(c).map_err(|m| {
            FileError::new(path, m.to_string())
                .at_line(index + 1)
                .field(format!("l{}", i + 1))
        })?;
    }
    Ok(legs)
}

/// The line a move command writes: legs in round-trip digits.
pub fn robot_state_line(legs: &[f64; LEGS]) -> String {
    legs.iter()
        .map(|l| format!("{l:?}"))
        .collect::<Vec<_>>()
        .join(",")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_reads_and_unknown_ones_are_named() {
        let p = Path::new("s.toml");
        let s = parse_probe_setup(
            "base_pose = [1, 2, 3, 0.1, 0.2, 0.3]\npoints_per_plane = 5\nhole_diameter_mm = 8\n\
             tip_radius_mm = 3.0\nmove_speed_mm_s = 500",
            p,
        )
        .unwrap();
        assert_eq!(s.points_per_plane, 5);
        assert_eq!(s.hole_diameter_mm, 8.0);
        assert_eq!(s.move_speed_mm_s, Some(500.0));
        assert_eq!(s.base_pose.to_array(), [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]);
        assert_eq!(parse_probe_setup("", p).unwrap(), ProbeSetup::default());
        let e = parse_probe_setup("clearance_mm = 20\nhole_dept_mm = 2", p).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.to_string().contains("hole_dept_mm"), "{e}");
        let e = parse_probe_setup("points_per_circle = 2", p).unwrap_err();
        assert!(e.to_string().contains("at least 3"), "{e}");
        let e = parse_probe_setup("base_pose = [1, 2]", p).unwrap_err();
        assert!(e.to_string().contains("machine_from_base"), "{e}");

        let s = parse_probe_setup("approach_mm = 1.5\npark_mm = [0, -100, 400.5]", p).unwrap();
        assert_eq!(s.approach(), 1.5);
        assert_eq!(s.park_mm, Some(nalgebra::Vector3::new(0.0, -100.0, 400.5)));
        // Half the room between a 3 mm tip and the wall of a 10 mm hole.
        let nist = parse_probe_setup("tip_radius_mm = 3", p).unwrap();
        assert_eq!(nist.approach(), 1.0);
        let e = parse_probe_setup("tip_radius_mm = 3\napproach_mm = 2", p).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.to_string().contains("below 2 mm"), "{e}");
        let e = parse_probe_setup("park_mm = [1, 2]", p).unwrap_err();
        assert!(e.to_string().contains("[x, y, z]"), "{e}");
    }

    #[test]
    fn robot_state_round_trips_and_names_bad_cells() {
        let legs = [300.1, 300.2, 0.1 + 0.2, 301.0, 302.0, 303.0];
        let p = Path::new("state");
        assert_eq!(
            parse_robot_state(&robot_state_line(&legs), p).unwrap(),
            legs
        );
        assert_eq!(
            parse_robot_state("\n1,2,3,4,5,6\n", p).unwrap(),
            [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
        );
        let e = parse_robot_state("1,2,x,4,5,6", p).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("l3"));
        assert!(parse_robot_state("1,2,3", p).is_err());
        assert!(parse_robot_state("", p).is_err());
    }
}
