//! Metadata record names and keys (all values are strings), with typed views.
//!
//! The writer puts `imurig.session` right after the MCAP header, so even a truncated file says
//! what it is; the other records follow before the first message, except `imurig.z_rate`,
//! which the plan's Z ratio step writes when it has measured.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::error::{Error, Result};
use crate::version::FORMAT_VERSION;

mod z_rate;
pub use z_rate::{Z_RATE_DISAGREE_SIGMA, ZRateRecord};

/// A metadata record's key/value map.
pub type MetadataMap = BTreeMap<String, String>;

/// Record names.
pub mod names {
    /// Session identity and provenance ([`super::SessionRecord`]).
    pub const SESSION: &str = "imurig.session";
    /// Site constants ([`super::SiteRecord`]).
    pub const SITE: &str = "imurig.site";
    /// Rig configuration ([`super::RigRecord`]).
    pub const RIG: &str = "imurig.rig";
    /// Prefix of the per-IMU records ([`super::ImuRecord`]).
    pub const IMU_PREFIX: &str = "imurig.imu.";
    /// Simulator ground truth (only when asked for).
    pub const TRUTH: &str = "imurig.truth";
    /// Calibrations written into the sensors before the run and applied on board: one key
    /// per sensor id, the value a comma list of banks (`accelerometer 2g,gyroscope 250dps`).
    /// Absent when nothing was written.
    pub const ONBOARD_CALIBRATION: &str = "imurig.onboard_calibration";
    /// Z counts per degree measured by the plan's `[z_rate]` step (keys in
    /// [`super::keys::z_rate`]): the recorder commanded every later spin with it, and its
    /// standard error replaces the rig record's `z_rate_std_ppm`. Absent without the step.
    pub const Z_RATE: &str = "imurig.z_rate";

    /// `imurig.imu.<sensor_id>`.
    pub fn imu(sensor_id: &str) -> String {
        format!("{IMU_PREFIX}{sensor_id}")
    }
}

