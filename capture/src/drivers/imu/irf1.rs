//! The IRF1 stream on the driver side: the shared codec of [`crate::protocol::irf1`] (frame
//! layout, CRC, resynchronising decoder with text pass-through) plus what only a receiver
//! needs: sequence tracking, loss counters ([`StreamStats`]) and the nominal SI conversion
//! into [`ImuReading`].

use crate::protocol::irf1::FrameDecoder;
pub use crate::protocol::irf1::{
    FRAME_LEN, Irf1Event, Irf1Frame, MAG_T_PER_COUNT, MAX_TEXT, PAYLOAD_LEN, SYNC,
    crc16_ccitt_false,
};

use super::{ImuReading, SequenceTracker, StreamStats};

/// The driver-side conversion of a decoded frame (the frame type lives in the protocol
/// crate, so the conversion into the drivers' [`ImuReading`] is an extension trait).
pub trait ToReading {
    /// Nominal SI conversion: `counts / (2^(bits-1) / range)` times g0 or pi/180;
    /// magnetometer counts become tesla at [`MAG_T_PER_COUNT`] when present.
    fn to_reading(&self) -> ImuReading;
}

impl ToReading for Irf1Frame {
    fn to_reading(&self) -> ImuReading {
        ImuReading {
            device_time_ns: Some(self.device_time_us.saturating_mul(1000)),
            sequence: self.seq,
            accel_mps2: self.accel_mps2(),
            gyro_radps: self.gyro_radps(),
            mag_t: self.mag_t(),
            temperature_c: Some(f64::from(self.temperature_centi_c) / 100.0),
            accel_range_g: self.accel_range_g,
            gyro_range_dps: self.gyro_range_dps,
            accel_saturated: self.flags & 2 != 0,
            gyro_saturated: self.flags & 4 != 0,
        }
    }
}

/// Streaming IRF1 receiver: push bytes in, take frames and text lines out; counts samples,
/// bad frames, skipped bytes and sequence gaps.
#[derive(Debug, Default)]
pub struct Irf1Decoder {
    frames: FrameDecoder,
    stats: StreamStats,
    sequence: SequenceTracker,
}

impl Irf1Decoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.frames.push(bytes);
    }

    /// Counters so far.
    pub fn stats(&self) -> StreamStats {
        StreamStats {
            bad_frames: self.frames.bad_frames,
            skipped_bytes: self.frames.skipped_bytes,
            ..self.stats
        }
    }

    /// Forget the sequence history (after a stop/start the device may restart counting).
    pub fn reset_sequence(&mut self) {
        self.sequence.reset();
    }

    /// The next frame or text line, if enough bytes are buffered.
    pub fn next_event(&mut self) -> Option<Irf1Event> {
        let ev = self.frames.next_event()?;
        if let Irf1Event::Frame(f) = &ev {
            self.sequence.track(f.seq, &mut self.stats);
            self.stats.samples += 1;
        }
        Some(ev)
    }

    /// The next valid frame, skipping text lines.
    pub fn next_frame(&mut self) -> Option<Irf1Frame> {
        loop {
            match self.next_event()? {
                Irf1Event::Frame(f) => return Some(f),
                Irf1Event::Text(_) => {}
            }
        }
    }
}
