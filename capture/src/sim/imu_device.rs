//! Simulated IMU on its own line: streams "IRF1" frames (see [`super::imu_frame`]) and
//! answers the text commands `RA<g>`, `RG<dps>`, `GO`, `ST`, `ID` with `OK`/`ERR`.

use super::imu_frame::{ImuFrame, encode_frame};
use super::imu_model::ImuModel;
use super::port::{Device, TimedBytes};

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
        }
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
        self.out.push(t_ns, &encode_frame(frame));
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

impl Device for SimImu {
    fn on_bytes(&mut self, now_ns: u64, bytes: &[u8]) {
        for &b in bytes {
            if b == b'\r' {
                let line = String::from_utf8_lossy(&self.inbuf).into_owned();
                self.inbuf.clear();
                self.handle(now_ns, &line);
            } else if self.inbuf.len() < 64 {
                self.inbuf.push(b);
            }
        }
    }

    fn poll_output(&mut self, now_ns: u64, out: &mut Vec<u8>) {
        self.out.take_ready(now_ns, usize::MAX, out);
    }
}
