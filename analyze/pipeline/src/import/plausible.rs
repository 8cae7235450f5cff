//! Unit plausibility of an import, on the probe rows (the first [`super::RATE_PROBE_ROWS`]):
//! a calibration log mostly rests, so the median |a| must be near g and the median |w| must
//! be a plausible rate. Impossibly far off (|a| above [`ACCEL_REFUSE_G`] g), the stated unit
//! is wrong: the import stops (exit 2) naming the likely unit, e.g.
//! "looks like raw counts; use `--accel-unit counts:LSB_PER_G`", instead of writing counts as
//! m/s^2 (which later exports as offsets of thousands). Merely off (|a| more than a factor
//! [`ACCEL_FACTOR`] from g, e.g. values in g stated as m/s^2), or a median |w| above 2000
//! deg/s (a log may hold long spins), the import goes on and its report notes the likely
//! unit. The gyroscope stops an import only when its median |w| is beyond any gyroscope's
//! reach ([`GYRO_REFUSE_RADPS`]: ten times the largest common full scale), as raw ADC codes
//! stated as rad/s or deg/s are.
//!
//! `counts:` units are not checked: unsigned ADC codes carry a large offset (the fit's bias
//! absorbs it), so |a| says nothing about the stated sensitivity. The check is reported
//! after every row has been read, so a row error (with its line and column) comes first.

use super::convert::Parsed;
use super::error::ImportError;
use super::units::{AccelUnit, GyroUnit, STANDARD_GRAVITY_MPS2};

/// Median |a| of the probe rows within this factor of g (either way) is plausible; outside,
/// the import notes it (a log may hold little rest).
pub const ACCEL_FACTOR: f64 = 2.0;
/// Median |a| above this many g cannot be an accelerometer at rest in the stated unit (8 g:
/// half the largest common full scale; m/s^2 read as g gives 9.8, counts thousands): the
/// import stops.
pub const ACCEL_REFUSE_G: f64 = 8.0;
/// Median |w| of the probe rows above this (rad/s: 2000 deg/s, the largest common gyro full
/// scale) cannot be rad/s.
pub const MAX_MEDIAN_GYRO_RADPS: f64 = 2000.0 * std::f64::consts::PI / 180.0;

/// Median |w| above this (rad/s: 20,000 deg/s, ten times the largest common full scale)
/// cannot come from a gyroscope in the stated unit: the import stops.
pub const GYRO_REFUSE_RADPS: f64 = 10.0 * MAX_MEDIAN_GYRO_RADPS;

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// What the accelerometer values look like when their median |a| (SI, after the stated
/// unit) is `a_si`; `None` when plausible.
pub fn accel_hint(unit: AccelUnit, a_si: f64) -> Option<String> {
    let ratio = a_si / STANDARD_GRAVITY_MPS2;
    if (1.0 / ACCEL_FACTOR..=ACCEL_FACTOR).contains(&ratio) {
        return None;
    }
    // The median |a| in the file's own numbers.
    let raw = match unit {
        AccelUnit::Mps2 => a_si,
        AccelUnit::G => a_si / STANDARD_GRAVITY_MPS2,
        AccelUnit::Counts { lsb_per_g } => ratio * lsb_per_g,
    };
    let near = |x: f64, target: f64| (x / target - 1.0).abs() < 0.5;
    let fix = if near(raw, 1.0) {
        "looks like g; use --accel-unit g".to_owned()
    } else if near(raw, STANDARD_GRAVITY_MPS2) {
        "looks like m/s^2; use --accel-unit mps2".to_owned()
    } else if raw > 50.0 {
        format!("looks like raw counts (about {raw:.0} per g); use --accel-unit counts:LSB_PER_G")
    } else {
        "check --accel-unit".to_owned()
    };
    Some(format!(
        "the accelerometer reads a median |a| of {a_si:.4} m/s^2 with --accel-unit {unit} \
         (expected about {STANDARD_GRAVITY_MPS2} at rest): {fix}"
    ))
}

/// What the gyroscope values look like when their median |w| (SI) is `w_si`.
pub fn gyro_hint(unit: GyroUnit, w_si: f64) -> Option<String> {
    if w_si <= MAX_MEDIAN_GYRO_RADPS {
        return None;
    }
    let fix = match unit {
        GyroUnit::Radps => {
            "looks like deg/s or raw counts; use --gyro-unit dps or --gyro-unit counts:LSB_PER_DPS"
        }
        GyroUnit::Dps => "looks like raw counts; use --gyro-unit counts:LSB_PER_DPS",
        GyroUnit::Counts { .. } => "check LSB_PER_DPS of --gyro-unit counts:",
    };
    Some(format!(
        "the gyroscope reads a median |w| of {w_si:.3} rad/s with --gyro-unit {unit} \
         (a calibration log mostly rests): {fix}"
    ))
}

/// Fails with [`ImportError::File`] when the probe rows' accelerometer or gyroscope values
/// cannot be in their stated unit; `Ok(Some(note))` when they are merely implausible.
pub fn check_units(
    probe: &[(u64, Parsed)],
    accel: AccelUnit,
    gyro: GyroUnit,
    what: &str,
) -> Result<Option<String>, ImportError> {
    let counts_a = matches!(accel, AccelUnit::Counts { .. });
    let counts_w = matches!(gyro, GyroUnit::Counts { .. });
    let a = (!counts_a)
        .then(|| median(probe.iter().map(|(_, p)| norm(p.accel_mps2)).collect()))
        .flatten();
    let w = (!counts_w)
        .then(|| median(probe.iter().map(|(_, p)| norm(p.gyro_radps)).collect()))
        .flatten();
    let refuse = |message: String| ImportError::File {
        path: what.to_owned(),
        message,
    };
    let gyro_note = w.and_then(|w| gyro_hint(gyro, w));
    if let (Some(w), Some(m)) = (w, &gyro_note)
        && w > GYRO_REFUSE_RADPS
    {
        return Err(refuse(m.clone()));
    }
    let Some(a) = a else { return Ok(gyro_note) };
    match accel_hint(accel, a) {
        Some(m) if a / STANDARD_GRAVITY_MPS2 > ACCEL_REFUSE_G => Err(refuse(m)),
        other => Ok(other.or(gyro_note)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hints_name_the_likely_unit() {
        let g = STANDARD_GRAVITY_MPS2;
        assert_eq!(accel_hint(AccelUnit::Mps2, g), None);
        assert_eq!(accel_hint(AccelUnit::G, g), None);
        let counts = accel_hint(AccelUnit::Mps2, 16384.0).unwrap();
        assert!(
            counts.contains("looks like raw counts (about 16384 per g)")
                && counts.contains("use --accel-unit counts:LSB_PER_G"),
            "{counts}"
        );
        let in_g = accel_hint(AccelUnit::Mps2, 1.0).unwrap();
        assert!(in_g.contains("use --accel-unit g"), "{in_g}");
        let in_mps2 = accel_hint(AccelUnit::G, g * g).unwrap();
        assert!(in_mps2.contains("use --accel-unit mps2"), "{in_mps2}");
        assert_eq!(gyro_hint(GyroUnit::Radps, 0.01), None);
        assert_eq!(gyro_hint(GyroUnit::Radps, 30.0), None);
        let dps = gyro_hint(GyroUnit::Radps, 40.0).unwrap();
        assert!(dps.contains("--gyro-unit dps"), "{dps}");
    }
}
