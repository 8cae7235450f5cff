//! One IMU source, read either inline by the recorder's loop (the fast simulator: reads
//! return at once, log time = the loop's virtual time) or by its own reader thread (real
//! ports: the thread blocks on the device and stamps each sample with the session clock the
//! moment it arrives, so slow drive round trips on the main loop do not delay the stamps).
//! Both hand the loop `(log time, reading)` pairs; commands (start, stop, ranges) go through
//! [`ImuReader::with_source`] in both cases.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use imurig_protocol::clock::ClockHandle;

use crate::drivers::imu::{ImuReading, ImuSource, StreamStats};
use crate::error::{Error, Result};

enum Msg {
    Reading(u64, ImuReading),
    Failed(Error),
}

struct Threaded {
    shared: Arc<Mutex<Box<dyn ImuSource>>>,
    rx: Receiver<Msg>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

enum Slot {
    Inline(Box<dyn ImuSource>),
    Threaded(Threaded),
}

/// An IMU source with its reading strategy.
pub struct ImuReader {
    id: String,
    slot: Slot,
}

fn poisoned(id: &str) -> Error {
    Error::LockPoisoned {
        what: format!("imu {id}: reader"),
    }
}

impl ImuReader {
    /// Read inline, from the recorder's loop.
    pub fn inline(id: &str, source: Box<dyn ImuSource>) -> Self {
        Self {
            id: id.to_string(),
            slot: Slot::Inline(source),
        }
    }

    /// Read on a thread of its own, stamping with `clock`.
    pub fn threaded(id: &str, source: Box<dyn ImuSource>, clock: ClockHandle) -> Result<Self> {
        let shared = Arc::new(Mutex::new(source));
        let stop = Arc::new(AtomicBool::new(false));
        let (tx, rx) = channel();
        let (s2, stop2) = (Arc::clone(&shared), Arc::clone(&stop));
        let handle = std::thread::Builder::new()
            .name(format!("imu-{id}"))
            .spawn(move || {
                while !stop2.load(Ordering::Relaxed) {
                    let got = match s2.lock() {
                        Ok(mut src) => src.next_reading(Duration::from_millis(20)),
                        Err(_) => return,
                    };
                    match got {
                        Ok(Some(r)) => {
                            let t = clock.now().as_ns();
                            if tx.send(Msg::Reading(t, r)).is_err() {
                                return;
                            }
                        }
                        // Let a command from the loop take the lock.
                        Ok(None) => std::thread::sleep(Duration::from_millis(1)),
                        Err(e) => {
                            let _ = tx.send(Msg::Failed(e));
                            return;
                        }
                    }
                }
            })
            .map_err(|e| Error::Io {
                context: format!("starting the reader thread of imu {id}"),
                source: e,
            })?;
        Ok(Self {
            id: id.to_string(),
            slot: Slot::Threaded(Threaded {
                shared,
                rx,
                stop,
                handle: Some(handle),
            }),
        })
    }

    /// Run `f` on the source (commands: start, stop, ranges, identify).
    pub fn with_source<T>(&mut self, f: impl FnOnce(&mut dyn ImuSource) -> Result<T>) -> Result<T> {
        match &mut self.slot {
            Slot::Inline(s) => f(s.as_mut()),
            Slot::Threaded(t) => {
                let mut g = t.shared.lock().map_err(|_| poisoned(&self.id))?;
                f(g.as_mut())
            }
        }
    }

    /// Loss counters.
    pub fn stats(&mut self) -> StreamStats {
        self.with_source(|s| Ok(s.stats())).unwrap_or_default()
    }

    /// Everything read since the last call, with log times (`now_ns` for inline reads).
    pub fn drain(
        &mut self,
        now_ns: u64,
        poll_timeout: Duration,
        out: &mut Vec<(u64, ImuReading)>,
    ) -> Result<()> {
        match &mut self.slot {
            Slot::Inline(s) => {
                // Bounded: a stream cannot starve the loop.
                for _ in 0..10_000 {
                    match s.next_reading(poll_timeout)? {
                        Some(r) => out.push((now_ns, r)),
                        None => break,
                    }
                }
                Ok(())
            }
            Slot::Threaded(t) => loop {
                match t.rx.try_recv() {
                    Ok(Msg::Reading(ts, r)) => out.push((ts, r)),
                    Ok(Msg::Failed(e)) => return Err(e),
                    Err(TryRecvError::Empty) => return Ok(()),
                    Err(TryRecvError::Disconnected) => {
                        return Err(Error::ReaderEnded {
                            imu: self.id.clone(),
                        });
                    }
                }
            },
        }
    }
}

impl Drop for ImuReader {
    fn drop(&mut self) {
        if let Slot::Threaded(t) = &mut self.slot {
            t.stop.store(true, Ordering::Relaxed);
            if let Some(h) = t.handle.take() {
                let _ = h.join();
            }
        }
    }
}
