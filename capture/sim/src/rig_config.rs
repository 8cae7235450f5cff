//! Configuration of the simulated rig (`SimRigConfig`, serde/TOML). Defaults describe the
//! thesis rig: Z outer velocity axis (14:1, 4096 counts/rev), X and Y position axes
//! (161:1, 3000 counts/rev, 1357.2 true counts per output degree), two inclinometers and
//! one IMU of each preset on the fixture.

use serde::{Deserialize, Serialize};

use super::faults::SimFaults;
use super::magnetometer::{MagErrorConfig, SiteField};
use super::presets::{ImuPreset, ImuSpec};
use super::thermal::{TemperatureProfile, ThermalConfig};

/// The whole simulated rig.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimRigConfig {
    /// Local gravity, m/s^2 (Bologna by default).
    pub gravity_mps2: f64,
    /// Site latitude, degrees.
    pub latitude_deg: f64,
    /// Physics step, microseconds (1 ms: motors and host receive times are resolved to it;
    /// IMU samples keep their own exact sample times within a step).
    pub physics_step_us: u64,
    /// Base tilt about world x and y, degrees (the base is not perfectly level).
    pub base_tilt_deg: [f64; 2],
    /// Amplitude of the base wobble at 250 deg/s of Z rate, degrees (scales with rate^2).
    pub wobble_deg_at_250dps: f64,
    /// Direction of the wobble's rocking axis in the table's frame, degrees from the table's
    /// x axis (the axis turns with the table).
    pub wobble_axis_deg: f64,
    /// Drive answer latency, microseconds.
    pub reply_latency_us: u64,
    /// Outer gimbal (velocity axis).
    pub z: AxisConfig,
    /// Middle gimbal (position axis).
    pub x: AxisConfig,
    /// Inner gimbal (position axis; carries the fork and the fixture).
    pub y: AxisConfig,
    /// The two inclinometers.
    pub inclinometer: InclinometerConfig,
    /// IMUs on the fixture.
    pub imus: Vec<SimImuConfig>,
    /// Fault injection.
    pub faults: SimFaults,
    /// Seed of the "hardware": the IMUs' true `S`, `b`, mounting errors, clock drifts and
    /// the inclinometers' zero offsets. `None` = the run seed (one seed drives everything).
    /// With a fixed truth seed, rigs built with different run seeds hold the same sensors
    /// while noise and positioning errors differ (repeated runs of one fleet).
    pub truth_seed: Option<u64>,
    /// The site's magnetic field.
    pub magnetic_field: SiteField,
    /// Temperature profile of the rig (ambient, drift, chamber schedule, self-heating).
    pub temperature: TemperatureProfile,
    /// Geometry drawn per truth seed instead of the fixed values above (each seed another
    /// rig built to a stated tolerance); all `None` by default.
    pub geometry_draw: GeometryDraw,
}

/// Which geometry errors the simulator draws per truth seed, each normal with the given
/// 1-sigma in degrees (`None`: the configured value is used as it is).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeometryDraw {
    /// The base tilt about world x and y (the spin axis against gravity).
    pub base_tilt_std_deg: Option<f64>,
    /// The X axis's tilt toward Z (Z-X non-orthogonality).
    pub x_non_orthogonality_std_deg: Option<f64>,
    /// The Y axis's tilt toward X (X-Y non-orthogonality).
    pub y_non_orthogonality_std_deg: Option<f64>,
    /// Relative 1-sigma of Z's true counts per degree against the configured value (the
    /// rig file's `[axes.z] counts_per_degree_std`: the Z ratio is known to that).
    pub z_counts_rel_std: Option<f64>,
    /// The base wobble at 250 deg/s as a rocking vector in the table's frame, each of its two
    /// components normal with this 1-sigma (the rig file's `[geometry] wobble_std_deg`): its
    /// length is the amplitude, its direction the rocking axis.
    pub wobble_std_deg: Option<f64>,
}

