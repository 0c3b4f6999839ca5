//! LinuxCNC's `genhexkins` (docs/FORMATS.md, "Deploy to LinuxCNC"): the numbers a LinuxCNC
//! hexapod config holds, from a calibrated robot and back.
//!
//! genhexkins knows joints and nothing else: a joint's position is the full strut length
//! `|p + R a_i − b_i|` (Eq. 1), so it takes the calibrated `base_joints` and
//! `platform_joints` as they are, and its joint positions are the calibrated strut lengths.
//! What the legs add on top (offset, scale, quadratic term: the reading `c` that gives the
//! strut length `l = c + δl + s (c − r) + q (c − r)²`) has no place in genhexkins; it goes
//! into the joint's type-1 compensation table, whose trim LinuxCNC adds to the motor
//! command, so that `motor-pos-cmd − (its value at home) = c − h`: the motor goes where the
//! calibrated model wants it. The home switch fixes the rest: the joint is given the strut
//! length `l(h)` there, `h` being the reading at the switch, and the trim is 0 there because
//! homing applies none.

use crate::model::{LEGS, Pose, Robot, Tool};

/// LinuxCNC reads at most this many lines of a compensation file.
pub const MAX_COMP_LINES: usize = 256;
/// How far the compensation table reaches beyond the stroke, as a share of the stroke: a
/// joint that overshoots a little still finds its trim.
const COMP_MARGIN: f64 = 0.02;

/// A linear unit of a LinuxCNC config (`[TRAJ]LINEAR_UNITS`) and its size in mm.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearUnits {
    /// The config's word for it (`mm`, `inch`, or the number as written).
    pub name: String,
    pub mm_per_unit: f64,
}

impl LinearUnits {
    pub fn mm() -> LinearUnits {
        LinearUnits {
            name: "mm".into(),
            mm_per_unit: 1.0,
        }
    }

    pub fn inch() -> LinearUnits {
        LinearUnits {
            name: "inch".into(),
            mm_per_unit: 25.4,
        }
    }

    /// The unit a config or `--units` names: LinuxCNC's words for mm and inch, `cm`, `m`,
    /// or a positive number of mm per unit. `None` for anything else.
    pub fn parse(word: &str) -> Option<LinearUnits> {
        let w = word.trim();
        let mm_per_unit = match w.to_ascii_lowercase().as_str() {
            "mm" | "metric" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => 1.0,
            "inch" | "in" | "inches" | "imperial" => 25.4,
            "cm" => 10.0,
            "m" | "meter" | "meters" | "metre" | "metres" => 1000.0,
            other => match other.parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => x,
                _ => return None,
            },
        };
        Some(LinearUnits {
            name: w.to_string(),
            mm_per_unit,
        })
    }

    /// `mm` in this unit, written with the fewest digits that give `mm` back exactly when
    /// multiplied by the unit again: a value imported from a config is written back as it
    /// was (13.25 in, not 13.250000000000002), and every value still round-trips.
    pub fn write(&self, mm: f64) -> String {
        let x = mm / self.mm_per_unit;
        for digits in 1..=17 {
            let s = format!("{:.*e}", digits - 1, x);
            if let Ok(back) = s.parse::<f64>()
                && back * self.mm_per_unit == mm
            {
                return plain_decimal(back);
            }
        }
        format!("{x}")
    }

    /// A length in this unit as mm.
    pub fn to_mm(&self, x: f64) -> f64 {
        x * self.mm_per_unit
    }
}

/// `x` as Rust writes an f64 (the shortest text that parses back to it), never in
/// exponent form, which LinuxCNC's INI and HAL readers may not take.
fn plain_decimal(x: f64) -> String {
    let s = format!("{x}");
    if s.contains('e') || s.contains('E') {
        // Rust's `{}` never uses an exponent for f64; kept for safety with odd values.
        format!("{x:.17}")
    } else {
        s
    }
}

/// The geometry and home of a genhexkins machine, in its own units (lengths in machine
/// units, angles in degrees, as LinuxCNC's config holds them).
#[derive(Debug, Clone, PartialEq)]
pub struct Genhex {
    pub units: LinearUnits,
    /// `genhexkins.base.N.x|y|z`: `b_i` in the world frame.
    pub base_joints: [[f64; 3]; LEGS],
    /// `genhexkins.platform.N.x|y|z`: `a_i` in the platform frame.
    pub platform_joints: [[f64; 3]; LEGS],
    /// `[TRAJ]HOME`: x y z (machine units) a b c (degrees).
    pub home: [f64; 6],
}

