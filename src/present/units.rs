//! Units as people read them: inside the library lengths are mm, angles rad, a leg scale a
//! ratio and a quadratic leg term 1/mm; on screen and on paper they are µm, mrad, degrees,
//! ppm and ppm/mm. Every front end takes its units from here, so that a figure reads the
//! same in the summary, the report and the window. A leaf: it uses nothing else of
//! `present`.

use crate::calib::setup::Unit as ParameterUnit;

/// A unit a number is shown in: its symbol and the factor from the library's unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// Empty for a plain number (a weight, a ratio of two figures).
    pub symbol: &'static str,
    pub scale: f64,
}

impl Unit {
    pub const fn new(symbol: &'static str, scale: f64) -> Self {
        Self { symbol, scale }
    }
}

/// Position errors and small lengths (from mm).
pub const UM: Unit = Unit::new("µm", 1e3);
/// Joint coordinates, frame positions, leg lengths.
pub const MM: Unit = Unit::new("mm", 1.0);
/// Errors of a robot that misses by metres.
pub const M: Unit = Unit::new("m", 1e-3);
/// Angle errors (from rad).
pub const MRAD: Unit = Unit::new("mrad", 1e3);
/// Frame and tool angles (from rad).
pub const DEGREE: Unit = Unit::new("°", 180.0 / std::f64::consts::PI);
/// A leg scale (from a ratio): 1 ppm is 1 µm per metre of travel.
pub const PPM: Unit = Unit::new("ppm", 1e6);
/// A quadratic leg term (from 1/mm).
pub const PPM_PER_MM: Unit = Unit::new("ppm/mm", 1e6);
/// A count of standard deviations: a standardized residual, a change over its σ.
pub const SIGMA: Unit = Unit::new("σ", 1.0);
/// A plain number: a weight between 0 and 1, a factor.
pub const PLAIN: Unit = Unit::new("", 1.0);

/// The unit a parameter of the layout is shown in: mm, degrees, ppm, ppm/mm.
pub fn of_parameter(u: ParameterUnit) -> Unit {
    match u {
        ParameterUnit::Mm => MM,
        ParameterUnit::Rad => DEGREE,
        ParameterUnit::Ratio => PPM,
        ParameterUnit::PerMm => PPM_PER_MM,
    }
}

/// A number as it is shown: its value in the library's unit, the unit it is shown in, the
/// digits after the point, and whether its sign is always written (a change).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number {
    pub value: f64,
    pub unit: Unit,
    pub decimals: usize,
    pub signed: bool,
}

impl Number {
    pub fn new(value: f64, unit: Unit, decimals: usize) -> Self {
        Self {
            value,
            unit,
            decimals,
            signed: false,
        }
    }

    /// A change: shown with its sign, `+0.12`.
    pub fn signed(self) -> Self {
        Self {
            signed: true,
            ..self
        }
    }

    /// `value ± sigma`'s precision: two significant digits of σ (see [`sigma_decimals`]).
    pub fn to_sigma(value: f64, sigma: f64, unit: Unit) -> Self {
        Self::new(value, unit, sigma_decimals(sigma * unit.scale))
    }

    /// The value in the unit it is shown in.
    pub fn shown(&self) -> f64 {
        self.value * self.unit.scale
    }

    /// The digits, without the unit (tables put it in the header); `–` for a value that is
    /// not a number, which never reads as a measurement.
    pub fn text(&self) -> String {
        let v = self.shown();
        let d = self.decimals;
        match (v.is_finite(), self.signed) {
            (false, _) => "–".into(),
            (true, true) => format!("{v:+.d$}"),
            (true, false) => format!("{v:.d$}"),
        }
    }

    /// The digits without a `+` even for a change: the command line's fixed-width tables
    /// have always printed them so, and scripts read those columns.
    pub fn unsigned_text(&self) -> String {
        Self {
            signed: false,
            ..*self
        }
        .text()
    }