impl GeometryDraw {
    /// `cfg` with the drawn values in place of the configured ones, from `rng`.
    pub fn apply(&self, cfg: &mut SimRigConfig, rng: &mut rand_chacha::ChaCha8Rng) {
        use rand_distr::{Distribution, StandardNormal};
        let mut draw = |std: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            z * std
        };
        if let Some(s) = self.base_tilt_std_deg {
            cfg.base_tilt_deg = [draw(s), draw(s)];
        }
        if let Some(s) = self.x_non_orthogonality_std_deg {
            cfg.x.non_orthogonality_deg = draw(s);
        }
        if let Some(s) = self.y_non_orthogonality_std_deg {
            cfg.y.non_orthogonality_deg = draw(s);
        }
        // Drawn last: the draws above stay what they were for rigs that state no Z ratio.
        if let Some(s) = self.z_counts_rel_std {
            let cpd = cfg.z.counts_per_deg();
            cfg.z.true_counts_per_deg = Some(cpd * (1.0 + draw(s)));
        }
        // After the Z ratio, for the same reason.
        if let Some(s) = self.wobble_std_deg {
            let (a, b) = (draw(s), draw(s));
            cfg.wobble_deg_at_250dps = a.hypot(b);
            cfg.wobble_axis_deg = b.atan2(a).to_degrees();
        }
    }
}

/// One motorised axis. A given axis section must list every field (except the optional
/// ones): the three axes have different defaults, so partial sections would be ambiguous.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisConfig {
    /// Node number of the drive on its line.
    pub node: u8,
    /// Gear ratio (motor turns per output turn).
    pub gear: f64,
    /// Encoder counts per motor revolution.
    pub counts_per_motor_rev: f64,
    /// True counts per output degree (absent = `counts_per_motor_rev * gear / 360`).
    #[serde(default)]
    pub true_counts_per_deg: Option<f64>,
    /// Mechanical limits of the output, degrees (absent = unlimited).
    #[serde(default)]
    pub range_deg: Option<[f64; 2]>,
    /// Output angle at encoder count 0, degrees.
    pub zero_offset_deg: f64,
    /// Tilt of the axis away from its nominal direction (non-orthogonality), degrees.
    pub non_orthogonality_deg: f64,
    /// Backlash (dead band) between motor and output, degrees.
    pub backlash_deg: f64,
    /// Standard deviation of the final positioning error, counts.
    pub positioning_error_counts: f64,
    /// Settling time after a positioning move before `p` is sent, ms.
    pub settle_ms: f64,
    /// Deceleration while coasting after `DI`, motor rev/s^2.
    pub coast_decel_rev_s2: f64,
    /// Firmware version answered to `VER`.
    pub firmware: String,
}

impl AxisConfig {
    fn position_axis(node: u8, range: [f64; 2]) -> Self {
        Self {
            node,
            gear: 161.0,
            counts_per_motor_rev: 3000.0,
            true_counts_per_deg: Some(1357.2),
            range_deg: Some(range),
            zero_offset_deg: 0.0,
            non_orthogonality_deg: 0.03,
            backlash_deg: 0.01,
            positioning_error_counts: 1.5,
            settle_ms: 40.0,
            coast_decel_rev_s2: 200.0,
            firmware: "MCBL2805 3.0 sim".into(),
        }
    }

    /// Default outer Z axis.
    pub fn default_z() -> Self {
        Self {
            node: 3,
            gear: 14.0,
            counts_per_motor_rev: 4096.0,
            true_counts_per_deg: None,
            range_deg: None,
            non_orthogonality_deg: 0.0,
            backlash_deg: 0.0,
            positioning_error_counts: 1.0,
            coast_decel_rev_s2: 20.0,
            firmware: "MCBL3006 3.0 sim".into(),
            ..Self::position_axis(3, [0.0, 0.0])
        }
    }

    /// Default X axis (node 2).
    pub fn default_x() -> Self {
        Self::position_axis(2, [-90.0, 90.0])
    }

    /// Default Y axis (node 1).
    pub fn default_y() -> Self {
        Self {
            non_orthogonality_deg: -0.02,
            ..Self::position_axis(1, [-90.0, 180.0])
        }
    }

    /// True counts per output degree.
    pub fn counts_per_deg(&self) -> f64 {
        self.true_counts_per_deg
            .unwrap_or(self.counts_per_motor_rev * self.gear / 360.0)
    }
}

impl Default for AxisConfig {
    fn default() -> Self {
        Self::default_x()
    }
}

