//! PX4 parameter file in `QGroundControl`'s format (`Vehicle-Id Component-Id Name Value Type`,
//! tab-separated, type 9 = float).
//!
//! PX4 corrects a sensor as `(raw - offset) .* scale` (`sensor_calibration` library,
//! `Correct()`), with offsets in m/s^2 (`CAL_ACC<n>_XOFF`...) or rad/s (`CAL_GYRO<n>_XOFF`...)
//! and a dimensionless `CAL_ACC<n>_XSCALE`.... So `OFF = b` and `SCALE = diag(C)`. Current PX4
//! has no gyroscope scale parameters (removed from the calibration library), so a gyroscope
//! export writes offsets only and warns that the scale is dropped as well. PX4 applies a
//! calibration only when `CAL_ACC<n>_ID` / `CAL_GYRO<n>_ID` match the device: keep the
//! vehicle's own ID parameters (this file does not set them).
//!
//! Sensor frame: PX4 applies offsets and scales in the sensor's own axes, before its
//! rotation (`CAL_ACC<n>_ROT` / `CAL_GYRO<n>_ROT`, and `SENS_BOARD_ROT`), as imurig fits them
//! in the raw sensor axes: the values need no rotation, and the rotation parameters stay the
//! vehicle's. The file says so.

use crate::error::{Error, Result};
use imurig_core::fit::{Calibration, Instrument};
use std::fmt::Write as _;

/// Parameter names and values in file order.
pub fn params(cal: &Calibration, instance: u8) -> Vec<(String, f64)> {
    let mut out = Vec::new();
    let stem = match cal.instrument {
        Instrument::Accelerometer => format!("CAL_ACC{instance}"),
        Instrument::Gyroscope => format!("CAL_GYRO{instance}"),
    };
    for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
        out.push((format!("{stem}_{a}OFF"), cal.b[k]));
    }
    if cal.instrument == Instrument::Accelerometer {
        for (k, a) in ["X", "Y", "Z"].iter().enumerate() {
            out.push((format!("{stem}_{a}SCALE"), cal.c[k][k]));
        }
    }
    out
}

/// The file text and warnings.
pub fn render(cal: &Calibration, instance: u8) -> Result<(String, Vec<String>)> {
    if instance > 3 {
        return Err(Error::invalid(
            "instance",
            "0..=3 (PX4 has four calibration slots)",
            instance,
        ));
    }
    let mut warnings: Vec<String> = super::misalignment_warning(cal, "PX4")
        .into_iter()
        .collect();
    if cal.instrument == Instrument::Gyroscope {
        let worst = (0..3)
            .map(|k| (cal.c[k][k] - 1.0).abs())
            .fold(0.0, f64::max);
        warnings.push(format!(
            "PX4 has no gyroscope scale parameters: the gyro scale correction (largest |C_ii - 1| = {:.0} ppm) is dropped, only offsets are written",
            worst * 1e6
        ));
    }
    let mut text = format!(
        "# PX4 parameters: {}\n\
         # imurig model: raw = S * ref + b; calibrated = C * (raw - b); C = S^-1 ({})\n\
         # PX4 applies: corrected = (raw - OFF) .* SCALE, hence OFF = b, SCALE = diag(C)\n\
         # Keep the vehicle's own CAL_*_ID parameters: PX4 uses a calibration only for the matching device.\n\
         # Sensor frame: offsets and scales are in the raw sensor axes, applied before CAL_*_ROT and SENS_BOARD_ROT (keep the vehicle's).\n",
        super::provenance(cal),
        cal.units
    );
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    text.push_str("#\n# Vehicle-Id\tComponent-Id\tName\tValue\tType\n");
    for (name, v) in params(cal, instance) {
        let _ = writeln!(text, "1\t1\t{name}\t{v:.18}\t9");
    }
    Ok((text, warnings))
}
