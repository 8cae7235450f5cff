//! Drive lines, gimbal axes, the gimbal chain and the motion settings.

use serde::{Deserialize, Serialize};

use super::port::PortSpec;

/// One serial line to one or more drives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineConfig {
    /// Endpoint.
    pub port: PortSpec,
    /// Baud rate (serial only).
    #[serde(default = "default_baud")]
    pub baud: u32,
    /// Answer timeout, ms.
    #[serde(default = "default_timeout_ms")]
    pub timeout_ms: u64,
    /// Extra attempts for requests safe to repeat.
    #[serde(default = "default_retries")]
    pub retries: u32,
}

pub(crate) fn default_baud() -> u32 {
    9600
}
pub(crate) fn default_timeout_ms() -> u64 {
    500
}
pub(crate) fn default_retries() -> u32 {
    2
}

/// One gimbal axis (`x`, `y` position controlled; `z` velocity controlled).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisConfig {
    /// Name of the line (a key of `[lines]`).
    pub line: String,
    /// Node number on that line.
    pub node: u8,
    /// Encoder counts per motor revolution (3000 for X/Y hall sensors, 4096 for Z).
    pub counts_per_rev: f64,
    /// Gearhead reduction (161 for X/Y, 14 for Z).
    pub gear_ratio: f64,
    /// Counts per output degree; default `counts_per_rev * gear_ratio / 360`.
    #[serde(default)]
    pub counts_per_degree: Option<f64>,
    /// Standard error of `counts_per_degree` as measured (`imurig-capture calibrate-rig
    /// --write` states it), counts per degree; absent = the value is taken as exact. On Z it
    /// is the relative uncertainty every spin rate, and so every gyroscope scale, inherits
    /// ([`Self::counts_per_degree_rel_std`]).
    #[serde(default)]
    pub counts_per_degree_std: Option<f64>,
    /// +1 or -1: sign of encoder counts for a positive (right-handed) gimbal rotation.
    #[serde(default = "one")]
    pub direction: i8,
    /// Gimbal angle when the encoder reads 0, degrees.
    #[serde(default)]
    pub zero_offset_deg: f64,
    /// Lower software limit, degrees (position axes; default -90).
    #[serde(default)]
    pub min_deg: Option<f64>,
    /// Upper software limit, degrees (position axes; default 90 for x, 180 for y).
    #[serde(default)]
    pub max_deg: Option<f64>,
    /// Send `CONTMOD` at init.
    #[serde(default)]
    pub continuous: bool,
    /// Acceleration, motor rev/s^2 (`AC`).
    pub ac: u32,
    /// Deceleration, motor rev/s^2 (`DEC`).
    pub dec: u32,
    /// Maximum speed, motor rpm (`SP`).
    pub sp: u32,
    /// Largest |rate| for velocity mode, deg/s (default: what `sp` allows).
    #[serde(default)]
    pub max_rate_dps: Option<f64>,
}

fn one() -> i8 {
    1
}

impl AxisConfig {
    /// Counts per output degree (configured or from the gear).
    pub fn counts_per_degree(&self) -> f64 {
        self.counts_per_degree
            .unwrap_or(self.counts_per_rev * self.gear_ratio / 360.0)
    }

    /// Relative 1-sigma of [`Self::counts_per_degree`] (0 when not stated).
    pub fn counts_per_degree_rel_std(&self) -> f64 {
        self.counts_per_degree_std.unwrap_or(0.0) / self.counts_per_degree()
    }

    /// Output degrees per motor revolution.
    pub fn deg_per_motor_rev(&self) -> f64 {
        self.counts_per_rev / self.counts_per_degree()
    }

    /// The rate `sp` allows, deg/s.
    pub fn sp_rate_dps(&self) -> f64 {
        f64::from(self.sp) / 60.0 * self.deg_per_motor_rev()
    }
}

/// The three axes by name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axes {
    /// Inner/outer tilt gimbal X (position controlled).
    pub x: AxisConfig,
    /// Tilt gimbal Y (position controlled).
    pub y: AxisConfig,
    /// Rate table Z (velocity controlled, continuous).
    pub z: AxisConfig,
}

impl Axes {
    /// The axis named `name` (`x`, `y`, `z`).
    pub fn get(&self, name: &str) -> Option<&AxisConfig> {
        match name {
            "x" => Some(&self.x),
            "y" => Some(&self.y),
            "z" => Some(&self.z),
            _ => None,
        }
    }
}

/// The gimbal chain: which axis carries which.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainConfig {
    /// Axis names from the outermost (on the base) to the innermost (carrying the fixture).
    /// Each gimbal turns about its own name's coordinate axis of its parent frame at zero.
    #[serde(default = "default_order")]
    pub order: Vec<String>,
}

impl Default for ChainConfig {
    fn default() -> Self {
        Self {
            order: default_order(),
        }
    }
}

fn default_order() -> Vec<String> {
    vec!["z".into(), "x".into(), "y".into()]
}

/// Positioning loop and timing settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    /// Positioning tolerance, degrees (inclinometer-checked where it can read).
    #[serde(default = "default_tolerance")]
    pub tolerance_deg: f64,
    /// Wait after arriving at a pose before recording, s.
    #[serde(default = "default_settle")]
    pub settle_s: f64,
    /// Wait after a spin reaches its rate before recording, s.
    #[serde(default = "default_spin_settle")]
    pub spin_settle_s: f64,
    /// Time allowed per pose for the inclinometer correction moves, s (duration estimate).
    #[serde(default = "default_correction_allowance")]
    pub correction_allowance_s: f64,
    /// Largest number of inclinometer correction moves per pose.
    #[serde(default = "default_max_corrections")]
    pub max_corrections: u32,
    /// Time allowed for an IMU range change (stop, set, restart), s.
    #[serde(default = "default_range_change")]
    pub range_change_s: f64,
    /// Added to the computed move time before a move counts as timed out, s.
    #[serde(default = "default_move_margin")]
    pub move_timeout_margin_s: f64,
    /// Z spins as positioning moves to a target this far ahead at the spin rate, s,
    /// extended while the recorder lives: Z comes to rest by itself this long after the
    /// recorder dies.
    #[serde(default = "default_spin_horizon")]
    pub spin_horizon_s: f64,
}

fn default_tolerance() -> f64 {
    0.02
}
fn default_settle() -> f64 {
    2.0
}
fn default_spin_settle() -> f64 {
    1.0
}
fn default_correction_allowance() -> f64 {
    3.0
}
fn default_max_corrections() -> u32 {
    3
}
fn default_range_change() -> f64 {
    0.5
}
fn default_move_margin() -> f64 {
    10.0
}
fn default_spin_horizon() -> f64 {
    8.0
}

impl Default for MotionConfig {
    fn default() -> Self {
        Self {
            tolerance_deg: default_tolerance(),
            settle_s: default_settle(),
            spin_settle_s: default_spin_settle(),
            correction_allowance_s: default_correction_allowance(),
            max_corrections: default_max_corrections(),
            range_change_s: default_range_change(),
            move_timeout_margin_s: default_move_margin(),
            spin_horizon_s: default_spin_horizon(),
        }
    }
}
