//! Leaving the rig safe.
//!
//! - Signals: SIGINT, SIGTERM, SIGHUP and SIGQUIT (Ctrl-C, `kill`, a closed terminal, a
//!   systemd stop, Ctrl-\) are caught by one thread ([`install_signal_handlers`], the
//!   `signal-hook` iterator; SIGQUIT no longer dumps core) and counted in a
//!   [`StopRequest`] that the recorder's loop checks. The first one ends the run through
//!   [`shut_down`](super::engine::shut_down); a second one makes the safe stop skip its wait for the drives to come
//!   to rest (the stops and `DI` are still sent).
//! - Every end of a run (normal or not) goes through [`shut_down`](super::engine::shut_down): a `FAULT` event with the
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

use signal_hook::consts::{SIGHUP, SIGINT, SIGQUIT, SIGTERM};
use signal_hook::iterator::Signals;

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
