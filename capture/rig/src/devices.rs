//! Inclinometers and IMUs on the rig.

use serde::{Deserialize, Serialize};

use super::axes::{default_retries, default_timeout_ms};
use super::port::PortSpec;

/// The names an inclinometer's `parser` may take (the drivers map each to a line parser).
pub const INCLINOMETER_PARSERS: [&str; 3] = ["default", "fallback", "auto"];

/// A two-axis inclinometer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InclinometerConfig {
    /// Endpoint.
    pub port: PortSpec,
    /// Baud rate.
    #[serde(default = "default_incl_baud")]
    pub baud: u32,
    /// Answer timeout, ms.
    #[serde(default = "default_timeout_ms")]
    pub timeout_ms: u64,
    /// Extra attempts on timeout.
    #[serde(default = "default_retries")]
    pub retries: u32,
    /// Line parser: `default` (PROTOCOLS.md format), `fallback` (CSV / key=value), `auto`.
    #[serde(default = "default_parser")]
    pub parser: String,
    /// The body it sits on: `base`, or a gimbal axis name (the innermost gimbal carries the
    /// fixture).
    pub mounted_on: String,
    /// The body axis the device's x axis points along (`+x`, `-y`, ...).
    #[serde(default = "plus_x")]
    pub x_axis: String,
    /// The body axis the device's y axis points along.
    #[serde(default = "plus_y")]
    pub y_axis: String,
    /// Measuring range, degrees (beyond it the device reads `OVR`).
    #[serde(default = "default_range")]
    pub range_deg: f64,
    /// Streaming rate while recording, Hz (0 = single reads only).
    #[serde(default = "default_stream_hz")]
    pub stream_hz: u32,
    /// Use this device to correct pose errors (the fork inclinometer).
    #[serde(default)]
    pub closes_loop: bool,
}

fn default_incl_baud() -> u32 {
    9600
}
fn default_parser() -> String {
    "default".into()
}
fn plus_x() -> String {
    "+x".into()
}
fn plus_y() -> String {
    "+y".into()
}
fn default_range() -> f64 {
    70.0
}
fn default_stream_hz() -> u32 {
    10
}

/// IMU wire protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImuProtocol {
    /// IRF1 binary frames with text commands.
    Irf1,
    /// Delimited text lines (needs a `[imus.csv]` table).
    Csv,
}

/// Column map and units of a text IMU stream.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvConfig {
    /// Column names in order: `t,ax,ay,az,gx,gy,gz` (`_` skips; optional `seq`,
    /// `mx,my,mz`, `temp`).
    pub columns: String,
    /// Field delimiter (one character); absent: commas, semicolons, tabs or spaces.
    #[serde(default)]
    pub delimiter: Option<String>,
    /// Time unit: `s`, `ms`, `us`, `ns`.
    #[serde(default = "default_time_unit")]
    pub time_unit: String,
    /// Accelerometer unit: `mps2`, `g`, `counts:<LSB per g>`.
    #[serde(default = "default_accel_unit")]
    pub accel_unit: String,
    /// Gyroscope unit: `radps`, `dps`, `counts:<LSB per deg/s>`.
    #[serde(default = "default_gyro_unit")]
    pub gyro_unit: String,
    /// Magnetometer unit: `t`, `ut`, `nt`, `gauss`.
    #[serde(default = "default_mag_unit")]
    pub mag_unit: String,
}

fn default_time_unit() -> String {
    "s".into()
}
fn default_accel_unit() -> String {
    "mps2".into()
}
fn default_gyro_unit() -> String {
    "radps".into()
}
fn default_mag_unit() -> String {
    "ut".into()
}

