//! The DMIS output reader: statements joined across `$` continuations, `FA(label) = FEAT/…`
//! actuals in Cartesian or polar coordinates, `UNITS/` honoured; everything else is skipped
//! and listed.

use std::path::Path;

use nalgebra::Vector3;

use super::file::{FeatureFile, FeatureFormat, Line, source};
use crate::cmm::{Feature, Geometry};
use crate::io::error::FileError;
use crate::io::text::{TextLines, parse_finite};

/// One DMIS statement with continuations joined and comments removed.
struct Statement {
    line: usize,
    text: String,
}

/// Splits DMIS text into statements: `$$` starts a comment, a trailing `$` continues the
/// statement on the next line.
fn statements(
    lines: impl Iterator<Item = Line>,
    path: &Path,
    mut each: impl FnMut(Statement) -> Result<(), FileError>,
) -> Result<(), FileError> {
    let mut current: Option<Statement> = None;
    let mut last_line = 0;
    for l in lines {
        let (n, raw) = l?;
        last_line = n;
        let code = match raw.find("$$") {
            Some(c) => &raw[..c],
            None => raw.as_str(),
        };
        let code = code.trim();
        let (body, continues) = match code.strip_suffix('$') {
            Some(b) => (b.trim_end(), true),
            None => (code, false),
        };
        match &mut current {
            Some(s) => {
                s.text.push(' ');
                s.text.push_str(body);
            }
            None if body.is_empty() && !continues => continue,
            None => {
                current = Some(Statement {
                    line: n,
                    text: body.to_string(),
                })
            }
        }
        if !continues && let Some(s) = current.take() {
            each(s)?;
        }
    }
    if let Some(s) = current {
        return Err(FileError::new(
            path,
            format!("the statement continues ($) past the end of the file (at line {last_line})"),
        )
        .at_line(s.line));
    }
    Ok(())
}

/// DMIS output: `FA(label) = FEAT/PLANE|CIRCLE|POINT|CYLNDR, …` actuals in `CART` or `POL`
/// coordinates; `UNITS/MM|INCH` honoured (inches become mm; other units are refused).
pub fn parse_dmis(text: &str, path: &Path) -> Result<FeatureFile, FileError> {
    dmis_from_lines(TextLines::new(text.as_bytes(), path, "a DMIS file"), path)
}

pub(super) fn dmis_from_lines(
    lines: impl Iterator<Item = Line>,
    path: &Path,
) -> Result<FeatureFile, FileError> {
    let mut units = Units {
        scale: 1.0,
        degrees: true,
    };
    let mut features = Vec::new();
    let mut skipped = Vec::new();
    statements(lines, path, |st| {
        let line = st.line;
        let err = |m: String| FileError::new(path, m).at_line(line);
        let upper = st.text.to_ascii_uppercase();
        if let Some(rest) = upper.strip_prefix("UNITS/") {
            units = units.set(rest, &err)?;
            return Ok(());
        }
        match actual(&st.text, units, &err)? {
            Read::Feature(label, geometry) => features.push(Feature {
                label,
                pose: None,
                geometry,
                source: source(path, line),
            }),
            Read::Skipped(what) => skipped.push((line, what)),
        }
        Ok(())
    })?;
    if features.is_empty() {
        return Err(FileError::new(
            path,
            "no feature actuals (FA(label) = FEAT/…) in this DMIS file",
        ));
    }
    Ok(FeatureFile {
        format: FeatureFormat::Dmis,
        features,
        skipped,
    })
}

/// The units `UNITS/` set: mm per length unit, and whether angles are in degrees.
#[derive(Debug, Clone, Copy)]
struct Units {
    scale: f64,
    degrees: bool,
}

