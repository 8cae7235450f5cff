//! The simulated rig that mirrors a rig file: [`SimRigConfig::from_rig_config`] and
//! [`SimHandle::from_rig`].
//!
//! What is taken from the file:
//! - `[site]`: gravity and latitude.
//! - `[axes.*]`: node, gear, counts per motor revolution, counts per degree (used as the
//!   true value), zero offset; the mechanical range is the simulator default widened to
//!   cover the software limits. The simulator has one line `xy` (X and Y) and one line `z`,
//!   the chain `z, x, y` and positive directions; a file that differs is refused.
//! - `[inclinometers.*]`: `fork` (on the innermost axis) and `base` (on `base`), axes
//!   `+x`/`+y`, their measuring range (one range for both). The simulator always has both
//!   lines (`incl_fork`, `incl_base`); one missing from the file is simply not opened.
//! - `[geometry] inclinometer_accuracy_deg`, when stated: the standard deviation of the
//!   inclinometers' zero offsets, drawn per seed (each seed one rig built to that tolerance).
//! - `[[imus]]` (as resolved into `imu_specs`): one simulated IMU per entry with the same
//!   id; preset from the model (`generic` and unknown models use the `exls3` physics with
//!   the file's ranges and bits), serial (else `SIM-<id>`), sample rate, ranges, ADC bits,
//!   initial ranges, nominal mounting = `sensor_from_fixture` (true mounting = nominal plus
//!   a [`MOUNTING_ERROR_DEG`] error drawn per seed), lever arm `[radius_m, 0, 0.02]` m in
//!   the fixture frame. A `csv` IMU streams text lines in its `[imus.csv]` format from
//!   power-on (it takes no commands).
//!
//! Then the `[sim]` table ([`SimOverrides`], seed-independent) is applied on top.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::faults::SimFaults;
use super::presets::ImuPreset;
use super::rig::SimHandle;
use super::rig_config::{AxisConfig, SimImuConfig, SimRigConfig};
use crate::{Error, Result};
use imurig_rig::{self as config, ImuProtocol, ImuSpec, RigConfig};

/// Mounting error of a simulated IMU (1-sigma per axis, degrees) unless `[sim.imus.<id>]`
/// says otherwise.
pub const MOUNTING_ERROR_DEG: f64 = 0.1;

/// Height of the sensors above the gimbal centre in the fixture frame, m (lever arm z).
const LEVER_Z_M: f64 = 0.02;

