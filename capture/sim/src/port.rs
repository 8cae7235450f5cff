//! How devices meet byte streams: [`SimPort`], an in-process duplex pipe to one device line of a shared [`SimRig`] that implements
//! `std::io::Read + Write` with timeouts measured on the virtual clock.

use std::io;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

use imurig_protocol::clock::{Clock, ClockHandle, ClockTime};

use super::clock::ClockMode;
pub use super::device::{Device, TimedBytes};
use super::rig::{SimHandle, SimRig};
use crate::{Error, Result};

/// Host side of one device line of a shared simulated rig.
///
/// Reads block until bytes are available or the timeout expires. In fast mode waiting
/// advances the virtual clock (so a recorder waiting for `p` simply makes time pass); in
/// paced mode it sleeps on the wall clock. Timeouts are virtual time in both modes.
#[derive(Debug, Clone)]
pub struct SimPort {
    rig: Arc<Mutex<SimRig>>,
    line: usize,
    timeout: Duration,
    name: String,
    drives_clock: bool,
}

/// Longest wall-clock wait of a passive port whose clock nobody advances.
const PASSIVE_WALL_LIMIT: Duration = Duration::from_secs(5);

/// How far one wait step advances the virtual clock in fast mode, ns.
const WAIT_STEP_NS: u64 = 1_000_000;

fn poisoned<T>(_: T) -> io::Error {
    io::Error::other("simulated rig lock poisoned")
}

impl SimPort {
    pub(crate) fn new(rig: Arc<Mutex<SimRig>>, line: usize, name: String) -> Self {
        Self {
            rig,
            line,
            timeout: Duration::from_secs(1),
            name,
            drives_clock: true,
        }
    }

    /// Whether a fast-mode read that finds no data advances the virtual clock (default
    /// true). With several reader threads in fast mode, let one thread drive the clock and
    /// make the others passive: a passive read waits (on the wall clock, up to 5 s) for
    /// another thread to advance virtual time, and still times out in virtual time.
    pub fn set_drives_clock(&mut self, drives: bool) {
        self.drives_clock = drives;
    }

    /// Line name (`xy`, `z`, `incl_fork`, `incl_base`, or the IMU id).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Read timeout (virtual time).
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// The read timeout.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    fn lock(&self) -> io::Result<MutexGuard<'_, SimRig>> {
        self.rig.lock().map_err(poisoned)
    }

    /// Current virtual time, ns.
    pub fn now_ns(&self) -> io::Result<u64> {
        Ok(self.lock()?.now_ns())
    }

    /// Read what is available, waiting up to the timeout; also returns the virtual time at
    /// which the first returned byte became available (the host receive time).
    /// `Ok((0, _))` means end of file (the device disconnected with EOF).
    pub fn read_timed(&mut self, buf: &mut [u8]) -> io::Result<(usize, u64)> {
        if buf.is_empty() {
            return Ok((0, self.now_ns()?));
        }
        let timeout_ns = u64::try_from(self.timeout.as_nanos()).unwrap_or(u64::MAX);
        let mut rig = self.lock()?;
        let deadline = rig.now_ns().saturating_add(timeout_ns);
        let mut tmp = Vec::with_capacity(buf.len());
        let wall_start = std::time::Instant::now();
        loop {
            if let Some(t) = rig.take_host_bytes(self.line, buf.len(), &mut tmp) {
                buf[..tmp.len()].copy_from_slice(&tmp);
                return Ok((tmp.len(), t));
            }
            if rig.line_at_eof(self.line) {
                return Ok((0, rig.now_ns()));
            }
            let now = rig.now_ns();
            if now >= deadline {
                return Err(io::Error::new(
                    io::ErrorKind::TimedOut,
                    format!("sim line {}: no data within {:?}", self.name, self.timeout),
                ));
            }
            match rig.clock_mode() {
                ClockMode::Fast if !self.drives_clock => {
                    if wall_start.elapsed() > PASSIVE_WALL_LIMIT {
                        return Err(io::Error::new(
                            io::ErrorKind::TimedOut,
                            format!("sim line {}: virtual clock not advancing", self.name),
                        ));
                    }
                    drop(rig);
                    std::thread::sleep(Duration::from_micros(200));
                    rig = self.lock()?;
                }
                ClockMode::Fast => {
                    let next = rig.next_output_time(self.line).unwrap_or(u64::MAX);
                    let step = (now + WAIT_STEP_NS).min(deadline);
                    rig.advance_to(step.min(next.max(now + 1)));
                }
                ClockMode::Paced { .. } => {
                    let target = rig.wall_target_ns().min(deadline);
                    if target > now {
                        rig.advance_to(target);
                    } else {
                        drop(rig);
                        std::thread::sleep(Duration::from_micros(500));
                        rig = self.lock()?;
                    }
                }
            }
        }
    }
}

