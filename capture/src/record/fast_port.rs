//! A non-blocking view of a simulated device line for the fast single-threaded loop.
//!
//! In fast mode the recorder owns the virtual clock: it advances it in small ticks and then
//! reads whatever every stream produced. A plain [`SimPort`] read that finds no data advances
//! the clock itself, which would let a stream poll move time on. [`FastPort`] returns at once
//! with a timeout instead (the bytes stamped with the time the loop reads them), unless the
//! shared `blocking` flag is set: then it reads like a [`SimPort`] (used while a driver sends
//! a command and waits for its answer, e.g. an IMU range change).

use std::io::{self, Read, Write};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::drivers::Transport;
use crate::error::{Error, Result};
use crate::sim::{SimHandle, SimPort};

/// A simulated line whose reads never advance the virtual clock (unless `blocking` is set).
pub struct FastPort {
    port: SimPort,
    sim: SimHandle,
    line: usize,
    blocking: Arc<AtomicBool>,
    scratch: Vec<u8>,
}

impl FastPort {
    /// The line `name` of `sim`; `blocking` switches all fast ports to clock-driving reads.
    pub fn open(sim: &SimHandle, name: &str, blocking: Arc<AtomicBool>) -> Result<Self> {
        let port = sim.port(name)?;
        let line = sim
            .lock()?
            .line_index(name)
            .ok_or_else(|| Error::Invalid(format!("no simulated line {name:?}")))?;
        Ok(Self {
            port,
            sim: sim.clone(),
            line,
            blocking,
            scratch: Vec::with_capacity(4096),
        })
    }
}

impl Read for FastPort {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.blocking.load(Ordering::Relaxed) {
            return self.port.read(buf);
        }
        let mut rig = self
            .sim
            .lock()
            .map_err(|e| io::Error::other(e.to_string()))?;
        self.scratch.clear();
        if rig
            .take_host_bytes(self.line, buf.len(), &mut self.scratch)
            .is_some()
        {
            let n = self.scratch.len();
            buf[..n].copy_from_slice(&self.scratch);
            return Ok(n);
        }
        if rig.line_at_eof(self.line) {
            return Ok(0);
        }
        Err(io::Error::new(io::ErrorKind::TimedOut, "no data yet"))
    }
}

impl Write for FastPort {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.port.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.port.flush()
    }
}

impl Transport for FastPort {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.port.set_timeout(timeout.max(Duration::from_millis(1)));
        Ok(())
    }
}

/// Sets the shared blocking flag for the lifetime of the guard.
pub struct BlockingGuard(Arc<AtomicBool>);

impl BlockingGuard {
    /// Switch the fast ports to blocking reads until the guard drops.
    pub fn new(flag: &Arc<AtomicBool>) -> Self {
        flag.store(true, Ordering::Relaxed);
        Self(Arc::clone(flag))
    }
}

impl Drop for BlockingGuard {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Relaxed);
    }
}