/// The `[sim]` table of a rig file: seed-independent settings applied on top of what the
/// rest of the file says. Every key is optional; unknown keys are errors.
///
/// ```toml
/// [sim]
/// seed = 7                        # default seed for tools given none (not read here)
/// truth_seed = 1                  # the sensors' truth from this seed: every run, same fleet
/// base_tilt_deg = [0.04, -0.025]  # base not level: about world x, y
/// wobble_deg_at_250dps = 0.01       # fixes the wobble (else drawn from [geometry])
/// wobble_axis_deg = 0.0              # its rocking axis in the table frame
/// reply_latency_us = 2000         # drive answer latency
/// physics_step_us = 1000
/// [sim.inclinometer]              # noise_deg, offset_std_deg, resolution_deg, temperature_c
/// noise_deg = 0.004
/// [sim.axes.x]                    # also y, z: non_orthogonality_deg, backlash_deg,
/// backlash_deg = 0.01             # positioning_error_counts, settle_ms, true_counts_per_deg,
/// [sim.axes.z]                    # gear_error_ppm (true counts/deg = file * (1 + ppm 1e-6)),
/// gear_error_ppm = 11600.0        # zero_offset_error_deg (true zero = file + error)
/// [sim.imus.exls3-a]              # per IMU id: mounting_error_deg, clock_drift_ppm,
/// clock_drift_ppm = 20.0          # drop_sample_rate, bias_drift, lever_arm_m
/// [sim.faults]                    # as `SimFaults` (line names xy, z, incl_<name>, IMU ids)
/// stream_stops = [{ imu = "exls3-b", at_s = 30.0 }]
/// [sim.magnetic_field]            # the site's field (SiteField)
/// intensity_ut = 47.0
/// inclination_deg = 60.0
/// declination_deg = 4.0
/// [sim.temperature]               # TemperatureProfile: ambient_c, drift_c_per_h,
/// schedule = [[0, 10], [600, 40]] # chamber [t_s, deg C], self_heating_c, self_heating_tau_s
/// [sim.imus.exls3-a.mag]          # MagErrorConfig: errors, hard_iron_max_ut, noise_ut, ...
/// noise_ut = 0.6
/// [sim.imus.exls3-a.thermal]      # ThermalConfig: enabled, reference_c, *_per_c, *_per_c2
/// enabled = true
/// ```
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimOverrides {
    /// Default seed for tools that are given none (the recorder's `--sim`); not used by
    /// [`SimRigConfig::from_rig_config`], which is seed-independent.
    pub seed: Option<u64>,
    /// Seed of the sensors' and the rig's truth (S, b, mounting errors, clock drifts,
    /// inclinometer offsets) instead of the run seed: runs with different `--seed` are then
    /// repeated runs of one fleet (new noise, same sensors).
    pub truth_seed: Option<u64>,
    /// Base tilt about world x and y, degrees.
    pub base_tilt_deg: Option<[f64; 2]>,
    /// Base wobble at 250 deg/s, degrees (given: not drawn from `[geometry]`).
    pub wobble_deg_at_250dps: Option<f64>,
    /// The wobble's rocking axis in the table frame, degrees from the table's x axis.
    pub wobble_axis_deg: Option<f64>,
    /// Drive answer latency, microseconds.
    pub reply_latency_us: Option<u64>,
    /// Physics step, microseconds.
    pub physics_step_us: Option<u64>,
    /// Inclinometer error model.
    pub inclinometer: InclinometerOverrides,
    /// Axis imperfections by axis name (`x`, `y`, `z`).
    pub axes: BTreeMap<String, AxisOverrides>,
    /// IMU settings by IMU id.
    pub imus: BTreeMap<String, ImuOverrides>,
    /// Fault injection.
    pub faults: Option<SimFaults>,
    /// The site's magnetic field.
    pub magnetic_field: Option<super::magnetometer::SiteField>,
    /// Temperature profile.
    pub temperature: Option<super::thermal::TemperatureProfile>,
}

/// `[sim.inclinometer]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InclinometerOverrides {
    /// White noise per reading, degrees.
    pub noise_deg: Option<f64>,
    /// Standard deviation of the zero offset drawn per axis and seed, degrees (default: the
    /// file's `[geometry] inclinometer_accuracy_deg`).
    pub offset_std_deg: Option<f64>,
    /// Resolution, degrees.
    pub resolution_deg: Option<f64>,
    /// Temperature reported, deg C.
    pub temperature_c: Option<f64>,
}

/// `[sim.axes.<x|y|z>]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AxisOverrides {
    /// Tilt of the axis away from nominal, degrees.
    pub non_orthogonality_deg: Option<f64>,
    /// Backlash, degrees.
    pub backlash_deg: Option<f64>,
    /// Final positioning error (1-sigma), counts.
    pub positioning_error_counts: Option<f64>,
    /// Settling time before `p`, ms.
    pub settle_ms: Option<f64>,
    /// True counts per output degree (default: the file's `counts_per_degree`).
    pub true_counts_per_deg: Option<f64>,
    /// Error of the gear ratio against the file's `counts_per_degree`, ppm: the true counts
    /// per degree are `counts_per_degree * (1 + gear_error_ppm * 1e-6)` (ignored when
    /// `true_counts_per_deg` is given). Default 0 (true = the file).
    pub gear_error_ppm: Option<f64>,
    /// Error of the file's `zero_offset_deg`, degrees: the true output angle at count 0 is
    /// `zero_offset_deg + zero_offset_error_deg`. Default 0.
    pub zero_offset_error_deg: Option<f64>,
}