impl Units {
    /// After `UNITS/rest` (`MM|INCH[, ANGDEC|ANGRAD]`); the angle unit stays when not given.
    fn set(self, rest: &str, err: &impl Fn(String) -> FileError) -> Result<Units, FileError> {
        let parts: Vec<&str> = rest.split(',').map(str::trim).collect();
        let scale = match parts.first().copied() {
            Some("MM") => 1.0,
            Some("INCH") => 25.4,
            Some(u) => {
                return Err(err(format!(
                    "unknown length unit '{u}' in UNITS/, expected MM or INCH"
                )));
            }
            None => return Err(err("UNITS/ names no unit, expected MM or INCH".into())),
        };
        let degrees = match parts.get(1) {
            None => self.degrees,
            Some(&"ANGDEC") => true,
            Some(&"ANGRAD") => false,
            Some(other) => {
                return Err(err(format!(
                    "angle unit '{other}' is not supported, expected ANGDEC or ANGRAD"
                )));
            }
        };
        Ok(Units { scale, degrees })
    }
}

/// What a statement other than `UNITS/` is.
enum Read {
    /// A feature actual: its label and geometry (mm).
    Feature(String, Geometry),
    /// Anything else, by its first word (or `FEAT/KIND` of an actual not read).
    Skipped(String),
}

/// A statement as a feature actual `FA(label) = FEAT/KIND, [INNER|OUTER,] CART|POL, …`.
fn actual(text: &str, units: Units, err: &impl Fn(String) -> FileError) -> Result<Read, FileError> {
    let Some((lhs, rhs)) = text.split_once('=') else {
        return Ok(Read::Skipped(first_word(text)));
    };
    let lhs = lhs.trim();
    let rhs = rhs.trim();
    let is_actual = lhs.len() > 3
        && lhs.get(..3).is_some_and(|p| p.eq_ignore_ascii_case("FA("))
        && lhs.ends_with(')');
    if !is_actual || !rhs.to_ascii_uppercase().starts_with("FEAT/") {
        return Ok(Read::Skipped(first_word(text)));
    }
    let label = lhs[3..lhs.len() - 1].trim().to_string();
    if label.is_empty() {
        return Err(err("FA() has an empty label".into()));
    }
    let args: Vec<&str> = rhs[5..].split(',').map(str::trim).collect();
    let kind = args[0].to_ascii_uppercase();
    let mut rest: Vec<&str> = args[1..].to_vec();
    // INNER/OUTER of circles and cylinders says which side was probed; the centre is the same.
    if matches!(kind.as_str(), "CIRCLE" | "CYLNDR")
        && rest
            .first()
            .is_some_and(|a| a.eq_ignore_ascii_case("INNER") || a.eq_ignore_ascii_case("OUTER"))
    {
        rest.remove(0);
    }
    let coords = match rest.first().map(|s| s.to_ascii_uppercase()) {
        Some(c) if c == "CART" || c == "POL" => c,
        other => {
            return Err(err(format!(
                "FA({label}) = FEAT/{kind}: expected CART or POL, found '{}'",
                other.unwrap_or_default()
            )));
        }
    };
    let nums: Vec<f64> = rest[1..]
        .iter()
        .enumerate()
        .map(|(k, s)| {
            parse_finite(s)
                .map_err(|m| err(format!("FA({label}) = FEAT/{kind}, value {}: {m}", k + 1)))
        })
        .collect::<Result<_, _>>()?;
    let need = |n: usize| -> Result<(), FileError> {
        if nums.len() < n {
            Err(err(format!(
                "FA({label}) = FEAT/{kind}: expected at least {n} numbers after {coords}, found {}",
                nums.len()
            )))
        } else {
            Ok(())
        }
    };
    let position = |nums: &[f64]| {
        let (a, b, c) = (nums[0], nums[1], nums[2]);
        let p = if coords == "POL" {
            let ang = if units.degrees { b.to_radians() } else { b };
            Vector3::new(a * ang.cos(), a * ang.sin(), c)
        } else {
            Vector3::new(a, b, c)
        };
        p * units.scale
    };
    let geometry = match kind.as_str() {
        "POINT" => {
            need(3)?;
            Geometry::Point(position(&nums))
        }
        "PLANE" => {
            need(6)?;
            Geometry::Plane {
                point: position(&nums),
                normal: Vector3::new(nums[3], nums[4], nums[5]),
            }
        }
        "CIRCLE" | "CYLNDR" => {
            need(7)?;
            Geometry::Circle {
                center: position(&nums),
                normal: Some(Vector3::new(nums[3], nums[4], nums[5])),
                diameter: Some(nums[6] * units.scale),
            }
        }
        other => return Ok(Read::Skipped(format!("FEAT/{other}"))),
    };
    finite_in_mm(&geometry).map_err(|what| {
        err(format!(
            "FA({label}) = FEAT/{kind}: the {what} is out of range once converted to mm"
        ))
    })?;
    Ok(Read::Feature(label, geometry))
}

