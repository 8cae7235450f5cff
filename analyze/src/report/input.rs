//! What the report reads: per-session, per-sensor window means with their rig references
//! ([`SessionWindows`]), optional decimated time series for the timeline plot
//! ([`TimelineSeries`]), and calibrations from earlier `fit` runs.
//!
//! These are plain serde types so a replay, a notebook or a test can produce them. On disk a
//! report input is a JSON file holding one [`SessionWindows`], an array of them, or a
//! [`ReportInput`] object; a [`Calibration`] JSON (from `imurig-analyze fit`) is recognised by
//! its `convention` field and feeds the repeatability and fleet tables only (it carries no
//! window means, so no percent errors).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::{Calibration, Instrument};
use crate::segment::WindowKind;

/// One window of one sensor and instrument, reduced to its mean and reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowRecord {
    /// Window label (pose or spin name); rows of the percent-error tables are matched across
    /// sessions by label.
    pub label: String,
    /// Static or spin.
    pub kind: WindowKind,
    /// Samples averaged.
    pub n: u64,
    /// Mean raw reading, SI (m/s^2 or rad/s, nominal device conversion).
    pub mean: [f64; 3],
    /// Covariance of the mean (sample covariance / n), SI squared.
    pub cov_of_mean: [[f64; 3]; 3],
    /// Reference in the sensor frame, SI: specific force (static) or rate vector (spin).
    pub reference: [f64; 3],
    /// False for flagged windows (clipped, dropped, motion, short): left out of fits and tables.
    pub used: bool,
    /// The magnitude the percent error divides by (local g, or the commanded rate), SI; when
    /// absent the norm of `reference` is used.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_magnitude: Option<f64>,
}

impl WindowRecord {
    /// The percent-error denominator.
    pub fn magnitude(&self) -> f64 {
        self.reference_magnitude
            .unwrap_or_else(|| self.reference.iter().map(|v| v * v).sum::<f64>().sqrt())
    }
}

/// The windows of one sensor, instrument and range in one session.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionWindows {
    /// Session id.
    pub session: String,
    /// Sensor id.
    pub sensor_id: String,
    /// Accelerometer or gyroscope.
    pub instrument: Instrument,
    /// Range label, e.g. `"2g"` or `"250dps"`.
    pub range: String,
    /// Windows in session order. Accelerometer: static windows. Gyroscope: spin windows
    /// (the percent-error rows) and static windows (they pin the bias).
    pub windows: Vec<WindowRecord>,
}

/// A span of the timeline shaded as a window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimelineWindow {
    /// Start, s from the session start.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Static or spin.
    pub kind: WindowKind,
    /// Label.
    pub label: String,
}

/// A named series sampled at [`TimelineSeries::t_s`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NamedSeries {
    /// Name (`x`, `y`, `z`, `fork x`, ...).
    pub name: String,
    /// Values, one per time stamp (NaN where there is no reading).
    pub values: Vec<f64>,
}

/// Decimated time series of one session and sensor for the timeline plot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimelineSeries {
    /// Session id.
    pub session: String,
    /// Sensor whose norms are shown.
    pub sensor_id: String,
    /// Time stamps, s from the session start.
    pub t_s: Vec<f64>,
    /// Gimbal angles, degrees.
    pub joints_deg: Vec<NamedSeries>,
    /// Inclinometer angles, degrees (NaN where it cannot read).
    pub inclinometer_deg: Vec<NamedSeries>,
    /// Accelerometer norm, g.
    pub accel_norm_g: Vec<f64>,
    /// Gyroscope norm, deg/s.
    pub gyro_norm_dps: Vec<f64>,
    /// Windows to shade.
    pub windows: Vec<TimelineWindow>,
}

/// Everything one report is built from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReportInput {
    /// Window means per session, sensor, instrument and range.
    #[serde(default)]
    pub sessions: Vec<SessionWindows>,
    /// Calibrations fitted elsewhere (one per session each), used for repeatability and the
    /// fleet table when no window means of that sensor are given.
    #[serde(default)]
    pub calibrations: Vec<Calibration>,
    /// Optional time series for timeline plots.
    #[serde(default)]
    pub timelines: Vec<TimelineSeries>,
    /// Notes from whoever produced the input (truncated files, windows without references).
    #[serde(default)]
    pub notes: Vec<String>,
}

impl ReportInput {
    /// Appends another input.
    pub fn extend(&mut self, other: ReportInput) {
        self.sessions.extend(other.sessions);
        self.calibrations.extend(other.calibrations);
        self.timelines.extend(other.timelines);
        self.notes.extend(other.notes);
    }
}

fn read_err(path: &Path, expected: &str, got: impl std::fmt::Display) -> Error {
    Error::invalid(&format!("report input {}", path.display()), expected, got)
}

/// Parses one JSON file: a [`ReportInput`], a [`SessionWindows`], an array of them, or a
/// [`Calibration`].
pub fn parse_input_json(path: &Path, text: &str) -> Result<ReportInput> {
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| read_err(path, "valid JSON", e))?;
    let one = |v: serde_json::Value| -> Result<ReportInput> {
        let Some(obj) = v.as_object() else {
            return Err(read_err(path, "a JSON object", v));
        };
        let mut input = ReportInput::default();
        if obj.contains_key("convention") {
            let cal: Calibration = serde_json::from_value(v.clone())
                .map_err(|e| read_err(path, "a calibration JSON", e))?;
            input.calibrations.push(cal);
        } else if obj.contains_key("windows") && obj.contains_key("session") {
            let sw: SessionWindows = serde_json::from_value(v.clone())
                .map_err(|e| read_err(path, "session windows JSON", e))?;
            input.sessions.push(sw);
        } else if obj.contains_key("sessions")
            || obj.contains_key("calibrations")
            || obj.contains_key("timelines")
            || obj.contains_key("notes")
        {
            input = serde_json::from_value(v.clone())
                .map_err(|e| read_err(path, "a report input JSON", e))?;
        } else {
            return Err(read_err(
                path,
                "a calibration, session windows or report input object",
                "an object without `convention`, `windows` or `sessions`",
            ));
        }
        Ok(input)
    };
    match value {
        serde_json::Value::Array(items) => {
            let mut all = ReportInput::default();
            for v in items {
                all.extend(one(v)?);
            }
            Ok(all)
        }
        v => one(v),
    }
}

/// JSON files a directory contributes, sorted; `summary.json` (the fit command's index) is
/// skipped because the calibrations it lists are read directly.
pub fn json_files_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| read_err(dir, "a readable directory", e))?;
    let mut files = Vec::new();
    for e in entries {
        let e = e.map_err(|e| read_err(dir, "a readable directory", e))?;
        let p = e.path();
        let is_json = p.extension().is_some_and(|x| x == "json");
        let is_summary = p.file_name().is_some_and(|n| n == "summary.json");
        if p.is_file() && is_json && !is_summary {
            files.push(p);
        }
    }
    files.sort();
    Ok(files)
}

/// Reads JSON inputs from files and directories (see [`parse_input_json`]). MCAP files are
/// not read here: they go through the session replay.
pub fn read_json_inputs(paths: &[PathBuf]) -> Result<ReportInput> {
    let mut all = ReportInput::default();
    for p in paths {
        let files = if p.is_dir() {
            json_files_in(p)?
        } else {
            vec![p.clone()]
        };
        for f in files {
            let text =
                std::fs::read_to_string(&f).map_err(|e| read_err(&f, "a readable file", e))?;
            all.extend(parse_input_json(&f, &text)?);
        }
    }
    Ok(all)
}
