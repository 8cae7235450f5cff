//! Calibration plans: built-in and TOML, expanded to steps, with a duration estimate.
//!
//! A [`Plan`] lists poses — by gimbal angles (`x_deg`, `y_deg`) or by which fixture axis
//! points up (`up = "+x"`, resolved through the rig's gimbal chain, see [`kinematics`]) —
//! each with a static dwell and spins of the Z table (rate in deg/s or as a fraction of the
//! gyroscope range, optionally both directions). Static windows can be repeated per
//! accelerometer range and spins per gyroscope range. [`expand`] turns a plan into a flat
//! list of [`Step`]s for a given rig (home, move, static, spin, range change), checking
//! every target against the rig's limits before anything moves; [`estimate_duration`]
//! adds up the time from the rig's motion profiles; [`render_plan`] prints the table
//! `imurig-capture plan NAME` shows.
//!
//! Built-ins ([`builtin()`]): `six-position` and `eleven-position`, see [`builtin`](mod@builtin).
//! A plan with a `[temperature]` schedule records its poses once per chamber set point,
//! each after a [`Step::Chamber`] (the recorder sets the chamber and waits until the IMUs'
//! temperatures have settled). A plan with a `[z_rate]` table measures the Z gear ratio
//! right after the first home ([`Step::ZRate`]), so that every spin is commanded with it.
//!
//! Example files: `capture/examples/plans/custom.toml`, `capture/examples/plans/chamber.toml`,
//! `capture/examples/plans/z-rate.toml`.

pub mod builtin;
mod duration;
pub mod kinematics;
mod model;
mod render;
mod step;

use std::time::Duration;

pub use builtin::{BUILTIN_NAMES, builtin};
pub use duration::{axis_move_time_s, estimate_steps, step_times_s, trapezoid_time_s};
pub use model::{Plan, PoseSpec, SET_POINT_LIMITS_C, SpinSpec, TemperaturePlan, ZRatePlan};
pub use render::{render_plan, render_steps};
pub use step::{Step, expand, pose_angles};

use crate::config::RigConfig;
use crate::error::Result;

/// Estimated duration of `plan` on `rig` (expands it first).
pub fn estimate_duration(plan: &Plan, rig: &RigConfig) -> Result<Duration> {
    Ok(estimate_steps(&expand(plan, rig)?, rig))
}
