//! Units and physical constants shared by the recorder and the analyzer.
//!
//! Inside imurig everything is SI (m/s^2, rad/s, T, s, rad); degrees and g appear only at
//! the edges (configuration, plans, command-line options, reports). These are the one set of
//! constants and conversions for those edges.

mod text;

pub use text::{AccelUnit, GyroUnit, MagUnit, TimeUnit};

/// Standard gravity, m/s^2: the definition of the unit g (not local gravity).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// Degrees to radians (`PI / 180`, the factor [`f64::to_radians`] uses).
pub const DEG_TO_RAD: f64 = std::f64::consts::PI / 180.0;

/// Multiples of standard gravity to m/s^2.
pub fn g_to_mps2(g: f64) -> f64 {
    g * STANDARD_GRAVITY_MPS2
}

/// m/s^2 to multiples of standard gravity.
pub fn mps2_to_g(mps2: f64) -> f64 {
    mps2 / STANDARD_GRAVITY_MPS2
}

/// Degrees per second to radians per second.
pub fn dps_to_radps(dps: f64) -> f64 {
    dps * DEG_TO_RAD
}

/// Radians per second to degrees per second.
pub fn radps_to_dps(radps: f64) -> f64 {
    radps.to_degrees()
}

/// The unit of a group of columns in a delimited IMU text stream or file, as spelled in a rig
/// file (`csv.*_unit`, the recorder's text driver) or on the command line (`--*-unit`, the
/// analyzer's importer). Both read spellings with the `parse_*_unit` functions below, so they
/// accept the same set (case and surrounding blanks ignored):
///
/// | group | spellings |
/// |---|---|
/// | accelerometer | `mps2`, `m/s^2`, `m/s2`, `si`; `g`; `counts:<LSB per g>` |
/// | gyroscope | `radps`, `rad/s`, `si`; `dps`, `deg/s`; `counts:<LSB per deg/s>` |
/// | magnetometer | `t`, `tesla`; `ut`, `microtesla`; `nt`, `nanotesla`; `gauss`, `g`; `mgauss`, `mg` |
/// | time | `s`, `sec`; `ms`; `us`; `ns` |
///
/// `counts:` takes a positive, finite number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TextUnit {
    /// m/s^2 or rad/s, tesla, seconds: the SI unit of the group.
    Si,
    /// Multiples of standard gravity (accelerometer).
    G,
    /// Degrees per second (gyroscope).
    Dps,
    /// Raw counts; the nominal sensitivity in LSB per g (accelerometer) or per deg/s
    /// (gyroscope).
    Counts(f64),
    /// Microtesla (magnetometer).
    Microtesla,
    /// Nanotesla (magnetometer).
    Nanotesla,
    /// Gauss, 1e-4 T (magnetometer).
    Gauss,
    /// Milligauss, 1e-7 T (magnetometer).
    Milligauss,
    /// Milliseconds (time).
    Ms,
    /// Microseconds (time).
    Us,
    /// Nanoseconds (time).
    Ns,
}

/// Which column group a unit spelling is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitGroup {
    /// Accelerometer columns.
    Accel,
    /// Gyroscope columns.
    Gyro,
    /// Magnetometer columns.
    Mag,
    /// The time column.
    Time,
}

impl UnitGroup {
    /// The group in words.
    pub fn name(self) -> &'static str {
        match self {
            Self::Accel => "accelerometer",
            Self::Gyro => "gyroscope",
            Self::Mag => "magnetometer",
            Self::Time => "time",
        }
    }

    /// The canonical spellings of the group, for error messages.
    pub fn expected(self) -> &'static str {
        match self {
            Self::Accel => "mps2, g or counts:LSB_PER_G (e.g. counts:2048)",
            Self::Gyro => "radps, dps or counts:LSB_PER_DPS (e.g. counts:16.384)",
            Self::Mag => "t, ut, nt, gauss or mgauss",
            Self::Time => "s, ms, us or ns",
        }
    }
}

/// Why a unit spelling was not accepted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UnitError {
    /// Not a spelling of this group.
    #[error("unit of the {} columns: expected {}, got {got:?}", .group.name(), .group.expected())]
    Unknown {
        /// The group.
        group: UnitGroup,
        /// The spelling given.
        got: String,
    },
    /// `counts:` followed by something that is not a positive, finite number.
    #[error("counts:LSB: expected a positive number, got {0:?}")]
    BadCounts(String),
}

