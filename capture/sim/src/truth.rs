//! Ground truth of a simulated rig: what the analyzer should find. Per IMU and range the
//! true `S` (raw SI = S * true SI + b) and `b` (SI), noise densities; rig truth (site
//! gravity, latitude, base tilt, axis non-orthogonality, true counts per degree,
//! mountings). Each range also states its noise in the terms of the noise contract
//! ([`RangeNoiseTruth`]). Serialised as JSON into the `imurig.truth` metadata record.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// Everything the simulator knows that a real rig would hide.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// Seed the rig was built with.
    pub seed: u64,
    /// Site.
    pub site: SiteTruth,
    /// Rig mechanics.
    pub rig: RigTruth,
    /// One entry per IMU, in configuration order.
    pub imus: Vec<ImuTruth>,
}

/// Site values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SiteTruth {
    /// Local gravity, m/s^2.
    pub gravity_mps2: f64,
    /// Latitude, degrees.
    pub latitude_deg: f64,
    /// Earth rotation in the world frame (x east, y north, z up), rad/s.
    pub earth_rate_world_radps: [f64; 3],
    /// Earth magnetic field in the world frame, tesla.
    pub magnetic_field_world_t: [f64; 3],
    /// The same field as the site configuration states it (intensity, inclination,
    /// declination); absent in records written before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub magnetic_field: Option<super::magnetometer::SiteField>,
    /// The rig's temperature profile ([`super::thermal`]); absent in older records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<super::thermal::TemperatureProfile>,
}

/// Rig mechanics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RigTruth {
    /// Base tilt about world x and y, degrees.
    pub base_tilt_deg: [f64; 2],
    /// Base wobble amplitude at 250 deg/s Z rate, degrees.
    pub wobble_deg_at_250dps: f64,
    /// Direction of the wobble's rocking axis in the table's frame, degrees from its x axis.
    #[serde(default)]
    pub wobble_axis_deg: f64,
    /// Axes `x`, `y`, `z`.
    pub axes: BTreeMap<String, AxisTruth>,
    /// Zero offsets of the inclinometers (`fork`, `base`), X and Y, degrees.
    pub inclinometer_offsets_deg: BTreeMap<String, [f64; 2]>,
}

/// One gimbal axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisTruth {
    /// Drive node number.
    pub node: u8,
    /// True encoder counts per output degree.
    pub true_counts_per_deg: f64,
    /// Pure-gear counts per output degree (counts/rev * gear / 360).
    pub gear_counts_per_deg: f64,
    /// Output angle at count 0, degrees.
    pub zero_offset_deg: f64,
    /// Tilt of the axis from its nominal direction, degrees.
    pub non_orthogonality_deg: f64,
    /// Unit axis direction in its parent frame (z in base, x in Z, y in X).
    pub axis_in_parent: [f64; 3],
    /// Backlash, degrees.
    pub backlash_deg: f64,
}

/// One IMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImuTruth {
    /// Sensor id.
    pub id: String,
    /// Model name.
    pub model: String,
    /// Serial.
    pub serial: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// ADC bits.
    pub adc_bits: u8,
    /// Device clock drift, ppm (device clock runs fast when positive).
    pub clock_drift_ppm: f64,
    /// True mounting `sensor_from_fixture` (row-major).
    pub sensor_from_fixture: [[f64; 3]; 3],
    /// Nominal mounting from the configuration (row-major).
    pub nominal_sensor_from_fixture: [[f64; 3]; 3],
    /// Sensor position in the fixture frame, m.
    pub lever_arm_m: [f64; 3],
    /// Accelerometer truth per range (units m/s^2).
    pub accel: Vec<RangeTruth>,
    /// Gyroscope truth per range (units rad/s).
    pub gyro: Vec<RangeTruth>,
    /// Magnetometer truth (soft iron, hard iron, noise) when the model has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub magnetometer: Option<super::magnetometer::MagTruth>,
    /// Thermal coefficients when the thermal model is enabled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal: Option<super::thermal::ThermalTruth>,
}