/// `[sim.imus.<id>]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuOverrides {
    /// Mounting error (1-sigma per axis), degrees.
    pub mounting_error_deg: Option<f64>,
    /// Device clock drift, ppm (default: drawn per seed).
    pub clock_drift_ppm: Option<f64>,
    /// Probability that a sample is dropped.
    pub drop_sample_rate: Option<f64>,
    /// Include the slow bias processes.
    pub bias_drift: Option<bool>,
    /// Sensor position in the fixture frame, m (instead of `[radius_m, 0, 0.02]`).
    pub lever_arm_m: Option<[f64; 3]>,
    /// Magnetometer errors.
    pub mag: Option<super::magnetometer::MagErrorConfig>,
    /// Thermal coefficients.
    pub thermal: Option<super::thermal::ThermalConfig>,
}

impl SimOverrides {
    /// The `[sim]` table of `rig` (defaults when absent).
    pub fn from_rig(rig: &RigConfig) -> Result<Self> {
        let Some(table) = &rig.sim else {
            return Ok(Self::default());
        };
        toml::Value::Table(table.clone())
            .try_into()
            .map_err(|source: toml::de::Error| Error::SimTable {
                path: rig.source_path.clone(),
                source,
            })
    }

    fn apply(&self, cfg: &mut SimRigConfig) -> std::result::Result<(), String> {
        if self.truth_seed.is_some() {
            cfg.truth_seed = self.truth_seed;
        }
        if let Some(v) = self.base_tilt_deg {
            cfg.base_tilt_deg = v;
            cfg.geometry_draw.base_tilt_std_deg = None;
        }
        if let Some(v) = self.wobble_deg_at_250dps {
            cfg.wobble_deg_at_250dps = v;
            cfg.geometry_draw.wobble_std_deg = None;
        }
        if let Some(v) = self.wobble_axis_deg {
            cfg.wobble_axis_deg = v;
        }
        if let Some(v) = self.reply_latency_us {
            cfg.reply_latency_us = v;
        }
        if let Some(v) = self.physics_step_us {
            cfg.physics_step_us = v;
        }
        let i = &self.inclinometer;
        let inc = &mut cfg.inclinometer;
        set(&mut inc.noise_deg, i.noise_deg);
        set(&mut inc.offset_std_deg, i.offset_std_deg);
        set(&mut inc.resolution_deg, i.resolution_deg);
        set(&mut inc.temperature_c, i.temperature_c);
        for (name, o) in &self.axes {
            let a = match name.as_str() {
                "x" => &mut cfg.x,
                "y" => &mut cfg.y,
                "z" => &mut cfg.z,
                other => return Err(format!("[sim.axes.{other}]: expected axis x, y or z")),
            };
            set(&mut a.non_orthogonality_deg, o.non_orthogonality_deg);
            if o.non_orthogonality_deg.is_some() {
                match name.as_str() {
                    "x" => cfg.geometry_draw.x_non_orthogonality_std_deg = None,
                    "y" => cfg.geometry_draw.y_non_orthogonality_std_deg = None,
                    _ => {}
                }
            }
            set(&mut a.backlash_deg, o.backlash_deg);
            set(&mut a.positioning_error_counts, o.positioning_error_counts);
            set(&mut a.settle_ms, o.settle_ms);
            if name == "z" && (o.true_counts_per_deg.is_some() || o.gear_error_ppm.is_some()) {
                cfg.geometry_draw.z_counts_rel_std = None;
            }
            if o.true_counts_per_deg.is_some() {
                a.true_counts_per_deg = o.true_counts_per_deg;
            } else if let Some(ppm) = o.gear_error_ppm {
                a.true_counts_per_deg = Some(a.counts_per_deg() * (1.0 + ppm * 1e-6));
            }
            if let Some(e) = o.zero_offset_error_deg {
                a.zero_offset_deg += e;
            }
        }
        for (id, o) in &self.imus {
            let Some(imu) = cfg.imus.iter_mut().find(|i| &i.id == id) else {
                return Err(format!(
                    "[sim.imus.{id}]: no IMU with id `{id}` in [[imus]]"
                ));
            };
            set(&mut imu.mounting_error_deg, o.mounting_error_deg);
            if o.clock_drift_ppm.is_some() {
                imu.clock_drift_ppm = o.clock_drift_ppm;
            }
            set(&mut imu.drop_sample_rate, o.drop_sample_rate);
            set(&mut imu.bias_drift, o.bias_drift);
            set(&mut imu.lever_arm_m, o.lever_arm_m);
            set(&mut imu.mag, o.mag);
            set(&mut imu.thermal, o.thermal);
        }
        set(&mut cfg.magnetic_field, self.magnetic_field);
        set(&mut cfg.temperature, self.temperature.clone());
        if let Some(f) = &self.faults {
            cfg.faults = f.clone();
        }
        Ok(())
    }
}

