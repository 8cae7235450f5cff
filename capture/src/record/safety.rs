//! Leaving the rig safe: Ctrl-C sets a flag the recorder's loop checks, and every end of a
//! run (normal or not) goes through [`shut_down`]: a `FAULT` event with the reason (when
//! there is one), `V0` on every axis (Z decelerates, X and Y stop where they are), wait for Z
//! to stop, `DI` on every drive, stop the IMU streams, log what is still buffered, and a
//! `SESSION_END` event. The caller then closes the file.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use imurig_schemas::EventKind;

use super::engine::Engine;
use crate::drivers::open::RigDrivers;

static CTRL_C: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// The process-wide Ctrl-C flag (the handler is installed once), cleared for a new run.
pub fn install_ctrlc() -> Arc<AtomicBool> {
    let flag = CTRL_C.get_or_init(|| {
        let f = Arc::new(AtomicBool::new(false));
        let h = Arc::clone(&f);
        if let Err(e) = ctrlc::set_handler(move || h.store(true, Ordering::SeqCst)) {
            tracing::warn!("cannot install the Ctrl-C handler: {e}");
        }
        f
    });
    flag.store(false, Ordering::SeqCst);
    Arc::clone(flag)
}

/// How long Z may take to spin down from its highest rate, plus the move margin.
pub fn spin_down_time(e: &Engine<'_>) -> Duration {
    let z = &e.rig.axes.z;
    let max = z.max_rate_dps.unwrap_or_else(|| z.sp_rate_dps());
    let s = max / z.deg_per_motor_rev() / f64::from(z.dec.max(1));
    Duration::from_secs_f64(s + e.rig.motion.move_timeout_margin_s)
}

/// End the run safely; returns the errors the safe stop met (empty = all went well).
pub fn shut_down(e: &mut Engine<'_>, drivers: &RigDrivers, fault: Option<&str>) -> Vec<String> {
    if let Some(reason) = fault {
        let r = reason.to_string();
        if let Err(err) = e.event(EventKind::Fault, |ev| ev.message = r) {
            tracing::error!("cannot log the FAULT event: {err}");
        }
    }
    let mut errors: Vec<String> = drivers
        .safe_stop(spin_down_time(e))
        .into_iter()
        .map(|err| err.to_string())
        .collect();
    e.streams.spinning = false;
    {
        let _g = e.blocking_guard();
        for s in &mut e.streams.imus {
            if let Err(err) = s.source.with_source(|src| src.stop()) {
                // A lost device cannot be stopped; that is already the fault.
                tracing::warn!(imu = s.id, "stopping the stream: {err}");
            }
        }
    }
    if let Ok(now) = e.now()
        && let Err(err) = e.streams.pump(now, &mut e.writer)
    {
        tracing::warn!("reading the last buffered data: {err}");
    }
    let msg = match fault {
        Some(r) => format!("aborted: {r}"),
        None if errors.is_empty() => "completed".to_string(),
        None => "completed; safe stop met errors".to_string(),
    };
    if let Err(err) = e.event(EventKind::SessionEnd, |ev| ev.message = msg) {
        errors.push(format!("logging SESSION_END: {err}"));
    }
    errors
}
