//! The plan file model (TOML) and loading.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A calibration plan: poses with static windows and spins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Plan name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Static windows at each pose are repeated once per accelerometer range listed
    /// (g); empty: the ranges in force (no range changes).
    #[serde(default)]
    pub accel_ranges_g: Vec<u16>,
    /// Spins at each pose are repeated once per gyroscope range listed (deg/s); empty:
    /// the ranges in force.
    #[serde(default)]
    pub gyro_ranges_dps: Vec<u16>,
    /// Default static dwell, s.
    #[serde(default = "default_dwell")]
    pub dwell_s: f64,
    /// Spins for poses that list none of their own.
    #[serde(default)]
    pub spins: Vec<SpinSpec>,
    /// Return home at the end.
    #[serde(default = "yes")]
    pub home_at_end: bool,
    /// The poses, in order.
    pub poses: Vec<PoseSpec>,
    /// Temperature set points: the poses are recorded once per set point, each time after
    /// the chamber has been set and every IMU's temperature has settled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<TemperaturePlan>,
    /// Measure Z counts per degree right after the first home, before any spin, and
    /// command every later spin with the measured ratio (see [`ZRatePlan`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub z_rate: Option<ZRatePlan>,
}

/// The Z rate calibration as a plan step (`[z_rate]`): the gear ratio of the rate table
/// measured by the gyro transfer of `calibrate-rig --z-rate` (X moves measured by the fork
/// inclinometer, whole Z turns by the encoder, both integrated by every IMU's gyroscope),
/// while every stream is logged. Each field defaults to the `calibrate-rig` value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZRatePlan {
    /// X moves go between `-x_span_deg` and `+x_span_deg` (default 60; within the
    /// inclinometer's range).
    #[serde(default = "default_z_span")]
    pub x_span_deg: f64,
    /// X moves, alternating direction (default 48).
    #[serde(default = "default_z_x_moves")]
    pub x_moves: usize,
    /// Whole Z turns per Z move (default 4).
    #[serde(default = "default_z_turns")]
    pub z_turns: u32,
    /// Z moves, alternating direction (default 12).
    #[serde(default = "default_z_moves")]
    pub z_moves: usize,
    /// Z rate during the turns, deg/s (default 200; within every gyroscope's range).
    #[serde(default = "default_z_rate")]
    pub z_rate_dps: f64,
    /// Rest before and after each move, s (default 3).
    #[serde(default = "default_z_rest")]
    pub rest_s: f64,
    /// Inclinometer readings averaged per angle (default 20).
    #[serde(default = "default_z_reads")]
    pub inclinometer_reads: usize,
    /// A probe turn first, and X and Y corrected to bring the Z axis onto the X moves' axis
    /// in the IMUs' frames (default true; `record::calibrate::z_align`).
    #[serde(default = "yes")]
    pub align: bool,
}

fn default_z_span() -> f64 {
    60.0
}
fn default_z_x_moves() -> usize {
    48
}
fn default_z_turns() -> u32 {
    4
}
fn default_z_moves() -> usize {
    12
}
fn default_z_rate() -> f64 {
    200.0
}
fn default_z_rest() -> f64 {
    3.0
}
fn default_z_reads() -> usize {
    20
}

impl Default for ZRatePlan {
    fn default() -> Self {
        Self {
            x_span_deg: default_z_span(),
            x_moves: default_z_x_moves(),
            z_turns: default_z_turns(),
            z_moves: default_z_moves(),
            z_rate_dps: default_z_rate(),
            rest_s: default_z_rest(),
            inclinometer_reads: default_z_reads(),
            align: true,
        }
    }
}

impl ZRatePlan {
    fn validate(&self) -> Result<(), String> {
        if !(self.x_span_deg.is_finite() && self.x_span_deg > 0.0 && self.x_span_deg <= 90.0) {
            return Err(format!(
                "z_rate.x_span_deg: expected degrees in (0, 90], got {}",
                self.x_span_deg
            ));
        }
        if self.x_moves < 2 {
            return Err(format!(
                "z_rate.x_moves: expected at least 2 (the scatter needs two), got {}",
                self.x_moves
            ));
        }
        if self.z_moves < 2 {
            return Err(format!(
                "z_rate.z_moves: expected at least 2 (both directions), got {}",
                self.z_moves
            ));
        }
        if self.z_turns == 0 {
            return Err("z_rate.z_turns: expected at least one whole turn".into());
        }
        if !(self.z_rate_dps.is_finite() && self.z_rate_dps > 0.0) {
            return Err(format!(
                "z_rate.z_rate_dps: expected a rate > 0 deg/s, got {}",
                self.z_rate_dps
            ));
        }
        if let Some(m) = dwell_problem("z_rate.rest_s", self.rest_s, true) {
            return Err(m);
        }
        if self.inclinometer_reads == 0 {
            return Err("z_rate.inclinometer_reads: expected at least one".into());
        }
        Ok(())
    }
}

