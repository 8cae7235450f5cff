//! Closing the positioning loop with the fork inclinometer, as the thesis did.
//!
//! This module is the pure correction maths (averaging, screening, the Jacobian step); the
//! loop itself, which moves the axes and reads the inclinometer, is `engine::pose`
//! (`go_to_pose`), so that the maths does not import the engine.
//!
//! After a move and the settle time the recorder averages a few streamed readings of the
//! loop inclinometer and compares them with what it should read at the target pose
//! ([`expected_inclinometer_deg`](crate::plan::kinematics::expected_inclinometer_deg)). The error is mapped back to gimbal angles through the
//! numerical Jacobian of that expectation (least squares over the axes the device can read;
//! the minimum-norm step when only one can), the axes are moved by the correction, and the
//! check repeats up to `motion.max_corrections` times or until every readable axis is
//! within `motion.tolerance_deg`. Where the inclinometer cannot read at all (beyond its
//! range, upside down: the 90-degree faces) the encoder is trusted.
//!
//! Noisy lines: the driver already rejects lines that do not match the device format.
//! What is left is screened before the loop uses it ([`screen`]):
//! - a reading that disagrees with what the encoders predict by more than
//!   [`plausibility_bound_deg`] (`max(0.5 deg, 25 x motion.tolerance_deg)`) is rejected: the
//!   loop corrects errors of a few tolerances, so a settled reading that far from the
//!   encoders is a line fault (a lost sign, a digit garbled into another digit), not the
//!   rig. The check starts once the encoder zero is established (from the second pose on:
//!   the first pose, normally the first home, is where the zero is set);
//! - a reading farther than [`spread_bound_deg`] (`2 x motion.tolerance_deg`) from the
//!   per-axis median of its window is rejected (a smaller garbled digit);
//! - at a pose where the loop can read, an axis reading `OVR` is rejected.
//!
//! Rejected readings are counted on the inclinometer (summary note) and announced in a
//! `NOTE` session event per pose. When a window of `3 n + 10` readings does not hold `n`
//! plausible ones, or readings stop arriving, the run stops with a FAULT naming the
//! inclinometer. A pose the loop can read that is still not within tolerance after
//! `motion.max_corrections` corrections is a FAULT as well (except the first home, whose
//! residual becomes the encoder zero): never a silently bad pose.

use crate::config::RigConfig;
use crate::drivers::inclinometer::InclinometerReading;

/// What the recorder achieved at one pose.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PoseResult {
    /// Pose name.
    pub name: String,
    /// Target X, Y, degrees.
    pub target_deg: [f64; 2],
    /// Encoder X, Y after the last correction, degrees.
    pub encoder_deg: [f64; 2],
    /// Expected loop-inclinometer reading at the target, degrees (None: cannot read).
    pub expected_incl_deg: [Option<f64>; 2],
    /// Mean loop-inclinometer reading at the end, degrees (None: cannot read).
    pub inclinometer_deg: [Option<f64>; 2],
    /// Correction moves made.
    pub corrections: u32,
    /// Every readable axis ended within tolerance (true when none is readable).
    pub within_tolerance: bool,
    /// The gimbal step that would null the last inclinometer error, degrees (the true
    /// pose is at `encoder + residual` as far as the inclinometer can tell).
    pub residual_deg: Option<(f64, f64)>,
}

impl PoseResult {
    /// Inclinometer minus expected, degrees, per axis where both exist.
    pub fn incl_error_deg(&self) -> [Option<f64>; 2] {
        [0, 1].map(|i| Some(self.inclinometer_deg[i]? - self.expected_incl_deg[i]?))
    }

    /// One line for the event message.
    pub fn describe(&self) -> String {
        let e = self.incl_error_deg();
        let f = |v: Option<f64>| v.map_or_else(|| "n/a".to_string(), |v| format!("{v:+.4}"));
        if e.iter().all(Option::is_none) {
            format!(
                "encoder trusted (inclinometer cannot read); {} corrections",
                self.corrections
            )
        } else {
            format!(
                "inclinometer error x {} deg, y {} deg after {} corrections{}",
                f(e[0]),
                f(e[1]),
                self.corrections,
                if self.within_tolerance {
                    ""
                } else {
                    " (NOT within tolerance)"
                }
            )
        }
    }
}