/// Keys, grouped by record.
pub mod keys {
    /// Keys of `imurig.session`.
    pub mod session {
        /// `major.minor`, see [`crate::FORMAT_VERSION`].
        pub const FORMAT_VERSION: &str = "format_version";
        /// Unique session id.
        pub const SESSION_ID: &str = "session_id";
        /// RFC 3339 start time.
        pub const START_TIME: &str = "start_time";
        /// (2.0) The session start as Unix epoch nanoseconds: every log time in the file is
        /// this plus the session time. Missing (1.x) = 0: log times are session times.
        pub const START_TIME_NS: &str = "start_time_ns";
        /// Software that wrote the file.
        pub const SOFTWARE: &str = "software";
        /// Its version.
        pub const SOFTWARE_VERSION: &str = "software_version";
        /// Plan name or path.
        pub const PLAN: &str = "plan";
        /// Index of this run in a series.
        pub const RUN_INDEX: &str = "run_index";
        /// `rig`, `sim` or `import`.
        pub const SOURCE: &str = "source";
    }
    /// Keys of `imurig.site`.
    pub mod site {
        /// Local gravity, m/s^2.
        pub const GRAVITY_MPS2: &str = "gravity_mps2";
        /// Latitude, degrees.
        pub const LATITUDE_DEG: &str = "latitude_deg";
    }
    /// Keys of `imurig.rig`.
    pub mod rig {
        /// Rig name.
        pub const NAME: &str = "name";
        /// Joint names, comma list in chain order.
        pub const JOINTS: &str = "joints";
        /// The whole rig TOML.
        pub const CONFIG_TOML: &str = "config_toml";
        /// (1.1, optional) Standard deviation of a common rotation of the reference frame
        /// (the level the fork inclinometer sets at home), degrees per axis.
        pub const FRAME_STD_DEG: &str = "frame_std_deg";
        /// (1.1, optional) Standard deviation of the spin (Z) axis direction relative to the
        /// gravity frame (base tilt, Z non-orthogonality not measured), degrees per axis.
        pub const SPIN_AXIS_STD_DEG: &str = "spin_axis_std_deg";
        /// (1.1, optional) Standard deviation of each pose's own, independent pointing error
        /// (positioning tolerance, backlash), degrees.
        pub const POINTING_STD_DEG: &str = "pointing_std_deg";
        /// (1.1, optional) Standard deviation of the part of each pose's pointing error a
        /// run has on its own (how its positioning loop and homing came out), degrees:
        /// shared by the pose's windows in that run, independent between runs (absent: 0,
        /// the whole pointing error repeats in every run).
        pub const RUN_POINTING_STD_DEG: &str = "run_pointing_std_deg";
        /// (1.1, optional) Standard deviation of the loop inclinometer's zero offset, degrees
        /// per axis: homing levels the fixture by it, so it tilts every pose.
        pub const INCLINOMETER_ACCURACY_DEG: &str = "inclinometer_accuracy_deg";
        /// (1.1, optional) Standard deviation of each of the Z-X and X-Y non-orthogonalities,
        /// degrees.
        pub const NON_ORTHOGONALITY_STD_DEG: &str = "non_orthogonality_std_deg";
        /// (1.1, optional) The recorder writes `SPIN_BEGIN` this many seconds after Z reached
        /// the commanded rate: the spin window holds no ramp, readers need no ramp margin.
        pub const SPIN_SETTLED_S: &str = "spin_settled_s";
        /// (1.1, optional) Relative standard error of the Z axis's counts per degree, ppm:
        /// every spin rate the recorder commands, and so every gyroscope scale a fit finds,
        /// is known to it (absent: the value is taken as exact).
        pub const Z_RATE_STD_PPM: &str = "z_rate_std_ppm";
        /// (1.1, optional) Standard deviation of each component of the base wobble at
        /// 250 deg/s of Z (a rocking of the base about an axis turning with the table),
        /// degrees; the wobble grows as the rate squared.
        pub const WOBBLE_STD_DEG: &str = "wobble_std_deg";
    }
    /// Keys of `imurig.z_rate`.
    pub mod z_rate {
        /// Measured Z counts per degree.
        pub const COUNTS_PER_DEGREE: &str = "counts_per_degree";
        /// Its relative standard error, ppm.
        pub const STD_PPM: &str = "std_ppm";
        /// The rig file's counts per degree (what the spins before the step, if any, used).
        pub const CONFIGURED: &str = "configured";
        /// IMUs that carried the transfer, comma list.
        pub const IMUS: &str = "imus";
    }
    /// Keys of `imurig.imu.<sensor_id>`.
    pub mod imu {
        /// Model.
        pub const MODEL: &str = "model";
        /// Serial number.
        pub const SERIAL: &str = "serial";
        /// Initial accelerometer range, g.
        pub const ACCEL_RANGE_G: &str = "accel_range_g";
        /// Initial gyroscope range, deg/s.
        pub const GYRO_RANGE_DPS: &str = "gyro_range_dps";
        /// Available accelerometer ranges, g (comma list).
        pub const ACCEL_RANGES_G: &str = "accel_ranges_g";
        /// Available gyroscope ranges, deg/s (comma list).
        pub const GYRO_RANGES_DPS: &str = "gyro_ranges_dps";
        /// ADC resolution, bits.
        pub const ADC_BITS: &str = "adc_bits";
        /// Output data rate, Hz.
        pub const SAMPLE_RATE_HZ: &str = "sample_rate_hz";
        /// Nominal accelerometer sensitivity, LSB per g.
        pub const ACCEL_LSB_PER_G: &str = "accel_lsb_per_g";
        /// Nominal gyroscope sensitivity, LSB per deg/s.
        pub const GYRO_LSB_PER_DPS: &str = "gyro_lsb_per_dps";
        /// `sensor_from_fixture`, 9 comma numbers, row-major.
        pub const MOUNTING: &str = "mounting";
        /// (optional) Datasheet noise of the accelerometer, SI (`docs/NOISE.md`):
        /// `N,B,K,tau_s` as four comma numbers (white noise two-sided density in
        /// (m/s^2)/sqrt(Hz), bias instability in m/s^2, rate random walk in
        /// (m/s^2)/sqrt(s), correlation time of the instability in s, `nan` when unknown).
        pub const ACCEL_NOISE: &str = "accel_noise";
        /// (optional) Datasheet noise of the gyroscope: `N,B,K,tau_s` in rad/s units.
        pub const GYRO_NOISE: &str = "gyro_noise";
    }
    /// Keys of `imurig.truth`.
    pub mod truth {
        /// The ground truth as JSON.
        pub const JSON: &str = "json";
    }
}

/// Where the session's data came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The real rig.
    Rig,
    /// The simulated rig.
    Sim,
    /// Converted from another tool's log.
    Import,
}

