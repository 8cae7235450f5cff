//! `OpenVINS` IMU file (`kalibr_imu_chain.yaml`, as in `OpenVINS`' `config/*/`): `%YAML:1.0`
//! (`OpenCV` `FileStorage`), one `imu0` map with `T_i_b`, the four noise values, `rostopic`,
//! `time_offset`, `update_rate`, `model` and the intrinsics `Tw`, `R_IMUtoGYRO`, `Ta`,
//! `R_IMUtoACC`, `Tg`.
//!
//! Noise values as in [`super::kalibr`] (from `--noise FILE`). The intrinsics are written as
//! identity (`Tg` zero), `model: "kalibr"`: `OpenVINS`' intrinsic models constrain `Tw`/`Ta`
//! to triangular matrices in frames of their own, which a full imurig `S` does not map onto
//! without moving the IMU frame, so the file expects IMU data already corrected with the
//! imurig calibration (`C * (raw - b)`, e.g. by the firmware C header or a ROS node). The
//! file says so.

use std::fmt::Write as _;

use imurig_core::fit::Calibration;

use crate::error::Result;
use crate::noise_file::NoiseFile;

const IDENTITY: &str =
    "    - [ 1.0, 0.0, 0.0 ]\n    - [ 0.0, 1.0, 0.0 ]\n    - [ 0.0, 0.0, 1.0 ]\n";
const ZERO: &str = "    - [ 0.0, 0.0, 0.0 ]\n    - [ 0.0, 0.0, 0.0 ]\n    - [ 0.0, 0.0, 0.0 ]\n";

/// The YAML text and warnings.
pub fn render(cal: &Calibration, noise: &NoiseFile) -> Result<(String, Vec<String>)> {
    let (a, g) = super::kalibr::noise_of(cal, noise)?;
    let mut warnings = vec![
        "OpenVINS intrinsics are written as identity: feed OpenVINS IMU data corrected with the imurig calibration (C * (raw - b))".to_owned(),
    ];
    warnings.extend(super::kalibr::noise_warnings(&a, &g));
    let mut text = String::from("%YAML:1.0\n");
    let _ = writeln!(text, "# OpenVINS IMU: {}", super::provenance(cal));
    let _ = writeln!(
        text,
        "# Noise from an imurig.noise/1 file (N two-sided, K rate random walk; largest axis)."
    );
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    text.push_str("\nimu0:\n  T_i_b:\n");
    text.push_str(
        "    - [1.0, 0.0, 0.0, 0.0]\n    - [0.0, 1.0, 0.0, 0.0]\n    - [0.0, 0.0, 1.0, 0.0]\n    - [0.0, 0.0, 0.0, 1.0]\n",
    );
    let _ = writeln!(
        text,
        "  accelerometer_noise_density: {:e}  # [ m / s^2 / sqrt(Hz) ]",
        a.noise_density
    );
    let _ = writeln!(
        text,
        "  accelerometer_random_walk: {:e}    # [ m / s^3 / sqrt(Hz) ]",
        a.random_walk
    );
    let _ = writeln!(
        text,
        "  gyroscope_noise_density: {:e}      # [ rad / s / sqrt(Hz) ]",
        g.noise_density
    );
    let _ = writeln!(
        text,
        "  gyroscope_random_walk: {:e}        # [ rad / s^2 / sqrt(Hz) ]",
        g.random_walk
    );
    let _ = writeln!(text, "  rostopic: {}", super::kalibr::rostopic(cal));
    let _ = writeln!(text, "  time_offset: 0.0");
    let _ = writeln!(text, "  update_rate: {:?}", g.sample_rate_hz);
    let _ = writeln!(text, "  model: \"kalibr\"");
    for (name, m) in [
        ("Tw", IDENTITY),
        ("R_IMUtoGYRO", IDENTITY),
        ("Ta", IDENTITY),
        ("R_IMUtoACC", IDENTITY),
        ("Tg", ZERO),
    ] {
        let _ = writeln!(text, "  {name}:");
        text.push_str(m);
    }
    Ok((text, warnings))
}