/// Mean of readings per axis (None when any reading of that axis is invalid or none exist).
pub fn mean_deg(readings: &[InclinometerReading]) -> [Option<f64>; 2] {
    if readings.is_empty() {
        return [None, None];
    }
    let n = readings.len() as f64;
    let x = readings
        .iter()
        .all(|r| r.x_valid)
        .then(|| readings.iter().map(|r| r.angle_x_rad).sum::<f64>() / n);
    let y = readings
        .iter()
        .all(|r| r.y_valid)
        .then(|| readings.iter().map(|r| r.angle_y_rad).sum::<f64>() / n);
    [x.map(f64::to_degrees), y.map(f64::to_degrees)]
}

/// Gimbal correction `(dx, dy)` (degrees) that removes the inclinometer error `err` at
/// `(x, y)`, from the numerical Jacobian of `expect`. `None` when no readable axis is
/// sensitive to the gimbals.
pub fn correction(
    expect: impl Fn(f64, f64) -> [Option<f64>; 2],
    x: f64,
    y: f64,
    err: [Option<f64>; 2],
) -> Option<(f64, f64)> {
    let h = 0.05;
    let mut rows: Vec<([f64; 2], f64)> = Vec::new();
    for (i, e) in err.iter().enumerate() {
        let Some(e) = *e else { continue };
        let d = |dx: f64, dy: f64| expect(x + dx, y + dy)[i];
        let (Some(xp), Some(xm), Some(yp), Some(ym)) =
            (d(h, 0.0), d(-h, 0.0), d(0.0, h), d(0.0, -h))
        else {
            continue;
        };
        rows.push(([(xp - xm) / (2.0 * h), (yp - ym) / (2.0 * h)], -e));
    }
    match rows.as_slice() {
        [(a, ea), (b, eb)] => {
            let det = a[0] * b[1] - a[1] * b[0];
            if det.abs() > 0.05 {
                return Some(((ea * b[1] - a[1] * eb) / det, (a[0] * eb - ea * b[0]) / det));
            }
            // Nearly parallel rows: minimum-norm step along the stronger one.
            let (r, e) = if a[0].hypot(a[1]) >= b[0].hypot(b[1]) {
                (a, ea)
            } else {
                (b, eb)
            };
            min_norm(*r, *e)
        }
        [(r, e)] => min_norm(*r, *e),
        _ => None,
    }
}

fn min_norm(r: [f64; 2], e: f64) -> Option<(f64, f64)> {
    let n2 = r[0] * r[0] + r[1] * r[1];
    (n2 > 0.01).then(|| (r[0] * e / n2, r[1] * e / n2))
}

/// Whether the loop can use the inclinometer at a pose whose expected reading is
/// `expected`: both axes must read and the total tilt from upright (`acos(up_z)`, with
/// `up_z^2 = 1 - sin^2 X - sin^2 Y`) must be within the range. On its side (a 90-degree
/// face) a two-axis inclinometer's remaining axis still reads, but it no longer measures
/// the gimbals (the Jacobian degenerates), so the encoder is trusted there.
pub fn readable(expected: [Option<f64>; 2], range_deg: f64) -> bool {
    let [Some(x), Some(y)] = expected else {
        return false;
    };
    let up_z2 = 1.0 - x.to_radians().sin().powi(2) - y.to_radians().sin().powi(2);
    up_z2 > 0.0 && up_z2.sqrt().acos().to_degrees() <= range_deg
}

/// Largest disagreement (deg, per axis) between a settled loop reading and the reading
/// the encoders predict: `max(0.5, 25 x motion.tolerance_deg)`.
pub fn plausibility_bound_deg(rig: &RigConfig) -> f64 {
    (25.0 * rig.motion.tolerance_deg).max(0.5)
}

/// Largest distance (deg, per axis) of a reading from the median of its window:
/// `2 x motion.tolerance_deg`.
pub fn spread_bound_deg(rig: &RigConfig) -> f64 {
    2.0 * rig.motion.tolerance_deg
}

/// How the readings of one window are screened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Screen {
    /// The reading the encoders predict (None: no encoder check yet).
    pub predicted: Option<[Option<f64>; 2]>,
    /// Bound against the prediction, deg.
    pub bound_deg: f64,
    /// Bound against the window median, deg.
    pub spread_deg: f64,
    /// Both axes must read (a pose where the loop uses the inclinometer).
    pub need_both: bool,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    })
}

fn axis_deg(r: &InclinometerReading, i: usize) -> Option<f64> {
    match i {
        0 => r.x_valid.then(|| r.angle_x_rad.to_degrees()),
        _ => r.y_valid.then(|| r.angle_y_rad.to_degrees()),
    }
}