/// One joint of a deployment, in machine units.
#[derive(Debug, Clone, PartialEq)]
pub struct DeployedJoint {
    /// `HOME_OFFSET` and `HOME`: the calibrated strut length when the actuator reads `h`.
    pub home: f64,
    /// `MIN_LIMIT`, `MAX_LIMIT`: the stroke of readings as calibrated strut lengths.
    pub min_limit: f64,
    pub max_limit: f64,
    /// The type-1 compensation table: (strut length, trim), ascending.
    pub comp: Vec<(f64, f64)>,
}

/// A calibrated robot as genhexkins takes it.
#[derive(Debug, Clone, PartialEq)]
pub struct Deployment {
    pub genhex: Genhex,
    pub joints: [DeployedJoint; LEGS],
    /// `h_n`: the actuators' readings at their home switches (mm).
    pub home_readings: [f64; LEGS],
    /// The largest difference between the table's linear interpolation and the exact trim,
    /// over every leg (mm).
    pub interpolation_error_mm: f64,
    /// What the robot holds that genhexkins cannot take, one sentence each.
    pub not_taken: Vec<String>,
}

/// Why a robot cannot be deployed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DeployError {
    #[error(
        "leg {leg}: the calibrated leg model gives no reading for strut length {length_mm:.6} mm (its quadratic term turns back inside the table)"
    )]
    NoReading { leg: usize, length_mm: f64 },
    #[error(
        "leg {leg}: the calibrated strut length does not grow with the reading over the stroke, so no joint limit or table can follow it"
    )]
    NotMonotonic { leg: usize },
    #[error("home reading of leg {leg} ({reading_mm} mm) is not a finite number")]
    BadHomeReading { leg: usize, reading_mm: f64 },
}

impl Genhex {
    /// The joints and home of `robot` in `units`.
    pub fn of_robot(robot: &Robot, units: LinearUnits) -> Genhex {
        let k = units.mm_per_unit;
        let v = |p: &nalgebra::Vector3<f64>| [p.x / k, p.y / k, p.z / k];
        let h = robot.home.to_array();
        Genhex {
            base_joints: robot.base_joints.each_ref().map(v),
            platform_joints: robot.platform_joints.each_ref().map(v),
            home: [
                h[0] / k,
                h[1] / k,
                h[2] / k,
                h[3].to_degrees(),
                h[4].to_degrees(),
                h[5].to_degrees(),
            ],
            units,
        }
    }

    /// The home pose in mm and rad.
    pub fn home_pose(&self) -> Pose {
        let k = self.units.mm_per_unit;
        let h = self.home;
        Pose::new(
            h[0] * k,
            h[1] * k,
            h[2] * k,
            h[3].to_radians(),
            h[4].to_radians(),
            h[5].to_radians(),
        )
    }

    /// The nominal robot of this config (mm, rad): its joints, its home, no leg terms, and
    /// the stroke given (mm).
    pub fn robot(&self, name: &str, stroke_mm: (f64, f64)) -> Robot {
        let k = self.units.mm_per_unit;
        let v = |p: &[f64; 3]| nalgebra::Vector3::new(p[0] * k, p[1] * k, p[2] * k);
        Robot {
            name: name.to_string(),
            base_joints: self.base_joints.each_ref().map(v),
            platform_joints: self.platform_joints.each_ref().map(v),
            leg_offsets: [0.0; LEGS],
            leg_min: stroke_mm.0,
            leg_max: stroke_mm.1,
            home: self.home_pose(),
            leg_scale: [0.0; LEGS],
            leg_quadratic: [0.0; LEGS],
            leg_reference: None,
            tool: None,
        }
    }
}