/// Both inclinometers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InclinometerConfig {
    /// Measuring range, +/- degrees; beyond it an axis reads `OVR`.
    pub range_deg: f64,
    /// White noise per reading (1-sigma), degrees.
    pub noise_deg: f64,
    /// Standard deviation of the zero offset drawn per axis and seed, degrees (normal; 0 =
    /// no offset). A rig built from a rig file takes its stated
    /// `[geometry] inclinometer_accuracy_deg`, so that each seed is one rig built to the
    /// stated tolerance.
    pub offset_std_deg: f64,
    /// Resolution, degrees.
    pub resolution_deg: f64,
    /// Stream rate at power-on, Hz.
    pub stream_hz: f64,
    /// Temperature reported, deg C.
    pub temperature_c: f64,
}

impl Default for InclinometerConfig {
    fn default() -> Self {
        Self {
            range_deg: 70.0,
            noise_deg: 0.004,
            offset_std_deg: imurig_rig::geometry::DEFAULT_INCLINOMETER_ACCURACY_DEG,
            resolution_deg: 0.01,
            stream_hz: 10.0,
            temperature_c: 24.6,
        }
    }
}

/// One IMU on the fixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimImuConfig {
    /// Sensor id (line name, topic name).
    pub id: String,
    /// Sensor model.
    pub preset: ImuPreset,
    /// Serial number answered to `ID`.
    pub serial: String,
    /// Sample rate, Hz (None = preset default).
    pub sample_rate_hz: Option<f64>,
    /// Initial accelerometer range, g (None = smallest).
    pub accel_range_g: Option<u16>,
    /// Initial gyroscope range, deg/s (None = smallest).
    pub gyro_range_dps: Option<u16>,
    /// Nominal mounting `sensor_from_fixture` as roll, pitch, yaw (deg, applied z-y-x).
    pub mounting_rpy_deg: [f64; 3],
    /// Mounting error drawn per seed, degrees (1-sigma per axis); 0 = exact.
    pub mounting_error_deg: f64,
    /// Position of the sensor in the fixture frame, from the gimbal centre, m.
    pub lever_arm_m: [f64; 3],
    /// Device clock drift, ppm (None = drawn from the preset spread).
    pub clock_drift_ppm: Option<f64>,
    /// Probability that a sample is dropped (its sequence number is skipped).
    pub drop_sample_rate: f64,
    /// Streaming at power-on (else waits for `GO`).
    pub streaming_at_start: bool,
    /// Include the slow bias processes (instability, random walk).
    pub bias_drift: bool,
    /// Nominal mounting as a row-major `sensor_from_fixture` rotation (the rig file's
    /// convention); when present it replaces `mounting_rpy_deg`.
    pub mounting_matrix: Option<[[f64; 3]; 3]>,
    /// Accelerometer ranges the device offers, g (None = the preset's).
    pub accel_ranges_g: Option<Vec<u16>>,
    /// Gyroscope ranges, deg/s (None = the preset's).
    pub gyro_ranges_dps: Option<Vec<u16>>,
    /// ADC bits of accelerometer and gyroscope (None = the preset's).
    pub adc_bits: Option<u8>,
    /// Stream delimited text lines in this format instead of IRF1 frames (a phone app);
    /// the device then ignores commands. Values are the nominal conversion of the counts.
    pub csv: Option<imurig_rig::CsvConfig>,
    /// Magnetometer errors (hard and soft iron drawn per seed, noise).
    pub mag: MagErrorConfig,
    /// Thermal coefficients of accelerometer and gyroscope (off by default).
    pub thermal: ThermalConfig,
}

impl SimImuConfig {
    /// The preset's characteristics with this IMU's overrides (ranges, ADC bits) applied.
    pub fn spec(&self) -> ImuSpec {
        let mut spec = self.preset.spec();
        if let Some(r) = &self.accel_ranges_g {
            spec.accel_ranges_g.clone_from(r);
        }
        if let Some(r) = &self.gyro_ranges_dps {
            spec.gyro_ranges_dps.clone_from(r);
        }
        if let Some(b) = self.adc_bits {
            spec.adc_bits = b;
        }
        spec
    }
}

