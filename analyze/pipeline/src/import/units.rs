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
//! g), never local gravity; `DEG_TO_RAD` is `PI / 180`. The unit types are
//! `imurig_schemas::units`' (the ones the recorder's text driver reads rig files with), so
//! both accept the same spellings and convert by the same formulas.
//!
//! For `counts:` units the session holds the *nominal* conversion only (counts over the nominal
//! sensitivity, in SI), like the recorder's sessions. The fitted scale matrix `S` then absorbs
//! the difference between the nominal and the true sensitivity (and the bias `b` the offset of
//! unsigned ADC codes), so a wrong nominal `L` does not spoil a calibration; it only moves `S`
//! away from identity.

pub use imurig_schemas::units::{
    AccelUnit, DEG_TO_RAD, GyroUnit, MagUnit, STANDARD_GRAVITY_MPS2, TimeUnit,
};

/// The unit a time column's header name states by its suffix (`time_ms` -> ms), if any.
pub fn time_unit_from_suffix(normalized_name: &str) -> Option<TimeUnit> {
    [
        ("ns", TimeUnit::Ns),
        ("us", TimeUnit::Us),
        ("ms", TimeUnit::Ms),
        ("s", TimeUnit::S),
    ]
    .into_iter()
    .find(|(suffix, _)| {
        normalized_name
            .strip_suffix(suffix)
            .is_some_and(|stem| matches!(stem, "t" | "time" | "timestamp" | "stamp"))
    })
    .map(|(_, u)| u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_unit_from_the_header_suffix() {
        assert_eq!(time_unit_from_suffix("timems"), Some(TimeUnit::Ms));
        assert_eq!(time_unit_from_suffix("ts"), Some(TimeUnit::S));
        assert_eq!(time_unit_from_suffix("time"), None);
        assert_eq!(time_unit_from_suffix("gyrs"), None);
    }
}
