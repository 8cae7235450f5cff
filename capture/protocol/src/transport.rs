//! The byte-stream abstraction every driver talks through, and the simulator implements.
//!
//! It lives here, below both the drivers and the simulator, so that the simulator's ports
//! can be [`Transport`]s without the simulator depending on the drivers or the other way
//! round. The implementations for real lines (serial, TCP, Unix sockets, tapped) are in
//! the recorder's drivers; the simulator's in-process line implements it in the simulator.

use std::io::{self, Read, Write};
use std::os::unix::net::UnixStream;
use std::time::Duration;

use crate::clock::{ClockHandle, WallClock};

/// A byte stream to one device (or one shared line) with a bounded read wait.
pub trait Transport: Read + Write + Send {
    /// Bound the wait of the following reads. Zero asks for what is already there; a
    /// transport that cannot wait less than a millisecond (the OS's serial and socket
    /// timeouts) raises it with [`at_least_1ms`].
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()>;

    /// True when a read that reports a timeout has waited the whole timeout last set.
    /// Drivers then end the wait at once instead of measuring the rest on the host clock,
    /// which is what makes them work on the simulator's virtual clock (its reads wait in
    /// virtual time). A transport whose reads return early on their own says `false`.
    fn timeout_is_exact(&self) -> bool {
        true
    }

    /// The clock this line's reads wait on, on which its driver measures deadlines: the
    /// host clock unless the transport says otherwise.
    fn clock(&self) -> ClockHandle {
        WallClock::handle()
    }
}

/// True when `err` is a read timeout (`WouldBlock` from sockets, `TimedOut` from serial ports).
pub fn is_timeout(err: &io::Error) -> bool {
    matches!(
        err.kind(),
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
    )
}

/// `timeout`, raised to at least one millisecond.
pub fn at_least_1ms(timeout: Duration) -> Duration {
    timeout.max(Duration::from_millis(1))
}

impl Transport for UnixStream {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        UnixStream::set_read_timeout(self, Some(at_least_1ms(timeout)))
    }
}

impl Transport for Box<dyn Transport> {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        (**self).set_read_timeout(timeout)
    }
    fn timeout_is_exact(&self) -> bool {
        (**self).timeout_is_exact()
    }
    fn clock(&self) -> ClockHandle {
        (**self).clock()
    }
}
