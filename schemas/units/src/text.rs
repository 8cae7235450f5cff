//! The typed units of delimited IMU text, one model for the recorder's text driver (rig file
//! `csv.*_unit`) and the analyzer's importer (`--*-unit`): each parses the spellings of
//! [`crate::parse_unit`], prints its canonical spelling, and converts one value to SI by one
//! multiplication or division by a documented constant.
//!
//! | unit | value `v` | SI |
//! |---|---|---|
//! | [`AccelUnit::Mps2`] / `G` / `Counts { lsb_per_g: L }` | m/s^2, g, counts | `v`, `v * STANDARD_GRAVITY_MPS2`, `v / L * STANDARD_GRAVITY_MPS2` |
//! | [`GyroUnit::Radps`] / `Dps` / `Counts { lsb_per_dps: L }` | rad/s, deg/s, counts | `v`, `v * DEG_TO_RAD`, `v / L * DEG_TO_RAD` |
//! | [`MagUnit`] | T, uT, nT, G, mG | `v`, `v * 1e-6`, `v * 1e-9`, `v * 1e-4`, `v * 1e-7` |
//! | [`TimeUnit`] | s, ms, us, ns | nanoseconds: `v * 1e9`, `1e6`, `1e3`, `1` |

use std::fmt;
use std::str::FromStr;

use crate::{DEG_TO_RAD, STANDARD_GRAVITY_MPS2, TextUnit, UnitError, UnitGroup, parse_unit};

/// Unit of the accelerometer columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AccelUnit {
    /// m/s^2 (no conversion).
    Mps2,
    /// Multiples of standard gravity.
    G,
    /// Raw counts with a nominal sensitivity in LSB per g.
    Counts {
        /// Nominal LSB per g.
        lsb_per_g: f64,
    },
}

/// Unit of the gyroscope columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GyroUnit {
    /// rad/s (no conversion).
    Radps,
    /// deg/s.
    Dps,
    /// Raw counts with a nominal sensitivity in LSB per deg/s.
    Counts {
        /// Nominal LSB per deg/s.
        lsb_per_dps: f64,
    },
}

/// Unit of the magnetometer columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MagUnit {
    /// Tesla.
    Tesla,
    /// Microtesla (the usual unit of IMU magnetometers).
    Microtesla,
    /// Nanotesla.
    Nanotesla,
    /// Gauss (1e-4 T).
    Gauss,
    /// Milligauss (1e-7 T).
    Milligauss,
}

/// Unit of the time column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeUnit {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
}

impl AccelUnit {
    /// Converts one value to m/s^2.
    pub fn to_mps2(self, v: f64) -> f64 {
        match self {
            Self::Mps2 => v,
            Self::G => v * STANDARD_GRAVITY_MPS2,
            Self::Counts { lsb_per_g } => v / lsb_per_g * STANDARD_GRAVITY_MPS2,
        }
    }

    /// The nominal sensitivity, LSB per g (0 = not counts).
    pub fn lsb_per_g(self) -> f64 {
        match self {
            Self::Counts { lsb_per_g } => lsb_per_g,
            _ => 0.0,
        }
    }
}

impl GyroUnit {
    /// Converts one value to rad/s.
    pub fn to_radps(self, v: f64) -> f64 {
        match self {
            Self::Radps => v,
            Self::Dps => v * DEG_TO_RAD,
            Self::Counts { lsb_per_dps } => v / lsb_per_dps * DEG_TO_RAD,
        }
    }

    /// The nominal sensitivity, LSB per deg/s (0 = not counts).
    pub fn lsb_per_dps(self) -> f64 {
        match self {
            Self::Counts { lsb_per_dps } => lsb_per_dps,
            _ => 0.0,
        }
    }
}

impl MagUnit {
    /// Converts one value to tesla.
    pub fn to_tesla(self, v: f64) -> f64 {
        match self {
            Self::Tesla => v,
            Self::Microtesla => v * 1e-6,
            Self::Nanotesla => v * 1e-9,
            Self::Gauss => v * 1e-4,
            Self::Milligauss => v * 1e-7,
        }
    }
}

impl TimeUnit {
    /// Nanoseconds per unit.
    pub fn ns_per_unit(self) -> i64 {
        match self {
            Self::S => 1_000_000_000,
            Self::Ms => 1_000_000,
            Self::Us => 1_000,
            Self::Ns => 1,
        }
    }

    /// Converts a time field to nanoseconds. Integers are converted exactly; decimals go
    /// through `f64` (`round(v * ns_per_unit)`). `None` when it is not a finite number or does
    /// not fit in i64 nanoseconds.
    pub fn parse_ns(self, field: &str) -> Option<i64> {
        if let Ok(i) = field.parse::<i64>() {
            return i.checked_mul(self.ns_per_unit());
        }
        let v: f64 = field.parse().ok()?;
        let ns = (v * self.ns_per_unit() as f64).round();
        (ns.is_finite() && ns.abs() < 9.2e18).then_some(ns as i64)
    }

    /// Converts a value in this unit to seconds.
    pub fn to_s(self, v: f64) -> f64 {
        v * self.ns_per_unit() as f64 * 1e-9
    }
}

impl fmt::Display for AccelUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mps2 => f.write_str("mps2"),
            Self::G => f.write_str("g"),
            Self::Counts { lsb_per_g } => write!(f, "counts:{lsb_per_g}"),
        }
    }
}

impl fmt::Display for GyroUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Radps => f.write_str("radps"),
            Self::Dps => f.write_str("dps"),
            Self::Counts { lsb_per_dps } => write!(f, "counts:{lsb_per_dps}"),
        }
    }
}