/// The readings of `window` that pass `screen`, and how many were rejected.
pub fn screen(
    window: &[InclinometerReading],
    screen: &Screen,
) -> (Vec<InclinometerReading>, usize) {
    let near_prediction = |r: &InclinometerReading| {
        (0..2).all(
            |i| match (axis_deg(r, i), screen.predicted.and_then(|p| p[i])) {
                (None, _) => !screen.need_both,
                (Some(v), Some(p)) => (v - p).abs() <= screen.bound_deg,
                (Some(_), None) => true,
            },
        )
    };
    let first: Vec<&InclinometerReading> = window.iter().filter(|r| near_prediction(r)).collect();
    let med = [0, 1].map(|i| median(first.iter().filter_map(|r| axis_deg(r, i)).collect()));
    let kept: Vec<InclinometerReading> = first
        .into_iter()
        .filter(|r| {
            (0..2).all(|i| match (axis_deg(r, i), med[i]) {
                (Some(v), Some(m)) => (v - m).abs() <= screen.spread_deg,
                _ => true,
            })
        })
        .cloned()
        .collect();
    let rejected = window.len() - kept.len();
    (kept, rejected)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn correction_inverts_a_linear_map() {
        // reading_x = -y, reading_y = x (a rotated pair of axes)
        let f = |x: f64, y: f64| [Some(-y), Some(x)];
        let (dx, dy) = correction(f, 0.0, 0.0, [Some(0.02), Some(-0.01)]).unwrap();
        assert!(
            (dx - 0.01).abs() < 1e-9 && (dy - 0.02).abs() < 1e-9,
            "{dx} {dy}"
        );
        // One readable axis: minimum-norm step.
        let (dx, dy) = correction(f, 0.0, 0.0, [Some(0.02), None]).unwrap();
        assert!(dx.abs() < 1e-12 && (dy - 0.02).abs() < 1e-9);
        assert!(readable([Some(45.0), Some(-30.0)], 70.0));
        assert!(!readable([Some(0.0), None], 70.0));
        assert!(!readable([Some(60.0), Some(60.0)], 70.0));
        // Nothing readable.
        assert!(correction(|_, _| [None, None], 0.0, 0.0, [None, None]).is_none());
    }

    fn at(x_deg: f64, y_deg: f64) -> InclinometerReading {
        InclinometerReading {
            angle_x_rad: x_deg.to_radians(),
            angle_y_rad: y_deg.to_radians(),
            x_valid: true,
            y_valid: true,
            temperature_c: None,
            raw_line: String::new(),
        }
    }

    #[test]
    fn screen_rejects_readings_far_from_the_encoders_or_the_window() {
        let sc = Screen {
            predicted: Some([Some(10.0), Some(-5.0)]),
            bound_deg: 0.5,
            spread_deg: 0.04,
            need_both: true,
        };
        let mut w: Vec<InclinometerReading> = (0..8)
            .map(|i| at(10.01 + 0.002 * f64::from(i), -5.0))
            .collect();
        w.push(at(-10.01, -5.0)); // a lost sign: far from the encoders
        w.push(at(10.31, -5.0)); // a garbled tenths digit: far from the others
        let mut ovr = at(10.01, 0.0);
        ovr.y_valid = false; // OVR where the loop must read
        w.push(ovr);
        let (kept, rejected) = screen(&w, &sc);
        assert_eq!((kept.len(), rejected), (8, 3));
        let m = mean_deg(&kept);
        assert!((m[0].unwrap() - 10.017).abs() < 1e-9, "{m:?}");
        // Before the encoder zero is known only the window check applies.
        let sc = Screen {
            predicted: None,
            ..sc
        };
        let w = [at(1.0, 1.0), at(1.01, 1.0), at(1.0, 1.01), at(3.0, 1.0)];
        let (kept, rejected) = screen(&w, &sc);
        assert_eq!((kept.len(), rejected), (3, 1));
    }

    #[test]
    fn mean_needs_every_reading_valid() {
        let r = |x: f64, xv: bool| InclinometerReading {
            angle_x_rad: x,
            angle_y_rad: 0.0,
            x_valid: xv,
            y_valid: true,
            temperature_c: None,
            raw_line: String::new(),
        };
        let m = mean_deg(&[r(0.01, true), r(0.03, true)]);
        assert!((m[0].unwrap() - 0.02f64.to_degrees()).abs() < 1e-12);
        assert!(mean_deg(&[r(0.0, true), r(0.0, false)])[0].is_none());
    }
}
