//! An IMU speaking IRF1 frames plus the text commands `RA`, `RG`, `GO`, `ST`, `ID`, and the
//! calibration registers (`CW`, `CR`, `CS`, `CE`) behind [`CalibrationMemory`].

use std::collections::VecDeque;
use std::time::Duration;

use imurig_protocol::clock::ClockTime;

use super::irf1::{Irf1Decoder, Irf1Event, Irf1Frame, ToReading};
use super::{CalibrationMemory, ImuReading, ImuSource, Instrument, StreamStats};
use crate::drivers::line_io::LineIo;
use crate::drivers::transport::Transport;
use crate::error::{Error, Result};
use crate::protocol::calreg;

/// An IRF1 IMU on its own line.
pub struct Irf1Imu {
    io: LineIo,
    decoder: Irf1Decoder,
    pending: VecDeque<Irf1Frame>,
    timeout: Duration,
    retries: u32,
    streaming: bool,
}

impl Irf1Imu {
    /// A device over `transport`, named `device`, answering commands within `timeout`.
    pub fn new(
        transport: Box<dyn Transport>,
        device: impl Into<String>,
        timeout: Duration,
        retries: u32,
    ) -> Self {
        Self {
            io: LineIo::new(transport, device),
            decoder: Irf1Decoder::new(),
            pending: VecDeque::new(),
            timeout,
            retries,
            streaming: false,
        }
    }

    /// Read once more into the decoder; false on timeout.
    fn pump(&mut self, deadline: ClockTime) -> Result<bool> {
        let mut chunk = [0u8; 1024];
        let n = self.io.read_raw(&mut chunk, deadline)?;
        self.decoder.push(&chunk[..n]);
        Ok(n > 0)
    }

    /// Send `cmd` and wait for its text answer; frames met on the way are kept for
    /// [`next_reading`](ImuSource::next_reading). Returns the answer line.
    fn request(&mut self, cmd: &str, retryable: bool) -> Result<String> {
        let attempts = if retryable { self.retries + 1 } else { 1 };
        for _ in 0..attempts {
            self.io.send(format!("{cmd}\r").as_bytes())?;
            let deadline = self.io.deadline_in(self.timeout);
            loop {
                match self.decoder.next_event() {
                    Some(Irf1Event::Frame(f)) => self.pending.push_back(f),
                    Some(Irf1Event::Text(t)) => {
                        if t == "ERR" {
                            return Err(Error::Protocol {
                                device: self.device().to_string(),
                                message: format!(
                                    "command `{cmd}`: expected OK, device answered `ERR`"
                                ),
                            });
                        }
                        return Ok(t);
                    }
                    None => {
                        if !self.pump(deadline)? && self.io.deadline_passed(deadline) {
                            break;
                        }
                    }
                }
            }
        }
        Err(Error::Timeout {
            device: self.device().to_string(),
            what: format!("`{cmd}` ({attempts} attempt(s))"),
            timeout_ms: self.timeout.as_millis() as u64,
        })
    }

    fn command_ok(&mut self, cmd: &str) -> Result<()> {
        let answer = self.request(cmd, true)?;
        if answer == "OK" {
            Ok(())
        } else {
            Err(Error::Protocol {
                device: self.device().to_string(),
                message: format!("command `{cmd}`: expected OK, got `{answer}`"),
            })
        }
    }

    /// Model and serial (`ID`, only while stopped: a streaming device is stopped first).
    pub fn id(&mut self) -> Result<(String, String)> {
        if self.streaming {
            self.stop()?;
        }
        let answer = self.request("ID", true)?;
        let parsed = answer
            .strip_prefix("ID=")
            .and_then(|rest| rest.split_once(','))
            .map(|(m, s)| (m.trim().to_string(), s.trim().to_string()));
        parsed.ok_or_else(|| Error::Protocol {
            device: self.device().to_string(),
            message: format!("command `ID`: expected `ID=<model>,<serial>`, got `{answer}`"),
        })
    }

    /// The next decoded frame in raw counts, or `None` on timeout.
    pub fn next_frame(&mut self, timeout: Duration) -> Result<Option<Irf1Frame>> {
        if let Some(f) = self.pending.pop_front() {
            return Ok(Some(f));
        }
        let deadline = self.io.deadline_in(timeout);
        loop {
            if let Some(f) = self.decoder.next_frame() {
                return Ok(Some(f));
            }
            if !self.pump(deadline)? && self.io.deadline_passed(deadline) {
                return Ok(None);
            }
        }
    }
}

impl ImuSource for Irf1Imu {
    fn device(&self) -> &str {
        self.io.device()
    }

    fn start(&mut self) -> Result<()> {
        self.decoder.reset_sequence();
        self.command_ok("GO")?;
        self.streaming = true;
        Ok(())
    }

    fn stop(&mut self) -> Result<()> {
        self.command_ok("ST")?;
        self.streaming = false;
        Ok(())
    }

    fn next_reading(&mut self, timeout: Duration) -> Result<Option<ImuReading>> {
        Ok(self.next_frame(timeout)?.map(|f| f.to_reading()))
    }

    fn set_ranges(&mut self, accel_g: Option<u16>, gyro_dps: Option<u16>) -> Result<()> {
        let was_streaming = self.streaming;
        if was_streaming {
            self.stop()?;
        }
        if let Some(g) = accel_g {
            self.command_ok(&format!("RA{g}"))?;
        }
        if let Some(d) = gyro_dps {
            self.command_ok(&format!("RG{d}"))?;
        }
        if was_streaming {
            self.start()?;
        }
        Ok(())
    }

    fn stats(&self) -> StreamStats {
        self.decoder.stats()
    }

    fn identify(&mut self) -> Result<Option<(String, String)>> {
        self.id().map(Some)
    }

    fn calibration_memory(&mut self) -> Option<&mut dyn CalibrationMemory> {
        Some(self)
    }
}

impl Irf1Imu {
    fn stopped(&mut self) -> Result<()> {
        if self.streaming {
            self.stop()?;
        }
        Ok(())
    }
}

impl CalibrationMemory for Irf1Imu {
    fn write_bank(&mut self, instrument: Instrument, range: u16, values: &[f32; 12]) -> Result<()> {
        self.stopped()?;
        for (reg, v) in (0u8..).zip(values) {
            self.command_ok(&calreg::write_command(instrument, range, reg, *v))?;
        }
        Ok(())
    }

    fn read_bank(&mut self, instrument: Instrument, range: u16) -> Result<[f32; 12]> {
        self.stopped()?;
        let mut out = [0f32; 12];
        for (reg, slot) in (0u8..).zip(out.iter_mut()) {
            let cmd = calreg::read_command(instrument, range, reg);
            let answer = self.request(&cmd, true)?;
            let bits = calreg::parse_read_answer(&answer).ok_or_else(|| Error::Protocol {
                device: self.device().to_string(),
                message: format!("command `{cmd}`: expected `CR=<8 hex digits>`, got `{answer}`"),
            })?;
            *slot = f32::from_bits(bits);
        }
        Ok(out)
    }

    fn store(&mut self) -> Result<()> {
        self.stopped()?;
        self.command_ok("CS")
    }

    fn enable(&mut self, on: bool) -> Result<()> {
        self.stopped()?;
        self.command_ok(if on { "CE1" } else { "CE0" })
    }
}
