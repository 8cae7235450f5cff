//! ROS `imu_calib` YAML. That package's `AccelCalib::applyCalib` computes
//! `corrected = SM * raw - bias` and its `loadCalib` reads `SM` (9 numbers, row-major) and
//! `bias` (3 numbers). From ours, `calibrated = C * (raw - b) = C * raw - C * b`, so
//! `SM = C` and `bias = C * b` (note: *not* `b`).
//!
//! `imu_calib`'s `apply_calib` node uses the file for the accelerometer only (it estimates the
//! gyro bias itself at start-up); a gyroscope calibration is written in the same layout with a
//! warning.

use imurig_core::fit::{Calibration, Instrument};
use std::fmt::Write as _;

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The YAML text and warnings.
pub fn render(cal: &Calibration) -> (String, Vec<String>) {
    let c = cal.c_matrix();
    let bias = c * cal.b_vector();
    let sm: Vec<f64> = (0..3)
        .flat_map(|i| (0..3).map(move |j| (i, j)))
        .map(|(i, j)| c[(i, j)])
        .collect();
    let mut warnings = Vec::new();
    if cal.instrument == Instrument::Gyroscope {
        warnings.push(
            "imu_calib's apply_calib applies SM and bias to the accelerometer only; this gyroscope file has the same layout but imu_calib will not use it".to_owned(),
        );
    }
    let mut text = format!(
        "# imu_calib calibration: {}\n\
         # imurig model: raw = S * ref + b; calibrated = C * (raw - b); C = S^-1 (units {})\n\
         # imu_calib applies: corrected = SM * raw - bias, hence SM = C (row-major) and bias = C * b\n",
        super::provenance(cal),
        cal.units
    );
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    let _ = writeln!(text, "SM: [{}]", list(&sm));
    let _ = writeln!(text, "bias: [{}]", list(&[bias[0], bias[1], bias[2]]));
    (text, warnings)
}
