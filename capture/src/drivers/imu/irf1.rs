//! The IRF1 binary frame and its streaming decoder.
//!
//! Layout (little-endian, 46 bytes): sync `A5 5A`, version 1, payload length 40,
//! timestamp u64 us, sequence u32, accel/gyro/mag 3 x i16 each, accel range u16 g,
//! gyro range u16 deg/s, temperature i16 (0.01 deg C), ADC bits u8, flags u8
//! (bit0 mag present, bit1 accel saturated, bit2 gyro saturated), reserved u16,
//! CRC-16/CCITT-FALSE over bytes 2..44.
//!
//! The decoder also passes through short ASCII lines (`OK`, `ERR`, `ID=...`) that the device
//! sends between frames in answer to commands: a line is recognised only at a frame
//! boundary, as printable ASCII ending in `\n`, at most [`MAX_TEXT`] bytes.

use std::f64::consts::PI;

use super::{G0_MPS2, ImuReading, StreamStats};

/// Frame size, bytes.
pub const FRAME_LEN: usize = 46;
/// Sync bytes.
pub const SYNC: [u8; 2] = [0xA5, 0x5A];
/// Payload length of version 1.
pub const PAYLOAD_LEN: u8 = 40;
/// Longest text line accepted between frames.
pub const MAX_TEXT: usize = 64;

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0).
pub fn crc16_ccitt_false(data: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    for &b in data {
        crc ^= u16::from(b) << 8;
        for _ in 0..8 {
            crc = if crc & 0x8000 != 0 {
                (crc << 1) ^ 0x1021
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// One decoded IRF1 frame (raw counts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Irf1Frame {
    /// Device clock, microseconds since power-on.
    pub timestamp_us: u64,
    /// Sequence number.
    pub sequence: u32,
    /// Accelerometer counts.
    pub accel: [i16; 3],
    /// Gyroscope counts.
    pub gyro: [i16; 3],
    /// Magnetometer counts (0 when absent).
    pub mag: [i16; 3],
    /// Accelerometer range, g.
    pub accel_range_g: u16,
    /// Gyroscope range, deg/s.
    pub gyro_range_dps: u16,
    /// Temperature, 0.01 deg C.
    pub temperature_centi_c: i16,
    /// ADC bits.
    pub adc_bits: u8,
    /// Flags: bit0 mag present, bit1 accel saturated, bit2 gyro saturated.
    pub flags: u8,
}

fn i16_at(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}
fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
fn tri(b: &[u8], o: usize) -> [i16; 3] {
    [i16_at(b, o), i16_at(b, o + 2), i16_at(b, o + 4)]
}

impl Irf1Frame {
    /// Decode a 46-byte frame whose sync, version, length and CRC have been checked.
    fn from_checked(b: &[u8]) -> Self {
        let mut ts = [0u8; 8];
        ts.copy_from_slice(&b[4..12]);
        Self {
            timestamp_us: u64::from_le_bytes(ts),
            sequence: u32::from_le_bytes([b[12], b[13], b[14], b[15]]),
            accel: tri(b, 16),
            gyro: tri(b, 22),
            mag: tri(b, 28),
            accel_range_g: u16_at(b, 34),
            gyro_range_dps: u16_at(b, 36),
            temperature_centi_c: i16_at(b, 38),
            adc_bits: b[40],
            flags: b[41],
        }
    }

    /// Encode (for tests and fakes).
    pub fn encode(&self) -> [u8; FRAME_LEN] {
        let mut b = [0u8; FRAME_LEN];
        b[0..2].copy_from_slice(&SYNC);
        b[2] = 1;
        b[3] = PAYLOAD_LEN;
        b[4..12].copy_from_slice(&self.timestamp_us.to_le_bytes());
        b[12..16].copy_from_slice(&self.sequence.to_le_bytes());
        for (i, v) in self
            .accel
            .iter()
            .chain(&self.gyro)
            .chain(&self.mag)
            .enumerate()
        {
            b[16 + 2 * i..18 + 2 * i].copy_from_slice(&v.to_le_bytes());
        }
        b[34..36].copy_from_slice(&self.accel_range_g.to_le_bytes());
        b[36..38].copy_from_slice(&self.gyro_range_dps.to_le_bytes());
        b[38..40].copy_from_slice(&self.temperature_centi_c.to_le_bytes());
        b[40] = self.adc_bits;
        b[41] = self.flags;
        let crc = crc16_ccitt_false(&b[2..44]);
        b[44..46].copy_from_slice(&crc.to_le_bytes());
        b
    }

    /// Nominal SI conversion: `counts / (2^(bits-1) / range)` times g0 or pi/180;
    /// magnetometer counts become tesla at [`MAG_T_PER_COUNT`] when present.
    pub fn to_reading(&self) -> ImuReading {
        let full = f64::from(1u32 << (self.adc_bits.clamp(2, 32) - 1).min(31));
        let accel_scale = f64::from(self.accel_range_g) / full * G0_MPS2;
        let gyro_scale = f64::from(self.gyro_range_dps) / full * PI / 180.0;
        let mag_present = self.flags & 1 != 0;
        ImuReading {
            device_time_ns: Some(self.timestamp_us.saturating_mul(1000)),
            sequence: self.sequence,
            accel_mps2: self.accel.map(|c| f64::from(c) * accel_scale),
            gyro_radps: self.gyro.map(|c| f64::from(c) * gyro_scale),
            mag_t: mag_present.then(|| self.mag.map(|c| f64::from(c) * MAG_T_PER_COUNT)),
            temperature_c: Some(f64::from(self.temperature_centi_c) / 100.0),
            accel_range_g: self.accel_range_g,
            gyro_range_dps: self.gyro_range_dps,
            accel_saturated: self.flags & 2 != 0,
            gyro_saturated: self.flags & 4 != 0,
        }
    }
}

/// Magnetometer nominal scale, tesla per count (0.3 uT, the MPU-9150's AK8975; the same
/// value the simulator uses).
pub const MAG_T_PER_COUNT: f64 = 0.3e-6;

/// What the decoder found next in the byte stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Irf1Event {
    /// A frame with a valid checksum.
    Frame(Irf1Frame),
    /// A text line between frames (command answer), without its line end.
    Text(String),
}

/// Streaming IRF1 decoder: push bytes in, take frames and text lines out.
#[derive(Debug, Default)]
pub struct Irf1Decoder {
    buf: Vec<u8>,
    stats: StreamStats,
    last_sequence: Option<u32>,
}

fn printable(b: u8) -> bool {
    (0x20..=0x7E).contains(&b) || b == b'\r'
}

impl Irf1Decoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Counters so far.
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Forget the sequence history (after a stop/start the device may restart counting).
    pub fn reset_sequence(&mut self) {
        self.last_sequence = None;
    }

    fn skip(&mut self, n: usize) {
        self.buf.drain(..n);
        self.stats.skipped_bytes += n as u64;
    }

    fn track_sequence(&mut self, seq: u32) {
        if let Some(last) = self.last_sequence {
            let expected = last.wrapping_add(1);
            if seq != expected {
                self.stats.sequence_gaps += 1;
                let missing = seq.wrapping_sub(expected);
                // A jump "backwards" (device restart) is a gap but not a count of losses.
                if missing < u32::MAX / 2 {
                    self.stats.missing_samples += u64::from(missing);
                }
            }
        }
        self.last_sequence = Some(seq);
    }

    /// The next frame or text line, if enough bytes are buffered.
    pub fn next_event(&mut self) -> Option<Irf1Event> {
        loop {
            let first = *self.buf.first()?;
            if first == SYNC[0] {
                if self.buf.len() < 2 {
                    return None;
                }
                if self.buf[1] != SYNC[1] {
                    self.skip(1);
                    continue;
                }
                if self.buf.len() >= 4 && (self.buf[2] != 1 || self.buf[3] != PAYLOAD_LEN) {
                    self.stats.bad_frames += 1;
                    self.skip(1);
                    continue;
                }
                if self.buf.len() < FRAME_LEN {
                    return None;
                }
                let crc = u16_at(&self.buf, 44);
                if crc16_ccitt_false(&self.buf[2..44]) != crc {
                    self.stats.bad_frames += 1;
                    self.skip(1);
                    continue;
                }
                let frame = Irf1Frame::from_checked(&self.buf[..FRAME_LEN]);
                self.buf.drain(..FRAME_LEN);
                self.track_sequence(frame.sequence);
                self.stats.samples += 1;
                return Some(Irf1Event::Frame(frame));
            }
            if printable(first) {
                // A text line candidate: printable bytes up to '\n'.
                let limit = self.buf.len().min(MAX_TEXT + 2);
                match self.buf[..limit].iter().position(|&b| !printable(b)) {
                    Some(i) if self.buf[i] == b'\n' => {
                        let line: Vec<u8> = self.buf.drain(..=i).collect();
                        let text = String::from_utf8_lossy(&line).trim().to_string();
                        if text.is_empty() {
                            continue;
                        }
                        return Some(Irf1Event::Text(text));
                    }
                    Some(_) => {
                        self.skip(1);
                        continue;
                    }
                    None if limit > MAX_TEXT => {
                        self.skip(1);
                        continue;
                    }
                    None => return None,
                }
            }
            if first == b'\n' {
                self.buf.drain(..1);
                continue;
            }
            self.skip(1);
        }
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