impl Source {
    /// The metadata value.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Rig => "rig",
            Self::Sim => "sim",
            Self::Import => "import",
        }
    }
}

fn get<'m>(map: &'m MetadataMap, record: &str, key: &str) -> Result<&'m str> {
    map.get(key)
        .map(String::as_str)
        .ok_or_else(|| Error::Metadata {
            path: None,
            record: record.to_owned(),
            key: key.to_owned(),
            message: "missing".to_owned(),
        })
}

fn parse<T: std::str::FromStr>(map: &MetadataMap, record: &str, key: &str) -> Result<T> {
    let v = get(map, record, key)?;
    v.trim().parse().map_err(|_| Error::Metadata {
        path: None,
        record: record.to_owned(),
        key: key.to_owned(),
        message: format!("expected a {}, got {v:?}", std::any::type_name::<T>()),
    })
}

fn parse_list<T: std::str::FromStr>(map: &MetadataMap, record: &str, key: &str) -> Result<Vec<T>> {
    let v = get(map, record, key)?;
    if v.trim().is_empty() {
        return Ok(Vec::new());
    }
    v.split(',')
        .map(|s| {
            s.trim().parse().map_err(|_| Error::Metadata {
                path: None,
                record: record.to_owned(),
                key: key.to_owned(),
                message: format!(
                    "expected a comma list of {}, got {v:?}",
                    std::any::type_name::<T>()
                ),
            })
        })
        .collect()
}

fn join<T: std::fmt::Display>(items: &[T]) -> String {
    let mut out = String::new();
    for (i, x) in items.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        let _ = write!(out, "{x}");
    }
    out
}

fn put(map: &mut MetadataMap, key: &str, value: impl std::fmt::Display) {
    map.insert(key.to_owned(), value.to_string());
}

/// `imurig.session`. The writer adds `format_version` itself.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SessionRecord {
    /// Unique session id.
    pub session_id: String,
    /// RFC 3339 start time.
    pub start_time: String,
    /// (2.0) The session start, Unix epoch ns: the writer adds it to every log time, the
    /// reader subtracts it. 0 when unknown (and for 1.x files).
    pub start_time_ns: u64,
    /// Software that wrote the file (e.g. `imurig-capture`).
    pub software: String,
    /// Its version.
    pub software_version: String,
    /// Plan name or path.
    pub plan: String,
    /// Index of this run in a series.
    pub run_index: u32,
    /// Where the data came from.
    pub source: Source,
}

impl SessionRecord {
    /// The record's map, `format_version` = [`FORMAT_VERSION`] included.
    pub fn to_map(&self) -> MetadataMap {
        use keys::session as k;
        let mut m = MetadataMap::new();
        put(&mut m, k::FORMAT_VERSION, FORMAT_VERSION);
        put(&mut m, k::SESSION_ID, &self.session_id);
        put(&mut m, k::START_TIME, &self.start_time);
        put(&mut m, k::START_TIME_NS, self.start_time_ns);
        put(&mut m, k::SOFTWARE, &self.software);
        put(&mut m, k::SOFTWARE_VERSION, &self.software_version);
        put(&mut m, k::PLAN, &self.plan);
        put(&mut m, k::RUN_INDEX, self.run_index);
        put(&mut m, k::SOURCE, self.source.as_str());
        m
    }

    /// Parses the record (the version is checked by the reader, not here).
    pub fn from_map(m: &MetadataMap) -> Result<Self> {
        use keys::session as k;
        let r = names::SESSION;
        let source = match get(m, r, k::SOURCE)? {
            "rig" => Source::Rig,
            "sim" => Source::Sim,
            "import" => Source::Import,
            other => {
                return Err(Error::Metadata {
                    path: None,
                    record: r.to_owned(),
                    key: k::SOURCE.to_owned(),
                    message: format!("expected rig, sim or import, got {other:?}"),
                });
            }
        };
        Ok(Self {
            session_id: get(m, r, k::SESSION_ID)?.to_owned(),
            start_time: get(m, r, k::START_TIME)?.to_owned(),
            start_time_ns: if m.contains_key(k::START_TIME_NS) {
                parse(m, r, k::START_TIME_NS)?
            } else {
                0
            },
            software: get(m, r, k::SOFTWARE)?.to_owned(),
            software_version: get(m, r, k::SOFTWARE_VERSION)?.to_owned(),
            plan: get(m, r, k::PLAN)?.to_owned(),
            run_index: parse(m, r, k::RUN_INDEX)?,
            source,
        })
    }
}