/// Truth for one instrument at one full-scale range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeTruth {
    /// Full scale (g or deg/s).
    pub range: u16,
    /// Label as in calibration results (`2g`, `250dps`).
    pub label: String,
    /// `S` (3x3 row-major, dimensionless): raw SI = S * true SI + b.
    #[serde(rename = "S")]
    pub s: [[f64; 3]; 3],
    /// `b` (SI units).
    pub b: [f64; 3],
    /// Nominal counts per SI unit.
    pub counts_per_si: f64,
    /// White-noise density as the preset states it, SI/sqrt(Hz), *one-sided* (the simulator
    /// draws a per-sample sigma of `noise_density * sqrt(rate / 2)`; the two-sided `N` is in
    /// [`Self::noise`]).
    pub noise_density: f64,
    /// Bias instability (1-sigma, Gauss-Markov), SI.
    pub bias_instability: f64,
    /// Bias random walk, SI/sqrt(s).
    pub random_walk: f64,
    /// The same noise in IEEE 952 terms (docs/NOISE.md), per axis; absent in records written
    /// before it existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<RangeNoiseTruth>,
}

/// What the simulator's noise is in the terms of the `noise.json` contract (docs/NOISE.md):
/// the `N`, `B`, `K`, `R`, `Q` and `tau_c_s` an Allan analysis of a long static recording at
/// this range should find, with `std` 0.
///
/// - `N` = `sqrt(sigma^2 + q^2) / sqrt(f)`: the per-sample white sigma at the sample rate `f`
///   (the preset's `noise_density` is one-sided, `sigma = noise_density sqrt(f / 2)`), plus
///   the ADC's `LSB^2 / 12` (`q^2`) when the white noise dithers the quantizer (sigma >= 0.5
///   LSB): rounding each rate sample independently is white rate noise (Allan slope -1/2),
///   not the angle quantization `Q` (slope -1), so `Q` is `null`.
/// - `B` = `0.9298 s` and `tau_c_s` = the correlation time, for the Gauss-Markov bias of
///   sigma `s` (the IEEE 952 read-off applied to the peak of its Allan curve, see
///   `imurig_core::noise::gauss_markov`); `null` when the slow bias processes are off.
/// - `K` = the bias random walk, `null` when off. `R` is `null` (no ramp).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeNoiseTruth {
    /// Always `two-sided`.
    pub density_convention: String,
    /// Sample rate the white noise is drawn at, Hz.
    pub sample_rate_hz: f64,
    /// The ADC step, SI per count.
    pub quantization_lsb: f64,
    /// Per-sample white sigma before quantization, SI.
    pub white_sigma: f64,
    /// `x`, `y`, `z`.
    pub axes: BTreeMap<String, imurig_core::noise::json::AxisNoise>,
}

impl GroundTruth {
    /// Pretty JSON (stable field order).
    pub fn to_json(&self) -> crate::Result<String> {
        serde_json::to_string_pretty(self).map_err(crate::Error::TruthToJson)
    }

    /// Parse from JSON.
    pub fn from_json(text: &str) -> crate::Result<Self> {
        serde_json::from_str(text).map_err(crate::Error::TruthFromJson)
    }

    /// IMU by id.
    pub fn imu(&self, id: &str) -> Option<&ImuTruth> {
        self.imus.iter().find(|i| i.id == id)
    }
}

impl ImuTruth {
    /// Accelerometer truth at `range_g`.
    pub fn accel_range(&self, range_g: u16) -> Option<&RangeTruth> {
        self.accel.iter().find(|r| r.range == range_g)
    }

    /// Gyroscope truth at `range_dps`.
    pub fn gyro_range(&self, range_dps: u16) -> Option<&RangeTruth> {
        self.gyro.iter().find(|r| r.range == range_dps)
    }
}
