//! Simulated IMU on its own line: streams "IRF1" frames (see [`crate::protocol::irf1`]) and
//! answers the text commands `RA<g>`, `RG<dps>`, `GO`, `ST`, `ID` with `OK`/`ERR`; or, with
//! a [`CsvWriter`], streams delimited text lines (a phone app) and ignores commands.

use std::fmt::Write as _;

use crate::config::CsvConfig;

use super::imu_model::ImuModel;
use super::port::{Device, TimedBytes};
use crate::protocol::irf1::{ImuFrame, encode_frame};

/// One IMU device: the error model plus the serial protocol.
#[derive(Debug)]
pub struct SimImu {
    /// The physics of the sensor.
    pub model: ImuModel,
    streaming: bool,
    /// Frames suppressed by a stream-stop fault.
    pub stream_fault: bool,
    inbuf: Vec<u8>,
    out: TimedBytes,
    /// Frames sent so far.
    pub frames_sent: u64,
    csv: Option<CsvWriter>,
    line: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Field {
    Time,
    Seq,
    Accel(usize),
    Gyro(usize),
    Mag(usize),
    Temp,
    Skip,
}

/// Writes samples as delimited text lines in the column map and units of a
/// [`CsvConfig`] (the same keys the text-IMU driver reads).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvWriter {
    fields: Vec<Field>,
    delimiter: String,
    time_per_us: f64,
    accel_per_mps2: f64,
    gyro_per_radps: f64,
    mag_per_t: f64,
}

fn counts_unit(unit: &str) -> Option<f64> {
    unit.strip_prefix("counts:")?.trim().parse().ok()
}

