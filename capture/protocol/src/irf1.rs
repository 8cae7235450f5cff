//! The "IRF1" framed binary IMU sample (46 bytes, see `docs/PROTOCOLS.md`): encoder, decoder,
//! a resynchronising stream decoder, and CRC-16/CCITT-FALSE. The simulated IMU
//! (`sim::imu_device`) writes it and the IMU driver (`drivers::imu::Irf1Imu`) reads it.
//!
//! Layout (little-endian): sync `A5 5A`, version 1, payload length 40, timestamp u64 us,
//! sequence u32, accel/gyro/mag 3 x i16 each, accel range u16 g, gyro range u16 deg/s,
//! temperature i16 (0.01 deg C), ADC bits u8, flags u8 (bit0 mag present, bit1 accel
//! saturated, bit2 gyro saturated, bit3/bit4 accel/gyro calibrated on board), reserved u16, CRC-16/CCITT-FALSE over bytes 2..44.
//!
//! The stream decoder also passes through short ASCII lines (`OK`, `ERR`, `ID=...`) that
//! the device sends between frames in answer to commands: a line is recognised only at a
//! frame boundary, as printable ASCII ending in `\n`, at most [`MAX_TEXT`] bytes (not
//! counting a trailing `\r`). A longer printable run is skipped whole, up to the next byte
//! that is not printable, so no tail of it can pass for an answer.

/// Total frame length in bytes.
pub const FRAME_LEN: usize = 46;
/// Sync bytes at the start of every frame.
pub const SYNC: [u8; 2] = [0xA5, 0x5A];
/// Frame version written by this encoder.
pub const FRAME_VERSION: u8 = 1;
/// Payload length for version 1 (offset 4 to the checksum).
pub const PAYLOAD_LEN: u8 = 40;
/// Flag bit: magnetometer present.
pub const FLAG_MAG: u8 = 1;
/// Flag bit: accelerometer saturated in this sample.
pub const FLAG_ACCEL_SAT: u8 = 2;
/// Flag bit: gyroscope saturated in this sample.
pub const FLAG_GYRO_SAT: u8 = 4;
/// Flag bit: the accelerometer values are calibrated on board (stored `C`, `b` applied).
pub const FLAG_ACCEL_CAL: u8 = 8;
/// Flag bit: the gyroscope values are calibrated on board.
pub const FLAG_GYRO_CAL: u8 = 16;
/// Longest text line accepted between frames, bytes.
pub const MAX_TEXT: usize = 64;
/// Magnetometer nominal scale, tesla per count (0.3 uT, the MPU-9150's AK8975).
pub const MAG_T_PER_COUNT: f64 = 0.3e-6;

/// One decoded IMU sample, raw device units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Irf1Frame {
    /// Device clock, microseconds since device power-on.
    pub device_time_us: u64,
    /// Sequence number (+1 per sample, wraps).
    pub seq: u32,
    /// Accelerometer counts x, y, z.
    pub accel: [i16; 3],
    /// Gyroscope counts x, y, z.
    pub gyro: [i16; 3],
    /// Magnetometer counts x, y, z (0 when absent).
    pub mag: [i16; 3],
    /// Accelerometer full-scale range, g.
    pub accel_range_g: u16,
    /// Gyroscope full-scale range, deg/s.
    pub gyro_range_dps: u16,
    /// Temperature, 0.01 deg C.
    pub temperature_centi_c: i16,
    /// ADC bits.
    pub adc_bits: u8,
    /// Flags (`FLAG_*`).
    pub flags: u8,
}

impl Irf1Frame {
    /// Nominal accelerometer sensitivity, counts per g.
    pub fn accel_lsb_per_g(&self) -> f64 {
        lsb_per_unit(self.adc_bits, f64::from(self.accel_range_g))
    }