impl fmt::Display for MagUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Tesla => "t",
            Self::Microtesla => "ut",
            Self::Nanotesla => "nt",
            Self::Gauss => "gauss",
            Self::Milligauss => "mgauss",
        })
    }
}

impl fmt::Display for TimeUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::S => "s",
            Self::Ms => "ms",
            Self::Us => "us",
            Self::Ns => "ns",
        })
    }
}

/// `parse_unit` of `group`, then the typed unit `pick` makes of it (`None`: a spelling of
/// another kind, which [`parse_unit`] already refuses for the group).
fn typed<T>(
    group: UnitGroup,
    s: &str,
    pick: impl Fn(TextUnit) -> Option<T>,
) -> Result<T, UnitError> {
    let unit = parse_unit(group, s)?;
    pick(unit).ok_or_else(|| UnitError::Unknown {
        group,
        got: s.to_owned(),
    })
}

impl FromStr for AccelUnit {
    type Err = UnitError;

    fn from_str(s: &str) -> Result<Self, UnitError> {
        typed(UnitGroup::Accel, s, |u| match u {
            TextUnit::Si => Some(Self::Mps2),
            TextUnit::G => Some(Self::G),
            TextUnit::Counts(lsb_per_g) => Some(Self::Counts { lsb_per_g }),
            _ => None,
        })
    }
}

impl FromStr for GyroUnit {
    type Err = UnitError;

    fn from_str(s: &str) -> Result<Self, UnitError> {
        typed(UnitGroup::Gyro, s, |u| match u {
            TextUnit::Si => Some(Self::Radps),
            TextUnit::Dps => Some(Self::Dps),
            TextUnit::Counts(lsb_per_dps) => Some(Self::Counts { lsb_per_dps }),
            _ => None,
        })
    }
}

impl FromStr for MagUnit {
    type Err = UnitError;

    fn from_str(s: &str) -> Result<Self, UnitError> {
        typed(UnitGroup::Mag, s, |u| match u {
            TextUnit::Si => Some(Self::Tesla),
            TextUnit::Microtesla => Some(Self::Microtesla),
            TextUnit::Nanotesla => Some(Self::Nanotesla),
            TextUnit::Gauss => Some(Self::Gauss),
            TextUnit::Milligauss => Some(Self::Milligauss),
            _ => None,
        })
    }
}

impl FromStr for TimeUnit {
    type Err = UnitError;

    fn from_str(s: &str) -> Result<Self, UnitError> {
        typed(UnitGroup::Time, s, |u| match u {
            TextUnit::Si => Some(Self::S),
            TextUnit::Ms => Some(Self::Ms),
            TextUnit::Us => Some(Self::Us),
            TextUnit::Ns => Some(Self::Ns),
            _ => None,
        })
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp, clippy::unwrap_used)] // the conversions are exact formulas
mod tests {
    use super::*;

    #[test]
    fn conversions_are_the_documented_formulas() {
        let a: AccelUnit = "counts:2048".parse().unwrap();
        assert_eq!(a.to_mps2(-2052.0), -2052.0 / 2048.0 * STANDARD_GRAVITY_MPS2);
        assert_eq!(a.lsb_per_g(), 2048.0);
        assert_eq!(
            "g".parse::<AccelUnit>().unwrap().to_mps2(1.0),
            STANDARD_GRAVITY_MPS2
        );
        let g: GyroUnit = "dps".parse().unwrap();
        assert_eq!(g.to_radps(180.0), std::f64::consts::PI);
        assert!("counts:0".parse::<GyroUnit>().is_err());
        let err = "furlongs".parse::<AccelUnit>().unwrap_err().to_string();
        assert!(err.contains("furlongs") && err.contains("mps2"), "{err}");
        assert_eq!("gauss".parse::<MagUnit>().unwrap().to_tesla(1.0), 1e-4);
        assert_eq!(TimeUnit::Ms.to_s(12.0), 0.012);
    }

    #[test]
    fn every_unit_prints_a_spelling_it_parses_back() {
        for a in [
            AccelUnit::Mps2,
            AccelUnit::G,
            AccelUnit::Counts { lsb_per_g: 4096.0 },
        ] {
            assert_eq!(a.to_string().parse::<AccelUnit>().unwrap(), a);
        }
        for g in [
            GyroUnit::Radps,
            GyroUnit::Dps,
            GyroUnit::Counts { lsb_per_dps: 16.4 },
        ] {
            assert_eq!(g.to_string().parse::<GyroUnit>().unwrap(), g);
        }
        for m in [
            MagUnit::Tesla,
            MagUnit::Microtesla,
            MagUnit::Nanotesla,
            MagUnit::Gauss,
            MagUnit::Milligauss,
        ] {
            assert_eq!(m.to_string().parse::<MagUnit>().unwrap(), m);
        }
        for t in [TimeUnit::S, TimeUnit::Ms, TimeUnit::Us, TimeUnit::Ns] {
            assert_eq!(t.to_string().parse::<TimeUnit>().unwrap(), t);
        }
    }

    #[test]
    fn time_parsing() {
        assert_eq!(TimeUnit::S.parse_ns("0.0298"), Some(29_800_000));
        assert_eq!(TimeUnit::Ms.parse_ns("12"), Some(12_000_000));
        assert_eq!(
            TimeUnit::Ns.parse_ns("1700000000123456789"),
            Some(1_700_000_000_123_456_789)
        );
        assert_eq!(TimeUnit::S.parse_ns("abc"), None);
        assert_eq!(TimeUnit::S.parse_ns("inf"), None);
    }
}
