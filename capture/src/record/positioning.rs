//! Closing the positioning loop with the fork inclinometer, as the thesis did.
//!
//! After a move and the settle time the recorder averages a few streamed readings of the
//! loop inclinometer and compares them with what it should read at the target pose
//! ([`expected_inclinometer_deg`]). The error is mapped back to gimbal angles through the
//! numerical Jacobian of that expectation (least squares over the axes the device can read;
//! the minimum-norm step when only one can), the axes are moved by the correction, and the
//! check repeats up to `motion.max_corrections` times or until every readable axis is
//! within `motion.tolerance_deg`. Where the inclinometer cannot read at all (beyond its
//! range, upside down: the 90-degree faces) the encoder is trusted.

use super::engine::Engine;
use crate::drivers::inclinometer::InclinometerReading;
use crate::error::Result;
use crate::plan::kinematics::expected_inclinometer_deg;

/// What the recorder achieved at one pose.
#[derive(Debug, Clone, PartialEq)]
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

/// Average `n` fresh readings of the loop inclinometer (waiting for them while logging).
fn read_loop(e: &mut Engine<'_>, n: usize) -> Result<[Option<f64>; 2]> {
    let since = e.now()?;
    let hz = e
        .rig
        .loop_inclinometer()
        .map_or(10.0, |(_, c)| f64::from(c.stream_hz.max(1)));
    let timeout = n as f64 / hz * 3.0 + 2.0;
    e.wait_until("fork inclinometer readings", timeout, |s| {
        s.streams.loop_readings_since(since).len() >= n
    })?;
    let r = e.streams.loop_readings_since(since);
    Ok(mean_deg(&r[..n.min(r.len())]))
}

/// Move to a pose, settle, and close the loop on the inclinometer where it can read.
pub fn go_to_pose(
    e: &mut Engine<'_>,
    name: &str,
    x_deg: f64,
    y_deg: f64,
    n_avg: usize,
) -> Result<PoseResult> {
    e.move_xy(x_deg, y_deg)?;
    e.dwell(e.rig.motion.settle_s)?;
    let tol = e.rig.motion.tolerance_deg;
    let loop_name = e.rig.loop_inclinometer().map(|(n, _)| n.to_string());
    let expect = |x: f64, y: f64| {
        loop_name
            .as_deref()
            .and_then(|n| expected_inclinometer_deg(e.rig, n, x, y))
            .unwrap_or([None, None])
    };
    let expected = expect(x_deg, y_deg);
    let readable = readable(
        expected,
        e.rig.loop_inclinometer().map_or(70.0, |(_, c)| c.range_deg),
    );
    let mut result = PoseResult {
        name: name.to_string(),
        target_deg: [x_deg, y_deg],
        encoder_deg: [e.joints.angle_deg[0], e.joints.angle_deg[1]],
        expected_incl_deg: expected,
        inclinometer_deg: [None, None],
        corrections: 0,
        within_tolerance: true,
        residual_deg: None,
    };
    if loop_name.is_none() {
        return Ok(result);
    }
    if !readable {
        // Recorded for the file, but not compared: the encoder is trusted here.
        result.expected_incl_deg = [None, None];
    }
    let (mut cx, mut cy) = (x_deg, y_deg);
    loop {
        let m = read_loop(e, n_avg)?;
        result.inclinometer_deg = m;
        if !readable {
            break;
        }
        let err = [0, 1].map(|i| Some(m[i]? - expected[i]?));
        result.within_tolerance = err.iter().flatten().all(|v| v.abs() <= tol);
        let rig = e.rig;
        let ln = loop_name.clone();
        let exp = move |x: f64, y: f64| {
            ln.as_deref()
                .and_then(|n| expected_inclinometer_deg(rig, n, x, y))
                .unwrap_or([None, None])
        };
        let step = correction(exp, x_deg, y_deg, err);
        result.residual_deg = step;
        if result.within_tolerance || result.corrections >= e.rig.motion.max_corrections {
            break;
        }
        let Some((dx, dy)) = step else {
            break;
        };
        cx += dx;
        cy += dy;
        e.move_xy(cx, cy)?;
        e.dwell(e.rig.motion.settle_s)?;
        result.corrections += 1;
    }
    result.encoder_deg = [e.joints.angle_deg[0], e.joints.angle_deg[1]];
    if readable && !result.within_tolerance {
        e.notes.push(format!("pose {name}: {}", result.describe()));
    }
    Ok(result)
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
