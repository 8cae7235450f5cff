//! The one unit style of printed calibration tables (`imurig-analyze fit`, the quick fit at
//! the end of `imurig-capture record`, the `imurig-demo` summary): the diagonal of `S`
//! (dimensionless) and `b` with their standard errors, `b` and residuals in mg for the
//! accelerometer and deg/s for the gyroscope, every column labelled with its unit. Files stay
//! SI (`m/s^2`, `rad/s`); only the printed text converts.

use std::fmt::Write as _;

use imurig_core::Calibration;
use imurig_core::Instrument;
use imurig_schemas::units::{STANDARD_GRAVITY_MPS2, radps_to_dps};

/// Decimals of a printed diagonal element of `S` (and its standard error).
pub const S_DECIMALS: usize = 6;

/// Decimals of a printed component of `b` (mg or deg/s) and its standard error.
pub const B_DECIMALS: usize = 4;

/// The printed unit of `b` and the residuals of an instrument: `(SI value * scale, label)`.
pub fn bias_unit(i: Instrument) -> (f64, &'static str) {
    match i {
        Instrument::Accelerometer => (1e3 / STANDARD_GRAVITY_MPS2, "mg"),
        Instrument::Gyroscope => (radps_to_dps(1.0), "deg/s"),
    }
}

/// One printed entry: a diagonal element of `S` or a component of `b`, in printed units.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// `S_xx` .. `S_zz`, `b_x` .. `b_z`.
    pub name: &'static str,
    /// The value (printed unit).
    pub value: f64,
    /// Its standard error (printed unit).
    pub std: f64,
    /// `1` for `S`, `mg` or `deg/s` for `b`.
    pub unit: &'static str,
    /// The factor from SI to the printed unit (1 for `S`).
    pub scale: f64,
}

impl Entry {
    /// `+1.002130 +/- 0.000040` (S, 6 decimals) or `+12.3456 +/- 0.0123` (b, 4 decimals).
    pub fn value_pm(&self) -> String {
        value_pm(self.value, self.std, self.decimals())
    }

    /// Decimals of this entry's printed values.
    pub fn decimals(&self) -> usize {
        if self.name.starts_with('S') {
            S_DECIMALS
        } else {
            B_DECIMALS
        }
    }
}

/// `value +/- std` with `decimals` decimals (sign always shown on the value).
pub fn value_pm(value: f64, std: f64, decimals: usize) -> String {
    format!("{value:+.decimals$} +/- {std:.decimals$}")
}

/// `S_xx, S_yy, S_zz, b_x, b_y, b_z` of `c` in printed units, with standard errors.
pub fn entries(c: &Calibration) -> [Entry; 6] {
    let (k, unit) = bias_unit(c.instrument);
    let s = |i: usize, name| Entry {
        name,
        value: c.s[i][i],
        std: c.s_std[i][i],
        unit: "1",
        scale: 1.0,
    };
    let b = |i: usize, name| Entry {
        name,
        value: c.b[i] * k,
        std: c.b_std[i] * k,
        unit,
        scale: k,
    };
    [
        s(0, "S_xx"),
        s(1, "S_yy"),
        s(2, "S_zz"),
        b(0, "b_x"),
        b(1, "b_y"),
        b(2, "b_z"),
    ]
}

/// The header line of one calibration: sensor, instrument, range, windows, residual RMS
/// (printed unit) and the reduced chi-square when the method has one.
pub fn calibration_heading(c: &Calibration) -> String {
    let (k, unit) = bias_unit(c.instrument);
    let chi2 = c.chi2.map_or_else(String::new, |x| {
        format!(", reduced chi-square {:.2} ({} dof)", x.reduced, x.dof)
    });
    format!(
        "{} {} {}: {} windows, residual rms {:.4} {unit}{chi2}",
        c.sensor_id,
        c.instrument.name(),
        c.range,
        c.windows_used,
        c.residual_rms * k
    )
}

/// One calibration as printed: [`calibration_heading`], then one line per entry
/// (`name  value +/- std  unit`).
pub fn calibration_block(c: &Calibration) -> String {
    let mut s = calibration_heading(c);
    s.push('\n');
    for e in entries(c) {
        let _ = writeln!(s, "  {:<5} {:>26} {}", e.name, e.value_pm(), e.unit);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bias_is_printed_in_mg_and_deg_per_s_with_its_error() {
        let (k, u) = bias_unit(Instrument::Accelerometer);
        assert_eq!(u, "mg");
        assert!((STANDARD_GRAVITY_MPS2 * k - 1000.0).abs() < 1e-9);
        let (k, u) = bias_unit(Instrument::Gyroscope);
        assert_eq!(u, "deg/s");
        assert!((std::f64::consts::PI * k - 180.0).abs() < 1e-9);
        assert_eq!(value_pm(12.34567, 0.01234, 4), "+12.3457 +/- 0.0123");
    }
}