/// `imurig.site`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteRecord {
    /// Local gravity, m/s^2.
    pub gravity_mps2: f64,
    /// Latitude, degrees.
    pub latitude_deg: f64,
}

impl SiteRecord {
    /// The record's map.
    pub fn to_map(&self) -> MetadataMap {
        let mut m = MetadataMap::new();
        put(&mut m, keys::site::GRAVITY_MPS2, self.gravity_mps2);
        put(&mut m, keys::site::LATITUDE_DEG, self.latitude_deg);
        m
    }

    /// Parses the record.
    pub fn from_map(m: &MetadataMap) -> Result<Self> {
        Ok(Self {
            gravity_mps2: parse(m, names::SITE, keys::site::GRAVITY_MPS2)?,
            latitude_deg: parse(m, names::SITE, keys::site::LATITUDE_DEG)?,
        })
    }
}

/// `imurig.rig`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RigRecord {
    /// Rig name.
    pub name: String,
    /// Joint names in chain order.
    pub joints: Vec<String>,
    /// The whole rig configuration file.
    pub config_toml: String,
}

impl RigRecord {
    /// The record's map.
    pub fn to_map(&self) -> MetadataMap {
        let mut m = MetadataMap::new();
        put(&mut m, keys::rig::NAME, &self.name);
        put(&mut m, keys::rig::JOINTS, self.joints.join(","));
        put(&mut m, keys::rig::CONFIG_TOML, &self.config_toml);
        m
    }

    /// Parses the record.
    pub fn from_map(m: &MetadataMap) -> Result<Self> {
        let r = names::RIG;
        Ok(Self {
            name: get(m, r, keys::rig::NAME)?.to_owned(),
            joints: parse_list(m, r, keys::rig::JOINTS)?,
            config_toml: get(m, r, keys::rig::CONFIG_TOML)?.to_owned(),
        })
    }
}

/// The optional geometry keys of `imurig.rig` (format 1.1): the rig's stated uncertainty of
/// its reference geometry and its window-marker policy. A 1.0 file has none of them: every
/// field is `None` and readers apply their defaults.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RigGeometry {
    /// [`keys::rig::FRAME_STD_DEG`].
    pub frame_std_deg: Option<f64>,
    /// [`keys::rig::SPIN_AXIS_STD_DEG`].
    pub spin_axis_std_deg: Option<f64>,
    /// [`keys::rig::POINTING_STD_DEG`].
    pub pointing_std_deg: Option<f64>,
    /// [`keys::rig::RUN_POINTING_STD_DEG`].
    pub run_pointing_std_deg: Option<f64>,
    /// [`keys::rig::INCLINOMETER_ACCURACY_DEG`].
    pub inclinometer_accuracy_deg: Option<f64>,
    /// [`keys::rig::NON_ORTHOGONALITY_STD_DEG`].
    pub non_orthogonality_std_deg: Option<f64>,
    /// [`keys::rig::SPIN_SETTLED_S`].
    pub spin_settled_s: Option<f64>,
    /// [`keys::rig::Z_RATE_STD_PPM`].
    pub z_rate_std_ppm: Option<f64>,
    /// [`keys::rig::WOBBLE_STD_DEG`].
    pub wobble_std_deg: Option<f64>,
}

impl RigGeometry {
    /// The keys that are set, to merge into the `imurig.rig` map.
    pub fn to_map(&self) -> MetadataMap {
        use keys::rig as k;
        let mut m = MetadataMap::new();
        for (key, v) in [
            (k::FRAME_STD_DEG, self.frame_std_deg),
            (k::SPIN_AXIS_STD_DEG, self.spin_axis_std_deg),
            (k::POINTING_STD_DEG, self.pointing_std_deg),
            (k::RUN_POINTING_STD_DEG, self.run_pointing_std_deg),
            (k::INCLINOMETER_ACCURACY_DEG, self.inclinometer_accuracy_deg),
            (k::NON_ORTHOGONALITY_STD_DEG, self.non_orthogonality_std_deg),
            (k::SPIN_SETTLED_S, self.spin_settled_s),
            (k::Z_RATE_STD_PPM, self.z_rate_std_ppm),
            (k::WOBBLE_STD_DEG, self.wobble_std_deg),
        ] {
            if let Some(v) = v {
                put(&mut m, key, v);
            }
        }
        m
    }

