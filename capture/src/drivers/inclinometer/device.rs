//! The inclinometer device: single reads, streaming, zeroing.
//!
//! Every line that is not a reading (by the strict parser), not `OK` and not empty is
//! rejected and counted ([`Inclinometer::rejected_lines`]); the last one is kept, escaped,
//! for the messages ([`Inclinometer::last_rejected`]). A damaged line is never a reading.

use std::time::Duration;

use super::InclinometerReading;
use super::parser::LineParser;
use crate::drivers::line_io::{LineIo, escape};
use crate::drivers::transport::Transport;
use crate::error::{Error, Result};

/// A two-axis inclinometer on its own line.
pub struct Inclinometer {
    io: LineIo,
    parser: Box<dyn LineParser>,
    timeout: Duration,
    retries: u32,
    unparsed_lines: u64,
    last_rejected: Option<String>,
    implausible: u64,
    counts_changed: bool,
}

impl Inclinometer {
    /// A device over `transport`, named `device` in errors, answering within `timeout`.
    pub fn new(
        transport: Box<dyn Transport>,
        device: impl Into<String>,
        parser: Box<dyn LineParser>,
        timeout: Duration,
        retries: u32,
    ) -> Self {
        Self {
            io: LineIo::new(transport, device),
            parser,
            timeout,
            retries,
            unparsed_lines: 0,
            last_rejected: None,
            implausible: 0,
            counts_changed: false,
        }
    }

    /// The device name.
    pub fn device(&self) -> &str {
        self.io.device()
    }

    /// Lines that were neither a reading nor an expected answer: damaged readings, junk
    /// (the same count as [`Self::rejected_lines`]).
    pub fn unparsed_lines(&self) -> u64 {
        self.unparsed_lines
    }

    /// Lines rejected as not matching the device format exactly.
    pub fn rejected_lines(&self) -> u64 {
        self.unparsed_lines
    }

    /// Count `n` readings that parsed but that the consumer rejected as implausible (the
    /// recorder's check against the encoders, `record::positioning`).
    pub fn note_implausible(&mut self, n: u64) {
        if n > 0 {
            self.implausible += n;
            self.counts_changed = true;
        }
    }

    /// Readings rejected as implausible by the consumer ([`Self::note_implausible`]).
    pub fn implausible_readings(&self) -> u64 {
        self.implausible
    }

    /// True once after any rejection count changed (for reporting only on change).
    pub fn take_counts_changed(&mut self) -> bool {
        std::mem::take(&mut self.counts_changed)
    }

    /// The last rejected line, control bytes escaped.
    pub fn last_rejected(&self) -> Option<&str> {
        self.last_rejected.as_deref()
    }

    fn timeout_err(&self, what: &str, attempts: u32) -> Error {
        Error::Timeout {
            device: self.device().to_string(),
            what: format!("{what} ({attempts} attempt(s))"),
            timeout_ms: self.timeout.as_millis() as u64,
        }
    }

    /// Stop streaming (`S0`) and discard lines still in flight.
    pub fn stop_streaming(&mut self) -> Result<()> {
        self.io.send(b"S0\r")?;
        self.io.drain(
            Duration::from_millis(30),
            self.timeout.max(Duration::from_millis(100)),
        )
    }

    /// Start streaming at `hz` (`S<hz>`; `0` stops).
    pub fn start_streaming(&mut self, hz: u32) -> Result<()> {
        if hz == 0 {
            return self.stop_streaming();
        }
        self.io.send(format!("S{hz}\r").as_bytes())
    }

    /// The next reading from the stream (or answer to `R`); `None` when none arrived
    /// within `timeout`. Lines that are not readings are skipped and counted; `ERR` is an
    /// error.
    pub fn next_reading(&mut self, timeout: Duration) -> Result<Option<InclinometerReading>> {
        let deadline = self.io.deadline_in(timeout);
        while let Some(line) = self.io.read_line(deadline)? {
            if let Some(r) = self.parser.parse(&line) {
                return Ok(Some(r));
            }
            let t = line.trim_matches(' ');
            if t == "ERR" {
                return Err(Error::Protocol {
                    device: self.device().to_string(),
                    message: "expected a reading, device answered `ERR`".to_string(),
                });
            }
            // `OK` answers `S<hz>` on some devices (the simulator): not a reading, not junk.
            if !t.is_empty() && t != "OK" {
                self.unparsed_lines += 1;
                self.counts_changed = true;
                let shown = escape(&line);
                tracing::debug!(
                    device = self.device(),
                    line = shown.as_str(),
                    "rejected inclinometer line"
                );
                self.last_rejected = Some(shown);
            }
        }
        Ok(None)
    }

    /// One reading on request (`R`), with bounded retries on timeout. Use while not
    /// streaming (a streamed line could otherwise answer first, which is harmless: it is
    /// just as fresh).
    pub fn read_once(&mut self) -> Result<InclinometerReading> {
        let attempts = self.retries + 1;
        for _ in 0..attempts {
            self.io.send(b"R\r")?;
            if let Some(r) = self.next_reading(self.timeout)? {
                return Ok(r);
            }
        }
        Err(self.timeout_err("`R` (single read)", attempts))
    }

    /// Average `n` single reads (validity: every read of that axis valid).
    pub fn read_mean(&mut self, n: usize) -> Result<InclinometerReading> {
        let n = n.max(1);
        let mut sx = 0.0;
        let mut sy = 0.0;
        let mut st = 0.0;
        let mut nt = 0;
        let mut xv = true;
        let mut yv = true;
        let mut last = String::new();
        for _ in 0..n {
            let r = self.read_once()?;
            xv &= r.x_valid;
            yv &= r.y_valid;
            sx += r.angle_x_rad;
            sy += r.angle_y_rad;
            if let Some(t) = r.temperature_c {
                st += t;
                nt += 1;
            }
            last = r.raw_line;
        }
        Ok(InclinometerReading {
            angle_x_rad: if xv { sx / n as f64 } else { f64::NAN },
            angle_y_rad: if yv { sy / n as f64 } else { f64::NAN },
            x_valid: xv,
            y_valid: yv,
            temperature_c: (nt > 0).then(|| st / f64::from(nt)),
            raw_line: last,
        })
    }

    /// Zero the device at its current angles (`Z`, answered `OK`). Re-sent after a lost
    /// or damaged `OK` (zeroing again at the same angles is the same zero), at most
    /// `retries` times, the line drained in between.
    pub fn zero(&mut self) -> Result<()> {
        let attempts = self.retries + 1;
        for attempt in 0..attempts {
            if attempt > 0 {
                self.io.drain(
                    Duration::from_millis(30),
                    self.timeout.max(Duration::from_millis(100)),
                )?;
            }
            self.io.send(b"Z\r")?;
            let deadline = self.io.deadline_in(self.timeout);
            while let Some(line) = self.io.read_line(deadline)? {
                match line.trim() {
                    "OK" => return Ok(()),
                    "ERR" => {
                        return Err(Error::Protocol {
                            device: self.device().to_string(),
                            message: "command `Z`: expected OK, device answered `ERR`".to_string(),
                        });
                    }
                    _ => {}
                }
            }
        }
        Err(self.timeout_err("`Z` (zero)", attempts))
    }
}
