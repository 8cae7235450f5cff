//! Simulated two-axis serial inclinometer (protocol in `docs/PROTOCOLS.md`): streams
//! `X=+01.23 Y=-00.12 T=+24.6` lines at a set rate, answers `R`, `S<hz>`, `Z`; noise, zero
//! offset, 0.01 deg resolution and `OVR` beyond the measuring range.
//!
//! The line is printed exactly as the driver's strict parser expects (sign always, two
//! integer digits and two decimals for angles, two and one for the temperature); the
//! format has no checksum. A unit test holds both sides to it.

use std::fmt::Write as _;

use nalgebra::Vector3;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::device::{Device, TimedBytes};
use super::gimbal::inclinometer_angles_deg;
use super::imu_device::take_cr_lines;
use super::rig_config::InclinometerConfig;

/// One inclinometer.
#[derive(Debug)]
pub struct SimInclinometer {
    cfg: InclinometerConfig,
    offset_deg: [f64; 2],
    zero_deg: [f64; 2],
    up: Vector3<f64>,
    stream_period_ns: Option<u64>,
    next_stream_ns: u64,
    inbuf: Vec<u8>,
    out: TimedBytes,
    latency_ns: u64,
    rng: ChaCha8Rng,
    line: String,
}

impl SimInclinometer {
    /// An inclinometer with a zero offset drawn from `rng`.
    pub fn new(cfg: &InclinometerConfig, latency_ns: u64, mut rng: ChaCha8Rng) -> Self {
        let offset_deg = Self::draw_offset_deg(cfg, &mut rng);
        let stream_period_ns = period_ns(cfg.stream_hz);
        Self {
            cfg: cfg.clone(),
            offset_deg,
            zero_deg: [0.0; 2],
            up: Vector3::z(),
            stream_period_ns,
            next_stream_ns: stream_period_ns.unwrap_or(0),
            inbuf: Vec::new(),
            out: TimedBytes::default(),
            latency_ns,
            rng,
            line: String::with_capacity(40),
        }
    }

    /// The same inclinometer with its zero offset replaced (an offset drawn from a separate
    /// truth seed, while `rng` of [`Self::new`] keeps driving the noise).
    #[must_use]
    pub fn with_offset_deg(mut self, offset_deg: [f64; 2]) -> Self {
        self.offset_deg = offset_deg;
        self
    }

    /// A zero offset drawn from `rng` as [`Self::new`] draws it: normal per axis with the
    /// standard deviation `offset_std_deg`.
    pub fn draw_offset_deg(cfg: &InclinometerConfig, rng: &mut ChaCha8Rng) -> [f64; 2] {
        let s = cfg.offset_std_deg;
        [0, 1].map(|_| s * rng.sample::<f64, _>(StandardNormal))
    }

    /// The true zero offset (deg) of the X and Y readings.
    pub fn offset_deg(&self) -> [f64; 2] {
        self.offset_deg
    }

    /// Set the true up direction in the device frame (called by the physics each step).
    pub fn set_up(&mut self, up: Vector3<f64>) {
        self.up = up;
    }

    /// Time of the earliest queued output.
    pub fn next_output_time(&self) -> Option<u64> {
        self.out.first_time()
    }

    /// The reading the device would give now (degrees; None = OVR), without noise.
    pub fn true_reading_deg(&self) -> [Option<f64>; 2] {
        let a = inclinometer_angles_deg(&self.up, self.cfg.range_deg);
        [0, 1].map(|i| a[i].map(|v| v + self.offset_deg[i] - self.zero_deg[i]))
    }

    fn format_reading(&mut self) {
        let r = self.true_reading_deg();
        let res = self.cfg.resolution_deg.max(1e-6);
        self.line.clear();
        for (i, axis) in ["X", "Y"].iter().enumerate() {
            let _ = write!(self.line, "{axis}=");
            match r[i] {
                Some(v) => {
                    let n: f64 = self.rng.sample(StandardNormal);
                    let q = ((v + n * self.cfg.noise_deg) / res).round() * res;
                    let _ = write!(
                        self.line,
                        "{}{:05.2} ",
                        if q < 0.0 { '-' } else { '+' },
                        q.abs()
                    );
                }
                None => self.line.push_str("OVR "),
            }
        }
        let t = self.cfg.temperature_c;
        let _ = write!(
            self.line,
            "T={}{:04.1}\r\n",
            if t < 0.0 { '-' } else { '+' },
            t.abs()
        );
    }