    /// Nominal gyroscope sensitivity, counts per deg/s.
    pub fn gyro_lsb_per_dps(&self) -> f64 {
        lsb_per_unit(self.adc_bits, f64::from(self.gyro_range_dps))
    }

    /// Accelerometer in m/s^2 by the nominal conversion (g0 = 9.80665).
    pub fn accel_mps2(&self) -> [f64; 3] {
        let k = STANDARD_GRAVITY_MPS2 / self.accel_lsb_per_g();
        self.accel.map(|c| f64::from(c) * k)
    }

    /// Gyroscope in rad/s by the nominal conversion.
    pub fn gyro_radps(&self) -> [f64; 3] {
        let k = imurig_units::DEG_TO_RAD / self.gyro_lsb_per_dps();
        self.gyro.map(|c| f64::from(c) * k)
    }

    /// Magnetometer in tesla at [`MAG_T_PER_COUNT`], when the frame says one is present.
    pub fn mag_t(&self) -> Option<[f64; 3]> {
        (self.flags & FLAG_MAG != 0).then(|| self.mag.map(|c| f64::from(c) * MAG_T_PER_COUNT))
    }

    /// Encode into the 46 frame bytes (same as [`encode_frame`]).
    pub fn encode(&self) -> [u8; FRAME_LEN] {
        encode_frame(self)
    }
}

/// The former name of [`Irf1Frame`] on the simulator side.
pub type ImuFrame = Irf1Frame;

/// Standard gravity used by the nominal device conversion, m/s^2.
pub use imurig_units::STANDARD_GRAVITY_MPS2;

/// Counts per unit of full scale: `2^(bits-1) / range`.
pub fn lsb_per_unit(adc_bits: u8, range: f64) -> f64 {
    let half = f64::from(1u32 << (u32::from(adc_bits.clamp(2, 16)) - 1));
    if range > 0.0 { half / range } else { half }
}

/// Why a frame could not be decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    /// Fewer bytes than a frame.
    #[error("frame too short: expected {FRAME_LEN} bytes, got {0}")]
    TooShort(usize),
    /// Wrong sync bytes.
    #[error("bad sync: expected A5 5A, got {0:02X} {1:02X}")]
    BadSync(u8, u8),
    /// Unknown frame version.
    #[error("unsupported frame version: expected 1, got {0}")]
    BadVersion(u8),
    /// Payload length not 40.
    #[error("bad payload length: expected 40, got {0}")]
    BadLength(u8),
    /// Checksum mismatch.
    #[error("bad CRC: computed {computed:04X}, frame says {stored:04X}")]
    BadCrc {
        /// CRC over offsets 2..44.
        computed: u16,
        /// CRC stored in the frame.
        stored: u16,
    },
}