/// What genhexkins cannot take of `robot`, in sentences for the README it is deployed with.
fn not_taken(robot: &Robot) -> Vec<String> {
    let mut out = Vec::new();
    match robot.tool {
        Some(Tool::Point(p)) if p.x != 0.0 || p.y != 0.0 => out.push(format!(
            "the tool point ({}, {}, {}) mm: genhexkins' tool offset is along the platform's z only; set the tool's z in LinuxCNC's tool table and mind the rest",
            p.x, p.y, p.z
        )),
        Some(Tool::Frame(f)) if f.position.x != 0.0 || f.position.y != 0.0 || f.angles.norm() != 0.0 => {
            out.push(format!(
                "the tool frame {}: genhexkins' tool offset is a length along the platform's z, without rotation",
                f.describe(6)
            ))
        }
        _ => {}
    }
    out.push(
        "the measuring instrument's frame (the CMM's or tracker's base frame): it is the measurement's, not the machine's, and stays in hexcal".into(),
    );
    out
}

/// `robot`, calibrated, as genhexkins takes it: its joints in `units`, each joint's home and
/// limits as calibrated strut lengths, and a compensation table per leg that makes the motor
/// follow the calibrated reading (module doc). `home_readings` are the actuators' readings
/// at their home switches (mm).
pub fn deploy(
    robot: &Robot,
    home_readings: [f64; LEGS],
    units: LinearUnits,
) -> Result<Deployment, DeployError> {
    for (i, h) in home_readings.iter().enumerate() {
        if !h.is_finite() {
            return Err(DeployError::BadHomeReading {
                leg: i + 1,
                reading_mm: *h,
            });
        }
    }
    let k = units.mm_per_unit;
    let l_home = robot.geometric_from_commanded(&home_readings);
    let l_min = robot.geometric_from_commanded(&[robot.leg_min; LEGS]);
    let l_max = robot.geometric_from_commanded(&[robot.leg_max; LEGS]);
    let mut worst = 0.0_f64;
    let mut joints = Vec::with_capacity(LEGS);
    let r = robot.leg_reference_lengths();
    for i in 0..LEGS {
        // dl/dc = 1 + s + 2q(c − r) is linear in c: positive at both ends of the stroke is
        // positive over it.
        let slope = |c: f64| 1.0 + robot.leg_scale[i] + 2.0 * robot.leg_quadratic[i] * (c - r[i]);
        if !(slope(robot.leg_min) > 0.0 && slope(robot.leg_max) > 0.0) {
            return Err(DeployError::NotMonotonic { leg: i + 1 });
        }
        let (comp, error) = comp_table(robot, i, home_readings[i], l_home[i], l_min[i], l_max[i])?;
        worst = worst.max(error);
        joints.push(DeployedJoint {
            home: l_home[i] / k,
            min_limit: l_min[i] / k,
            max_limit: l_max[i] / k,
            comp: comp.into_iter().map(|(l, t)| (l / k, t / k)).collect(),
        });
    }
    let joints: [DeployedJoint; LEGS] = match joints.try_into() {
        Ok(j) => j,
        Err(_) => unreachable!("one joint per leg"),
    };
    Ok(Deployment {
        genhex: Genhex::of_robot(robot, units),
        joints,
        home_readings,
        interpolation_error_mm: worst,
        not_taken: not_taken(robot),
    })
}

/// Where the actuators' home readings `h_n` came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HomeReadingsFrom {
    /// Given by the user (`--home-legs`).
    Given,
    /// The config's `[JOINT_n]HOME_OFFSET`: the config being calibrated was nominal, so
    /// its strut lengths at home were the readings.
    ConfigHomeOffsets,
    /// The nominal robot's commanded legs at the calibrated robot's home pose.
    NominalAtHome,
}

impl HomeReadingsFrom {
    pub fn describe(self) -> &'static str {
        match self {
            HomeReadingsFrom::Given => "as given",
            HomeReadingsFrom::ConfigHomeOffsets => "the config's [JOINT_n]HOME_OFFSET",
            HomeReadingsFrom::NominalAtHome => "the nominal robot's legs at the home pose",
        }
    }
}

