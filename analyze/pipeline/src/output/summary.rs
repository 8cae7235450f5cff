//! `summary.json`: the sessions read (truncation, totals, notes), the calibrations written,
//! the fits that could not be made and why, and the list of problems (data lost or skipped).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::output::calibration_file_name;
use crate::pipeline::{FitReport, SkippedFit};
use crate::replay::{SegmentationUsed, SensorTotals};
use imurig_core::fit::{CONVENTION, Method, Skipped};

/// Where a truncated file stops.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct TruncationSummary {
    /// First byte not part of a complete record.
    pub offset: u64,
    /// File size.
    pub file_len: u64,
    /// Complete chunks read.
    pub complete_chunks: u64,
    /// What was found there.
    pub reason: String,
}

/// One session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionSummary {
    /// The file as given.
    pub path: String,
    /// Session id.
    pub session_id: String,
    /// Markers or signals (with the reason).
    pub segmentation: SegmentationUsed,
    /// `null` for a complete file.
    pub truncated: Option<TruncationSummary>,
    /// Totals per sensor.
    pub sensors: BTreeMap<String, SensorTotals>,
    /// Windows found (all sensors).
    pub windows: usize,
    /// Notes (faults, unmatched markers, missing records).
    pub notes: Vec<String>,
}

/// One calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSummary {
    /// Sensor id.
    pub sensor_id: String,
    /// `accelerometer` or `gyroscope`.
    pub instrument: String,
    /// Range label.
    pub range: String,
    /// File name inside the output directory.
    pub file: String,
    /// Windows used.
    pub windows_used: usize,
    /// Residual RMS.
    pub residual_rms: f64,
    /// Reduced chi-square (rig).
    pub reduced_chi2: Option<f64>,
    /// Condition number of the design (rig).
    pub condition: Option<f64>,
    /// Sessions pooled.
    pub sessions: Vec<String>,
    /// Windows left out.
    pub skipped_windows: Vec<Skipped>,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Version of `imurig-analyze`.
    pub software_version: String,
    /// Method.
    pub method: Method,
    /// The sensor model's convention.
    pub convention: String,
    /// Sessions read.
    pub sessions: Vec<SessionSummary>,
    /// Calibrations written.
    pub calibrations: Vec<CalibrationSummary>,
    /// Fits that could not be made.
    pub skipped_fits: Vec<SkippedFit>,
    /// Data lost or skipped, one line each (exit code 3 when not empty).
    pub problems: Vec<String>,
    /// Information that is not a loss (e.g. an instrument not recorded).
    pub notes: Vec<String>,
}

/// Builds the summary of a fit.
pub fn summary_of(r: &FitReport) -> Summary {
    Summary {
        software_version: env!("CARGO_PKG_VERSION").to_owned(),
        method: r.method,
        convention: CONVENTION.to_owned(),
        sessions: r
            .sessions
            .iter()
            .map(|s| SessionSummary {
                path: s.path.display().to_string(),
                session_id: s.session_id.clone(),
                segmentation: s.segmentation.clone(),
                truncated: s.truncated.as_ref().map(|t| TruncationSummary {
                    offset: t.offset,
                    file_len: t.file_len,
                    complete_chunks: t.complete_chunks,
                    reason: t.reason.clone(),
                }),
                sensors: s.sensors.clone(),
                windows: s.windows.len(),
                notes: s.notes.clone(),
            })
            .collect(),
        calibrations: r
            .fits
            .iter()
            .map(|f| CalibrationSummary {
                sensor_id: f.key.sensor_id.clone(),
                instrument: f.key.instrument.as_str().to_owned(),
                range: f.key.range.clone(),
                file: calibration_file_name(&f.key),
                windows_used: f.calibration.windows_used,
                residual_rms: f.calibration.residual_rms,
                reduced_chi2: f.reduced_chi2,
                condition: f.condition,
                sessions: f.calibration.sessions.clone(),
                skipped_windows: f.skipped_windows.clone(),
            })
            .collect(),
        skipped_fits: r.skipped_fits.clone(),
        problems: r.problems(),
        notes: r.notes.clone(),
    }
}