const fn crc_table() -> [u16; 256] {
    let mut t = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = (i as u16) << 8;
        let mut k = 0;
        while k < 8 {
            c = if c & 0x8000 != 0 {
                (c << 1) ^ 0x1021
            } else {
                c << 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}

/// Second table for two bytes per step: `T2[x] = (T[x] << 8) ^ T[T[x] >> 8]` (the CRC is
/// linear, so two independent lookups replace two dependent ones).
const fn crc_table2(t: &[u16; 256]) -> [u16; 256] {
    let mut t2 = [0u16; 256];
    let mut i = 0;
    while i < 256 {
        t2[i] = (t[i] << 8) ^ t[(t[i] >> 8) as usize];
        i += 1;
    }
    t2
}

static CRC_TABLE: [u16; 256] = crc_table();
static CRC_TABLE2: [u16; 256] = crc_table2(&crc_table());

/// CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0).
pub fn crc16_ccitt_false(data: &[u8]) -> u16 {
    let mut crc: u16 = 0xFFFF;
    let mut pairs = data.chunks_exact(2);
    for p in &mut pairs {
        crc = CRC_TABLE2[usize::from((crc >> 8) as u8 ^ p[0])]
            ^ CRC_TABLE[usize::from((crc & 0xFF) as u8 ^ p[1])];
    }
    for &b in pairs.remainder() {
        crc = (crc << 8) ^ CRC_TABLE[usize::from((crc >> 8) as u8 ^ b)];
    }
    crc
}

/// Encode a frame into its 46 bytes.
pub fn encode_frame(f: &Irf1Frame) -> [u8; FRAME_LEN] {
    let mut b = [0u8; FRAME_LEN];
    b[0..2].copy_from_slice(&SYNC);
    b[2] = FRAME_VERSION;
    b[3] = PAYLOAD_LEN;
    b[4..12].copy_from_slice(&f.device_time_us.to_le_bytes());
    b[12..16].copy_from_slice(&f.seq.to_le_bytes());
    for i in 0..3 {
        b[16 + 2 * i..18 + 2 * i].copy_from_slice(&f.accel[i].to_le_bytes());
        b[22 + 2 * i..24 + 2 * i].copy_from_slice(&f.gyro[i].to_le_bytes());
        b[28 + 2 * i..30 + 2 * i].copy_from_slice(&f.mag[i].to_le_bytes());
    }
    b[34..36].copy_from_slice(&f.accel_range_g.to_le_bytes());
    b[36..38].copy_from_slice(&f.gyro_range_dps.to_le_bytes());
    b[38..40].copy_from_slice(&f.temperature_centi_c.to_le_bytes());
    b[40] = f.adc_bits;
    b[41] = f.flags;
    let crc = crc16_ccitt_false(&b[2..44]);
    b[44..46].copy_from_slice(&crc.to_le_bytes());
    b
}

fn i16_at(b: &[u8], o: usize) -> i16 {
    i16::from_le_bytes([b[o], b[o + 1]])
}

fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}

/// Decode one frame from the start of `bytes` (at least 46 bytes).
pub fn decode_frame(bytes: &[u8]) -> Result<Irf1Frame, FrameError> {
    if bytes.len() < FRAME_LEN {
        return Err(FrameError::TooShort(bytes.len()));
    }
    let b = &bytes[..FRAME_LEN];
    if b[0..2] != SYNC {
        return Err(FrameError::BadSync(b[0], b[1]));
    }
    if b[2] != FRAME_VERSION {
        return Err(FrameError::BadVersion(b[2]));
    }
    if b[3] != PAYLOAD_LEN {
        return Err(FrameError::BadLength(b[3]));
    }
    let computed = crc16_ccitt_false(&b[2..44]);
    let stored = u16_at(b, 44);
    if computed != stored {
        return Err(FrameError::BadCrc { computed, stored });
    }
    let mut t = [0u8; 8];
    t.copy_from_slice(&b[4..12]);
    let mut s = [0u8; 4];
    s.copy_from_slice(&b[12..16]);
    Ok(Irf1Frame {
        device_time_us: u64::from_le_bytes(t),
        seq: u32::from_le_bytes(s),
        accel: [i16_at(b, 16), i16_at(b, 18), i16_at(b, 20)],
        gyro: [i16_at(b, 22), i16_at(b, 24), i16_at(b, 26)],
        mag: [i16_at(b, 28), i16_at(b, 30), i16_at(b, 32)],
        accel_range_g: u16_at(b, 34),
        gyro_range_dps: u16_at(b, 36),
        temperature_centi_c: i16_at(b, 38),
        adc_bits: b[40],
        flags: b[41],
    })
}

/// What the stream decoder found next.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Irf1Event {
    /// A frame with a valid checksum.
    Frame(Irf1Frame),
    /// A text line between frames (command answer), without its line end.
    Text(String),
}

fn printable(b: u8) -> bool {
    (0x20..=0x7E).contains(&b) || b == b'\r'
}