    /// The digits and the unit, `12.34 µm` (a plain number alone).
    pub fn with_unit(&self) -> String {
        if self.unit.symbol.is_empty() {
            self.text()
        } else {
            format!("{} {}", self.text(), self.unit.symbol)
        }
    }
}

/// Digits after the point so that a standard deviation (in the unit it is shown in) has two
/// significant digits, the usual way to state an uncertainty; 4 when it has none.
pub fn sigma_decimals(sigma: f64) -> usize {
    if sigma.is_finite() && sigma > 0.0 {
        (1.0 - sigma.log10().floor()).clamp(0.0, 8.0) as usize
    } else {
        4
    }
}

/// How a set of errors reads at the robot's scale (docs/FORMATS.md, "Units people read"): the
/// unit and decimals of its positions and angles, chosen once for a whole table from its
/// largest position error, so that a column never mixes units. Below 1 mm (a precision
/// stage) µm to 0.01 and mrad to 0.0001; from 1 mm (a metre-size robot, its errors
/// millimetres) mm to 0.01 and mrad to 0.01; from 1 m, m to 0.0001. Nothing is lost in the
/// small class and no noise digit is shown in the large ones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorScale {
    pub position: Unit,
    pub position_decimals: usize,
    pub angle: Unit,
    pub angle_decimals: usize,
}

impl ErrorScale {
    /// The scale for errors whose largest position error is `largest_mm` (a NaN or none:
    /// the small class).
    pub fn of(largest_mm: f64) -> Self {
        let (position, position_decimals, angle_decimals) = if largest_mm >= 1000.0 {
            (M, 4, 2)
        } else if largest_mm >= 1.0 {
            (MM, 2, 2)
        } else {
            (UM, 2, 4)
        };
        Self {
            position,
            position_decimals,
            angle: MRAD,
            angle_decimals,
        }
    }

    /// The scale of the largest of `errors_mm`.
    pub fn of_all(errors_mm: impl IntoIterator<Item = f64>) -> Self {
        Self::of(
            errors_mm
                .into_iter()
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max),
        )
    }

    pub fn position(&self, mm: f64) -> Number {
        Number::new(mm, self.position, self.position_decimals)
    }

    pub fn angle(&self, rad: f64) -> Number {
        Number::new(rad, self.angle, self.angle_decimals)
    }
}

/// `n` significant digits without trailing zeros: the noise options as the user typed them
/// (0.3, 0.0006), and what is derived from them to a sensible precision.
pub fn significant(v: f64, n: i32) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let d = (n - 1 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let t = format!("{v:.d$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_carry_their_unit() {
        let e = Number::new(0.0123, UM, 2);
        assert_eq!(e.text(), "12.30");
        assert_eq!(e.with_unit(), "12.30 µm");
        assert_eq!(Number::new(-0.0012, UM, 2).signed().text(), "-1.20");
        assert_eq!(Number::new(0.0012, UM, 2).signed().text(), "+1.20");
        assert_eq!(Number::new(0.0012, UM, 2).signed().unsigned_text(), "1.20");
        assert_eq!(Number::new(f64::NAN, MM, 3).with_unit(), "– mm");
        // A leg 0.05 % long is 500 ppm.
        assert_eq!(Number::new(5e-4, PPM, 0).with_unit(), "500 ppm");
        assert_eq!(of_parameter(ParameterUnit::Ratio), PPM);
        assert_eq!(Number::new(0.5, PLAIN, 3).with_unit(), "0.500");
    }

    #[test]
    fn a_sigma_keeps_two_significant_digits() {
        assert_eq!(sigma_decimals(0.15), 2);
        assert_eq!(sigma_decimals(1508.6), 0);
        assert_eq!(sigma_decimals(0.0), 4);
        assert_eq!(Number::to_sigma(-7.8e-4, 1.5e-4, PPM).text(), "-780");
        assert_eq!(significant(0.0006, 4), "0.0006");
        assert_eq!(significant(0.031_527, 3), "0.0315");
        assert_eq!(significant(f64::INFINITY, 3), "–");
    }
}
