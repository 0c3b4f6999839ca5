//! How numbers read on screen: mm and rad inside, µm, mrad and degrees where people read
//! them, every figure with its unit. A leaf module: it uses nothing else of `ui`; the
//! units and decimals of a run's figures are `present`'s, so the window reads as the summary.

use crate::present::{self, ErrorScale};

/// A message as a sentence on screen: its first letter upper-case (errors are written
/// lower-case, as the command line prints them after `error: `).
pub fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}

/// A position error in mm in `scale`'s unit (no unit: tables put it in the header), to the
/// decimals the summary and the report show it with (`present::position`).
pub fn position(scale: &ErrorScale, mm: f64) -> String {
    present::position(scale, mm).text()
}

/// A position and angle error with units, e.g. `12.34 µm, 0.0567 mrad`; no angle for a
/// point measurement.
pub fn error_pair(scale: &ErrorScale, position_mm: f64, angle_rad: Option<f64>) -> String {
    let position = present::position(scale, position_mm).with_unit();
    match angle_rad {
        Some(_) => format!(
            "{position}, {}",
            present::angle(scale, angle_rad).with_unit()
        ),
        None => position,
    }
}

/// An arrow magnification: whole numbers from 10 up.
pub fn magnification(m: f32) -> String {
    if m >= 10.0 {
        format!("{m:.0}")
    } else {
        format!("{m:.1}")
    }
}

/// 1, 2 or 5 times a power of ten, at least `x`.
pub fn nice_ceiling(x: f64) -> f64 {
    let p = 10f64.powf(x.log10().floor());
    for m in [1.0, 2.0, 5.0, 10.0] {
        if m * p >= x * 0.999_999 {
            return m * p;
        }
    }
    10.0 * p
}

/// A count with its noun, singular or plural: `1 pose`, `13 poses`.
pub fn count(n: usize, singular: &str, plural: &str) -> String {
    if n == 1 {
        format!("1 {singular}")
    } else {
        format!("{n} {plural}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_ceilings_are_1_2_5() {
        assert_eq!(nice_ceiling(0.013), 0.02);
        assert_eq!(nice_ceiling(3.0), 5.0);
        assert_eq!(nice_ceiling(10.0), 10.0);
        assert_eq!(nice_ceiling(0.7), 1.0);
    }

    #[test]
    fn units_are_on_the_pair() {
        let small = ErrorScale::of(0.5);
        assert_eq!(
            error_pair(&small, 0.0123, Some(0.0004)),
            "12.30 µm, 0.4000 mrad"
        );
        // A metre-size robot's errors read in mm, its angles to 0.01 mrad.
        assert_eq!(
            error_pair(&ErrorScale::of(52.9), 3.80647, Some(0.0111388)),
            "3.81 mm, 11.14 mrad"
        );
        assert_eq!(count(1, "pose", "poses"), "1 pose");
        assert_eq!(count(3, "pose", "poses"), "3 poses");
    }
}