/// Stream decoder: feed arbitrary chunks, take whole frames (and the text lines between
/// them) out. Resynchronises on the sync bytes after garbage or a bad checksum, and counts
/// what it rejected and skipped.
#[derive(Debug, Default, Clone)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    start: usize,
    /// Frames rejected (bad CRC, version or length) so far.
    pub bad_frames: u64,
    /// Bytes skipped while searching for sync.
    pub skipped_bytes: u64,
    /// Inside a printable run longer than [`MAX_TEXT`]: skip it up to its end.
    discarding: bool,
}

impl FrameDecoder {
    /// An empty decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 && self.start * 2 >= self.buf.len() {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes buffered but not yet consumed (a partial frame, or text between frames).
    pub fn pending(&self) -> &[u8] {
        &self.buf[self.start..]
    }

    fn skip(&mut self, n: usize) {
        self.start += n;
        self.skipped_bytes += n as u64;
    }

    /// The next valid frame or text line, if enough bytes are buffered.
    pub fn next_event(&mut self) -> Option<Irf1Event> {
        loop {
            let rest = &self.buf[self.start..];
            let first = *rest.first()?;
            if !printable(first) {
                self.discarding = false;
            } else if self.discarding {
                // the rest of an over-long line: up to the next byte that is not printable
                if let Some(n) = rest.iter().position(|&b| !printable(b)) {
                    self.discarding = false;
                    self.skip(n);
                    continue;
                }
                let n = rest.len();
                self.skip(n);
                return None;
            }
            if first == SYNC[0] {
                if rest.len() < 2 {
                    return None;
                }
                if rest[1] != SYNC[1] {
                    self.skip(1);
                    continue;
                }
                if rest.len() >= 4 && (rest[2] != FRAME_VERSION || rest[3] != PAYLOAD_LEN) {
                    self.bad_frames += 1;
                    self.skip(1);
                    continue;
                }
                if rest.len() < FRAME_LEN {
                    return None;
                }
                if let Ok(f) = decode_frame(rest) {
                    self.start += FRAME_LEN;
                    return Some(Irf1Event::Frame(f));
                }
                self.bad_frames += 1;
                self.skip(1);
                continue;
            }
            if first == b'\n' {
                self.start += 1;
                continue;
            }
            if !printable(first) {
                // garbage: skip to the next sync candidate or printable byte
                let n = rest
                    .iter()
                    .position(|&b| b == SYNC[0] || b == b'\n' || printable(b))
                    .unwrap_or(rest.len());
                self.skip(n);
                continue;
            }
            // a text line candidate: printable bytes up to '\n'
            let limit = rest.len().min(MAX_TEXT + 2);
            match rest[..limit].iter().position(|&b| !printable(b)) {
                Some(i) if rest[i] == b'\n' => {
                    let line = &rest[..i];
                    if line.strip_suffix(b"\r").unwrap_or(line).len() > MAX_TEXT {
                        self.skip(i);
                        continue;
                    }
                    let text = String::from_utf8_lossy(line).trim().to_string();
                    self.start += i + 1;
                    if !text.is_empty() {
                        return Some(Irf1Event::Text(text));
                    }
                }
                Some(_) => self.skip(1),
                None if limit > MAX_TEXT + 1 => self.discarding = true,
                None => return None,
            }
        }
    }