fn set<T>(dst: &mut T, v: Option<T>) {
    if let Some(v) = v {
        *dst = v;
    }
}

/// The simulator preset imitating rig-file model `model`.
fn sim_preset(model: &str) -> ImuPreset {
    match config::preset(model).map(|p| p.name) {
        Some("wave_track") => ImuPreset::WaveTrack,
        Some("galaxy_s4_mini") => ImuPreset::GalaxyS4Mini,
        _ => ImuPreset::Exls3,
    }
}

fn sim_axis(
    rig: &RigConfig,
    name: &str,
    default: AxisConfig,
) -> std::result::Result<AxisConfig, String> {
    let a = rig
        .axes
        .get(name)
        .ok_or_else(|| format!("no axis `{name}`"))?;
    if a.direction != 1 {
        return Err(format!(
            "axes.{name}.direction: the simulator models +1 only, got {}",
            a.direction
        ));
    }
    let range_deg = match (default.range_deg, rig.limits_deg(name)) {
        (Some([lo, hi]), Some((min, max))) => Some([lo.min(min), hi.max(max)]),
        (r, _) => r,
    };
    Ok(AxisConfig {
        node: a.node,
        gear: a.gear_ratio,
        counts_per_motor_rev: a.counts_per_rev,
        true_counts_per_deg: Some(a.counts_per_degree()),
        range_deg,
        zero_offset_deg: a.zero_offset_deg,
        ..default
    })
}

fn sim_imu(s: &ImuSpec) -> std::result::Result<SimImuConfig, String> {
    let csv = match s.protocol {
        ImuProtocol::Irf1 => None,
        ImuProtocol::Csv => Some(
            s.csv
                .clone()
                .ok_or_else(|| format!("imu {}: protocol csv without [imus.csv]", s.id))?,
        ),
    };
    Ok(SimImuConfig {
        id: s.id.clone(),
        preset: sim_preset(&s.model),
        serial: s.serial.clone().unwrap_or_else(|| format!("SIM-{}", s.id)),
        sample_rate_hz: Some(s.sample_rate_hz),
        accel_range_g: Some(s.accel_range_g),
        gyro_range_dps: Some(s.gyro_range_dps),
        mounting_rpy_deg: [0.0; 3],
        mounting_matrix: Some(s.sensor_from_fixture),
        mounting_error_deg: MOUNTING_ERROR_DEG,
        lever_arm_m: [s.radius_m.unwrap_or(0.0), 0.0, LEVER_Z_M],
        accel_ranges_g: Some(s.accel_ranges_g.clone()),
        gyro_ranges_dps: Some(s.gyro_ranges_dps.clone()),
        adc_bits: Some(s.adc_bits),
        // a text stream takes no `GO`: it streams from power-on
        streaming_at_start: csv.is_some(),
        csv,
        ..SimImuConfig::default()
    })
}