    fn emit(&mut self, t_ns: u64) {
        self.format_reading();
        self.out.push(t_ns, self.line.as_bytes());
    }

    /// Stream readings due up to `now_ns`.
    pub fn step(&mut self, now_ns: u64) {
        if let Some(p) = self.stream_period_ns {
            while self.next_stream_ns <= now_ns {
                let t = self.next_stream_ns;
                self.emit(t);
                self.next_stream_ns += p;
            }
        }
    }

    fn handle(&mut self, now_ns: u64, cmd: &str) {
        let cmd = cmd.trim_matches('\n').trim().to_ascii_uppercase();
        let t = now_ns + self.latency_ns;
        if cmd.is_empty() {
            return;
        }
        if cmd == "R" {
            self.emit(t);
        } else if cmd == "Z" {
            let a = inclinometer_angles_deg(&self.up, self.cfg.range_deg);
            self.zero_deg = [0, 1].map(|i| a[i].map_or(0.0, |v| v + self.offset_deg[i]));
            self.out.push(t, b"OK\r\n");
        } else if let Some(hz) = cmd
            .strip_prefix('S')
            .and_then(|h| h.parse::<f64>().ok())
            .filter(|h| (0.0..=100.0).contains(h))
        {
            self.stream_period_ns = period_ns(hz);
            self.next_stream_ns = now_ns + self.stream_period_ns.unwrap_or(0);
            self.out.push(t, b"OK\r\n");
        } else {
            self.out.push(t, b"ERR\r\n");
        }
    }
}

fn period_ns(hz: f64) -> Option<u64> {
    (hz > 0.0).then(|| (1e9 / hz).round() as u64)
}

impl Device for SimInclinometer {
    fn on_bytes(&mut self, now_ns: u64, bytes: &[u8]) {
        for line in take_cr_lines(&mut self.inbuf, bytes) {
            self.handle(now_ns, &line);
        }
    }

    fn poll_output(&mut self, now_ns: u64, out: &mut Vec<u8>) {
        self.out.take_ready(now_ns, usize::MAX, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn dev() -> SimInclinometer {
        let cfg = InclinometerConfig {
            noise_deg: 0.0,
            offset_std_deg: 0.0,
            stream_hz: 0.0,
            ..InclinometerConfig::default()
        };
        SimInclinometer::new(&cfg, 0, ChaCha8Rng::seed_from_u64(1))
    }

    fn talk(d: &mut SimInclinometer, now: u64, cmd: &str) -> String {
        d.on_bytes(now, cmd.as_bytes());
        d.step(now);
        let mut out = Vec::new();
        d.poll_output(now, &mut out);
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn reads_format_and_overflow() {
        let mut d = dev();
        let a = 12.345f64.to_radians();
        d.set_up(Vector3::new(0.0, a.sin(), a.cos()));
        assert_eq!(talk(&mut d, 0, "R\r"), "X=+12.35 Y=+00.00 T=+24.6\r\n");
        let a = 75f64.to_radians();
        d.set_up(Vector3::new(a.sin(), 0.0, a.cos()));
        assert_eq!(talk(&mut d, 0, "R\r"), "X=+00.00 Y=OVR T=+24.6\r\n");
        assert_eq!(talk(&mut d, 0, "Q\r"), "ERR\r\n");
    }

    #[test]
    fn streams_at_the_set_rate_and_zeroes() {
        let mut d = dev();
        let a = 5f64.to_radians();
        d.set_up(Vector3::new(0.0, a.sin(), a.cos()));
        assert_eq!(talk(&mut d, 0, "Z\r"), "OK\r\n");
        assert_eq!(talk(&mut d, 0, "S20\r"), "OK\r\n");
        let s = talk(&mut d, 1_000_000_000, "");
        assert_eq!(s.lines().count(), 20, "{s}");
        assert!(s.starts_with("X=+00.00 Y=+00.00"), "{s}");
        assert_eq!(talk(&mut d, 1_000_000_000, "S0\r"), "OK\r\n");
        assert_eq!(talk(&mut d, 3_000_000_000, ""), "");
    }
}