    /// Reads the keys from an `imurig.rig` map; a missing key is `None`, a key that is not a
    /// finite, non-negative number is an error.
    pub fn from_map(m: &MetadataMap) -> Result<Self> {
        use keys::rig as k;
        let opt = |key: &str| -> Result<Option<f64>> {
            if !m.contains_key(key) {
                return Ok(None);
            }
            let v: f64 = parse(m, names::RIG, key)?;
            if v.is_finite() && v >= 0.0 {
                Ok(Some(v))
            } else {
                Err(Error::Metadata {
                    path: None,
                    record: names::RIG.to_owned(),
                    key: key.to_owned(),
                    message: format!("expected a finite number >= 0, got {v}"),
                })
            }
        };
        Ok(Self {
            frame_std_deg: opt(k::FRAME_STD_DEG)?,
            spin_axis_std_deg: opt(k::SPIN_AXIS_STD_DEG)?,
            pointing_std_deg: opt(k::POINTING_STD_DEG)?,
            run_pointing_std_deg: opt(k::RUN_POINTING_STD_DEG)?,
            inclinometer_accuracy_deg: opt(k::INCLINOMETER_ACCURACY_DEG)?,
            non_orthogonality_std_deg: opt(k::NON_ORTHOGONALITY_STD_DEG)?,
            spin_settled_s: opt(k::SPIN_SETTLED_S)?,
            z_rate_std_ppm: opt(k::Z_RATE_STD_PPM)?,
            wobble_std_deg: opt(k::WOBBLE_STD_DEG)?,
        })
    }
}

/// Datasheet noise of one instrument, SI, in the terms of `docs/NOISE.md` (`N` two-sided).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseTerms {
    /// White noise (angle / velocity random walk), u/sqrt(Hz), two-sided.
    #[serde(rename = "N")]
    pub n: f64,
    /// Bias instability, u (taken as the 1-sigma of a Gauss-Markov process).
    #[serde(rename = "B")]
    pub b: f64,
    /// Rate random walk, u/sqrt(s).
    #[serde(rename = "K")]
    pub k: f64,
    /// Correlation time of the bias instability, s, when known.
    #[serde(default)]
    pub tau_s: Option<f64>,
}

impl NoiseTerms {
    fn to_value(self) -> String {
        let tau = self
            .tau_s
            .map_or_else(|| "nan".to_owned(), |t| t.to_string());
        format!("{},{},{},{tau}", self.n, self.b, self.k)
    }

    fn from_value(record: &str, key: &str, v: &str) -> Result<Self> {
        let bad = |message: String| Error::Metadata {
            path: None,
            record: record.to_owned(),
            key: key.to_owned(),
            message,
        };
        let parts: Vec<f64> = v
            .split(',')
            .map(|p| p.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| bad(format!("expected N,B,K,tau_s numbers, got `{v}`: {e}")))?;
        let [n, b, k, tau] = parts[..] else {
            return Err(bad(format!(
                "expected 4 comma numbers N,B,K,tau_s, got `{v}`"
            )));
        };
        if ![n, b, k].iter().all(|x| x.is_finite() && *x >= 0.0) {
            return Err(bad(format!("N, B, K must be finite and >= 0, got `{v}`")));
        }
        Ok(Self {
            n,
            b,
            k,
            tau_s: (tau.is_finite() && tau > 0.0).then_some(tau),
        })
    }
}

/// The optional datasheet noise keys of `imurig.imu.<sensor_id>` (the rig file's
/// `[imus.noise]`, or the preset's values): read and written next to [`ImuRecord`], like
/// [`RigGeometry`] next to [`RigRecord`]. Files without them give `None` per instrument.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuNoise {
    /// Accelerometer, m/s^2 units.
    #[serde(default)]
    pub accel: Option<NoiseTerms>,
    /// Gyroscope, rad/s units.
    #[serde(default)]
    pub gyro: Option<NoiseTerms>,
}

impl ImuNoise {
    /// The keys that are set, to merge into the `imurig.imu.<id>` map.
    pub fn to_map(&self) -> MetadataMap {
        let mut m = MetadataMap::new();
        for (key, v) in [
            (keys::imu::ACCEL_NOISE, self.accel),
            (keys::imu::GYRO_NOISE, self.gyro),
        ] {
            if let Some(v) = v {
                put(&mut m, key, v.to_value());
            }
        }
        m
    }

