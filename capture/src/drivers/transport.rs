//! Byte transports: the one thing every driver talks through.
//!
//! The trait lives in [`imurig_protocol::transport`] (below both the drivers and the
//! simulator) and is re-exported here. A [`Transport`] is anything that is `Read + Write + Send` and can bound how long a read
//! waits. Implementations:
//! - [`SerialTransport`]: a serial port (or a pseudo-terminal opened as one) through the
//!   `serialport` crate (built without libudev: no USB enumeration, paths only);
//! - [`TcpTransport`]: a `std::net::TcpStream` (`tcp://host:port` in the rig file);
//! - `UnixStream`: handy for tests and in-process peers (implemented in the protocol crate);
//! - the simulator's in-process line (`SimPort`, virtual-time waits) implements the trait
//!   on the simulator side;
//! - [`BoxedTransport`]: any boxed `Read + Write + Send` whose reads already return on their
//!   own (a simulator pipe with its own timeout, a plain file on a pty);
//! - [`TappedTransport`]: wraps another transport and copies every byte sent and received to
//!   a callback (the recorder's `SerialTraffic` log).
//!
//! Read timeouts: a read that times out returns `Err` with kind `WouldBlock` or `TimedOut`
//! (sockets and serial ports differ); [`is_timeout`] recognises both. Drivers never rely on
//! a read returning a whole message: they buffer and split themselves.

use std::io::{self, Read, Write};
use std::net::TcpStream;

use std::sync::Arc;
use std::time::Duration;

use crate::error::{Error, Result};
use imurig_protocol::clock::ClockHandle;
pub use imurig_protocol::transport::{Transport, at_least_1ms, is_timeout};

/// A serial port (RS-232 adapter, or a pseudo-terminal opened as a serial port).
pub struct SerialTransport {
    port: Box<dyn serialport::SerialPort>,
}

impl SerialTransport {
    /// Open `path` at `baud`, 8N1, no flow control.
    pub fn open(path: &str, baud: u32) -> Result<Self> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(100))
            .open()
            .map_err(|e| Error::Io {
                context: format!("opening serial port {path} at {baud} baud"),
                source: io::Error::other(e.to_string()),
            })?;
        Ok(Self { port })
    }
}

impl Read for SerialTransport {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.port.read(buf)
    }
}

impl Write for SerialTransport {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.port.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.port.flush()
    }
}

impl Transport for SerialTransport {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.port
            .set_timeout(at_least_1ms(timeout))
            .map_err(|e| io::Error::other(e.to_string()))
    }
}

/// A TCP connection (`tcp://host:port`), e.g. a phone app or a serial-to-Ethernet bridge.
pub struct TcpTransport {
    stream: TcpStream,
}

impl TcpTransport {
    /// Connect to `addr` (`host:port`), waiting at most `connect_timeout`.
    pub fn connect(addr: &str, connect_timeout: Duration) -> Result<Self> {
        use std::net::ToSocketAddrs;
        let io_err = |e: io::Error| Error::Io {
            context: format!("connecting to tcp://{addr}"),
            source: e,
        };
        let mut last = io::Error::new(io::ErrorKind::NotFound, "address resolved to nothing");
        for sock in addr.to_socket_addrs().map_err(io_err)? {
            match TcpStream::connect_timeout(&sock, at_least_1ms(connect_timeout)) {
                Ok(stream) => {
                    stream.set_nodelay(true).map_err(io_err)?;
                    return Ok(Self { stream });
                }
                Err(e) => last = e,
            }
        }
        Err(io_err(last))
    }

    /// Wrap an already connected stream.
    pub fn from_stream(stream: TcpStream) -> Self {
        Self { stream }
    }
}

impl Read for TcpTransport {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.stream.read(buf)
    }
}

impl Write for TcpTransport {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.stream.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.stream.flush()
    }
}

impl Transport for TcpTransport {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.stream.set_read_timeout(Some(at_least_1ms(timeout)))
    }
}

/// Something that reads and writes bytes and can be sent to another thread.
pub trait ReadWrite: Read + Write + Send {}
impl<T: Read + Write + Send> ReadWrite for T {}

/// Callback that applies a read timeout to a [`BoxedTransport`]'s inner stream.
pub type TimeoutSetter = Box<dyn FnMut(Duration) -> io::Result<()> + Send>;

/// Any boxed `Read + Write + Send`. Its reads must return by themselves (with data or a
/// timeout error); an optional setter forwards [`Transport::set_read_timeout`].
pub struct BoxedTransport {
    inner: Box<dyn ReadWrite>,
    set_timeout: Option<TimeoutSetter>,
}

impl BoxedTransport {
    /// Wrap `inner`; read timeouts are left to the stream itself.
    pub fn new(inner: Box<dyn ReadWrite>) -> Self {
        Self {
            inner,
            set_timeout: None,
        }
    }

    /// Wrap `inner` and forward read timeouts to `set_timeout`.
    pub fn with_timeout_setter(inner: Box<dyn ReadWrite>, set_timeout: TimeoutSetter) -> Self {
        Self {
            inner,
            set_timeout: Some(set_timeout),
        }
    }
}

impl Read for BoxedTransport {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.inner.read(buf)
    }
}

impl Write for BoxedTransport {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.inner.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl Transport for BoxedTransport {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        match &mut self.set_timeout {
            Some(f) => f(at_least_1ms(timeout)),
            None => Ok(()),
        }
    }
    fn timeout_is_exact(&self) -> bool {
        self.set_timeout.is_some()
    }
}

/// Which way bytes went, seen from the host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Host to device.
    Tx,
    /// Device to host.
    Rx,
}

/// Receives every byte chunk a [`TappedTransport`] sends or receives: device name,
/// direction, bytes.
pub type TapFn = Arc<dyn Fn(&str, Direction, &[u8]) + Send + Sync>;

/// A transport that copies all traffic to a [`TapFn`].
pub struct TappedTransport {
    inner: Box<dyn Transport>,
    device: String,
    tap: TapFn,
}

impl TappedTransport {
    /// Tap `inner`, reporting chunks under the name `device`.
    pub fn new(inner: Box<dyn Transport>, device: impl Into<String>, tap: TapFn) -> Self {
        Self {
            inner,
            device: device.into(),
            tap,
        }
    }
}

impl Read for TappedTransport {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n > 0 {
            (self.tap)(&self.device, Direction::Rx, &buf[..n]);
        }
        Ok(n)
    }
}

impl Write for TappedTransport {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        if n > 0 {
            (self.tap)(&self.device, Direction::Tx, &buf[..n]);
        }
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

impl Transport for TappedTransport {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.inner.set_read_timeout(timeout)
    }
    fn timeout_is_exact(&self) -> bool {
        self.inner.timeout_is_exact()
    }
    fn clock(&self) -> ClockHandle {
        self.inner.clock()
    }
}