impl io::Read for SimPort {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.read_timed(buf).map(|(n, _)| n)
    }
}

impl io::Write for SimPort {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let mut rig = self.lock()?;
        if rig.line_at_eof(self.line) {
            return Err(io::Error::new(
                io::ErrorKind::BrokenPipe,
                format!("sim line {} closed", self.name),
            ));
        }
        if let ClockMode::Paced { .. } = rig.clock_mode() {
            let target = rig.wall_target_ns();
            rig.advance_to(target);
        }
        rig.host_write(self.line, buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

// `SimHandle::port` lives here, not in `rig`, so that the rig does not import its ports.
impl SimHandle {
    /// A byte port to the device line `name` (`xy`, `z`, `incl_fork`, `incl_base`, IMU id).
    pub fn port(&self, name: &str) -> Result<SimPort> {
        let rig = self.lock()?;
        let line = rig.line_index(name).ok_or_else(|| Error::UnknownLine {
            name: name.to_string(),
            expected: rig.line_names(),
        })?;
        Ok(SimPort::new(Arc::clone(&self.0), line, name.to_string()))
    }
}

/// The simulator's in-process line: reads wait in virtual time, and the driver on it
/// measures its deadlines on the virtual clock.
impl imurig_protocol::transport::Transport for SimPort {
    /// Zero is a poll of what is ready at the current virtual time (it never advances the
    /// clock: the fast recording's stream reads); other waits are at least 1 ms, as on a
    /// serial port.
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.set_timeout(if timeout.is_zero() {
            timeout
        } else {
            imurig_protocol::transport::at_least_1ms(timeout)
        });
        Ok(())
    }

    fn clock(&self) -> ClockHandle {
        Arc::new(SimHandle(Arc::clone(&self.rig)))
    }
}

/// The rig's virtual clock, for drivers and the recorder's engine (a poisoned lock still
/// reads it: the time is a plain number, and a deadline must still pass; it no longer moves
/// it, since the physics behind it may be half updated).
impl Clock for SimHandle {
    fn now(&self) -> ClockTime {
        ClockTime(
            self.0
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .now_ns(),
        )
    }

    /// In fast mode, advance the virtual clock (and the physics) by `dt` at once; in paced
    /// mode, sleep `dt` on the host and then catch the simulator up with the wall clock.
    fn sleep(&self, dt: Duration) -> io::Result<()> {
        let mode = self.0.lock().map_err(poisoned)?.clock_mode();
        if let ClockMode::Paced { .. } = mode {
            std::thread::sleep(dt);
        }
        let mut rig = self.0.lock().map_err(poisoned)?;
        let target = match mode {
            ClockMode::Fast => rig
                .now_ns()
                .saturating_add(u64::try_from(dt.as_nanos()).unwrap_or(u64::MAX)),
            ClockMode::Paced { .. } => rig.wall_target_ns(),
        };
        rig.advance_to(target);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timed_bytes_release_in_time_order() {
        let mut q = TimedBytes::default();
        q.push(10, b"ab");
        q.push(10, b"c");
        q.push(20, b"de");
        assert_eq!(q.ready_len(5), 0);
        assert_eq!(q.ready_len(15), 3);
        let mut out = Vec::new();
        assert_eq!(q.take_ready(15, 2, &mut out), Some(10));
        assert_eq!(out, b"ab");
        out.clear();
        assert_eq!(q.take_ready(25, 10, &mut out), Some(10));
        assert_eq!(out, b"cde");
        assert!(q.is_empty());
    }

    #[test]
    fn the_fast_virtual_clock_moves_by_exactly_the_sleep() {
        let sim = SimHandle::new(crate::SimRigConfig::default(), 1).unwrap();
        let wall = std::time::Instant::now();
        sim.sleep(Duration::from_secs(3)).unwrap();
        assert_eq!(sim.now(), ClockTime(3_000_000_000));
        sim.sleep(Duration::from_millis(7)).unwrap();
        assert_eq!(sim.now(), ClockTime(3_007_000_000));
        // Fast: no host sleep behind it.
        assert!(wall.elapsed() < Duration::from_secs(3));
    }
}