    /// Reads the keys from an `imurig.imu.<sensor_id>` map; a missing key is `None`.
    pub fn from_map(sensor_id: &str, m: &MetadataMap) -> Result<Self> {
        let record = names::imu(sensor_id);
        let read = |key: &str| {
            m.get(key)
                .map(|v| NoiseTerms::from_value(&record, key, v))
                .transpose()
        };
        Ok(Self {
            accel: read(keys::imu::ACCEL_NOISE)?,
            gyro: read(keys::imu::GYRO_NOISE)?,
        })
    }
}

/// `imurig.imu.<sensor_id>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImuRecord {
    /// Model.
    pub model: String,
    /// Serial number.
    pub serial: String,
    /// Initial accelerometer range, g.
    pub accel_range_g: u16,
    /// Initial gyroscope range, deg/s.
    pub gyro_range_dps: u16,
    /// Available accelerometer ranges, g.
    pub accel_ranges_g: Vec<u16>,
    /// Available gyroscope ranges, deg/s.
    pub gyro_ranges_dps: Vec<u16>,
    /// ADC resolution, bits.
    pub adc_bits: u32,
    /// Output data rate, Hz.
    pub sample_rate_hz: f64,
    /// Nominal accelerometer sensitivity at the initial range, LSB/g.
    pub accel_lsb_per_g: f64,
    /// Nominal gyroscope sensitivity at the initial range, LSB/(deg/s).
    pub gyro_lsb_per_dps: f64,
    /// `sensor_from_fixture`, row-major.
    pub mounting: [f64; 9],
}

impl ImuRecord {
    /// The record's map.
    pub fn to_map(&self) -> MetadataMap {
        use keys::imu as k;
        let mut m = MetadataMap::new();
        put(&mut m, k::MODEL, &self.model);
        put(&mut m, k::SERIAL, &self.serial);
        put(&mut m, k::ACCEL_RANGE_G, self.accel_range_g);
        put(&mut m, k::GYRO_RANGE_DPS, self.gyro_range_dps);
        put(&mut m, k::ACCEL_RANGES_G, join(&self.accel_ranges_g));
        put(&mut m, k::GYRO_RANGES_DPS, join(&self.gyro_ranges_dps));
        put(&mut m, k::ADC_BITS, self.adc_bits);
        put(&mut m, k::SAMPLE_RATE_HZ, self.sample_rate_hz);
        put(&mut m, k::ACCEL_LSB_PER_G, self.accel_lsb_per_g);
        put(&mut m, k::GYRO_LSB_PER_DPS, self.gyro_lsb_per_dps);
        put(&mut m, k::MOUNTING, join(&self.mounting));
        m
    }

