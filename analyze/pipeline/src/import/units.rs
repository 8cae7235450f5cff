//! Units of the imported columns and their conversion to SI.
//!
//! Every conversion is one multiplication or division by a documented constant, so a test
//! (or a user) can reproduce an imported value exactly:
//!
//! | option | file value `v` | written (SI) |
//! |---|---|---|
//! | `--accel-unit mps2` | m/s^2 | `v` |
//! | `--accel-unit g` | g | `v * STANDARD_GRAVITY_MPS2` |
//! | `--accel-unit counts:L` | counts, `L` LSB per g | `v / L * STANDARD_GRAVITY_MPS2` |
//! | `--gyro-unit radps` | rad/s | `v` |
//! | `--gyro-unit dps` | deg/s | `v * DEG_TO_RAD` |
//! | `--gyro-unit counts:L` | counts, `L` LSB per deg/s | `v / L * DEG_TO_RAD` |
//! | `--mag-unit ut` (default) | microtesla | `v * 1e-6` (also `t`, `nt`, `gauss`, `mgauss`) |
//! | `--time-unit s` (default) | seconds | nanoseconds |
//!
//! `STANDARD_GRAVITY_MPS2` is standard gravity (9.80665 m/s^2, the definition of the unit
//! g), never local gravity; `DEG_TO_RAD` is `PI / 180` (both from `imurig_schemas::units`).
//!
//! For `counts:` units the session holds the *nominal* conversion only (counts over the nominal
//! sensitivity, in SI), like the recorder's sessions. The fitted scale matrix `S` then absorbs
//! the difference between the nominal and the true sensitivity (and the bias `b` the offset of
//! unsigned ADC codes), so a wrong nominal `L` does not spoil a calibration; it only moves `S`
//! away from identity.

use std::fmt;

use super::error::ImportError;

pub use imurig_schemas::units::{DEG_TO_RAD, STANDARD_GRAVITY_MPS2};
use imurig_schemas::units::{TextUnit, UnitError, UnitGroup, parse_unit};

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

impl AccelUnit {
    /// Converts one value to m/s^2.
    pub fn to_mps2(self, v: f64) -> f64 {
        match self {
            Self::Mps2 => v,
            Self::G => v * STANDARD_GRAVITY_MPS2,
            Self::Counts { lsb_per_g } => v / lsb_per_g * STANDARD_GRAVITY_MPS2,
        }
    }