    /// Next whole valid frame, if any (text lines are consumed and dropped).
    pub fn next_frame(&mut self) -> Option<Irf1Frame> {
        loop {
            match self.next_event()? {
                Irf1Event::Frame(f) => return Some(f),
                Irf1Event::Text(_) => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Irf1Frame {
        Irf1Frame {
            device_time_us: 123_456_789,
            seq: 42,
            accel: [1, -2, 16384],
            gyro: [-32768, 32767, 0],
            mag: [5, 6, 7],
            accel_range_g: 2,
            gyro_range_dps: 250,
            temperature_centi_c: 2460,
            adc_bits: 16,
            flags: FLAG_MAG,
        }
    }

    #[test]
    fn crc_check_value() {
        assert_eq!(crc16_ccitt_false(b"123456789"), 0x29B1);
        assert_eq!(crc16_ccitt_false(b"12345678"), bitwise_crc(b"12345678"));
        assert_eq!(crc16_ccitt_false(b""), 0xFFFF);
    }

    fn bitwise_crc(data: &[u8]) -> u16 {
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

    #[test]
    fn round_trip_and_layout() {
        let f = sample();
        let b = encode_frame(&f);
        assert_eq!(&b[0..4], &[0xA5, 0x5A, 1, 40]);
        assert_eq!(b[40], 16);
        assert_eq!(decode_frame(&b), Ok(f));
        assert!((f.accel_mps2()[2] - STANDARD_GRAVITY_MPS2).abs() < 1e-9);
    }

    #[test]
    fn corrupt_frame_is_rejected_and_stream_resyncs() {
        let f = sample();
        let mut bad = encode_frame(&f);
        bad[20] ^= 0x10;
        assert!(matches!(decode_frame(&bad), Err(FrameError::BadCrc { .. })));
        let mut d = FrameDecoder::new();
        d.push(b"junk\xA5");
        d.push(&bad);
        let good = encode_frame(&Irf1Frame { seq: 43, ..f });
        d.push(&good[..10]);
        assert_eq!(d.next_frame(), None);
        d.push(&good[10..]);
        assert_eq!(d.next_frame().map(|x| x.seq), Some(43));
        assert!(d.bad_frames >= 1);
        assert_eq!(d.next_frame(), None);
    }

    #[test]
    fn text_answers_between_frames_pass_through() {
        let mut d = FrameDecoder::new();
        let f = sample();
        d.push(&encode_frame(&f));
        d.push(b"OK\r\n");
        d.push(&encode_frame(&Irf1Frame { seq: 43, ..f }));
        assert!(matches!(d.next_event(), Some(Irf1Event::Frame(x)) if x.seq == 42));
        assert_eq!(d.next_event(), Some(Irf1Event::Text("OK".into())));
        assert!(matches!(d.next_event(), Some(Irf1Event::Frame(x)) if x.seq == 43));
        assert_eq!(d.next_event(), None);
        assert_eq!((d.bad_frames, d.skipped_bytes), (0, 0));
        assert_eq!(f.mag_t().map(|m| m[0]), Some(5.0 * MAG_T_PER_COUNT));
    }

    /// Found by the `irf1_decode` fuzz target: the last 65 bytes of an over-long printable
    /// line came out as a text answer (and a line of `MAX_TEXT + 1` bytes was accepted).
    #[test]
    fn no_tail_of_an_over_long_line_passes_for_an_answer() {
        let long = format!("{}OK\n", "h".repeat(80));
        let at_limit = format!("{}\r\n", "x".repeat(MAX_TEXT));
        let one_over = format!("{}\n", "y".repeat(MAX_TEXT + 1));
        let stream = [
            long.as_bytes(),
            at_limit.as_bytes(),
            one_over.as_bytes(),
            b"OK\r\n",
        ]
        .concat();
        for chunk in [1, 7, 64, stream.len()] {
            let mut d = FrameDecoder::new();
            let mut events = Vec::new();
            for c in stream.chunks(chunk) {
                d.push(c);
                events.extend(std::iter::from_fn(|| d.next_event()));
            }
            assert_eq!(
                events,
                [
                    Irf1Event::Text("x".repeat(MAX_TEXT)),
                    Irf1Event::Text("OK".into())
                ],
                "chunks of {chunk}"
            );
            assert_eq!(
                d.skipped_bytes,
                (long.len() - 1 + one_over.len() - 1) as u64
            );
            // a frame right after an over-long line is still found
            d.push("z".repeat(100).as_bytes());
            d.push(&encode_frame(&sample()));
            assert!(matches!(d.next_event(), Some(Irf1Event::Frame(_))));
        }
    }
}
