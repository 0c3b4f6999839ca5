//! The values that flags take, parsed and checked with a message naming the flag: ranges
//! (`MIN:MAX`), points (`x,y,z`), poses, tools, scales and non-negative numbers. A leaf like
//! `common`, so that two subcommands taking the same kind of value parse it alike.

use anyhow::{Context, Result, bail};

use hexcal::model::{Pose, Tool};

/// `MIN:MAX` or one number (both ends then), non-negative mm; `flag` names the option in
/// the message.
pub fn parse_range(flag: &str, s: &str) -> Result<(f64, f64)> {
    let parse = |t: &str| -> Result<f64> {
        let v: f64 = t
            .trim()
            .parse()
            .with_context(|| format!("{flag}: expected MIN:MAX in mm, found '{s}'"))?;
        if !(v.is_finite() && v >= 0.0) {
            bail!("{flag}: expected non-negative numbers of mm, found '{s}'");
        }
        Ok(v)
    };
    match s.split_once(':') {
        Some((a, b)) => {
            let (lo, hi) = (parse(a)?, parse(b)?);
            if lo > hi {
                bail!("{flag}: MIN must not exceed MAX, found '{s}'");
            }
            Ok((lo, hi))
        }
        None => {
            let v = parse(s)?;
            Ok((v, v))
        }
    }
}

/// A range as `parse_range` reads it, for a flag's default.
pub fn range_text((lo, hi): (f64, f64)) -> String {
    format!("{lo}:{hi}")
}

/// The comma-separated numbers of `s`, each finite; `expected` ends the message naming the
/// first that is not.
fn numbers(flag: &str, s: &str, expected: &str) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    for (k, p) in s.split(',').map(str::trim).enumerate() {
        match p.parse::<f64>() {
            Ok(x) if x.is_finite() => v.push(x),
            _ => bail!(
                "{flag}: value {} ('{p}') is not a finite number; expected {expected}",
                k + 1
            ),
        }
    }
    Ok(v)
}

/// Whether `s` has `count` comma-separated parts; if not, a message saying `what` was
/// expected.
fn check_count(flag: &str, s: &str, count: usize, what: &str) -> Result<()> {
    let found = s.split(',').count();
    if found != count {
        bail!("{flag}: expected {what}, found {found} in '{s}'");
    }
    Ok(())
}

/// A point given on the command line as `x,y,z` (mm) after `flag`, e.g. `--pivot`.
pub fn parse_point(flag: &str, s: &str) -> Result<nalgebra::Vector3<f64>> {
    check_count(flag, s, 3, "three numbers x,y,z (mm)")?;
    let v = numbers(flag, s, "x,y,z (mm)")?;
    Ok(nalgebra::Vector3::new(v[0], v[1], v[2]))
}

/// A pose given on the command line as `x,y,z,alpha,beta,gamma` (mm, rad) after `flag`.
pub fn parse_pose(flag: &str, s: &str) -> Result<Pose> {
    const POSE: &str = "x,y,z,alpha,beta,gamma (mm, rad)";
    check_count(flag, s, 6, &format!("six numbers {POSE}"))?;
    let v = numbers(flag, s, POSE)?;
    Ok(Pose::from_array(std::array::from_fn(|i| v[i])))
}

/// What `--tool` may be where it is given: the numbers it expects (for the messages) and,
/// where a frame is not measured, why six numbers are refused.
pub struct ToolRule<'a> {
    /// The forms accepted, as the messages say them: "x,y,z (mm)".
    pub expected: &'a str,
    /// `None` where a frame tool is accepted; else the sentence refusing six numbers, with
    /// `{s}` for the value given.
    pub no_frame: Option<&'a str>,
}

/// `--tool`: `x,y,z` (mm), or `x,y,z,alpha,beta,gamma` (mm, rad) where frames are measured.
pub fn parse_tool(s: &str, rule: &ToolRule) -> Result<Tool> {
    let v = numbers("--tool", s, rule.expected)?;
    match (v.len(), rule.no_frame) {
        (3, _) => Ok(Tool::Point(nalgebra::Vector3::new(v[0], v[1], v[2]))),
        (6, None) => Ok(Tool::Frame(Pose::from_array(std::array::from_fn(|i| v[i])))),
        (6, Some(why)) => bail!("--tool: {}", why.replace("{s}", s)),
        (n, _) => bail!(
            "--tool: expected {}, found {n} numbers in '{s}'",
            rule.expected
        ),
    }
}

/// `v` itself if finite and not negative; `flag` names the option in the message.
pub fn non_negative(flag: &str, v: f64) -> Result<f64> {
    if !(v.is_finite() && v >= 0.0) {
        bail!("{flag}: expected a finite, non-negative number, found {v}");
    }
    Ok(v)
}

/// A fraction (`0.0005`) or parts per million (`500ppm`), for `--scale-error`.
pub fn parse_scale(s: &str) -> Result<f64> {
    let t = s.trim();
    let (number, factor) = match t.strip_suffix("ppm") {
        Some(n) => (n.trim(), 1e-6),
        None => (t, 1.0),
    };
    match number.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v * factor),
        _ => bail!(
            "--scale-error: expected a non-negative fraction (0.0005) or ppm (500ppm), found '{s}'"
        ),
    }
}
