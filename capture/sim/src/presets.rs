//! Sensor presets modelled on the thesis sensors: Cometa `WaveTrack`, EXEL `EXLs3`
//! (MPU-9150) and the Samsung Galaxy S4 mini. Noise figures are typical datasheet magnitudes.

use imurig_schemas::units::{DEG_TO_RAD, STANDARD_GRAVITY_MPS2};
use serde::{Deserialize, Serialize};

/// Which sensor model a simulated IMU imitates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImuPreset {
    /// Cometa `WaveTrack`: 143 Hz, 10-bit, 2/6/8 g, 250/500/2000 deg/s.
    WaveTrack,
    /// EXEL `EXLs3` with MPU-9150: 16-bit, up to 1 kHz, 2/4/8/16 g, 250..2000 deg/s, magnetometer.
    Exls3,
    /// Samsung Galaxy S4 mini phone sensors: about 100-200 Hz, 16-bit.
    GalaxyS4Mini,
}

/// The nominal characteristics of a sensor model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImuSpec {
    /// Model name written in `ID` answers and metadata.
    pub model: String,
    /// Default sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Highest sample rate the model supports, Hz.
    pub max_sample_rate_hz: f64,
    /// ADC bits of accelerometer and gyroscope.
    pub adc_bits: u8,
    /// Accelerometer full-scale ranges, g.
    pub accel_ranges_g: Vec<u16>,
    /// Gyroscope full-scale ranges, deg/s.
    pub gyro_ranges_dps: Vec<u16>,
    /// Accelerometer white-noise density, (m/s^2)/sqrt(Hz), one-sided: the simulator draws a
    /// per-sample sigma of `density * sqrt(rate / 2)`, the two-sided `N` is `density / sqrt 2`.
    pub accel_noise_density: f64,
    /// Gyroscope white-noise density, (rad/s)/sqrt(Hz), one-sided (see the accelerometer).
    pub gyro_noise_density: f64,
    /// Accelerometer bias instability (1-sigma of a slow Gauss-Markov process), m/s^2.
    pub accel_bias_instability: f64,
    /// Gyroscope bias instability, rad/s.
    pub gyro_bias_instability: f64,
    /// Accelerometer bias random walk, (m/s^2) per sqrt(s).
    pub accel_random_walk: f64,
    /// Gyroscope bias random walk, (rad/s) per sqrt(s).
    pub gyro_random_walk: f64,
    /// Sample-time jitter (1-sigma), microseconds.
    pub timestamp_jitter_us: f64,
    /// Spread of the device clock drift (uniform +/-), ppm.
    pub clock_drift_ppm_max: f64,
    /// Magnetometer present.
    pub has_mag: bool,
    /// Magnetometer sensitivity, tesla per count (0.3 uT for the MPU-9150's AK8975; must be
    /// the IRF1 scale `protocol::irf1::MAG_T_PER_COUNT` for IMUs served as IRF1).
    pub mag_tesla_per_count: f64,
    /// Magnetometer ADC bits.
    pub mag_bits: u8,
}

/// One milli-g, m/s^2.
const MG: f64 = STANDARD_GRAVITY_MPS2 / 1000.0;

impl ImuPreset {
    /// The nominal characteristics of this model.
    pub fn spec(self) -> ImuSpec {
        match self {
            Self::WaveTrack => ImuSpec {
                model: "Cometa WaveTrack".into(),
                sample_rate_hz: 143.0,
                max_sample_rate_hz: 143.0,
                adc_bits: 10,
                accel_ranges_g: vec![2, 6, 8],
                gyro_ranges_dps: vec![250, 500, 2000],
                accel_noise_density: 0.3 * MG,
                gyro_noise_density: 0.03 * DEG_TO_RAD,
                accel_bias_instability: 0.05 * MG,
                gyro_bias_instability: 0.005 * DEG_TO_RAD,
                accel_random_walk: 0.002 * MG,
                gyro_random_walk: 0.0005 * DEG_TO_RAD,
                timestamp_jitter_us: 150.0,
                clock_drift_ppm_max: 50.0,
                has_mag: false,
                mag_tesla_per_count: 0.3e-6,
                mag_bits: 13,
            },
            Self::Exls3 => ImuSpec {
                model: "EXEL EXLs3 (MPU-9150)".into(),
                sample_rate_hz: 200.0,
                max_sample_rate_hz: 1000.0,
                adc_bits: 16,
                accel_ranges_g: vec![2, 4, 8, 16],
                gyro_ranges_dps: vec![250, 500, 1000, 2000],
                accel_noise_density: 0.4 * MG,
                gyro_noise_density: 0.005 * DEG_TO_RAD,
                accel_bias_instability: 0.04 * MG,
                gyro_bias_instability: 0.002 * DEG_TO_RAD,
                accel_random_walk: 0.001 * MG,
                gyro_random_walk: 0.0002 * DEG_TO_RAD,
                timestamp_jitter_us: 20.0,
                clock_drift_ppm_max: 30.0,
                has_mag: true,
                mag_tesla_per_count: 0.3e-6,
                mag_bits: 13,
            },
            Self::GalaxyS4Mini => ImuSpec {
                model: "Samsung Galaxy S4 mini".into(),
                sample_rate_hz: 100.0,
                max_sample_rate_hz: 200.0,
                adc_bits: 16,
                accel_ranges_g: vec![2, 4, 8],
                gyro_ranges_dps: vec![500, 2000],
                accel_noise_density: 0.25 * MG,
                gyro_noise_density: 0.01 * DEG_TO_RAD,
                accel_bias_instability: 0.1 * MG,
                gyro_bias_instability: 0.01 * DEG_TO_RAD,
                accel_random_walk: 0.003 * MG,
                gyro_random_walk: 0.001 * DEG_TO_RAD,
                timestamp_jitter_us: 800.0,
                clock_drift_ppm_max: 100.0,
                has_mag: true,
                // the IRF1 frame fixes 0.3 uT per count (docs/PROTOCOLS.md), so a phone
                // served as IRF1 must use it too (its own sensor resolves 0.15 uT)
                mag_tesla_per_count: imurig_protocol::irf1::MAG_T_PER_COUNT,
                mag_bits: 16,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_match_the_thesis_sensors() {
        let w = ImuPreset::WaveTrack.spec();
        assert_eq!((w.adc_bits, w.sample_rate_hz), (10, 143.0));
        assert_eq!(w.accel_ranges_g, vec![2, 6, 8]);
        let e = ImuPreset::Exls3.spec();
        assert_eq!(e.gyro_ranges_dps, vec![250, 500, 1000, 2000]);
        assert!(e.has_mag && e.max_sample_rate_hz >= 1000.0);
    }
}