impl CsvWriter {
    /// A writer for `cfg`; an error names the unsupported column or unit.
    pub fn new(cfg: &CsvConfig) -> Result<Self, String> {
        let fields = cfg
            .columns
            .split(',')
            .map(|c| match c.trim() {
                "t" | "time" => Ok(Field::Time),
                "seq" => Ok(Field::Seq),
                "ax" => Ok(Field::Accel(0)),
                "ay" => Ok(Field::Accel(1)),
                "az" => Ok(Field::Accel(2)),
                "gx" => Ok(Field::Gyro(0)),
                "gy" => Ok(Field::Gyro(1)),
                "gz" => Ok(Field::Gyro(2)),
                "mx" => Ok(Field::Mag(0)),
                "my" => Ok(Field::Mag(1)),
                "mz" => Ok(Field::Mag(2)),
                "temp" => Ok(Field::Temp),
                "_" => Ok(Field::Skip),
                other => Err(format!("unknown column `{other}`")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let time_per_us = match cfg.time_unit.as_str() {
            "s" => 1e-6,
            "ms" => 1e-3,
            "us" => 1.0,
            "ns" => 1e3,
            u => return Err(format!("time_unit `{u}`")),
        };
        let g0 = crate::protocol::irf1::STANDARD_GRAVITY_MPS2;
        let accel_per_mps2 = match cfg.accel_unit.as_str() {
            "mps2" => 1.0,
            "g" => 1.0 / g0,
            u => counts_unit(u)
                .map(|lsb| lsb / g0)
                .ok_or(format!("accel_unit `{u}`"))?,
        };
        let gyro_per_radps = match cfg.gyro_unit.as_str() {
            "radps" => 1.0,
            "dps" => 180.0 / std::f64::consts::PI,
            u => counts_unit(u)
                .map(|lsb| lsb * 180.0 / std::f64::consts::PI)
                .ok_or(format!("gyro_unit `{u}`"))?,
        };
        let mag_per_t = match cfg.mag_unit.as_str() {
            "t" => 1.0,
            "ut" => 1e6,
            "nt" => 1e9,
            "gauss" => 1e4,
            u => return Err(format!("mag_unit `{u}`")),
        };
        Ok(Self {
            fields,
            delimiter: cfg.delimiter.clone().unwrap_or_else(|| ",".into()),
            time_per_us,
            accel_per_mps2,
            gyro_per_radps,
            mag_per_t,
        })
    }

    /// Append the line for `frame` (nominal conversion; magnetometer at `mag_t_per_count`,
    /// 0 when absent) to `out`, ending in `\r\n`.
    pub fn write_line(&self, frame: &ImuFrame, mag_t_per_count: f64, out: &mut String) {
        let a = frame.accel_mps2();
        let g = frame.gyro_radps();
        let has_mag = frame.flags & crate::protocol::irf1::FLAG_MAG != 0;
        for (i, f) in self.fields.iter().enumerate() {
            if i > 0 {
                out.push_str(&self.delimiter);
            }
            let _ = match *f {
                Field::Time => write!(out, "{:.3}", frame.device_time_us as f64 * self.time_per_us),
                Field::Seq => write!(out, "{}", frame.seq),
                Field::Accel(k) => write!(out, "{:.6}", a[k] * self.accel_per_mps2),
                Field::Gyro(k) => write!(out, "{:.7}", g[k] * self.gyro_per_radps),
                Field::Mag(k) => {
                    let t = if has_mag {
                        f64::from(frame.mag[k]) * mag_t_per_count
                    } else {
                        0.0
                    };
                    write!(out, "{:.4}", t * self.mag_per_t)
                }
                Field::Temp => write!(out, "{:.2}", f64::from(frame.temperature_centi_c) / 100.0),
                Field::Skip => write!(out, "0"),
            };
        }
        out.push_str("\r\n");
    }
}

impl SimImu {
    /// A device around `model`.
    pub fn new(model: ImuModel, streaming: bool) -> Self {
        Self {
            model,
            streaming,
            stream_fault: false,
            inbuf: Vec::new(),
            out: TimedBytes::default(),
            frames_sent: 0,
            csv: None,
            line: String::new(),
        }
    }

    /// Stream text lines written by `csv` instead of IRF1 frames (None = frames).
    #[must_use]
    pub fn with_csv(mut self, csv: Option<CsvWriter>) -> Self {
        self.csv = csv;
        self
    }

    /// Whether the device is streaming (after `GO`).
    pub fn streaming(&self) -> bool {
        self.streaming
    }

    /// Whether frames are actually being sent.
    pub fn emitting(&self) -> bool {
        self.streaming && !self.stream_fault
    }

    /// Queue a produced sample at `t_ns`.
    pub fn emit_frame(&mut self, t_ns: u64, frame: &ImuFrame) {
        if let Some(w) = &self.csv {
            self.line.clear();
            w.write_line(frame, self.model.spec.mag_tesla_per_count, &mut self.line);
            self.out.push(t_ns, self.line.as_bytes());
        } else {
            self.out.push(t_ns, &encode_frame(frame));
        }
        self.frames_sent += 1;
    }

    /// Time of the earliest queued output.
    pub fn next_output_time(&self) -> Option<u64> {
        self.out.first_time()
    }

    fn handle(&mut self, now_ns: u64, cmd: &str) {
        let cmd = cmd.trim_matches('\n').trim().to_ascii_uppercase();
        if cmd.is_empty() {
            return;
        }
        let ok = match cmd.as_str() {
            "GO" => {
                self.streaming = true;
                true
            }
            "ST" => {
                self.streaming = false;
                true
            }
            "ID" if !self.streaming => {
                let text = format!("ID={},{}\r\n", self.model.spec.model, self.model.serial);
                self.out.push(now_ns, text.as_bytes());
                return;
            }
            c => {
                if let Some(g) = c.strip_prefix("RA").and_then(|v| v.parse::<u16>().ok()) {
                    self.model.set_accel_range(g)
                } else if let Some(d) = c.strip_prefix("RG").and_then(|v| v.parse::<u16>().ok()) {
                    self.model.set_gyro_range(d)
                } else {
                    false
                }
            }
        };
        self.out
            .push(now_ns, if ok { b"OK\r\n" } else { b"ERR\r\n" });
    }
}

/// Longest command line kept, bytes; more are dropped until the CR.
const MAX_LINE: usize = 64;

/// Appends `bytes` to the pending command `inbuf` and returns the lines each CR completes
/// (lossy UTF-8, CR dropped); bytes beyond [`MAX_LINE`] in a line are dropped. Shared by the
/// simulated IMU and inclinometer.
pub(super) fn take_cr_lines(inbuf: &mut Vec<u8>, bytes: &[u8]) -> Vec<String> {
    let mut lines = Vec::new();
    for &b in bytes {
        if b == b'\r' {
            lines.push(String::from_utf8_lossy(inbuf).into_owned());
            inbuf.clear();
        } else if inbuf.len() < MAX_LINE {
            inbuf.push(b);
        }
    }
    lines
}

impl Device for SimImu {
    fn on_bytes(&mut self, now_ns: u64, bytes: &[u8]) {
        if self.csv.is_some() {
            return;
        }
        for line in take_cr_lines(&mut self.inbuf, bytes) {
            self.handle(now_ns, &line);
        }
    }

    fn poll_output(&mut self, now_ns: u64, out: &mut Vec<u8>) {
        self.out.take_ready(now_ns, usize::MAX, out);
    }
}
