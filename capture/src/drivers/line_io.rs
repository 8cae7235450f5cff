//! Line-oriented I/O over a [`Transport`], shared by the text-protocol drivers.
//!
//! Devices answer in lines ending `\r\n` (Faulhaber, inclinometer, CSV IMUs); a line is split
//! on `\n` and a trailing `\r` removed. Reads wait at most until a caller-given deadline,
//! so every driver call is bounded in time. Deadlines are points on the line's own clock
//! ([`Transport::clock`], kept by [`LineIo`]: [`LineIo::now`], [`LineIo::deadline_in`]),
//! never the host clock directly. Bytes that never form a line are bounded too:
//! a "line" longer than [`MAX_LINE`] is a protocol error (a wrong baud rate looks like this).
//!
//! Noisy lines: [`LineIo::discard_partial`] drops an unfinished line (the tail of an answer
//! whose line end was lost would otherwise be glued to the front of the next answer), and
//! [`escape`] makes a received line safe to print in an error or FAULT message (control
//! bytes as `\r`, `\n`, `\t`, `\xNN`).

use std::io::{Read, Write};
use std::time::Duration;

use imurig_protocol::clock::{ClockHandle, ClockTime};

use super::transport::{Transport, is_timeout};
use crate::error::{Error, Result};

/// Longest accepted line, bytes.
pub const MAX_LINE: usize = 4096;

/// `text` with control characters escaped (`\r`, `\n`, `\t`, `\\`, `\xNN`; a byte that
/// was not UTF-8, received as U+FFFD, as `\u{fffd}`), for error messages.
pub fn escape(text: &str) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\r' => out.push_str("\\r"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\\' => out.push_str("\\\\"),
            c if c.is_ascii_control() => {
                let _ = write!(out, "\\x{:02x}", u32::from(c));
            }
            c if c.is_ascii() => out.push(c),
            c => {
                let _ = write!(out, "\\u{{{:x}}}", u32::from(c));
            }
        }
    }
    out
}

/// A transport plus a receive buffer, splitting input into lines.
pub struct LineIo {
    transport: Box<dyn Transport>,
    buf: Vec<u8>,
    device: String,
    /// The clock deadlines are measured on (the transport's).
    clock: ClockHandle,
    /// The deadline a timed-out read has already waited for.
    expired: Option<ClockTime>,
}

impl LineIo {
    /// Wrap `transport`; `device` names the device in errors.
    pub fn new(transport: Box<dyn Transport>, device: impl Into<String>) -> Self {
        Self {
            clock: transport.clock(),
            transport,
            buf: Vec::new(),
            device: device.into(),
            expired: None,
        }
    }

    /// The device name used in errors.
    pub fn device(&self) -> &str {
        &self.device
    }

    /// Now, on the line's clock.
    pub fn now(&self) -> ClockTime {
        self.clock.now()
    }

    /// The deadline `timeout` from now, on the line's clock.
    pub fn deadline_in(&self, timeout: Duration) -> ClockTime {
        self.now() + timeout
    }

    /// Send `bytes` completely.
    pub fn send(&mut self, bytes: &[u8]) -> Result<()> {
        let ctx = |e| Error::Io {
            context: format!("writing to {}", self.device),
            source: e,
        };
        self.transport.write_all(bytes).map_err(ctx)?;
        self.transport.flush().map_err(|e| Error::Io {
            context: format!("flushing {}", self.device),
            source: e,
        })
    }

    /// The complete lines already received (without waiting), in order.
    pub fn buffered_lines(&mut self) -> Vec<String> {
        std::iter::from_fn(|| self.take_line()).collect()
    }

    /// The unfinished line at the end of the buffer, if any (bytes that arrived without
    /// their line end: a reply whose `\n` was lost).
    pub fn partial(&self) -> Option<String> {
        let start = self
            .buf
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        (start < self.buf.len()).then(|| String::from_utf8_lossy(&self.buf[start..]).into_owned())
    }