    /// The nominal sensitivity for the IMU record (0 = not given).
    pub fn lsb_per_g(self) -> f64 {
        match self {
            Self::Counts { lsb_per_g } => lsb_per_g,
            _ => 0.0,
        }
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

impl std::str::FromStr for AccelUnit {
    type Err = ImportError;

    fn from_str(s: &str) -> Result<Self, ImportError> {
        match spelled(UnitGroup::Accel, "--accel-unit counts:LSB_PER_G", s)? {
            Some(TextUnit::Si) => Ok(Self::Mps2),
            Some(TextUnit::G) => Ok(Self::G),
            Some(TextUnit::Counts(lsb_per_g)) => Ok(Self::Counts { lsb_per_g }),
            _ => Err(ImportError::usage(format!(
                "--accel-unit: expected mps2, g or counts:LSB_PER_G (e.g. counts:2048), got {s:?}"
            ))),
        }
    }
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

impl GyroUnit {
    /// Converts one value to rad/s.
    pub fn to_radps(self, v: f64) -> f64 {
        match self {
            Self::Radps => v,
            Self::Dps => v * DEG_TO_RAD,
            Self::Counts { lsb_per_dps } => v / lsb_per_dps * DEG_TO_RAD,
        }
    }

    /// The nominal sensitivity for the IMU record (0 = not given).
    pub fn lsb_per_dps(self) -> f64 {
        match self {
            Self::Counts { lsb_per_dps } => lsb_per_dps,
            _ => 0.0,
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

impl std::str::FromStr for GyroUnit {
    type Err = ImportError;

    fn from_str(s: &str) -> Result<Self, ImportError> {
        match spelled(UnitGroup::Gyro, "--gyro-unit counts:LSB_PER_DPS", s)? {
            Some(TextUnit::Si) => Ok(Self::Radps),
            Some(TextUnit::Dps) => Ok(Self::Dps),
            Some(TextUnit::Counts(lsb_per_dps)) => Ok(Self::Counts { lsb_per_dps }),
            _ => Err(ImportError::usage(format!(
                "--gyro-unit: expected radps, dps or counts:LSB_PER_DPS (e.g. counts:16.384), got {s:?}"
            ))),
        }
    }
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

impl std::str::FromStr for MagUnit {
    type Err = ImportError;

    fn from_str(s: &str) -> Result<Self, ImportError> {
        match spelled(UnitGroup::Mag, "--mag-unit", s)? {
            Some(TextUnit::Si) => Ok(Self::Tesla),
            Some(TextUnit::Microtesla) => Ok(Self::Microtesla),
            Some(TextUnit::Nanotesla) => Ok(Self::Nanotesla),
            Some(TextUnit::Gauss) => Ok(Self::Gauss),
            Some(TextUnit::Milligauss) => Ok(Self::Milligauss),
            _ => Err(ImportError::usage(format!(
                "--mag-unit: expected t, ut, nt, gauss or mgauss, got {s:?}"
            ))),
        }
    }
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

    /// The unit a header name's suffix states (`time_ms` -> ms), if any.
    pub fn from_suffix(normalized_name: &str) -> Option<Self> {
        [
            ("ns", Self::Ns),
            ("us", Self::Us),
            ("ms", Self::Ms),
            ("s", Self::S),
        ]
        .into_iter()
        .find(|(suffix, _)| {
            normalized_name
                .strip_suffix(suffix)
                .is_some_and(|stem| matches!(stem, "t" | "time" | "timestamp" | "stamp"))
        })
        .map(|(_, u)| u)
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

impl std::str::FromStr for TimeUnit {
    type Err = ImportError;

    fn from_str(s: &str) -> Result<Self, ImportError> {
        match spelled(UnitGroup::Time, "--time-unit", s)? {
            Some(TextUnit::Si) => Ok(Self::S),
            Some(TextUnit::Ms) => Ok(Self::Ms),
            Some(TextUnit::Us) => Ok(Self::Us),
            Some(TextUnit::Ns) => Ok(Self::Ns),
            _ => Err(ImportError::usage(format!(
                "--time-unit: expected s, ms, us or ns, got {s:?}"
            ))),
        }
    }
}

/// The unit `s` spells for `group` ([`imurig_schemas::units::parse_unit`], the spellings the
/// recorder's text driver accepts too); `None` when it is no spelling of the group (the caller
/// words that error), an error naming `counts_option` for a bad `counts:` sensitivity.
fn spelled(
    group: UnitGroup,
    counts_option: &str,
    s: &str,
) -> Result<Option<TextUnit>, ImportError> {
    match parse_unit(group, s) {
        Ok(unit) => Ok(Some(unit)),
        Err(UnitError::Unknown { .. }) => Ok(None),
        Err(UnitError::BadCounts(l)) => Err(ImportError::usage(format!(
            "{counts_option}: expected a positive number, got {l:?}"
        ))),
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the conversions are exact formulas
mod tests {
    use super::*;

    #[test]
    fn conversions_are_the_documented_formulas() {
        let a: AccelUnit = "counts:2048".parse().unwrap();
        assert_eq!(a.to_mps2(-2052.0), -2052.0 / 2048.0 * STANDARD_GRAVITY_MPS2);
        assert_eq!(
            "g".parse::<AccelUnit>().unwrap().to_mps2(1.0),
            STANDARD_GRAVITY_MPS2
        );
        let g: GyroUnit = "dps".parse().unwrap();
        assert_eq!(g.to_radps(180.0), std::f64::consts::PI);
        assert!("counts:0".parse::<GyroUnit>().is_err());
        assert!(
            "furlongs"
                .parse::<AccelUnit>()
                .unwrap_err()
                .to_string()
                .contains("furlongs")
        );
        assert_eq!("gauss".parse::<MagUnit>().unwrap().to_tesla(1.0), 1e-4);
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
        assert_eq!(TimeUnit::from_suffix("timems"), Some(TimeUnit::Ms));
        assert_eq!(TimeUnit::from_suffix("ts"), Some(TimeUnit::S));
        assert_eq!(TimeUnit::from_suffix("time"), None);
        assert_eq!(TimeUnit::from_suffix("gyrs"), None);
    }
}