/// A temperature schedule (`[temperature]`): set points and when an IMU counts as settled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TemperaturePlan {
    /// Chamber set points, deg C, in the order they are visited.
    pub set_points_c: Vec<f64>,
    /// Settled: over the last `stable_s` every IMU's temperature readings span at most
    /// this, deg C (default 0.2).
    #[serde(default = "default_band")]
    pub band_c: f64,
    /// The span is taken over this long, s (default 120).
    #[serde(default = "default_stable")]
    pub stable_s: f64,
    /// Settled only with the readings' mean within this of the set point, deg C (default 5:
    /// an IMU runs warmer than the air by its self-heating; a chamber that was never set
    /// must not pass as settled at the old temperature).
    #[serde(default = "default_near")]
    pub near_c: f64,
    /// Longest wait for one set point before the run stops with a fault, s (default 7200).
    #[serde(default = "default_settle_timeout")]
    pub timeout_s: f64,
}

fn default_band() -> f64 {
    0.2
}
fn default_near() -> f64 {
    5.0
}
fn default_stable() -> f64 {
    120.0
}
fn default_settle_timeout() -> f64 {
    7200.0
}

/// Coldest and hottest set point a plan may ask for, deg C (beyond any IMU's rating).
pub const SET_POINT_LIMITS_C: (f64, f64) = (-60.0, 150.0);

impl TemperaturePlan {
    fn validate(&self) -> Result<(), String> {
        if self.set_points_c.is_empty() {
            return Err("temperature.set_points_c: expected at least one set point".into());
        }
        let (lo, hi) = SET_POINT_LIMITS_C;
        if let Some(t) = self
            .set_points_c
            .iter()
            .find(|t| !(t.is_finite() && (lo..=hi).contains(*t)))
        {
            return Err(format!(
                "temperature.set_points_c: expected deg C in [{lo}, {hi}], got {t}"
            ));
        }
        if !(self.band_c.is_finite() && self.band_c > 0.0) {
            return Err(format!(
                "temperature.band_c: expected > 0 deg C, got {}",
                self.band_c
            ));
        }
        if !(self.near_c.is_finite() && self.near_c > 0.0) {
            return Err(format!(
                "temperature.near_c: expected > 0 deg C, got {}",
                self.near_c
            ));
        }
        if let Some(m) = dwell_problem("temperature.stable_s", self.stable_s, true) {
            return Err(m);
        }
        if let Some(m) = dwell_problem("temperature.timeout_s", self.timeout_s, true) {
            return Err(m);
        }
        if self.timeout_s < self.stable_s {
            return Err(format!(
                "temperature.timeout_s: {} s is shorter than stable_s ({} s): no set point could settle",
                self.timeout_s, self.stable_s
            ));
        }
        Ok(())
    }
}

/// Longest dwell of one static window or spin, s (one day): a longer one is a typo (and
/// `1e300` would overflow the duration estimate and the recorder's timers).
pub const MAX_DWELL_S: f64 = 86_400.0;

/// `None` when `dwell` lies within `[0, MAX_DWELL_S]` (`> 0` when `positive`), else what is
/// wrong with `field`.
fn dwell_problem(field: &str, dwell: f64, positive: bool) -> Option<String> {
    let low_ok = if positive { dwell > 0.0 } else { dwell >= 0.0 };
    let low = if positive { "(0" } else { "[0" };
    (!(dwell.is_finite() && low_ok && dwell <= MAX_DWELL_S))
        .then(|| format!("{field}: expected seconds in {low}, {MAX_DWELL_S}], got {dwell}"))
}

fn default_dwell() -> f64 {
    10.0
}
fn yes() -> bool {
    true
}

