//! The inclinometer positioning loop on the engine: moves, reads and corrects with the
//! maths of [`crate::record::positioning`] (see there for the method).

use imurig_schemas::EventKind;

use super::Engine;
use crate::error::{Error, Result};
use crate::plan::kinematics::expected_inclinometer_deg;
use crate::record::positioning::{
    PoseResult, Screen, correction, mean_deg, plausibility_bound_deg, readable, screen,
    spread_bound_deg,
};

/// The loop inclinometer's name, for messages.
fn loop_device(e: &Engine<'_>) -> String {
    e.rig
        .loop_inclinometer()
        .map_or_else(|| "loop".to_string(), |(n, _)| n.to_string())
}

/// The FAULT when the loop inclinometer does not deliver: names the device and says what
/// its line did.
fn starved(e: &mut Engine<'_>, pose: &str, detail: &str) -> Error {
    let name = loop_device(e);
    let (lines, last) = e.streams.loop_stream().map_or((0, None), |s| {
        (
            s.device.rejected_lines(),
            s.device.last_rejected().map(str::to_string),
        )
    });
    let last = last.map_or_else(String::new, |l| format!(", last `{l}`"));
    Error::Protocol {
        device: format!("{name} inclinometer"),
        message: format!(
            "pose {pose}: {detail}; {lines} damaged line(s) rejected so far{last} (noisy or lost line?)"
        ),
    }
}

/// Average `n` plausible fresh readings of the loop inclinometer (waiting for them while
/// logging); returns the mean and the number of readings rejected on the way.
pub(super) fn read_loop(
    e: &mut Engine<'_>,
    pose: &str,
    n: usize,
    sc: &Screen,
) -> Result<([Option<f64>; 2], usize)> {
    let since = e.now();
    let hz = e
        .rig
        .loop_inclinometer()
        .map_or(10.0, |(_, c)| f64::from(c.stream_hz.max(1)));
    let limit = 3 * n + 10;
    let mut need = n;
    loop {
        let have = e.streams.loop_readings_since(since).len();
        let timeout = (need - have.min(need)) as f64 / hz * 3.0 + 2.0;
        let what = format!("{} inclinometer readings", loop_device(e));
        let waited = e.wait_until(&what, timeout, |s| {
            s.streams.loop_readings_since(since).len() >= need
        });
        // Only this wait's own timeout (a driver's timeout met while waiting is its own
        // fault and names its line).
        if matches!(&waited, Err(Error::Timeout { device, what: w, .. }) if device == "rig" && *w == what)
        {
            let got = e.streams.loop_readings_since(since).len();
            let detail = format!("expected {need} readings within {timeout:.1} s, got {got}");
            return Err(starved(e, pose, &detail));
        }
        waited?;
        let window = e.streams.loop_readings_since(since);
        let (kept, rejected) = screen(&window, sc);
        if (kept.len() >= n || window.len() >= limit)
            && let Some(s) = e.streams.loop_stream()
        {
            s.device.note_implausible(rejected as u64);
        }
        if kept.len() >= n {
            return Ok((mean_deg(&kept), rejected));
        }
        if window.len() >= limit {
            let detail = format!(
                "only {} of {} readings plausible (within {:.2} deg of the encoders' prediction and {:.3} deg of each other), {n} needed",
                kept.len(),
                window.len(),
                sc.bound_deg,
                sc.spread_deg
            );
            return Err(starved(e, pose, &detail));
        }
        need = window.len() + (n - kept.len());
    }
}

/// The screen for a window read now: predicted from the encoders once the zero is set.
pub(super) fn screen_now(e: &Engine<'_>, loop_name: &str, readable: bool) -> Screen {
    let homed = !e.poses.is_empty();
    let enc = e.joints.angle_deg;
    Screen {
        predicted: homed
            .then(|| expected_inclinometer_deg(e.rig, loop_name, enc[0], enc[1]))
            .flatten(),
        bound_deg: plausibility_bound_deg(e.rig),
        spread_deg: spread_bound_deg(e.rig),
        need_both: readable,
    }
}

/// A `NOTE` event (and a log line) when readings were rejected at a pose.
fn note_rejections(e: &mut Engine<'_>, pose: &str, rejected: usize) -> Result<()> {
    if rejected == 0 {
        return Ok(());
    }
    let name = loop_device(e);
    let msg = format!(
        "pose {pose}: {rejected} {name} inclinometer reading(s) rejected as implausible (bound {:.2} deg from the encoders, {:.3} deg from the window median)",
        plausibility_bound_deg(e.rig),
        spread_bound_deg(e.rig)
    );
    tracing::warn!("{msg}");
    e.event(EventKind::Note, |ev| {
        ev.pose_name = pose.to_string();
        ev.message = msg;
    })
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
    let Some(loop_name) = loop_name else {
        return Ok(result);
    };
    if !readable {
        // Recorded for the file, but not compared: the encoder is trusted here.
        result.expected_incl_deg = [None, None];
    }
    let first_pose = e.poses.is_empty();
    let (mut cx, mut cy) = (x_deg, y_deg);
    let mut rejected = 0;
    loop {
        let sc = screen_now(e, &loop_name, readable);
        let (m, r) = read_loop(e, name, n_avg, &sc)?;
        rejected += r;
        result.inclinometer_deg = m;
        if !readable {
            break;
        }
        let err = [0, 1].map(|i| Some(m[i]? - expected[i]?));
        result.within_tolerance = err.iter().flatten().all(|v| v.abs() <= tol);
        let rig = e.rig;
        let ln = loop_name.clone();
        let exp =
            move |x: f64, y: f64| expected_inclinometer_deg(rig, &ln, x, y).unwrap_or([None, None]);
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
    note_rejections(e, name, rejected)?;
    if readable && !result.within_tolerance {
        if !first_pose {
            return Err(Error::Protocol {
                device: format!("{loop_name} inclinometer"),
                message: format!("pose {name}: {} (tolerance {tol} deg)", result.describe()),
            });
        }
        e.notes.push(format!("pose {name}: {}", result.describe()));
    }
    Ok(result)
}