/// Parse a unit spelling of `group` (see [`TextUnit`] for the accepted set).
pub fn parse_unit(group: UnitGroup, spelling: &str) -> Result<TextUnit, UnitError> {
    let s = spelling.trim().to_ascii_lowercase();
    let unit = match (group, s.as_str()) {
        (UnitGroup::Accel, "mps2" | "m/s^2" | "m/s2" | "si")
        | (UnitGroup::Gyro, "radps" | "rad/s" | "si")
        | (UnitGroup::Mag, "t" | "tesla")
        | (UnitGroup::Time, "s" | "sec") => TextUnit::Si,
        (UnitGroup::Accel, "g") => TextUnit::G,
        (UnitGroup::Gyro, "dps" | "deg/s") => TextUnit::Dps,
        (UnitGroup::Mag, "ut" | "microtesla") => TextUnit::Microtesla,
        (UnitGroup::Mag, "nt" | "nanotesla") => TextUnit::Nanotesla,
        (UnitGroup::Mag, "gauss" | "g") => TextUnit::Gauss,
        (UnitGroup::Mag, "mgauss" | "mg") => TextUnit::Milligauss,
        (UnitGroup::Time, "ms") => TextUnit::Ms,
        (UnitGroup::Time, "us") => TextUnit::Us,
        (UnitGroup::Time, "ns") => TextUnit::Ns,
        (UnitGroup::Accel | UnitGroup::Gyro, other) if other.starts_with("counts:") => {
            let l = &other["counts:".len()..];
            match l.trim().parse::<f64>() {
                Ok(v) if v.is_finite() && v > 0.0 => TextUnit::Counts(v),
                _ => return Err(UnitError::BadCounts(l.to_owned())),
            }
        }
        _ => {
            return Err(UnitError::Unknown {
                group,
                got: spelling.to_owned(),
            });
        }
    };
    Ok(unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::float_cmp)] // exact: each conversion is one multiplication
    fn conversions_are_one_multiplication() {
        assert_eq!(g_to_mps2(1.0), 9.806_65);
        assert_eq!(mps2_to_g(STANDARD_GRAVITY_MPS2), 1.0);
        assert_eq!(dps_to_radps(90.0), 90f64.to_radians());
        assert!((radps_to_dps(std::f64::consts::PI) - 180.0).abs() < 1e-12);
    }

    /// Every accepted spelling, per group: the one list the recorder's text driver and the
    /// analyzer's importer both accept.
    #[test]
    fn accepted_unit_spellings() {
        use TextUnit as U;
        use UnitGroup as G;
        let accepted: &[(G, &str, U)] = &[
            (G::Accel, "mps2", U::Si),
            (G::Accel, "m/s^2", U::Si),
            (G::Accel, "m/s2", U::Si),
            (G::Accel, "si", U::Si),
            (G::Accel, "g", U::G),
            (G::Accel, "counts:2048", U::Counts(2048.0)),
            (G::Gyro, "radps", U::Si),
            (G::Gyro, "rad/s", U::Si),
            (G::Gyro, "si", U::Si),
            (G::Gyro, "dps", U::Dps),
            (G::Gyro, "deg/s", U::Dps),
            (G::Gyro, "counts:16.384", U::Counts(16.384)),
            (G::Mag, "t", U::Si),
            (G::Mag, "tesla", U::Si),
            (G::Mag, "ut", U::Microtesla),
            (G::Mag, "microtesla", U::Microtesla),
            (G::Mag, "nt", U::Nanotesla),
            (G::Mag, "nanotesla", U::Nanotesla),
            (G::Mag, "gauss", U::Gauss),
            (G::Mag, "g", U::Gauss),
            (G::Mag, "mgauss", U::Milligauss),
            (G::Mag, "mg", U::Milligauss),
            (G::Time, "s", U::Si),
            (G::Time, "sec", U::Si),
            (G::Time, "ms", U::Ms),
            (G::Time, "us", U::Us),
            (G::Time, "ns", U::Ns),
        ];
        for &(group, spelling, unit) in accepted {
            assert_eq!(
                parse_unit(group, spelling),
                Ok(unit),
                "{group:?} {spelling}"
            );
            let loud = format!("  {}  ", spelling.to_ascii_uppercase());
            assert_eq!(parse_unit(group, &loud), Ok(unit), "{group:?} {loud}");
        }
        for (group, spelling) in [
            (G::Accel, "dps"),
            (G::Gyro, "g"),
            (G::Time, "counts:10"),
            (G::Mag, "counts:10"),
            (G::Accel, "mg"),
            (G::Time, "min"),
        ] {
            assert!(
                matches!(parse_unit(group, spelling), Err(UnitError::Unknown { .. })),
                "{group:?} {spelling}"
            );
        }
        for bad in ["counts:", "counts:0", "counts:-2", "counts:inf", "counts:x"] {
            assert!(matches!(
                parse_unit(G::Accel, bad),
                Err(UnitError::BadCounts(_))
            ));
        }
    }
}