/// One pose: by gimbal angles, or by which fixture axis points up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Pose name (`Z+`, `tilt-45-a`, ...).
    pub name: String,
    /// Gimbal X angle, degrees (with `y_deg`).
    #[serde(default)]
    pub x_deg: Option<f64>,
    /// Gimbal Y angle, degrees (with `x_deg`).
    #[serde(default)]
    pub y_deg: Option<f64>,
    /// The fixture axis that must point up: `+x`, `-z`, ... (instead of angles).
    #[serde(default)]
    pub up: Option<String>,
    /// The fixture vector that must point up (instead of angles), any length.
    #[serde(default)]
    pub up_vector: Option<[f64; 3]>,
    /// Static dwell, s (default: the plan's `dwell_s`; 0 = no static window).
    #[serde(default)]
    pub dwell_s: Option<f64>,
    /// Spins at this pose (default: the plan's `spins`).
    #[serde(default)]
    pub spins: Option<Vec<SpinSpec>>,
}

/// A spin of the Z rate table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpinSpec {
    /// Rate, deg/s (positive: right-handed about world +z).
    #[serde(default)]
    pub rate_dps: Option<f64>,
    /// Rate as a fraction of the gyroscope range in force (instead of `rate_dps`).
    #[serde(default)]
    pub rate_fraction: Option<f64>,
    /// Also spin the other way (cancels bias and Earth rate).
    #[serde(default = "yes")]
    pub both_directions: bool,
    /// Steady-rate dwell, s.
    #[serde(default = "default_dwell")]
    pub dwell_s: f64,
}

impl Plan {
    /// Parse plan TOML; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let plan: Self = toml::from_str(text).map_err(|e| Error::Config {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        plan.validate().map_err(|message| Error::Config {
            path: path.to_path_buf(),
            message,
        })?;
        Ok(plan)
    }

    /// Read and parse a plan file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            context: format!("reading plan file {}", path.display()),
            source: e,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// The plan as TOML (for the session's `plan.toml` attachment, also for built-ins);
    /// [`from_toml_str`](Self::from_toml_str) reads it back to an equal plan.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|source| Error::PlanToml {
            plan: self.name.clone(),
            source,
        })
    }

    /// Checks that need no rig: names, how each pose is given, dwell and rates.
    pub fn validate(&self) -> Result<(), String> {
        if self.poses.is_empty() {
            return Err("poses: expected at least one pose".into());
        }
        if let Some(m) = dwell_problem("dwell_s", self.dwell_s, false) {
            return Err(m);
        }
        for (i, s) in self.spins.iter().enumerate() {
            s.validate().map_err(|m| format!("spins[{i}].{m}"))?;
        }
        if let Some(t) = &self.temperature {
            t.validate()?;
        }
        if let Some(z) = &self.z_rate {
            z.validate()?;
        }
        let mut names = std::collections::BTreeSet::new();
        for (i, p) in self.poses.iter().enumerate() {
            let f = |m: String| format!("poses[{i}] (`{}`).{m}", p.name);
            if p.name.trim().is_empty() {
                return Err(format!("poses[{i}].name: expected a name"));
            }
            if !names.insert(p.name.clone()) {
                return Err(f("name: used twice".into()));
            }
            let by_angles = p.x_deg.is_some() || p.y_deg.is_some();
            let ways = usize::from(by_angles)
                + usize::from(p.up.is_some())
                + usize::from(p.up_vector.is_some());
            if ways != 1 {
                return Err(f(
                    "x_deg/y_deg, up, up_vector: give exactly one way to place the pose".into(),
                ));
            }
            if by_angles && (p.x_deg.is_none() || p.y_deg.is_none()) {
                return Err(f("x_deg/y_deg: give both".into()));
            }
            if let Some(up) = &p.up {
                crate::config::mounting::signed_axis(up).map_err(|m| f(format!("up: {m}")))?;
            }
            if let Some(m) = p.dwell_s.and_then(|d| dwell_problem("dwell_s", d, false)) {
                return Err(f(m));
            }
            for (j, s) in p.spins.iter().flatten().enumerate() {
                s.validate().map_err(|m| f(format!("spins[{j}].{m}")))?;
            }
        }
        Ok(())
    }
}

impl SpinSpec {
    fn validate(&self) -> Result<(), String> {
        match (self.rate_dps, self.rate_fraction) {
            (Some(r), None) if r.is_finite() && r != 0.0 => {}
            (None, Some(f)) if f.is_finite() && f > 0.0 && f <= 1.0 => {}
            (Some(_), Some(_)) | (None, None) => {
                return Err("rate_dps/rate_fraction: give exactly one".into());
            }
            (Some(r), None) => return Err(format!("rate_dps: expected a non-zero rate, got {r}")),
            (None, Some(f)) => return Err(format!("rate_fraction: expected (0, 1], got {f}")),
        }
        dwell_problem("dwell_s", self.dwell_s, true).map_or(Ok(()), Err)
    }
}