    /// Parses the record named `imurig.imu.<sensor_id>`.
    pub fn from_map(sensor_id: &str, m: &MetadataMap) -> Result<Self> {
        use keys::imu as k;
        let record = names::imu(sensor_id);
        let r = record.as_str();
        let mounting: Vec<f64> = parse_list(m, r, k::MOUNTING)?;
        let mounting: [f64; 9] = mounting.try_into().map_err(|v: Vec<f64>| Error::Metadata {
            path: None,
            record: record.clone(),
            key: k::MOUNTING.to_owned(),
            message: format!("expected 9 numbers, got {}", v.len()),
        })?;
        Ok(Self {
            model: get(m, r, k::MODEL)?.to_owned(),
            serial: get(m, r, k::SERIAL)?.to_owned(),
            accel_range_g: parse(m, r, k::ACCEL_RANGE_G)?,
            gyro_range_dps: parse(m, r, k::GYRO_RANGE_DPS)?,
            accel_ranges_g: parse_list(m, r, k::ACCEL_RANGES_G)?,
            gyro_ranges_dps: parse_list(m, r, k::GYRO_RANGES_DPS)?,
            adc_bits: parse(m, r, k::ADC_BITS)?,
            sample_rate_hz: parse(m, r, k::SAMPLE_RATE_HZ)?,
            accel_lsb_per_g: parse(m, r, k::ACCEL_LSB_PER_G)?,
            gyro_lsb_per_dps: parse(m, r, k::GYRO_LSB_PER_DPS)?,
            mounting,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imu_noise_round_trips_and_is_optional() {
        let n = ImuNoise {
            accel: Some(NoiseTerms {
                n: 2.8e-3,
                b: 3.9e-4,
                k: 1e-5,
                tau_s: Some(100.0),
            }),
            gyro: None,
        };
        let m = n.to_map();
        assert_eq!(m.len(), 1);
        assert_eq!(ImuNoise::from_map("a", &m).unwrap(), n);
        assert_eq!(
            ImuNoise::from_map("a", &MetadataMap::new()).unwrap(),
            ImuNoise::default()
        );
        let mut bad = MetadataMap::new();
        bad.insert(keys::imu::GYRO_NOISE.to_owned(), "1,2".to_owned());
        assert!(ImuNoise::from_map("a", &bad).is_err());
        bad.insert(keys::imu::GYRO_NOISE.to_owned(), "1,-2,0,nan".to_owned());
        assert!(ImuNoise::from_map("a", &bad).is_err());
    }

    #[test]
    fn records_round_trip() {
        let s = SessionRecord {
            session_id: "s1".into(),
            start_time: "2026-01-01T00:00:00Z".into(),
            start_time_ns: 1_767_225_600_000_000_000,
            software: "imurig-capture".into(),
            software_version: "0.1.0".into(),
            plan: "six".into(),
            run_index: 2,
            source: Source::Sim,
        };
        let m = s.to_map();
        assert_eq!(m[keys::session::FORMAT_VERSION], "2.0");
        assert_eq!(SessionRecord::from_map(&m).unwrap(), s);
        // A 1.x record has no start_time_ns: log times are session times.
        let mut old = m.clone();
        old.remove(keys::session::START_TIME_NS);
        assert_eq!(SessionRecord::from_map(&old).unwrap().start_time_ns, 0);
        let site = SiteRecord {
            gravity_mps2: 9.80665,
            latitude_deg: 44.49,
        };
        assert_eq!(SiteRecord::from_map(&site.to_map()).unwrap(), site);
        let rig = RigRecord {
            name: "lab".into(),
            joints: vec!["z".into(), "x".into(), "y".into()],
            config_toml: "a = 1\n".into(),
        };
        assert_eq!(RigRecord::from_map(&rig.to_map()).unwrap(), rig);
        // A 1.0 rig record has no geometry keys: all None.
        assert_eq!(
            RigGeometry::from_map(&rig.to_map()).unwrap(),
            RigGeometry::default()
        );
        let geo = RigGeometry {
            frame_std_deg: Some(0.03),
            spin_axis_std_deg: Some(0.05),
            pointing_std_deg: None,
            run_pointing_std_deg: Some(0.001),
            inclinometer_accuracy_deg: Some(0.02),
            non_orthogonality_std_deg: None,
            spin_settled_s: Some(1.0),
            z_rate_std_ppm: Some(15.0),
            wobble_std_deg: None,
        };
        let mut m = rig.to_map();
        m.extend(geo.to_map());
        assert_eq!(RigRecord::from_map(&m).unwrap(), rig);
        assert_eq!(RigGeometry::from_map(&m).unwrap(), geo);
        m.insert(keys::rig::FRAME_STD_DEG.into(), "-1".into());
        assert!(RigGeometry::from_map(&m).is_err());
        let imu = ImuRecord {
            model: "MPU-9150".into(),
            serial: "42".into(),
            accel_range_g: 2,
            gyro_range_dps: 250,
            accel_ranges_g: vec![2, 4, 8, 16],
            gyro_ranges_dps: vec![250, 500, 1000, 2000],
            adc_bits: 16,
            sample_rate_hz: 100.0,
            accel_lsb_per_g: 16384.0,
            gyro_lsb_per_dps: 131.0,
            mounting: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        };
        assert_eq!(ImuRecord::from_map("imu0", &imu.to_map()).unwrap(), imu);
        let mut bad = imu.to_map();
        bad.insert(keys::imu::MOUNTING.into(), "1,2".into());
        let e = ImuRecord::from_map("imu0", &bad).unwrap_err().to_string();
        assert!(
            e.contains("imurig.imu.imu0") && e.contains("expected 9 numbers, got 2"),
            "{e}"
        );
        let mut bad = imu.to_map();
        bad.remove(keys::imu::MODEL);
        assert!(
            ImuRecord::from_map("imu0", &bad)
                .unwrap_err()
                .to_string()
                .contains("missing")
        );
    }
}
