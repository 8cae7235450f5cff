//! The safe stop on the engine (see [`crate::record::safety`] for what it does and why):
//! here, below the engine's own module, so that `safety` (signals and the stop request,
//! which the engine checks) does not import the engine.

use std::sync::Arc;
use std::time::Duration;

use imurig_schemas::EventKind;

use super::Engine;
use crate::rig_io::{RigDrivers, StopReport};

/// How long Z may take to spin down from its highest rate, plus the move margin.
pub fn spin_down_time(e: &Engine<'_>) -> Duration {
    let z = &e.rig.axes.z;
    let max = z.max_rate_dps.unwrap_or_else(|| z.sp_rate_dps());
    let s = max / z.deg_per_motor_rev() / f64::from(z.dec.max(1));
    Duration::from_secs_f64(s + e.rig.motion.move_timeout_margin_s)
}

/// What [`shut_down`] met: errors on the way and the read-back of every drive.
#[derive(Debug)]
pub struct ShutDown {
    /// Errors of the safe stop and of the last events, as text.
    pub errors: Vec<String>,
    /// The safe stop's report.
    pub stop: StopReport,
}

/// End the run safely.
pub fn shut_down(e: &mut Engine<'_>, drivers: &RigDrivers, fault: Option<&str>) -> ShutDown {
    if let Some(reason) = fault {
        let r = reason.to_string();
        if let Err(err) = e.event(EventKind::Fault, |ev| ev.message = r) {
            tracing::error!("cannot log the FAULT event: {err}");
        }
    }
    e.spin_lease = None;
    let stop_req = Arc::clone(&e.stop);
    let stop = drivers.safe_stop_report(spin_down_time(e), &|| stop_req.urgent());
    let mut errors: Vec<String> = stop.errors.iter().map(ToString::to_string).collect();
    let readback: Vec<String> = stop
        .drives
        .iter()
        .map(|d| format!("safe stop: {d}"))
        .collect();
    for (d, line) in stop.drives.iter().zip(&readback) {
        if !d.confirmed() {
            tracing::error!("{line}");
        }
    }
    e.streams.spinning = false;
    for s in &mut e.streams.imus {
        if let Err(err) = s.source.with_source(|src| src.stop()) {
            // A lost device cannot be stopped; that is already the fault.
            tracing::warn!(imu = s.id, "stopping the stream: {err}");
        }
    }
    let now = e.now();
    if let Err(err) = e.streams.pump(now, &mut e.writer) {
        tracing::warn!("reading the last buffered data: {err}");
    }
    let unconfirmed = stop.unconfirmed().count();
    let msg = match fault {
        Some(r) => format!("aborted: {r}"),
        None if unconfirmed > 0 => {
            format!("completed; {unconfirmed} drive(s) not confirmed at rest and disabled")
        }
        None if errors.is_empty() => "completed".to_string(),
        None => "completed; safe stop met errors".to_string(),
    };
    let msg = std::iter::once(msg)
        .chain(readback)
        .collect::<Vec<_>>()
        .join("\n");
    if let Err(err) = e.event(EventKind::SessionEnd, |ev| ev.message = msg) {
        errors.push(format!("logging SESSION_END: {err}"));
    }
    ShutDown { errors, stop }
}