/// One IMU on the fixture, as written in the file (preset values fill what is absent).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuConfig {
    /// Sensor id (topic `/imu/<id>`): 1 to 64 lowercase letters, digits, `_`, `-`.
    pub id: String,
    /// Model or preset name (`wave_track`, `exls3`, `galaxy_s4_mini`, `generic`; the
    /// simulator's preset names). Unknown names use `generic`.
    pub model: String,
    /// Serial number, when known (else asked with `ID` for IRF1 devices).
    #[serde(default)]
    pub serial: Option<String>,
    /// Endpoint.
    pub port: PortSpec,
    /// Baud rate (default from the preset, else 115200).
    #[serde(default)]
    pub baud: Option<u32>,
    /// Answer timeout, ms.
    #[serde(default = "default_timeout_ms")]
    pub timeout_ms: u64,
    /// Extra attempts on timeout.
    #[serde(default = "default_retries")]
    pub retries: u32,
    /// Wire protocol (default from the preset).
    #[serde(default)]
    pub protocol: Option<ImuProtocol>,
    /// Text stream format (protocol `csv`).
    #[serde(default)]
    pub csv: Option<CsvConfig>,
    /// Nominal sample rate, Hz.
    #[serde(default)]
    pub sample_rate_hz: Option<f64>,
    /// Accelerometer full-scale ranges the device offers, g.
    #[serde(default)]
    pub accel_ranges_g: Option<Vec<u16>>,
    /// Gyroscope full-scale ranges, deg/s.
    #[serde(default)]
    pub gyro_ranges_dps: Option<Vec<u16>>,
    /// Initial accelerometer range, g (default: the smallest).
    #[serde(default)]
    pub accel_range_g: Option<u16>,
    /// Initial gyroscope range, deg/s (default: the smallest).
    #[serde(default)]
    pub gyro_range_dps: Option<u16>,
    /// ADC resolution, bits.
    #[serde(default)]
    pub adc_bits: Option<u8>,
    /// Nominal accelerometer sensitivity at the initial range, LSB per g
    /// (default `2^(bits-1) / range`).
    #[serde(default)]
    pub accel_lsb_per_g: Option<f64>,
    /// Nominal gyroscope sensitivity at the initial range, LSB per deg/s.
    #[serde(default)]
    pub gyro_lsb_per_dps: Option<f64>,
    /// Mounting as an axis map (`"x=+y y=-x z=+z"`) or `"identity"` (the default).
    #[serde(default)]
    pub mounting: Option<String>,
    /// Mounting as a 3x3 row-major `sensor_from_fixture` matrix (instead of `mounting`).
    #[serde(default)]
    pub mounting_matrix: Option<[[f64; 3]; 3]>,
    /// Distance of the sensor from the Z axis, m (for the record; centripetal effects).
    #[serde(default)]
    pub radius_m: Option<f64>,
    /// Datasheet noise (`[imus.noise.accel]`, `[imus.noise.gyro]`: `N`, `B`, `K`, optional
    /// `tau_s`, SI, `N` two-sided; see `docs/NOISE.md`). Absent: the preset's values.
    #[serde(default)]
    pub noise: Option<imurig_schemas::ImuNoise>,
}

/// Datasheet noise of a preset as datasheets state it: white-noise densities one-sided (as
/// MEMS datasheets quote them), bias instability, rate random walk, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetNoise {
    /// Accelerometer white-noise density, one-sided, (m/s^2)/sqrt(Hz).
    pub accel_density_one_sided: f64,
    /// Accelerometer bias instability, m/s^2.
    pub accel_bias_instability: f64,
    /// Accelerometer rate random walk, (m/s^2)/sqrt(s).
    pub accel_random_walk: f64,
    /// Gyroscope white-noise density, one-sided, (rad/s)/sqrt(Hz).
    pub gyro_density_one_sided: f64,
    /// Gyroscope bias instability, rad/s.
    pub gyro_bias_instability: f64,
    /// Gyroscope rate random walk, (rad/s)/sqrt(s).
    pub gyro_random_walk: f64,
    /// Correlation time of the bias instability, s.
    pub tau_s: f64,
}

impl PresetNoise {
    /// In the terms of `docs/NOISE.md` (`N` two-sided: the one-sided density / sqrt(2)).
    pub fn terms(&self) -> imurig_schemas::ImuNoise {
        let t = |n1: f64, b: f64, k: f64| imurig_schemas::NoiseTerms {
            n: n1 / std::f64::consts::SQRT_2,
            b,
            k,
            tau_s: Some(self.tau_s),
        };
        imurig_schemas::ImuNoise {
            accel: Some(t(
                self.accel_density_one_sided,
                self.accel_bias_instability,
                self.accel_random_walk,
            )),
            gyro: Some(t(
                self.gyro_density_one_sided,
                self.gyro_bias_instability,
                self.gyro_random_walk,
            )),
        }
    }
}

/// One milli-g, m/s^2.
const MG: f64 = imurig_schemas::units::STANDARD_GRAVITY_MPS2 / 1000.0;
/// One degree, rad.
const DEG: f64 = imurig_schemas::units::DEG_TO_RAD;

/// Defaults of a known IMU model.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuPreset {
    /// Preset name.
    pub name: &'static str,
    /// Human-readable model.
    pub description: &'static str,
    /// Default protocol.
    pub protocol: ImuProtocol,
    /// Default baud.
    pub baud: u32,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Accelerometer ranges, g.
    pub accel_ranges_g: &'static [u16],
    /// Gyroscope ranges, deg/s.
    pub gyro_ranges_dps: &'static [u16],
    /// ADC bits.
    pub adc_bits: u8,
    /// Datasheet noise (typical magnitudes of the thesis sensors); `None` for `generic`.
    pub noise: Option<PresetNoise>,
}

