//! IMU sample sources: the framed binary "IRF1" stream and generic delimited text.
//!
//! Both produce [`ImuReading`] in SI units with the *nominal* device conversion (no
//! calibration is applied here; the recorder stores what the device reports, converted
//! exactly as its datasheet says). The recorder turns readings into `sensor_msgs/Imu`.
//!
//! - [`irf1`]: the binary frames of `docs/PROTOCOLS.md` (46 bytes, sync `A5 5A`,
//!   CRC-16/CCITT-FALSE). [`Irf1Decoder`] is a streaming decoder that resynchronises on the
//!   sync bytes after garbage or a bad checksum, and counts bad frames, skipped bytes and
//!   sequence gaps. [`Irf1Imu`] adds the text commands `RA`, `RG`, `GO`, `ST`, `ID`.
//! - [`text`]: one sample per line with a column map (`t,ax,ay,az,gx,gy,gz`, `_` skips) and
//!   unit scales, for phones and microcontrollers printing CSV over serial or TCP.
//!
//! Both implement [`ImuSource`], so the recorder reads any IMU the same way. A device that
//! can store a calibration also offers [`CalibrationMemory`] (the IRF1 IMU does).

pub mod irf1;
mod irf1_device;
pub mod text;
mod text_device;

use std::time::Duration;

pub use irf1::{Irf1Decoder, Irf1Event, Irf1Frame, ToReading};
pub use irf1_device::Irf1Imu;
pub use text::{AccelUnit, Column, GyroUnit, MagUnit, TextFormat, TimeUnit};
pub use text_device::TextImu;

use crate::error::Result;
pub use crate::protocol::calreg::Instrument;

/// Standard gravity used by the nominal conversion (not local g).
pub use imurig_schemas::units::STANDARD_GRAVITY_MPS2;

/// One IMU sample in SI units (nominal device conversion).
#[derive(Debug, Clone, PartialEq)]
pub struct ImuReading {
    /// Device clock, ns, when the device sends one.
    pub device_time_ns: Option<u64>,
    /// Device sequence number (or a line counter for text streams).
    pub sequence: u32,
    /// Specific force, m/s^2.
    pub accel_mps2: [f64; 3],
    /// Angular rate, rad/s.
    pub gyro_radps: [f64; 3],
    /// Magnetic field, tesla, when present.
    pub mag_t: Option<[f64; 3]>,
    /// Temperature, deg C, when present.
    pub temperature_c: Option<f64>,
    /// Accelerometer full-scale range in force, g (0 when unknown).
    pub accel_range_g: u16,
    /// Gyroscope full-scale range in force, deg/s (0 when unknown).
    pub gyro_range_dps: u16,
    /// The accelerometer clipped on some axis.
    pub accel_saturated: bool,
    /// The gyroscope clipped on some axis.
    pub gyro_saturated: bool,
}

/// Counters of what a stream lost or could not read.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Samples delivered.
    pub samples: u64,
    /// Frames or lines rejected (bad checksum, unparsable line).
    pub bad_frames: u64,
    /// Bytes skipped while searching for a frame start.
    pub skipped_bytes: u64,
    /// Number of sequence discontinuities.
    pub sequence_gaps: u64,
    /// Samples missing according to the sequence numbers.
    pub missing_samples: u64,
}

/// Sequence-number bookkeeping shared by the IMU sources: counts discontinuities and the
/// samples they imply are missing into [`StreamStats`].
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct SequenceTracker {
    last: Option<u32>,
}

impl SequenceTracker {
    /// Forget the history (after a stop/start the device may restart counting).
    pub(crate) fn reset(&mut self) {
        self.last = None;
    }

    /// Account for sample `seq`.
    pub(crate) fn track(&mut self, seq: u32, stats: &mut StreamStats) {
        if let Some(last) = self.last {
            let expected = last.wrapping_add(1);
            if seq != expected {
                stats.sequence_gaps += 1;
                let missing = seq.wrapping_sub(expected);
                // A jump "backwards" (device restart) is a gap but not a count of losses.
                if missing < u32::MAX / 2 {
                    stats.missing_samples += u64::from(missing);
                }
            }
        }
        self.last = Some(seq);
    }
}

/// A source of IMU samples (binary frames or text lines).
pub trait ImuSource: Send {
    /// Device name from the rig configuration.
    fn device(&self) -> &str;
    /// Start the stream (devices that need a command).
    fn start(&mut self) -> Result<()>;
    /// Stop the stream.
    fn stop(&mut self) -> Result<()>;
    /// The next sample, or `None` if none arrived within `timeout`.
    fn next_reading(&mut self, timeout: Duration) -> Result<Option<ImuReading>>;
    /// Change the full-scale ranges (each `None` = unchanged). Stops and restarts a
    /// streaming device as its protocol requires. Sources that cannot change ranges
    /// refuse with [`Error::FixedRanges`](crate::Error::FixedRanges).
    fn set_ranges(&mut self, accel_g: Option<u16>, gyro_dps: Option<u16>) -> Result<()>;
    /// Loss counters so far.
    fn stats(&self) -> StreamStats;
    /// Model and serial as the device reports them (`None` when it cannot say).
    fn identify(&mut self) -> Result<Option<(String, String)>> {
        Ok(None)
    }
    /// The device's calibration memory, when it can store a calibration and apply it on
    /// board (`None`: it cannot; the analyzer applies the correction instead).
    fn calibration_memory(&mut self) -> Option<&mut dyn CalibrationMemory> {
        None
    }
}

/// A device that stores `C` and `b` per instrument and range and applies them on board.
/// The device-specific part of write-back: the procedure (write, read back, compare, store,
/// enable) is [`crate::write_cal`]'s.
pub trait CalibrationMemory {
    /// Writes the 12 registers (`C` row-major, then `b` in SI) of one bank. The device
    /// must be stopped.
    fn write_bank(&mut self, instrument: Instrument, range: u16, values: &[f32; 12]) -> Result<()>;
    /// Reads the 12 registers of one bank back.
    fn read_bank(&mut self, instrument: Instrument, range: u16) -> Result<[f32; 12]>;
    /// Makes the written banks permanent.
    fn store(&mut self) -> Result<()>;
    /// Applies (true) or bypasses (false) the stored calibration in the stream.
    fn enable(&mut self, on: bool) -> Result<()>;
}