impl Default for SimImuConfig {
    fn default() -> Self {
        Self {
            id: "imu0".into(),
            preset: ImuPreset::Exls3,
            serial: "SIM0001".into(),
            sample_rate_hz: None,
            accel_range_g: None,
            gyro_range_dps: None,
            mounting_rpy_deg: [0.0; 3],
            mounting_error_deg: 0.0,
            lever_arm_m: [0.0, 0.0, 0.02],
            clock_drift_ppm: None,
            drop_sample_rate: 0.0,
            streaming_at_start: false,
            bias_drift: true,
            mounting_matrix: None,
            accel_ranges_g: None,
            gyro_ranges_dps: None,
            adc_bits: None,
            csv: None,
            mag: MagErrorConfig::default(),
            thermal: ThermalConfig::default(),
        }
    }
}

impl Default for SimRigConfig {
    fn default() -> Self {
        Self {
            gravity_mps2: 9.8036,
            latitude_deg: 44.4949,
            physics_step_us: 1000,
            base_tilt_deg: [0.04, -0.025],
            wobble_deg_at_250dps: 0.01,
            wobble_axis_deg: 0.0,
            reply_latency_us: 2000,
            z: AxisConfig::default_z(),
            x: AxisConfig::default_x(),
            y: AxisConfig::default_y(),
            inclinometer: InclinometerConfig::default(),
            imus: vec![
                SimImuConfig {
                    id: "wavetrack".into(),
                    preset: ImuPreset::WaveTrack,
                    serial: "WT-0001".into(),
                    lever_arm_m: [0.02, 0.0, 0.02],
                    ..SimImuConfig::default()
                },
                SimImuConfig {
                    id: "exls3".into(),
                    preset: ImuPreset::Exls3,
                    serial: "EXL-0001".into(),
                    mounting_rpy_deg: [0.0, 0.0, 90.0],
                    lever_arm_m: [-0.02, 0.0, 0.02],
                    ..SimImuConfig::default()
                },
                SimImuConfig {
                    id: "s4mini".into(),
                    preset: ImuPreset::GalaxyS4Mini,
                    serial: "S4M-0001".into(),
                    lever_arm_m: [0.0, 0.03, 0.02],
                    ..SimImuConfig::default()
                },
            ],
            faults: SimFaults::default(),
            truth_seed: None,
            magnetic_field: SiteField::default(),
            temperature: TemperatureProfile::default(),
            geometry_draw: GeometryDraw::default(),
        }
    }
}

impl SimRigConfig {
    /// Parse from TOML text.
    pub fn from_toml(text: &str) -> crate::Result<Self> {
        toml::from_str(text).map_err(crate::Error::ConfigToml)
    }

    /// A rig with `n` `EXLs3` IMUs at `rate_hz` (benchmarks and tests).
    pub fn with_exls3_fleet(n: usize, rate_hz: f64) -> Self {
        let imus = (0..n)
            .map(|i| SimImuConfig {
                id: format!("imu{i}"),
                preset: ImuPreset::Exls3,
                serial: format!("EXL-{i:04}"),
                sample_rate_hz: Some(rate_hz),
                lever_arm_m: [0.02 * (i as f64 % 3.0 - 1.0), 0.01, 0.02],
                ..SimImuConfig::default()
            })
            .collect();
        Self {
            imus,
            ..Self::default()
        }
    }