/// Which part of a converted geometry is not finite, if any: a finite number in inches
/// can overflow in mm.
fn finite_in_mm(g: &Geometry) -> Result<(), &'static str> {
    let ok = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    match g {
        Geometry::Point(p) if !ok(p) => Err("position"),
        Geometry::Plane { point, .. } if !ok(point) => Err("position"),
        Geometry::Circle { center, .. } if !ok(center) => Err("centre"),
        Geometry::Circle {
            diameter: Some(d), ..
        } if !d.is_finite() => Err("diameter"),
        _ => Ok(()),
    }
}

fn first_word(s: &str) -> String {
    s.split(['/', '(', ' ', '='])
        .next()
        .unwrap_or("")
        .to_ascii_uppercase()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dmis_statements_continuations_comments_and_units() {
        let text = "FILNAM/'x'\nUNITS/INCH, ANGDEC\n$$ a comment\nFA(C1) = FEAT/CIRCLE, INNER, CART, $\n  1.0 , 2.0, 3.0, 0, 0, 1, 0.5 $$ hole\nF(N) = FEAT/POINT, CART, 1, 2, 3\nFA(P) = FEAT/POINT, POL, 2.0, 90, 1.0, 0, 0, 1\nENDFIL\n";
        let f = parse_dmis(text, Path::new("t.dmo")).unwrap();
        assert_eq!(f.features.len(), 2);
        let Geometry::Circle {
            center, diameter, ..
        } = f.features[0].geometry
        else {
            panic!("a circle")
        };
        assert!((center - Vector3::new(25.4, 50.8, 76.2)).norm() < 1e-12);
        assert_eq!(diameter, Some(12.7));
        assert_eq!(f.features[0].source, "t.dmo:4");
        let p = f.features[1].geometry.location();
        assert!((p - Vector3::new(0.0, 50.8, 25.4)).norm() < 1e-9);
        assert_eq!(
            f.skipped.len(),
            3,
            "FILNAM, F(N) and ENDFIL: {:?}",
            f.skipped
        );
    }

    #[test]
    fn dmis_errors_name_the_line() {
        let e = parse_dmis(
            "UNITS/CM\nFA(A)=FEAT/POINT,CART,1,2,3\n",
            Path::new("u.dmo"),
        )
        .unwrap_err();
        assert!(e.to_string().starts_with("u.dmo:1:"), "{e}");
        assert!(e.to_string().contains("CM"), "{e}");
        let e = parse_dmis("FA(A)=FEAT/POINT,CART,1,2,$\n", Path::new("t.dmo")).unwrap_err();
        assert!(e.to_string().contains("past the end"), "{e}");
        let e = parse_dmis(
            "FA(A)=FEAT/CIRCLE,INNER,CART,1,2,3,0,0,1\n",
            Path::new("s.dmo"),
        )
        .unwrap_err();
        assert!(e.to_string().contains("at least 7 numbers"), "{e}");
        let e = parse_dmis("FA(A)=FEAT/POINT,CART,1,NaN,3\n", Path::new("n.dmo")).unwrap_err();
        assert!(
            e.to_string().starts_with("n.dmo:1:") && e.to_string().contains("NaN"),
            "{e}"
        );
    }
}