fn check_inclinometers(rig: &RigConfig, cfg: &mut SimRigConfig) -> std::result::Result<(), String> {
    let inner = rig.chain.order.last().map_or("y", String::as_str);
    let mut range: Option<f64> = None;
    for (name, c) in &rig.inclinometers {
        let want = match name.as_str() {
            "fork" => inner,
            "base" => "base",
            other => {
                return Err(format!(
                    "inclinometers.{other}: the simulator has `fork` and `base` only"
                ));
            }
        };
        if c.mounted_on != want {
            return Err(format!(
                "inclinometers.{name}.mounted_on: the simulator has it on `{want}`, got `{}`",
                c.mounted_on
            ));
        }
        if c.x_axis != "+x" || c.y_axis != "+y" {
            return Err(format!(
                "inclinometers.{name}: the simulator models x_axis = \"+x\", y_axis = \"+y\""
            ));
        }
        match range {
            Some(r) if (r - c.range_deg).abs() > 1e-9 => {
                return Err(format!(
                    "inclinometers.{name}.range_deg: the simulator has one range for both, \
                     got {r} and {}",
                    c.range_deg
                ));
            }
            _ => range = Some(c.range_deg),
        }
    }
    if let Some(r) = range {
        cfg.inclinometer.range_deg = r;
    }
    Ok(())
}

impl SimRigConfig {
    /// The simulated rig that mirrors `rig` (see the [module docs](self)), with its
    /// `[sim]` table applied. Refuses, naming the field, what the simulator cannot model.
    pub fn from_rig_config(rig: &RigConfig) -> Result<Self> {
        let err = |message: String| Error::RigFile {
            path: rig.source_path.clone(),
            message: format!("simulating this rig: {message}"),
        };
        if rig.chain.order != ["z", "x", "y"] {
            return Err(err(format!(
                "chain.order: the simulator has [\"z\", \"x\", \"y\"], got {:?}",
                rig.chain.order
            )));
        }
        let (x, y, z) = (&rig.axes.x, &rig.axes.y, &rig.axes.z);
        if x.line != y.line || z.line == x.line {
            return Err(err(format!(
                "axes: the simulator has X and Y on one line and Z on another, got x on `{}`, \
                 y on `{}`, z on `{}`",
                x.line, y.line, z.line
            )));
        }
        if x.node == y.node {
            return Err(err(format!("axes: x and y share node {}", x.node)));
        }
        let defaults = Self::default();
        let mut cfg = Self {
            gravity_mps2: rig.site.gravity_mps2,
            latitude_deg: rig.site.latitude_deg,
            x: sim_axis(rig, "x", defaults.x.clone()).map_err(err)?,
            y: sim_axis(rig, "y", defaults.y.clone()).map_err(err)?,
            z: sim_axis(rig, "z", defaults.z.clone()).map_err(err)?,
            imus: rig
                .imu_specs
                .iter()
                .map(sim_imu)
                .collect::<std::result::Result<_, _>>()
                .map_err(err)?,
            ..defaults
        };
        check_inclinometers(rig, &mut cfg).map_err(err)?;
        // The inclinometers' zero offsets are drawn from the accuracy the file states: each
        // seed is one rig built to the file's tolerance, so that the fit's frame budget
        // (which defaults to that accuracy) is tested against the spread it claims.
        if let Some(acc) = rig.geometry.inclinometer_accuracy_deg {
            cfg.inclinometer.offset_std_deg = acc;
        }
        // So are the spin axis against gravity (as a base tilt) and the X and Y
        // non-orthogonalities, from the file's `[geometry]` (with its defaults), unless
        // `[sim]` fixes them.
        let budget = rig.geometry.budget();
        cfg.geometry_draw = crate::rig_config::GeometryDraw {
            base_tilt_std_deg: Some(budget.spin_axis_std_deg),
            x_non_orthogonality_std_deg: Some(budget.non_orthogonality_std_deg),
            y_non_orthogonality_std_deg: Some(budget.non_orthogonality_std_deg),
            // The Z ratio: the file's value is right to the standard error it states.
            z_counts_rel_std: rig
                .axes
                .z
                .counts_per_degree_std
                .map(|_| rig.axes.z.counts_per_degree_rel_std()),
            // The base wobble: the rocking the file states.
            wobble_std_deg: rig.geometry.wobble_std_deg.filter(|s| *s > 0.0),
        };
        SimOverrides::from_rig(rig)?.apply(&mut cfg).map_err(err)?;
        // Name the rig file in what the simulator's own checks refuse.
        cfg.validate().map_err(|e| match e {
            Error::Config(m) => err(m),
            e => e,
        })?;
        Ok(cfg)
    }
}

