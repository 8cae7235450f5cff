//! Duration estimate of an expanded plan from the rig's motion profiles.
//!
//! - Moves: X and Y move together; each is a trapezoidal (or triangular) profile on the
//!   motor shaft at `AC` / `DEC` (rev/s^2) up to `SP` (rpm), the distance in motor
//!   revolutions being `delta_deg * counts_per_degree / counts_per_rev`. Each move then adds
//!   `motion.settle_s` (not when the pose is where the rig already is) and, when an
//!   inclinometer closes the loop, `motion.correction_allowance_s`.
//! - Spins: ramp up `rate / AC`, `motion.spin_settle_s`, the dwell, ramp down `rate / DEC`
//!   (rates as motor rev/s).
//! - Static windows: their dwell. Range changes: `motion.range_change_s`.
//! - The Z ratio step: its X moves, Z turns at the turn rate and rests (see
//!   `z_rate_time_s`).
//! - Chamber steps: their `stable_s`, the least a set point takes (the chamber's own ramp
//!   and the IMUs' lag behind it are not known in advance).

use std::time::Duration;

use super::step::Step;
use crate::config::{AxisConfig, RigConfig};
pub use crate::motion::trapezoid_time_s;

/// Time for `axis` to move `delta_deg`, s.
pub fn axis_move_time_s(axis: &AxisConfig, delta_deg: f64) -> f64 {
    trapezoid_time_s(
        delta_deg / axis.deg_per_motor_rev(),
        f64::from(axis.sp) / 60.0,
        f64::from(axis.ac),
        f64::from(axis.dec),
    )
}

/// Time of each step, s, in order (starting from home).
pub fn step_times_s(steps: &[Step], rig: &RigConfig) -> Vec<f64> {
    let m = &rig.motion;
    let correction = if rig.loop_inclinometer().is_some() {
        m.correction_allowance_s
    } else {
        0.0
    };
    let z = &rig.axes.z;
    let (mut x, mut y) = (0.0_f64, 0.0_f64);
    let mut first_home = true;
    steps
        .iter()
        .map(|s| match s {
            Step::Home | Step::Move { .. } => {
                let (tx, ty) = match s {
                    Step::Move { x_deg, y_deg, .. } => (*x_deg, *y_deg),
                    _ => (0.0, 0.0),
                };
                let t = axis_move_time_s(&rig.axes.x, tx - x)
                    .max(axis_move_time_s(&rig.axes.y, ty - y));
                (x, y) = (tx, ty);
                // The first home starts from an assumed home: only the check remains.
                let was_first =
                    std::mem::replace(&mut first_home, false) && matches!(s, Step::Home);
                if was_first || t == 0.0 {
                    // First home (assumed there) or already at the pose (Z+ right after
                    // home): only the inclinometer check remains.
                    correction
                } else {
                    t + m.settle_s + correction
                }
            }
            Step::Static { dwell_s, .. } => *dwell_s,
            Step::Spin {
                rate_dps, dwell_s, ..
            } => {
                let rev_s = rate_dps.abs() / z.deg_per_motor_rev();
                rev_s / f64::from(z.ac) + m.spin_settle_s + dwell_s + rev_s / f64::from(z.dec)
            }
            Step::Range { .. } => m.range_change_s,
            Step::Chamber { stable_s, .. } => *stable_s,
            Step::ZRate(z) => {
                (x, y) = (0.0, 90.0);
                z_rate_time_s(z, rig)
            }
        })
        .collect()
}

/// The Z ratio step: X moves of twice the span, Z moves of whole turns at the turn rate
/// (and a probe turn), each between two rests, and the inclinometer reads after each X move.
fn z_rate_time_s(z: &super::model::ZRatePlan, rig: &RigConfig) -> f64 {
    let reads_s = rig.loop_inclinometer().map_or(0.0, |(_, c)| {
        z.inclinometer_reads as f64 / f64::from(c.stream_hz.max(1))
    });
    let x_move = axis_move_time_s(&rig.axes.x, 2.0 * z.x_span_deg) + 2.0 * z.rest_s + reads_s;
    let turn_deg = 360.0 * f64::from(z.z_turns);
    let z_move = turn_deg / z.z_rate_dps + 2.0 * z.rest_s + rig.motion.spin_settle_s;
    let z_count = z.z_moves as f64 + if z.align { 1.0 } else { 0.0 };
    let repose = axis_move_time_s(&rig.axes.y, 90.0) + rig.motion.settle_s;
    z.x_moves as f64 * x_move + z_count * z_move + 2.0 * repose
}

/// Total estimated duration of `steps` on `rig`.
pub fn estimate_steps(steps: &[Step], rig: &RigConfig) -> Duration {
    // Validated plans bound every dwell; the saturation only guards the conversion.
    Duration::try_from_secs_f64(step_times_s(steps, rig).iter().sum::<f64>().max(0.0))
        .unwrap_or(Duration::MAX)
}
