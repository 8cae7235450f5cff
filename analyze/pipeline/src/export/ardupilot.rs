//! `ArduPilot` parameter file (`NAME,VALUE` lines, `#` comments, as Mission Planner saves and
//! loads them).
//!
//! `ArduPilot`'s IMU backend corrects the accelerometer as `(raw - INS_ACCOFFS) .* INS_ACCSCAL`
//! (offsets first, then scaling, in the sensor frame before the board rotation) and the gyro as
//! `raw - INS_GYROFFS`; offsets in m/s^2 and rad/s. So `OFFS = b`, `SCAL = diag(C)`, and the
//! gyro scale (`ArduPilot` has no gyro scale parameter) is dropped with a warning. Instance 0
//! is `INS_ACCOFFS_X` / `INS_GYROFFS_X`, instance 1 `INS_ACC2OFFS_X` / `INS_GYR2OFFS_X`,
//! instance 2 `INS_ACC3...` / `INS_GYR3...`.
//!
//! A gyroscope export also sets `INS_GYR_CAL,0` (never): with its default (1, at start-up)
//! `ArduPilot` re-estimates the gyro offsets at every boot and overwrites the exported ones.
//! The parameter is global (all gyros); the file says so.

use crate::error::{Error, Result};
use imurig_core::fit::{Calibration, Instrument};
use std::fmt::Write as _;

/// Parameter names and values in file order.
pub fn params(cal: &Calibration, instance: u8) -> Vec<(String, f64)> {
    let n = if instance == 0 {
        String::new()
    } else {
        (instance + 1).to_string()
    };
    let mut out = Vec::new();
    match cal.instrument {
        Instrument::Accelerometer => {
            for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
                out.push((format!("INS_ACC{n}OFFS_{a}"), cal.b[k]));
            }
            for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
                out.push((format!("INS_ACC{n}SCAL_{a}"), cal.c[k][k]));
            }
        }
        Instrument::Gyroscope => {
            let stem = if instance == 0 {
                "INS_GYROFFS".to_owned()
            } else {
                format!("INS_GYR{n}OFFS")
            };
            for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
                out.push((format!("{stem}_{a}"), cal.b[k]));
            }
            out.push((GYR_CAL.to_owned(), 0.0));
        }
    }
    out
}

/// `ArduPilot`'s gyro calibration-at-boot switch (0 never, 1 at start-up, the default).
pub const GYR_CAL: &str = "INS_GYR_CAL";

/// The file text and warnings.
pub fn render(cal: &Calibration, instance: u8) -> Result<(String, Vec<String>)> {
    if instance > 2 {
        return Err(Error::invalid(
            "instance",
            "0..=2 (ArduPilot has three IMU slots)",
            instance,
        ));
    }
    let mut warnings: Vec<String> = super::misalignment_warning(cal, "ArduPilot")
        .into_iter()
        .collect();
    match cal.instrument {
        Instrument::Gyroscope => {
            let worst = (0..3)
                .map(|k| (cal.c[k][k] - 1.0).abs())
                .fold(0.0, f64::max);
            warnings.push(format!(
                "ArduPilot has no gyroscope scale parameter: the gyro scale correction (largest |C_ii - 1| = {:.0} ppm) is dropped, only offsets are written",
                worst * 1e6
            ));
        }
        Instrument::Accelerometer => {
            if (0..3).any(|k| !(0.8..=1.2).contains(&cal.c[k][k])) {
                warnings.push(
                    "an INS_ACCSCAL value is outside ArduPilot's accepted 0.8..1.2".to_owned(),
                );
            }
        }
    }
    let mut text = format!(
        "# ArduPilot parameters: {}\n\
         # imurig model: raw = S * ref + b; calibrated = C * (raw - b); C = S^-1 ({})\n\
         # ArduPilot applies: accel (raw - OFFS) .* SCAL, gyro raw - OFFS; hence OFFS = b, SCAL = diag(C)\n",
        super::provenance(cal),
        cal.units
    );
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    if cal.instrument == Instrument::Gyroscope {
        let _ = writeln!(
            text,
            "# {GYR_CAL},0: keep these offsets (ArduPilot would re-estimate them at every boot; global, for all gyros)"
        );
    }
    for (name, v) in params(cal, instance) {
        if name == GYR_CAL {
            let _ = writeln!(text, "{name},0");
        } else {
            let _ = writeln!(text, "{name},{v:.9}");
        }
    }
    Ok((text, warnings))
}