/// The home readings `h_n` (mm), in the order docs/FORMATS.md gives: given, else the
/// config's home offsets, else the nominal robot's legs at `calibrated`'s home; `None` when
/// none of the three is there.
pub fn home_readings(
    given: Option<[f64; LEGS]>,
    config_home_offsets: Option<[f64; LEGS]>,
    nominal: Option<&Robot>,
    calibrated: &Robot,
) -> Option<([f64; LEGS], HomeReadingsFrom)> {
    given
        .map(|h| (h, HomeReadingsFrom::Given))
        .or(config_home_offsets.map(|h| (h, HomeReadingsFrom::ConfigHomeOffsets)))
        .or_else(|| {
            nominal.map(|n| {
                (
                    n.commanded_legs(&calibrated.home),
                    HomeReadingsFrom::NominalAtHome,
                )
            })
        })
}

impl Deployment {
    /// The sentence every front end says after writing a deployment of `files` files to
    /// `dir`.
    pub fn summary(&self, files: usize, dir: &str, from: HomeReadingsFrom) -> String {
        // A precision stage's figure, in µm; below a nanometre the digits say nothing.
        let um = self.interpolation_error_mm * 1e3;
        let within = if um < 0.001 {
            "below 0.001 µm".to_string()
        } else {
            format!("{um:.3} µm")
        };
        format!(
            "deployed to LinuxCNC ({}): {files} files in {dir}; home readings {}; the compensation tables follow the leg model to {within}",
            self.genhex.units.name,
            from.describe(),
        )
    }
}

/// The reading of leg `leg` that gives strut length `length` (mm), by the exact inverse of
/// the leg model.
fn reading(robot: &Robot, leg: usize, length: f64) -> f64 {
    let mut legs = [length; LEGS];
    legs[leg] = length;
    robot.commanded_from_geometric(&legs)[leg]
}

/// The trim of a strut length: `trim(L) = (c(L) − L) − (h − l(h))` (docs/FORMATS.md), 0 at
/// the home strut length `l(h)`.
fn trim(robot: &Robot, leg: usize, length: f64, h: f64, l_home: f64) -> Result<f64, DeployError> {
    let c = reading(robot, leg, length);
    if !c.is_finite() {
        return Err(DeployError::NoReading {
            leg: leg + 1,
            length_mm: length,
        });
    }
    Ok((c - length) - (h - l_home))
}

/// Leg `leg`'s table over the stroke and a little beyond, the home strut length one of its
/// nodes (so the trim there is exactly 0), and the largest interpolation error between nodes
/// (mm, both).
fn comp_table(
    robot: &Robot,
    leg: usize,
    h: f64,
    l_home: f64,
    l_min: f64,
    l_max: f64,
) -> Result<(Vec<(f64, f64)>, f64), DeployError> {
    let margin = COMP_MARGIN * (l_max - l_min);
    let (lo, hi) = (l_min.min(l_home) - margin, l_max.max(l_home) + margin);
    let nodes = MAX_COMP_LINES - 1;
    let step = (hi - lo) / (nodes - 1) as f64;
    let mut positions: Vec<f64> = (0..nodes).map(|j| lo + step * j as f64).collect();
    // The home node replaces a node nearer than a tenth of a step, so none sit too close.
    positions.retain(|p| (p - l_home).abs() > 0.1 * step);
    positions.push(l_home);
    positions.sort_by(f64::total_cmp);
    let table = positions
        .iter()
        .map(|&l| Ok((l, trim(robot, leg, l, h, l_home)?)))
        .collect::<Result<Vec<_>, DeployError>>()?;
    let mut error = 0.0_f64;
    for w in table.windows(2) {
        let (mid, interpolated) = (0.5 * (w[0].0 + w[1].0), 0.5 * (w[0].1 + w[1].1));
        error = error.max((interpolated - trim(robot, leg, mid, h, l_home)?).abs());
    }
    Ok((table, error))
}

