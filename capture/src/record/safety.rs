//! Leaving the rig safe.
//!
//! - Signals: SIGINT, SIGTERM, SIGHUP and SIGQUIT (Ctrl-C, `kill`, a closed terminal, a
//!   systemd stop, Ctrl-\) are caught by one thread ([`install_signal_handlers`], the
//!   `signal-hook` iterator; SIGQUIT no longer dumps core) and counted in a
//!   [`StopRequest`] that the recorder's loop checks. The first one ends the run through
//!   [`shut_down`]; a second one makes the safe stop skip its wait for the drives to come
//!   to rest (the stops and `DI` are still sent).
//! - Every end of a run (normal or not) goes through [`shut_down`]: a `FAULT` event with the
//!   reason (when there is one), `V0` on every axis (Z decelerates, X and Y stop where they
//!   are), wait for the drives to report 0 rpm, `DI` on every drive, read back `GV` and
//!   `GST` of each drive, stop the IMU streams, log what is still buffered, and a
//!   `SESSION_END` event whose message has one more line per drive saying what it answered
//!   (`safe stop: axis z (drive_z node 3): at rest (0 rpm) and disabled ...`). The caller
//!   then closes the file. Only drives that read back at rest and disabled count as stopped.
//! - A recorder killed outright (`kill -9`) cannot stop anything; Z then stops by itself,
//!   because it spins as bounded moves (see `Engine::spin_up`).

use std::io::Write as _;
use std::sync::atomic::{AtomicI32, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use imurig_schemas::EventKind;
use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
use signal_hook::iterator::Signals;

use super::engine::Engine;
use crate::rig_io::{RigDrivers, StopReport};

/// The signals that run the safe stop.
pub const STOP_SIGNALS: [i32; 4] = [SIGINT, SIGTERM, SIGHUP, SIGQUIT];

/// Stop requests (signals) received since the last [`clear`](Self::clear).
#[derive(Debug, Default)]
pub struct StopRequest {
    count: AtomicUsize,
    last: AtomicI32,
}

impl StopRequest {
    /// Record one request for `signal` (a signal number; 0 for a request without one).
    pub fn request(&self, signal: i32) {
        self.last.store(signal, Ordering::SeqCst);
        self.count.fetch_add(1, Ordering::SeqCst);
    }

    /// At least one request arrived.
    pub fn requested(&self) -> bool {
        self.count.load(Ordering::SeqCst) > 0
    }

    /// A second request arrived: skip the waiting of the safe stop.
    pub fn urgent(&self) -> bool {
        self.count.load(Ordering::SeqCst) > 1
    }

    /// Forget earlier requests.
    pub fn clear(&self) {
        self.count.store(0, Ordering::SeqCst);
        self.last.store(0, Ordering::SeqCst);
    }

    /// The last signal's name (`SIGTERM`), or `stop request` without one.
    pub fn reason(&self) -> &'static str {
        signal_name(self.last.load(Ordering::SeqCst))
    }
}

/// `SIGINT (Ctrl-C)`, `SIGTERM`, ... for the stop signals.
pub fn signal_name(signal: i32) -> &'static str {
    match signal {
        SIGINT => "SIGINT (Ctrl-C)",
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        SIGQUIT => "SIGQUIT",
        _ => "stop request",
    }
}

static STOP: OnceLock<Arc<StopRequest>> = OnceLock::new();

/// The process-wide stop request, fed by the signal thread (installed on the first call;
/// later calls return the same request, not cleared).
pub fn install_signal_handlers() -> Arc<StopRequest> {
    let req = STOP.get_or_init(|| {
        let req = Arc::new(StopRequest::default());
        match Signals::new(STOP_SIGNALS) {
            Ok(mut signals) => {
                let r = Arc::clone(&req);
                let spawned = std::thread::Builder::new()
                    .name("signals".into())
                    .spawn(move || {
                        for sig in signals.forever() {
                            r.request(sig);
                            let what = if r.urgent() {
                                "again: not waiting any more"
                            } else {
                                "stopping (a second signal skips the waiting)"
                            };
                            // stderr may be gone (SIGHUP): never panic on it.
                            let _ = writeln!(
                                std::io::stderr(),
                                "imurig-capture: {} received, {what}",
                                signal_name(sig)
                            );
                        }
                    });
                if let Err(e) = spawned {
                    tracing::error!("cannot start the signal thread: {e}");
                }
            }
            Err(e) => tracing::error!("cannot install the signal handlers: {e}"),
        }
        req
    });
    Arc::clone(req)
}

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