/// The known presets.
pub const PRESETS: &[ImuPreset] = &[
    ImuPreset {
        name: "wave_track",
        description: "Cometa WaveTrack (thesis): 143 Hz, 10-bit ADCs",
        protocol: ImuProtocol::Irf1,
        baud: 115_200,
        sample_rate_hz: 143.0,
        accel_ranges_g: &[2, 6, 8],
        gyro_ranges_dps: &[250, 500, 2000],
        adc_bits: 10,
        noise: Some(PresetNoise {
            accel_density_one_sided: 0.3 * MG,
            accel_bias_instability: 0.05 * MG,
            accel_random_walk: 0.002 * MG,
            gyro_density_one_sided: 0.03 * DEG,
            gyro_bias_instability: 0.005 * DEG,
            gyro_random_walk: 0.0005 * DEG,
            tau_s: 100.0,
        }),
    },
    ImuPreset {
        name: "exls3",
        description: "EXEL EXLs3 (MPU-9150): 16-bit accelerometer and gyroscope, magnetometer",
        protocol: ImuProtocol::Irf1,
        baud: 115_200,
        sample_rate_hz: 100.0,
        accel_ranges_g: &[2, 4, 8, 16],
        gyro_ranges_dps: &[250, 500, 1000, 2000],
        adc_bits: 16,
        noise: Some(PresetNoise {
            accel_density_one_sided: 0.4 * MG,
            accel_bias_instability: 0.04 * MG,
            accel_random_walk: 0.001 * MG,
            gyro_density_one_sided: 0.005 * DEG,
            gyro_bias_instability: 0.002 * DEG,
            gyro_random_walk: 0.0002 * DEG,
            tau_s: 100.0,
        }),
    },
    ImuPreset {
        name: "galaxy_s4_mini",
        description: "Samsung Galaxy S4 mini streaming CSV from an app (fixed ranges)",
        protocol: ImuProtocol::Csv,
        baud: 115_200,
        sample_rate_hz: 100.0,
        accel_ranges_g: &[2],
        gyro_ranges_dps: &[500],
        adc_bits: 16,
        noise: Some(PresetNoise {
            accel_density_one_sided: 0.25 * MG,
            accel_bias_instability: 0.1 * MG,
            accel_random_walk: 0.003 * MG,
            gyro_density_one_sided: 0.01 * DEG,
            gyro_bias_instability: 0.01 * DEG,
            gyro_random_walk: 0.001 * DEG,
            tau_s: 100.0,
        }),
    },
    ImuPreset {
        name: "generic",
        description: "Any IMU; every field given in the rig file",
        protocol: ImuProtocol::Irf1,
        baud: 115_200,
        sample_rate_hz: 100.0,
        accel_ranges_g: &[],
        gyro_ranges_dps: &[],
        adc_bits: 16,
        noise: None,
    },
];

/// The preset named `name` (case, `-` and `_` ignored: `WaveTrack`, `wave-track` match).
pub fn preset(name: &str) -> Option<&'static ImuPreset> {
    let norm = |s: &str| {
        s.chars()
            .filter(|c| *c != '-' && *c != '_')
            .collect::<String>()
            .to_ascii_lowercase()
    };
    let want = norm(name);
    PRESETS.iter().find(|p| norm(p.name) == want)
}

/// An IMU with every value resolved (file values over preset values) and validated.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuSpec {
    /// Sensor id.
    pub id: String,
    /// Model / preset name.
    pub model: String,
    /// Serial number when configured.
    pub serial: Option<String>,
    /// Endpoint.
    pub port: PortSpec,
    /// Baud rate.
    pub baud: u32,
    /// Answer timeout, ms.
    pub timeout_ms: u64,
    /// Extra attempts.
    pub retries: u32,
    /// Protocol.
    pub protocol: ImuProtocol,
    /// Text format (protocol csv).
    pub csv: Option<CsvConfig>,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Accelerometer ranges, g (ascending).
    pub accel_ranges_g: Vec<u16>,
    /// Gyroscope ranges, deg/s (ascending).
    pub gyro_ranges_dps: Vec<u16>,
    /// Initial accelerometer range, g.
    pub accel_range_g: u16,
    /// Initial gyroscope range, deg/s.
    pub gyro_range_dps: u16,
    /// ADC bits.
    pub adc_bits: u8,
    /// Nominal LSB per g at the initial range.
    pub accel_lsb_per_g: f64,
    /// Nominal LSB per deg/s at the initial range.
    pub gyro_lsb_per_dps: f64,
    /// `sensor_from_fixture`, row-major.
    pub sensor_from_fixture: [[f64; 3]; 3],
    /// Distance from the Z axis, m.
    pub radius_m: Option<f64>,
    /// Datasheet noise: the file's `[imus.noise]`, else the preset's (written into the
    /// session's `imurig.imu.<id>` record).
    pub noise: imurig_schemas::ImuNoise,
}

impl ImuSpec {
    /// Nominal LSB per g at `range_g` (`2^(bits-1) / range`).
    pub fn nominal_accel_lsb_per_g(&self, range_g: u16) -> f64 {
        f64::from(1u32 << (self.adc_bits - 1)) / f64::from(range_g.max(1))
    }

    /// Nominal LSB per deg/s at `range_dps`.
    pub fn nominal_gyro_lsb_per_dps(&self, range_dps: u16) -> f64 {
        f64::from(1u32 << (self.adc_bits - 1)) / f64::from(range_dps.max(1))
    }

    /// The mounting as 9 comma-separated numbers (metadata `mounting`).
    pub fn mounting_csv(&self) -> String {
        self.sensor_from_fixture
            .iter()
            .flatten()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(",")
    }
}