impl Deployment {
    /// The trim LinuxCNC interpolates for leg `leg` at strut length `length` (machine units),
    /// as `compute_screw_comp` does: linear between nodes, the end values beyond.
    pub fn interpolated_trim(&self, leg: usize, length: f64) -> f64 {
        let t = &self.joints[leg].comp;
        match t.iter().position(|(l, _)| *l > length) {
            Some(0) => t[0].1,
            None => t.last().map_or(0.0, |(_, trim)| *trim),
            Some(j) => {
                let ((l0, t0), (l1, t1)) = (t[j - 1], t[j]);
                t0 + (t1 - t0) * (length - l0) / (l1 - l0)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn calibrated() -> Robot {
        let mut r = crate::sspm_robot();
        r.leg_offsets = [0.012, -0.008, 0.020, -0.015, 0.005, 0.010];
        r.leg_scale = [3e-4, -2e-4, 1e-4, 5e-4, -4e-4, 2e-4];
        r.leg_quadratic = [2e-6, -1e-6, 3e-6, 0.0, -2e-6, 1e-6];
        r.base_joints[2].x += 0.03;
        r
    }

    #[test]
    fn a_length_is_written_back_as_it_was_read_and_round_trips() {
        let inch = LinearUnits::inch();
        for written in ["13.25", "-22.95", "29.7466", "-26.5", "0", "10.459"] {
            let mm = inch.to_mm(written.parse().unwrap());
            assert_eq!(inch.write(mm), written.trim_start_matches('+'));
        }
        for mm in [107.30000000000001, 1.0 / 3.0, -59.09, 1e-9] {
            let back: f64 = inch.write(mm).parse().unwrap();
            assert_eq!(back * 25.4, mm, "{mm}");
        }
        assert_eq!(LinearUnits::mm().write(107.3), "107.3");
    }

    #[test]
    fn units_are_the_configs_words_or_a_number_of_mm() {
        assert_eq!(LinearUnits::parse("inch").unwrap().mm_per_unit, 25.4);
        assert_eq!(LinearUnits::parse(" MM ").unwrap().mm_per_unit, 1.0);
        assert_eq!(LinearUnits::parse("2.5").unwrap().mm_per_unit, 2.5);
        for bad in ["furlong", "-1", "0", "nan", ""] {
            assert!(LinearUnits::parse(bad).is_none(), "{bad}");
        }
    }

    /// The deployed joint, driven as LinuxCNC drives it: the motor command minus its value at
    /// home is the calibrated reading minus the home reading, at every strut length.
    #[test]
    fn the_motor_follows_the_calibrated_reading_over_the_stroke() {
        let r = calibrated();
        let h = [107.5, 106.0, 108.25, 107.0, 105.5, 109.0];
        let d = deploy(&r, h, LinearUnits::mm()).unwrap();
        assert!(
            d.interpolation_error_mm < 1e-7,
            "{}",
            d.interpolation_error_mm
        );
        for (i, j) in d.joints.iter().enumerate() {
            assert!(j.comp.len() <= MAX_COMP_LINES);
            assert!(j.comp.windows(2).all(|w| w[0].0 < w[1].0));
            assert!(
                d.interpolated_trim(i, j.home).abs() < 1e-12,
                "no trim at home"
            );
            let motor_home = j.home; // + trim 0 + motor offset, which cancels
            for s in 0..=20 {
                let c = r.leg_min + (r.leg_max - r.leg_min) * s as f64 / 20.0;
                let mut legs = [c; LEGS];
                legs[i] = c;
                let l = r.geometric_from_commanded(&legs)[i];
                let motor = l + d.interpolated_trim(i, l);
                assert!(
                    ((motor - motor_home) - (c - h[i])).abs() < 1e-7,
                    "leg {i} at {c}: {} vs {}",
                    motor - motor_home,
                    c - h[i]
                );
            }
            assert!(j.min_limit < j.home && j.home < j.max_limit);
        }
    }

    #[test]
    fn a_robot_of_the_papers_kind_deploys_its_offsets_as_constant_trims() {
        let mut r = crate::sspm_robot();
        r.leg_offsets = [0.1, 0.0, -0.2, 0.0, 0.0, 0.05];
        let h = r.commanded_legs(&r.home);
        let d = deploy(&r, h, LinearUnits::inch()).unwrap();
        for j in &d.joints {
            let worst = j.comp.iter().map(|(_, t)| t.abs()).fold(0.0, f64::max);
            assert!(worst < 1e-12, "{worst}");
        }
        assert!(d.not_taken.iter().any(|s| s.contains("instrument")));
    }

    #[test]
    fn a_quadratic_term_that_turns_back_is_refused_naming_the_leg() {
        let mut r = crate::sspm_robot();
        r.leg_quadratic[3] = -0.05;
        let h = r.commanded_legs(&r.home);
        let e = deploy(&r, h, LinearUnits::mm()).unwrap_err();
        assert!(e.to_string().starts_with("leg 4"), "{e}");
    }
}
