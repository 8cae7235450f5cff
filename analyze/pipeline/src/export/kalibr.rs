//! Kalibr `imu.yaml` (the IMU noise file of Kalibr's camera-IMU calibration, also read by
//! `VINS-Fusion`-style and many other VIO setups): `accelerometer_noise_density`,
//! `accelerometer_random_walk`, `gyroscope_noise_density`, `gyroscope_random_walk`,
//! `rostopic`, `update_rate`.
//!
//! The values come from an `imurig.noise/1` file (`--noise FILE`, `docs/NOISE.md`): the noise
//! density is `N` (two-sided, which is Kalibr's convention), the random walk is `K` (rate
//! random walk, u*sqrt(Hz) = Kalibr's m/s^3/sqrt(Hz), rad/s^2/sqrt(Hz)), or its upper bound
//! `K_upper` where the recording does not resolve `K` (with a warning). Kalibr takes one
//! number per instrument: the largest of the three axes is written (conservative). Kalibr's
//! documentation advises inflating Allan-derived values for real motion; that is left to the
//! user and said in the file. The calibration itself (S, b) is not part of this file: Kalibr
//! expects the IMU data as published (apply the imurig calibration upstream).

use std::fmt::Write as _;

use imurig_core::fit::Calibration;

use crate::error::Result;
use crate::noise_file::{InstrumentNoise, NoiseFile};

/// The noise values of both instruments of the calibration's sensor, the calibration's own
/// instrument at its range.
pub fn noise_of(
    cal: &Calibration,
    noise: &NoiseFile,
) -> Result<(InstrumentNoise, InstrumentNoise)> {
    let own = super::range_value(&cal.range);
    let (accel_range, gyro_range) = match cal.instrument {
        imurig_core::fit::Instrument::Accelerometer => (own, None),
        imurig_core::fit::Instrument::Gyroscope => (None, own),
    };
    Ok((
        noise.instrument(&cal.sensor_id, "accel", accel_range)?,
        noise.instrument(&cal.sensor_id, "gyro", gyro_range)?,
    ))
}

/// The warnings both VIO exports give for their noise values: a random walk that is only an
/// upper bound (the recording was too short to resolve `K`).
pub fn noise_warnings(accel: &InstrumentNoise, gyro: &InstrumentNoise) -> Vec<String> {
    [("accelerometer", accel), ("gyroscope", gyro)]
        .iter()
        .filter(|(_, n)| n.random_walk_is_bound)
        .map(|(name, _)| {
            format!(
                "the {name} random walk is an upper bound (K_upper: the recording does not resolve K); record longer for the value"
            )
        })
        .collect()
}

/// The ROS topic of the sensor in imurig sessions.
pub fn rostopic(cal: &Calibration) -> String {
    imurig_schemas::topics::imu(&cal.sensor_id)
}

/// The YAML text and warnings.
pub fn render(cal: &Calibration, noise: &NoiseFile) -> Result<(String, Vec<String>)> {
    let (a, g) = noise_of(cal, noise)?;
    let mut warnings = noise_warnings(&a, &g);
    if (a.sample_rate_hz - g.sample_rate_hz).abs() > 1e-9 {
        warnings.push(format!(
            "the noise file states {} Hz for the accelerometer and {} Hz for the gyroscope; update_rate is the gyroscope's",
            a.sample_rate_hz, g.sample_rate_hz
        ));
    }
    let mut text = format!(
        "# Kalibr imu.yaml: {}\n\
         # Noise from an imurig.noise/1 file: noise density = N (two-sided, Kalibr's convention),\n\
         # random walk = K (rate random walk); the largest of the three axes. Kalibr advises\n\
         # inflating Allan values for real motion (e.g. x10 for the random walks).\n",
        super::provenance(cal)
    );
    for w in &warnings {
        let _ = writeln!(text, "# WARNING: {w}");
    }
    let _ = writeln!(text, "\n#Accelerometers");
    let _ = writeln!(
        text,
        "accelerometer_noise_density: {:e}   # m/s^2/sqrt(Hz)",
        a.noise_density
    );
    let _ = writeln!(
        text,
        "accelerometer_random_walk: {:e}     # m/s^3/sqrt(Hz)",
        a.random_walk
    );
    let _ = writeln!(text, "\n#Gyroscopes");
    let _ = writeln!(
        text,
        "gyroscope_noise_density: {:e}       # rad/s/sqrt(Hz)",
        g.noise_density
    );
    let _ = writeln!(
        text,
        "gyroscope_random_walk: {:e}         # rad/s^2/sqrt(Hz)",
        g.random_walk
    );
    let _ = writeln!(text);
    let _ = writeln!(text, "rostopic: {}", rostopic(cal));
    let _ = writeln!(text, "update_rate: {:?}   # Hz", g.sample_rate_hz);
    Ok((text, warnings))
}
