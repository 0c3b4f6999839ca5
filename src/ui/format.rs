//! How numbers read on screen: mm and rad inside, µm, mrad and degrees where people read
//! them, every figure with its unit. A leaf module: it uses nothing else of `ui`.

/// A length in mm as µm with two decimals (no unit: tables put it in the header).
pub fn um(mm: f64) -> String {
    format!("{:.2}", mm * 1e3)
}

/// An angle in rad as mrad with four decimals (no unit: tables put it in the header).
pub fn mrad(rad: f64) -> String {
    format!("{:.4}", rad * 1e3)
}

/// An angle that a point measurement does not have: blank then (FORMATS.md).
pub fn mrad_opt(rad: Option<f64>) -> String {
    rad.map(mrad).unwrap_or_default()
}

/// A position and angle error with units, e.g. `12.34 µm, 0.0567 mrad`.
pub fn error_pair(position_mm: f64, angle_rad: Option<f64>) -> String {
    match angle_rad {
        Some(a) => format!("{} µm, {} mrad", um(position_mm), mrad(a)),
        None => format!("{} µm", um(position_mm)),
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
        assert_eq!(error_pair(0.0123, Some(0.0004)), "12.30 µm, 0.4000 mrad");
        assert_eq!(count(1, "pose", "poses"), "1 pose");
        assert_eq!(count(3, "pose", "poses"), "3 poses");
    }
}
