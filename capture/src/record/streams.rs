//! Reading every stream continuously: IMU samples, inclinometer readings and (optionally)
//! serial traffic, written to the session as they are read.
//!
//! The recorder's loop calls [`Streams::pump`] after each tick. On the fast simulator
//! `poll_timeout` is zero on the virtual clock (the reads take what is ready and return); on
//! real ports they wait at most `poll_timeout`, so one pump costs a few milliseconds per
//! device. Each IMU sample becomes a
//! `sensor_msgs/Imu` on `/imu/<id>` with the MCAP sequence = the device sequence number and
//! the header stamp = the device clock; the log time is the loop's receive time.
//!
//! Inclinometer lines that do not match the device format exactly are rejected by the
//! driver (never logged as readings); the loop inclinometer's readings are screened for
//! plausibility where the positioning loop consumes them (`positioning`). Both counts are
//! kept per inclinometer and reported in the summary notes ([`Streams::sync_line_notes`]).

use std::collections::{BTreeMap, VecDeque};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use imurig_protocol::clock::ClockHandle;
use imurig_schemas::{
    Header, Imu, InclinometerReading as InclMsg, MagneticField, SerialTraffic, SessionWriter,
    Temperature, Time, Vector3,
};

use crate::drivers::imu::ImuReading;
use crate::drivers::inclinometer::{Inclinometer, InclinometerReading};
use crate::drivers::{Direction, TapFn};
use crate::error::Result;

use super::calibrate::z_rate::Track;
use super::imu_reader::ImuReader;

/// Loop-inclinometer readings kept for the positioning loop (more than it asks for at
/// once, rejected readings included: `3 n + 10` with n = 20 at the first home).
pub const LOOP_READINGS_KEPT: usize = 128;

/// Counters of one IMU stream.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImuTally {
    /// Samples written.
    pub samples: u64,
    /// Samples with a saturated accelerometer or gyroscope while Z was spinning.
    pub saturated_in_spin: u64,
    /// Samples with a saturated accelerometer or gyroscope while static.
    pub saturated_static: u64,
    /// Log time of the last sample, ns.
    pub last_ns: Option<u64>,
    /// Longest gap between two samples (or from the start), ns.
    pub longest_gap_ns: u64,
}

/// One IMU being read.
pub struct ImuStream {
    /// Sensor id.
    pub id: String,
    /// The driver and how it is read.
    pub source: ImuReader,
    /// Counters.
    pub tally: ImuTally,
    next_temperature_ns: u64,
    /// The temperatures written (`(log time ns, deg C)`, one a second, the last
    /// [`TEMPERATURE_HISTORY`]): what a chamber step watches settle.
    pub temperatures: VecDeque<(u64, f64)>,
}

/// Temperature readings kept per IMU (one an hour at one a second).
pub const TEMPERATURE_HISTORY: usize = 3600;

/// One inclinometer being read.
pub struct InclStream {
    /// Name (`fork`, `base`).
    pub name: String,
    /// The driver.
    pub device: Inclinometer,
    /// Readings written.
    pub readings: u64,
}

/// Serial traffic captured by the tap, waiting to be written.
pub type SerialBuffer = Arc<Mutex<Vec<(u64, SerialTraffic)>>>;

/// A tap that stamps traffic with the session clock into `buffer`.
pub fn serial_tap(clock: ClockHandle, buffer: SerialBuffer) -> TapFn {
    Arc::new(move |device: &str, dir: Direction, bytes: &[u8]| {
        let now = clock.now().as_ns();
        let msg = SerialTraffic {
            stamp: Time::from_ns(now as i64),
            device: device.to_string(),
            direction: match dir {
                Direction::Tx => imurig_schemas::Direction::Tx,
                Direction::Rx => imurig_schemas::Direction::Rx,
            },
            data: bytes.to_vec(),
        };
        if let Ok(mut b) = buffer.lock() {
            b.push((now, msg));
        }
    })
}

/// Everything the recorder reads continuously.
pub struct Streams {
    /// IMUs in configuration order.
    pub imus: Vec<ImuStream>,
    /// Inclinometers by name order.
    pub inclinometers: Vec<InclStream>,
    /// Longest wait per read.
    pub poll_timeout: Duration,
    /// Name of the inclinometer that closes the positioning loop.
    pub loop_name: Option<String>,
    /// Recent readings of the loop inclinometer (log time, reading), newest last.
    pub loop_readings: VecDeque<(u64, InclinometerReading)>,
    /// Base inclinometer readings while static: (sum x, sum y, count), degrees.
    pub base_static: (f64, f64, u64),
    /// Largest |angle| of the base inclinometer while spinning, degrees.
    pub base_spin_max_deg: f64,
    /// Captured serial traffic (with `--log-serial`).
    pub serial: Option<SerialBuffer>,
    /// Z is spinning (saturation counts as a spin warning).
    pub spinning: bool,
    /// While set, every IMU's gyro samples are also kept here by sensor id (device time s,
    /// or log time where the IMU has no clock; rad/s): the Z ratio step integrates them.
    pub gyro_tap: Option<BTreeMap<String, Track>>,
}

fn imu_message(id: &str, stamp_ns: u64, r: &ImuReading) -> Imu {
    let stamp = r.device_time_ns.unwrap_or(stamp_ns);
    Imu::new(Header::new(stamp as i64, id), r.accel_mps2, r.gyro_radps)
}