    /// Drop an unfinished line at the end of the buffer; returns how many bytes went.
    pub fn discard_partial(&mut self) -> usize {
        let keep = self
            .buf
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |p| p + 1);
        let n = self.buf.len() - keep;
        self.buf.truncate(keep);
        n
    }

    /// Take one complete line from the buffer, if there is one.
    fn take_line(&mut self) -> Option<String> {
        let pos = self.buf.iter().position(|&b| b == b'\n')?;
        let mut line: Vec<u8> = self.buf.drain(..=pos).collect();
        line.pop();
        if line.last() == Some(&b'\r') {
            line.pop();
        }
        Some(String::from_utf8_lossy(&line).into_owned())
    }

    /// Read more bytes into the buffer, waiting at most until `deadline`.
    /// Returns the number of bytes read (0 on timeout). After a timeout of a transport with
    /// exact timeouts, the deadline counts as reached (see
    /// [`Transport::timeout_is_exact`]).
    fn fill(&mut self, deadline: ClockTime) -> Result<usize> {
        let now = self.now();
        if now > deadline || self.expired == Some(deadline) {
            return Ok(0);
        }
        // Zero at the deadline itself: one read of what is already there (a zero-timeout
        // poll), on hardware as on the simulator.
        let wait = deadline - now;
        let io_err = |e| Error::Io {
            context: format!("reading from {}", self.device),
            source: e,
        };
        self.transport.set_read_timeout(wait).map_err(io_err)?;
        let mut chunk = [0u8; 512];
        loop {
            match self.transport.read(&mut chunk) {
                Ok(0) => {
                    return Err(Error::Io {
                        context: format!("reading from {}", self.device),
                        source: std::io::Error::new(
                            std::io::ErrorKind::UnexpectedEof,
                            "device closed the connection",
                        ),
                    });
                }
                Ok(n) => {
                    self.buf.extend_from_slice(&chunk[..n]);
                    return Ok(n);
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) if is_timeout(&e) => {
                    if self.transport.timeout_is_exact() {
                        self.expired = Some(deadline);
                    }
                    return Ok(0);
                }
                Err(e) => {
                    return Err(Error::Io {
                        context: format!("reading from {}", self.device),
                        source: e,
                    });
                }
            }
        }
    }

    /// The next line, or `None` if none completed before `deadline`.
    pub fn read_line(&mut self, deadline: ClockTime) -> Result<Option<String>> {
        loop {
            if let Some(line) = self.take_line() {
                return Ok(Some(line));
            }
            if self.buf.len() > MAX_LINE {
                let len = self.buf.len();
                self.buf.clear();
                return Err(Error::Protocol {
                    device: self.device.clone(),
                    message: format!(
                        "expected lines ending in CR LF, got {len} bytes without a line end (wrong baud rate?)"
                    ),
                });
            }
            if self.deadline_passed(deadline) {
                return Ok(None);
            }
            self.fill(deadline)?;
        }
    }

    /// Discard buffered input and whatever arrives until the line has been quiet for `quiet`
    /// (bounded by `max`). Used after a timeout so a late answer is not taken for the next.
    pub fn drain(&mut self, quiet: Duration, max: Duration) -> Result<()> {
        self.buf.clear();
        let end = self.deadline_in(max);
        loop {
            let now = self.now();
            if now >= end {
                break;
            }
            let n = self.fill((now + quiet).min(end))?;
            self.buf.clear();
            if n == 0 {
                break;
            }
        }
        Ok(())
    }

    /// True when `deadline` has passed on the line's clock, or a read already waited for it
    /// (at the deadline itself one read of what is already there is still made).
    pub fn deadline_passed(&self, deadline: ClockTime) -> bool {
        self.now() > deadline || self.expired == Some(deadline)
    }

    /// Read raw bytes (for binary protocols): up to `out.len()`, waiting at most until
    /// `deadline`; buffered bytes are returned first. Returns 0 on timeout.
    pub fn read_raw(&mut self, out: &mut [u8], deadline: ClockTime) -> Result<usize> {
        if self.buf.is_empty() {
            self.fill(deadline)?;
        }
        let n = self.buf.len().min(out.len());
        out[..n].copy_from_slice(&self.buf[..n]);
        self.buf.drain(..n);
        Ok(n)
    }
}

#[cfg(test)]
mod tests {
    use super::escape;

    #[test]
    fn escape_shows_control_bytes() {
        assert_eq!(escape("0\r0"), "0\\r0");
        assert_eq!(escape("a\0b\x1b\n\t\\"), "a\\x00b\\x1b\\n\\t\\\\");
        assert_eq!(escape("12\u{fffd}"), "12\\u{fffd}");
        assert_eq!(escape("X=+01.23"), "X=+01.23");
    }
}
