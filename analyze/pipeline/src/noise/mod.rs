//! `imurig-analyze noise`: the Allan deviation of the long static window(s) of sessions and
//! the IEEE 952 noise terms per sensor, instrument, range and axis (docs/NOISE.md).
//!
//! One streaming pass per session ([`pass`]): every `STATIC_BEGIN..STATIC_END` window feeds
//! one Allan accumulator per sensor, instrument and axis (after a settle margin at its start);
//! the longest window per sensor is kept. A session without static markers (an imported
//! static log, for instance) is taken whole. Memory is bounded per open window (see
//! `imurig_core::noise::allan`), not by the recording length. Then [`analyze_sessions`] fits
//! each curve (`imurig_core::noise::fit`) and [`output`] writes `noise.json`, the curve CSV and
//! the stdout table.
//!
//! Samples are the session's SI values (m/s^2, rad/s). Allan cluster times assume uniform
//! sampling at the window's mean rate (samples over log-time span); dropped samples shorten
//! the record but are not interpolated.

pub mod output;
pub mod pass;

use std::path::{Path, PathBuf};

use imurig_core::noise::fit::{NoiseFit, fit_noise};

use crate::error::{Error, Result};
use pass::WindowCurves;

/// Options of the noise analysis.
#[derive(Debug, Clone)]
pub struct NoiseOptions {
    /// Seconds left out at the start of each static window (settling after the move).
    pub settle_s: f64,
    /// Fewest samples a window must hold to be analysed.
    pub min_samples: u64,
    /// Largest cluster size computed fully overlapping (see `imurig_core::noise::allan`).
    pub exact_max_m: usize,
    /// Progress on stderr (a spinner with the message count) when stderr is a terminal.
    pub progress: bool,
    /// `sensor_msgs/msg/Imu` topics to read (empty: every one); any ROS 2 MCAP file or
    /// rosbag2 directory is read, imurig metadata or not.
    pub imu_topics: Vec<String>,
}

impl Default for NoiseOptions {
    fn default() -> Self {
        Self {
            settle_s: 5.0,
            min_samples: 1000,
            exact_max_m: imurig_core::noise::allan::DEFAULT_EXACT_MAX_M,
            progress: false,
            imu_topics: Vec::new(),
        }
    }
}

/// `accel` or `gyro`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum NoiseInstrument {
    /// Accelerometer, m/s^2.
    Accel,
    /// Gyroscope, rad/s.
    Gyro,
}

impl NoiseInstrument {
    /// The contract's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Accel => "accel",
            Self::Gyro => "gyro",
        }
    }

    /// SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            Self::Accel => "m/s^2",
            Self::Gyro => "rad/s",
        }
    }
}

/// The analysis of one sensor, instrument and range.
#[derive(Debug, Clone)]
pub struct NoiseResult {
    /// Session file.
    pub session: PathBuf,
    /// Sensor id.
    pub sensor: String,
    /// Instrument.
    pub instrument: NoiseInstrument,
    /// Full scale (g or deg/s; 0 = unknown).
    pub range: f64,
    /// The window used (`pose name`, or `whole recording`).
    pub window: String,
    /// Samples used.
    pub n_samples: u64,
    /// Mean sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Span of the samples used, s.
    pub duration_s: f64,
    /// Fit per axis x, y, z.
    pub axes: [NoiseFit; 3],
}

/// The analysis of several sessions, and what was left out.
#[derive(Debug, Clone, Default)]
pub struct NoiseReport {
    /// One result per sensor, instrument and range (the longest window over all sessions).
    pub results: Vec<NoiseResult>,
    /// What was skipped and why.
    pub notes: Vec<String>,
}

fn fit_curves(w: &WindowCurves, session: &Path) -> Result<Vec<NoiseResult>> {
    let mut out = Vec::new();
    for (instrument, curves) in [
        (NoiseInstrument::Accel, &w.accel),
        (NoiseInstrument::Gyro, &w.gyro),
    ] {
        let Some(curves) = curves else { continue };
        let fit = |i: usize| {
            fit_noise(&curves[i]).map_err(|e| Error::BadSession {
                path: session.display().to_string(),
                message: format!(
                    "{} {} axis {}: {e}",
                    w.sensor,
                    instrument.name(),
                    ["x", "y", "z"][i]
                ),
            })
        };
        out.push(NoiseResult {
            session: session.to_path_buf(),
            sensor: w.sensor.clone(),
            instrument,
            range: match instrument {
                NoiseInstrument::Accel => f64::from(w.accel_range_g),
                NoiseInstrument::Gyro => f64::from(w.gyro_range_dps),
            },
            window: w.label.clone(),
            n_samples: w.n_samples,
            sample_rate_hz: w.rate_hz,
            duration_s: w.duration_s,
            axes: [fit(0)?, fit(1)?, fit(2)?],
        });
    }
    Ok(out)
}

/// Analyses every session and keeps, per sensor, instrument and range, the longest window.
pub fn analyze_sessions(paths: &[PathBuf], opts: &NoiseOptions) -> Result<NoiseReport> {
    if paths.is_empty() {
        return Err(Error::invalid(
            "SESSION",
            "at least one session file",
            "none",
        ));
    }
    let mut report = NoiseReport::default();
    for path in paths {
        let pass = pass::run(path, opts)?;
        report.notes.extend(pass.notes);
        for w in &pass.windows {
            for r in fit_curves(w, path)? {
                let same = report.results.iter().position(|o| {
                    o.sensor == r.sensor
                        && o.instrument == r.instrument
                        && o.range.to_bits() == r.range.to_bits()
                });
                match same {
                    Some(i) if report.results[i].duration_s >= r.duration_s => {
                        report.notes.push(format!(
                            "{} {} {}: a shorter window in {} left out",
                            r.sensor,
                            r.instrument.name(),
                            r.range,
                            path.display()
                        ));
                    }
                    Some(i) => report.results[i] = r,
                    None => report.results.push(r),
                }
            }
        }
    }
    if report.results.is_empty() {
        let why = if report.notes.is_empty() {
            "none in the given sessions".to_owned()
        } else {
            format!("none usable: {}", report.notes.join("; "))
        };
        return Err(Error::invalid(
            "SESSION",
            "a static window (or a static recording) with IMU samples",
            why,
        ));
    }
    report
        .results
        .sort_by(|a, b| (&a.sensor, a.instrument).cmp(&(&b.sensor, b.instrument)));
    Ok(report)
}
