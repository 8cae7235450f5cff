//! A text-line IMU stream (serial or TCP).

use std::time::Duration;

use super::text::{Column, TextFormat};
use super::{ImuReading, ImuSource, SequenceTracker, StreamStats};
use crate::drivers::line_io::LineIo;
use crate::drivers::transport::Transport;
use crate::error::{Error, Result};

/// A device printing one sample per line. It needs no commands: `start`/`stop` only
/// reset the counters' sequence tracking, and ranges cannot be changed remotely.
pub struct TextImu {
    io: LineIo,
    format: TextFormat,
    stats: StreamStats,
    line_counter: u32,
    sequence: SequenceTracker,
}

impl TextImu {
    /// A stream over `transport`, named `device`, read with `format`.
    pub fn new(
        transport: Box<dyn Transport>,
        device: impl Into<String>,
        format: TextFormat,
    ) -> Self {
        Self {
            io: LineIo::new(transport, device),
            format,
            stats: StreamStats::default(),
            line_counter: 0,
            sequence: SequenceTracker::default(),
        }
    }
}

impl ImuSource for TextImu {
    fn device(&self) -> &str {
        self.io.device()
    }

    fn start(&mut self) -> Result<()> {
        self.sequence.reset();
        Ok(())
    }

    fn stop(&mut self) -> Result<()> {
        Ok(())
    }

    fn next_reading(&mut self, timeout: Duration) -> Result<Option<ImuReading>> {
        let deadline = self.io.deadline_in(timeout);
        while let Some(line) = self.io.read_line(deadline)? {
            if line.trim().is_empty() {
                continue;
            }
            match super::text::parse_line(&self.format, &line, self.line_counter) {
                Ok(r) => {
                    self.line_counter = self.line_counter.wrapping_add(1);
                    if self.format.columns.contains(&Column::Sequence) {
                        self.sequence.track(r.sequence, &mut self.stats);
                    }
                    self.stats.samples += 1;
                    return Ok(Some(r));
                }
                Err(why) => {
                    self.stats.bad_frames += 1;
                    tracing::debug!(device = self.device(), line, %why, "skipped text IMU line");
                }
            }
        }
        Ok(None)
    }

    fn set_ranges(&mut self, accel_g: Option<u16>, gyro_dps: Option<u16>) -> Result<()> {
        if accel_g.is_none() && gyro_dps.is_none() {
            return Ok(());
        }
        Err(Error::FixedRanges {
            device: self.device().to_string(),
            accel_g,
            gyro_dps,
        })
    }

    fn stats(&self) -> StreamStats {
        self.stats
    }
}
