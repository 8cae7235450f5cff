//! Simulated IMU on its own line: streams "IRF1" frames (see [`imurig_protocol::irf1`]) and
//! answers the text commands `RA<g>`, `RG<dps>`, `GO`, `ST`, `ID` with `OK`/`ERR`, and the
//! calibration-register commands of [`imurig_protocol::calreg`] (memory and on-board
//! correction in [`super::onboard_cal`]); or, with
//! a [`CsvWriter`] (in [`super::csv_writer`]), streams delimited text lines (a phone app) and ignores commands.

pub use super::csv_writer::CsvWriter;
use super::device::{Device, TimedBytes};
use super::imu_model::ImuModel;
use super::onboard_cal::{Answer, OnboardCal};
use imurig_protocol::calreg::{self, Instrument};
use imurig_protocol::irf1::{ImuFrame, encode_frame};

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
    /// Calibration memory (IRF1 devices only; a text stream ignores commands).
    pub cal: OnboardCal,
    /// Time (ns) and the fork's orientation in the world at the previous sample: a reading's
    /// rate is the rotation since then over the interval (the sensor averages over its
    /// sample period), so every motion of the output reaches the gyroscope's integral.
    pub last_fork: Option<(u64, nalgebra::Rotation3<f64>)>,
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
            cal: OnboardCal::default(),
            last_fork: None,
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
            let mut frame = *frame;
            self.cal.apply(&mut frame);
            self.out.push(t_ns, &encode_frame(&frame));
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
        if let Some(c) = calreg::parse_command(&cmd) {
            let model = &self.model;
            let offers = |i: Instrument, range: u16| match i {
                Instrument::Accel => model.accel.iter().any(|r| r.range == range),
                Instrument::Gyro => model.gyro.iter().any(|r| r.range == range),
            };
            let answer = match self.cal.handle(c, self.streaming, offers) {
                Answer::Ok => "OK".to_string(),
                Answer::Err => "ERR".to_string(),
                Answer::Text(t) => t,
            };
            self.out.push(now_ns, format!("{answer}\r\n").as_bytes());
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
