//! Writing the imported session: metadata records, IMU / magnetometer / temperature samples,
//! and session events for labelled windows.
//!
//! Log time is the file's time minus its first time stamp (the session clock starts at 0);
//! `header.stamp` keeps the file's own clock. Events are written in log-time order with the
//! samples: `*_BEGIN` just before a window's first sample, `*_END` (stamped with the window's
//! last sample) just before the first sample after it.

use std::fs::File;
use std::io::BufWriter;

use imurig_schemas::{
    EventKind, Header, Imu, MagneticField, MetadataMap, SessionEvent, SessionWriter, Temperature,
    Vector3,
};

use super::convert::Parsed;
use super::error::ImportError;
use super::report::ImportedWindow;

/// A label run in progress.
#[derive(Debug, Clone)]
struct OpenWindow {
    w: ImportedWindow,
}

/// The session being written.
pub struct Output {
    writer: SessionWriter<BufWriter<File>>,
    sensor_id: String,
    t0_ns: Option<i64>,
    spin: Box<dyn Fn(&str) -> bool>,
    open: Option<OpenWindow>,
    /// Closed windows.
    pub windows: Vec<ImportedWindow>,
    /// Samples written.
    pub samples: u64,
    /// Log time of the last sample written, ns.
    pub last_log_ns: u64,
    /// The sample rate written in the IMU record, Hz.
    pub rate_hz: f64,
}

impl Output {
    /// Wraps a writer whose metadata has been written.
    pub fn new(
        writer: SessionWriter<BufWriter<File>>,
        sensor_id: String,
        spin: Box<dyn Fn(&str) -> bool>,
    ) -> Self {
        Self {
            writer,
            sensor_id,
            t0_ns: None,
            spin,
            open: None,
            windows: Vec::new(),
            samples: 0,
            last_log_ns: 0,
            rate_hz: 0.0,
        }
    }

    /// Writes a metadata record.
    pub fn metadata(&mut self, name: &str, map: &MetadataMap) -> Result<(), ImportError> {
        self.writer
            .write_metadata(name, map)
            .map_err(ImportError::from)
    }

    fn close_window(&mut self) -> Result<(), ImportError> {
        if let Some(open) = self.open.take() {
            let kind = if open.w.spin {
                EventKind::SpinEnd
            } else {
                EventKind::StaticEnd
            };
            self.event(&open.w, kind)?;
            self.windows.push(open.w);
        }
        Ok(())
    }

    fn event(&mut self, w: &ImportedWindow, kind: EventKind) -> Result<(), ImportError> {
        let at = if matches!(kind, EventKind::StaticEnd | EventKind::SpinEnd) {
            w.end_ns
        } else {
            w.start_ns
        };
        let mut e = SessionEvent::new(at as i64, kind, self.windows.len() as u32);
        e.pose_name.clone_from(&w.label);
        e.sensor_id.clone_from(&self.sensor_id);
        e.message = if w.spin {
            "imported from a label column; spin rate unknown (0)".to_owned()
        } else {
            "imported from a label column".to_owned()
        };
        self.writer.write_event(at, &e).map_err(ImportError::from)
    }

    /// Writes one sample (and opens or closes label windows); `line` is its line in the file.
    pub fn sample(&mut self, p: &Parsed, line: u64) -> Result<(), ImportError> {
        let t0 = *self.t0_ns.get_or_insert(p.stamp_ns);
        // The converter guarantees non-decreasing stamps, so this cannot go negative.
        let log_ns = u64::try_from(p.stamp_ns.saturating_sub(t0)).unwrap_or(0);
        let label = p.label.as_deref().filter(|l| !l.is_empty());
        let same = matches!((&self.open, label), (Some(o), Some(l)) if o.w.label == l);
        if !same {
            self.close_window()?;
            if let Some(l) = label {
                let w = ImportedWindow {
                    label: l.to_owned(),
                    spin: (self.spin)(l),
                    first_line: line,
                    samples: 0,
                    start_ns: log_ns,
                    end_ns: log_ns,
                };
                let kind = if w.spin {
                    EventKind::SpinBegin
                } else {
                    EventKind::StaticBegin
                };
                self.event(&w, kind)?;
                self.open = Some(OpenWindow { w });
            }
        }
        if let Some(o) = &mut self.open {
            o.w.samples += 1;
            o.w.end_ns = log_ns;
        }
        let header = Header::new(p.stamp_ns, self.sensor_id.as_str());
        let mut imu = Imu::new(header.clone(), p.accel_mps2, p.gyro_radps);
        // ROS convention: covariance[0] = -1 marks a field the sensor does not provide.
        if p.accel_mps2[0].is_nan() {
            imu.linear_acceleration_covariance[0] = -1.0;
        }
        if p.gyro_radps[0].is_nan() {
            imu.angular_velocity_covariance[0] = -1.0;
        }
        let Self {
            writer,
            sensor_id: id,
            ..
        } = self;
        let err = ImportError::from;
        writer
            .write_imu(id, log_ns, p.sequence, &imu)
            .map_err(err)?;
        if let Some(m) = p.mag_t {
            let msg = MagneticField {
                header: header.clone(),
                magnetic_field: Vector3::from_array(m),
                magnetic_field_covariance: [0.0; 9],
            };
            writer
                .write_mag(id, log_ns, p.sequence, &msg)
                .map_err(err)?;
        }
        if let Some(t) = p.temp_c {
            let msg = Temperature {
                header,
                temperature: t,
                variance: 0.0,
            };
            writer
                .write_temperature(id, log_ns, p.sequence, &msg)
                .map_err(err)?;
        }
        self.samples += 1;
        self.last_log_ns = log_ns;
        Ok(())
    }

    /// Windows written so far, the open one included.
    pub fn window_count(&self) -> u64 {
        self.windows.len() as u64 + u64::from(self.open.is_some())
    }

    /// Closes the last window, writes `summary` as the record `summary_name`, and finishes
    /// the file.
    pub fn finish(
        mut self,
        summary_name: &str,
        summary: &MetadataMap,
    ) -> Result<Vec<ImportedWindow>, ImportError> {
        self.close_window()?;
        self.metadata(summary_name, summary)?;
        let Self {
            writer, windows, ..
        } = self;
        writer.finish()?;
        Ok(windows)
    }
}