impl SimHandle {
    /// The simulated rig mirroring `rig` ([`SimRigConfig::from_rig_config`]) built for
    /// `seed`; open the drivers on it with `RigDrivers::open_sim`.
    pub fn from_rig(rig: &RigConfig, seed: u64) -> Result<Self> {
        Self::new(SimRigConfig::from_rig_config(rig)?, seed)
    }
}

/// The simulator line name serving `device` of `config`: the line carrying X/Y is `xy`,
/// the line carrying Z is `z`, inclinometer `n` is `incl_<n>`, an IMU is its id.
pub fn sim_line_name(config: &RigConfig, device: &str) -> String {
    if config.lines.contains_key(device) {
        if config.axes.z.line == device {
            return "z".into();
        }
        return "xy".into();
    }
    if config.inclinometers.contains_key(device) {
        return format!("incl_{device}");
    }
    device.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIM_TOML: &str = include_str!("../../examples/rigs/sim.toml");

    #[test]
    fn gear_and_zero_offset_errors_apply_on_top_of_the_file() {
        let text = format!(
            "{SIM_TOML}\n[sim.axes.z]\ngear_error_ppm = 10000.0\nzero_offset_error_deg = 0.02\n\
             [sim.axes.x]\ntrue_counts_per_deg = 1350.0\ngear_error_ppm = 5.0\n"
        );
        let rig = RigConfig::from_toml_str(&text, "t.toml").unwrap();
        let cfg = SimRigConfig::from_rig_config(&rig).unwrap();
        let nominal = 4096.0 * 14.0 / 360.0;
        assert!((cfg.z.counts_per_deg() - nominal * 1.01).abs() < 1e-9);
        assert!((cfg.z.zero_offset_deg - 0.02).abs() < 1e-12);
        // An explicit true value wins over the ppm error.
        assert!((cfg.x.counts_per_deg() - 1350.0).abs() < 1e-12);
        // Without the keys the truth is the file.
        let plain =
            SimRigConfig::from_rig_config(&RigConfig::from_toml_str(SIM_TOML, "p.toml").unwrap())
                .unwrap();
        assert!((plain.z.counts_per_deg() - nominal).abs() < 1e-9);
        assert!(plain.z.zero_offset_deg.abs() < 1e-12);
    }

    #[test]
    fn inclinometer_offsets_follow_the_stated_accuracy_unless_the_sim_table_says_otherwise() {
        let cfg = |extra: &str| {
            // the shipped file's own `[geometry]` table gives way to the test's
            let text = if extra.contains("[geometry]") {
                let start = SIM_TOML.find("\n[geometry]\n").expect("a [geometry] table");
                let end = start
                    + SIM_TOML[start..]
                        .find("\n\n")
                        .expect("a blank line after it");
                format!("{}{}", &SIM_TOML[..start], &SIM_TOML[end..])
            } else {
                SIM_TOML.to_owned()
            };
            let rig = RigConfig::from_toml_str(&format!("{text}\n{extra}"), "t.toml").unwrap();
            SimRigConfig::from_rig_config(&rig)
                .unwrap()
                .inclinometer
                .offset_std_deg
        };
        let default = imurig_rig::geometry::DEFAULT_INCLINOMETER_ACCURACY_DEG;
        assert!((cfg("") - default).abs() < 1e-12);
        let stated = "[geometry]\ninclinometer_accuracy_deg = 0.01\npointing_std_deg = 0.005\n";
        assert!((cfg(stated) - 0.01).abs() < 1e-12);
        let both = format!("{stated}[sim.inclinometer]\noffset_std_deg = 0.0\n");
        assert!(cfg(&both).abs() < 1e-12);
    }

    /// A rig file that states its Z counts per degree to a standard error gets a Z ratio
    /// drawn from it per seed, unless `[sim.axes.z]` fixes the gear error.
    #[test]
    fn the_z_ratio_is_drawn_from_the_stated_error_unless_the_sim_table_fixes_it() {
        let stated =
            SIM_TOML.replacen("[axes.z]\n", "[axes.z]\ncounts_per_degree_std = 0.016\n", 1);
        let draw = |text: &str| {
            let rig = RigConfig::from_toml_str(text, "t.toml").unwrap();
            SimRigConfig::from_rig_config(&rig)
                .unwrap()
                .geometry_draw
                .z_counts_rel_std
        };
        assert_eq!(draw(SIM_TOML), None);
        let rel = draw(&stated).unwrap();
        assert!(
            (rel - 0.016 / (4096.0 * 14.0 / 360.0)).abs() < 1e-12,
            "{rel}"
        );
        let fixed = format!("{stated}\n[sim.axes.z]\ngear_error_ppm = 100.0\n");
        assert_eq!(draw(&fixed), None);
    }

    /// The shipped file states the base wobble's 1-sigma: each seed rocks by another vector
    /// drawn from it (amplitude and axis), unless `[sim]` fixes the amplitude.
    #[test]
    fn the_wobble_is_drawn_from_the_stated_sigma_unless_the_sim_table_fixes_it() {
        let cfg = |text: &str| {
            SimRigConfig::from_rig_config(&RigConfig::from_toml_str(text, "t.toml").unwrap())
                .unwrap()
        };
        assert_eq!(cfg(SIM_TOML).geometry_draw.wobble_std_deg, Some(0.01));
        let rigs: Vec<(f64, f64)> = (1..=200)
            .map(|seed| {
                let r = crate::SimRig::new(cfg(SIM_TOML), seed).unwrap();
                (r.config().wobble_deg_at_250dps, r.config().wobble_axis_deg)
            })
            .collect();
        // Two normal components of 0.01 deg: the mean square amplitude is 2e-4 deg^2 (200
        // draws: within 25 %), and the axis is spread over every direction.
        let ms = rigs.iter().map(|(a, _)| a * a).sum::<f64>() / rigs.len() as f64;
        assert!((ms / 2e-4 - 1.0).abs() < 0.25, "mean square {ms}");
        for quadrant in 0..4 {
            let lo = -180.0 + 90.0 * f64::from(quadrant);
            let n = rigs
                .iter()
                .filter(|(_, d)| *d >= lo && *d < lo + 90.0)
                .count();
            assert!(n > 25, "{n} axes in [{lo}, {}) deg", lo + 90.0);
        }
        let fixed = cfg(&format!("{SIM_TOML}\n[sim]\nwobble_deg_at_250dps = 0.02\n"));
        assert_eq!(fixed.geometry_draw.wobble_std_deg, None);
        let r = crate::SimRig::new(fixed, 3).unwrap();
        assert!((r.config().wobble_deg_at_250dps - 0.02).abs() < 1e-15);
    }
}