fn incl_message(name: &str, now_ns: u64, r: &InclinometerReading) -> InclMsg {
    InclMsg {
        header: Header::new(now_ns as i64, name),
        angle_x_rad: if r.x_valid { r.angle_x_rad } else { f64::NAN },
        angle_y_rad: if r.y_valid { r.angle_y_rad } else { f64::NAN },
        x_valid: r.x_valid,
        y_valid: r.y_valid,
        temperature_c: r.temperature_c.unwrap_or(f64::NAN),
        raw_line: r.raw_line.clone(),
    }
}

impl ImuStream {
    /// Wrap a source.
    pub fn new(id: String, source: ImuReader) -> Self {
        Self {
            id,
            source,
            tally: ImuTally::default(),
            next_temperature_ns: 0,
            temperatures: VecDeque::new(),
        }
    }
}

impl Streams {
    /// Read everything available now and write it with log time `now_ns`.
    pub fn pump(&mut self, now_ns: u64, w: &mut SessionWriter) -> Result<()> {
        let mut batch = Vec::new();
        for s in &mut self.imus {
            batch.clear();
            s.source.drain(now_ns, self.poll_timeout, &mut batch)?;
            for (t_ns, r) in &batch {
                let t_ns = *t_ns;
                let msg = imu_message(&s.id, t_ns, r);
                w.write_imu(&s.id, t_ns, r.sequence, &msg)?;
                if let Some(tap) = &mut self.gyro_tap {
                    let sample = (r.device_time_ns.unwrap_or(t_ns) as f64 * 1e-9, r.gyro_radps);
                    match tap.get_mut(&s.id) {
                        Some(track) => track.push(sample),
                        None => {
                            tap.insert(s.id.clone(), vec![sample]);
                        }
                    }
                }
                if let Some(m) = r.mag_t {
                    let mag = MagneticField {
                        header: msg.header.clone(),
                        magnetic_field: Vector3::from_array(m),
                        magnetic_field_covariance: [0.0; 9],
                    };
                    w.write_mag(&s.id, t_ns, r.sequence, &mag)?;
                }
                if let Some(t) = r.temperature_c
                    && t_ns >= s.next_temperature_ns
                {
                    let temp = Temperature {
                        header: msg.header.clone(),
                        temperature: t,
                        variance: 0.0,
                    };
                    w.write_temperature(&s.id, t_ns, r.sequence, &temp)?;
                    s.next_temperature_ns = t_ns + 1_000_000_000;
                    if s.temperatures.len() == TEMPERATURE_HISTORY {
                        s.temperatures.pop_front();
                    }
                    s.temperatures.push_back((t_ns, t));
                }
                let t = &mut s.tally;
                t.samples += 1;
                if r.accel_saturated || r.gyro_saturated {
                    if self.spinning {
                        t.saturated_in_spin += 1;
                    } else {
                        t.saturated_static += 1;
                    }
                }
                t.longest_gap_ns = t
                    .longest_gap_ns
                    .max(t_ns.saturating_sub(t.last_ns.unwrap_or(0)));
                t.last_ns = Some(t_ns);
            }
        }
        for s in &mut self.inclinometers {
            for _ in 0..1000 {
                let Some(r) = s.device.next_reading(self.poll_timeout)? else {
                    break;
                };
                w.write_inclinometer(&s.name, now_ns, &incl_message(&s.name, now_ns, &r))?;
                s.readings += 1;
                if self.loop_name.as_deref() == Some(s.name.as_str()) {
                    self.loop_readings.push_back((now_ns, r.clone()));
                    while self.loop_readings.len() > LOOP_READINGS_KEPT {
                        self.loop_readings.pop_front();
                    }
                }
                if s.name == "base" && r.x_valid && r.y_valid {
                    let (x, y) = (r.angle_x_rad.to_degrees(), r.angle_y_rad.to_degrees());
                    if self.spinning {
                        self.base_spin_max_deg = self.base_spin_max_deg.max(x.abs().max(y.abs()));
                    } else {
                        self.base_static.0 += x;
                        self.base_static.1 += y;
                        self.base_static.2 += 1;
                    }
                }
            }
        }
        self.write_serial(w)
    }

    /// Write the captured serial traffic.
    pub fn write_serial(&mut self, w: &mut SessionWriter) -> Result<()> {
        let Some(buf) = &self.serial else {
            return Ok(());
        };
        let items = match buf.lock() {
            Ok(mut b) => std::mem::take(&mut *b),
            Err(_) => Vec::new(),
        };
        for (t, msg) in items {
            w.write_serial(t, &msg)?;
        }
        Ok(())
    }

    /// The stream of the loop inclinometer.
    pub fn loop_stream(&mut self) -> Option<&mut InclStream> {
        let name = self.loop_name.as_deref()?;
        self.inclinometers.iter_mut().find(|s| s.name == name)
    }

    /// Keep one summary note per inclinometer with rejected lines or readings up to date
    /// (replaced in `notes` when its counts change; nothing to do otherwise).
    pub fn sync_line_notes(&mut self, notes: &mut Vec<String>) {
        for s in &mut self.inclinometers {
            if !s.device.take_counts_changed() {
                continue;
            }
            let note = super::summary::inclinometer_line_note(
                &s.name,
                s.readings,
                s.device.rejected_lines(),
                s.device.implausible_readings(),
                s.device.last_rejected(),
            );
            let prefix = super::summary::inclinometer_note_prefix(&s.name);
            match notes.iter_mut().find(|n| n.starts_with(&prefix)) {
                Some(n) => *n = note,
                None => notes.push(note),
            }
        }
    }

    /// The loop inclinometer readings logged at or after `since_ns`.
    pub fn loop_readings_since(&self, since_ns: u64) -> Vec<InclinometerReading> {
        self.loop_readings
            .iter()
            .filter(|(t, _)| *t >= since_ns)
            .map(|(_, r)| r.clone())
            .collect()
    }
}