    /// Rates, probabilities and error sizes: finite, in range, naming the field.
    fn validate_rates(&self) -> crate::Result<()> {
        let bad = |field: String, expected: &str, got: f64| {
            Err(crate::Error::Config(format!(
                "sim rig config: {field}: expected {expected}, got {got}"
            )))
        };
        let non_negative = |field: String, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(field, "a finite number >= 0", v)
            }
        };
        non_negative("wobble_deg_at_250dps".into(), self.wobble_deg_at_250dps)?;
        if !self.wobble_axis_deg.is_finite() {
            return bad(
                "wobble_axis_deg".into(),
                "a finite angle in degrees",
                self.wobble_axis_deg,
            );
        }
        for (k, v) in self.base_tilt_deg.iter().enumerate() {
            if !(v.is_finite() && v.abs() <= 10.0) {
                return bad(format!("base_tilt_deg[{k}]"), "degrees in [-10, 10]", *v);
            }
        }
        self.magnetic_field
            .check()
            .and_then(|()| self.temperature.check())
            .map_err(|m| crate::Error::Config(format!("sim rig config: {m}")))?;
        for imu in &self.imus {
            non_negative(format!("imus.{}.mag.noise_ut", imu.id), imu.mag.noise_ut)?;
            non_negative(
                format!("imus.{}.mag.hard_iron_max_ut", imu.id),
                imu.mag.hard_iron_max_ut,
            )?;
        }
        let inc = &self.inclinometer;
        non_negative("inclinometer.noise_deg".into(), inc.noise_deg)?;
        non_negative("inclinometer.offset_std_deg".into(), inc.offset_std_deg)?;
        non_negative("inclinometer.resolution_deg".into(), inc.resolution_deg)?;
        if !(inc.stream_hz.is_finite() && inc.stream_hz > 0.0) {
            return bad("inclinometer.stream_hz".into(), "a rate > 0", inc.stream_hz);
        }
        for (name, a) in [("x", &self.x), ("y", &self.y), ("z", &self.z)] {
            let f = |field: &str| format!("{name}.{field}");
            non_negative(f("backlash_deg"), a.backlash_deg)?;
            non_negative(f("positioning_error_counts"), a.positioning_error_counts)?;
            non_negative(f("settle_ms"), a.settle_ms)?;
            if !a.non_orthogonality_deg.is_finite() {
                return bad(
                    f("non_orthogonality_deg"),
                    "a finite number",
                    a.non_orthogonality_deg,
                );
            }
            if !(a.coast_decel_rev_s2.is_finite() && a.coast_decel_rev_s2 > 0.0) {
                return bad(f("coast_decel_rev_s2"), "a rate > 0", a.coast_decel_rev_s2);
            }
        }
        for imu in &self.imus {
            let f = |field: &str| format!("imus.{}.{field}", imu.id);
            if !(0.0..=1.0).contains(&imu.drop_sample_rate) {
                return bad(
                    f("drop_sample_rate"),
                    "a probability in [0, 1]",
                    imu.drop_sample_rate,
                );
            }
            non_negative(f("mounting_error_deg"), imu.mounting_error_deg)?;
            if let Some(d) = imu.clock_drift_ppm
                && !(d.is_finite() && d.abs() <= 1000.0)
            {
                return bad(f("clock_drift_ppm"), "ppm in [-1000, 1000]", d);
            }
            for (k, v) in imu.lever_arm_m.iter().enumerate() {
                if !(v.is_finite() && v.abs() <= 1.0) {
                    return bad(f(&format!("lever_arm_m[{k}]")), "metres in [-1, 1]", *v);
                }
            }
        }
        Ok(())
    }

    /// Check the values make sense.
    pub fn validate(&self) -> crate::Result<()> {
        let bad = |m: String| Err(crate::Error::Config(format!("sim rig config: {m}")));
        if !(9.0..10.5).contains(&self.gravity_mps2) {
            return bad(format!(
                "gravity_mps2: expected 9..10.5, got {}",
                self.gravity_mps2
            ));
        }
        if !(-90.0..=90.0).contains(&self.latitude_deg) {
            return bad(format!(
                "latitude_deg: expected [-90, 90], got {}",
                self.latitude_deg
            ));
        }
        if self.physics_step_us == 0 || self.physics_step_us > 10_000 {
            return bad(format!(
                "physics_step_us: expected 1..=10000, got {}",
                self.physics_step_us
            ));
        }
        let mut ids: Vec<&str> = self.imus.iter().map(|i| i.id.as_str()).collect();
        ids.sort_unstable();
        if ids.windows(2).any(|w| w[0] == w[1]) {
            return bad("imus: ids must be unique".into());
        }
        for imu in &self.imus {
            imurig_schemas::topics::check_name(&imu.id)
                .map_err(|e| crate::Error::Config(format!("sim rig config: imus.id: {e}")))?;
            if ["xy", "z", "incl_fork", "incl_base"].contains(&imu.id.as_str()) {
                return bad(format!("imu id {:?} clashes with a line name", imu.id));
            }
            let spec = imu.spec();
            if spec.accel_ranges_g.is_empty() || spec.gyro_ranges_dps.is_empty() {
                return bad(format!("imu {}: needs at least one range each", imu.id));
            }
            if !(2..=16).contains(&spec.adc_bits) {
                return bad(format!(
                    "imu {}: adc_bits expected 2..=16, got {}",
                    imu.id, spec.adc_bits
                ));
            }
            if let Some(m) = &imu.mounting_matrix {
                imurig_rig::mounting::check_rotation(m).map_err(|e| {
                    crate::Error::Config(format!("imu {}: mounting_matrix: {e}", imu.id))
                })?;
            }
            if let Some(csv) = &imu.csv {
                super::csv_writer::CsvWriter::new(csv)
                    .map_err(|e| crate::Error::Config(format!("imu {}: csv: {e}", imu.id)))?;
            }
            let rate = imu.sample_rate_hz.unwrap_or(spec.sample_rate_hz);
            if !(rate > 0.0 && rate <= spec.max_sample_rate_hz) {
                return bad(format!(
                    "imu {}: sample_rate_hz expected (0, {}], got {rate}",
                    imu.id, spec.max_sample_rate_hz
                ));
            }
            if let Some(r) = imu.accel_range_g
                && !spec.accel_ranges_g.contains(&r)
            {
                return bad(format!(
                    "imu {}: accel range {r} g not in {:?}",
                    imu.id, spec.accel_ranges_g
                ));
            }
            if let Some(r) = imu.gyro_range_dps
                && !spec.gyro_ranges_dps.contains(&r)
            {
                return bad(format!(
                    "imu {}: gyro range {r} dps not in {:?}",
                    imu.id, spec.gyro_ranges_dps
                ));
            }
        }
        for (name, a) in [("x", &self.x), ("y", &self.y), ("z", &self.z)] {
            let positive = |v: f64| v.is_finite() && v > 0.0;
            if !(positive(a.gear)
                && positive(a.counts_per_motor_rev)
                && positive(a.counts_per_deg()))
            {
                return bad(format!("axis {name}: gear and counts must be positive"));
            }
        }
        let imu_ids: Vec<&str> = self.imus.iter().map(|i| i.id.as_str()).collect();
        self.faults.validate(&imu_ids)?;
        self.validate_rates()?;
        let nodes = [self.x.node, self.y.node];
        if nodes[0] == nodes[1] || nodes.contains(&0) {
            return bad(format!(
                "x and y need distinct non-zero nodes, got {nodes:?}"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_thesis_rig_and_valid() {
        let c = SimRigConfig::default();
        c.validate().unwrap();
        assert_eq!(c.x.range_deg, Some([-90.0, 90.0]));
        assert_eq!(c.y.range_deg, Some([-90.0, 180.0]));
        assert!((c.x.counts_per_deg() - 1357.2).abs() < 1e-9);
        assert!((c.z.counts_per_deg() - 4096.0 * 14.0 / 360.0).abs() < 1e-9);
        assert_eq!((c.y.node, c.x.node), (1, 2));
        let text = toml::to_string(&c).unwrap();
        assert_eq!(SimRigConfig::from_toml(&text).unwrap(), c);
    }

    #[test]
    fn bad_values_are_refused() {
        let mut c = SimRigConfig::with_exls3_fleet(2, 1000.0);
        c.validate().unwrap();
        c.imus[1].id = "imu0".into();
        assert!(c.validate().is_err());
        let mut c = SimRigConfig::default();
        c.imus[0].accel_range_g = Some(3);
        assert!(c.validate().is_err());
        assert!(SimRigConfig::from_toml("nonsense = 1").is_err());
        for id in ["", "a b", "a/b", "a\nb"] {
            let mut c = SimRigConfig::default();
            c.imus[0].id = id.into();
            let e = c.validate().unwrap_err().to_string();
            assert!(
                e.contains("imus.id") && e.contains(&format!("{id:?}")),
                "{e}"
            );
        }
        let mut c = SimRigConfig::default();
        c.faults.drop_byte_rate = 2.0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("faults.drop_byte_rate"), "{e}");
    }
}
