//! What the report reads: per-session, per-sensor window means with their rig references
//! ([`SessionWindows`]), optional decimated time series for the timeline plot
//! ([`TimelineSeries`]), and calibrations from earlier `fit` runs.
//!
//! These are plain serde types so a replay, a notebook or a test can produce them. On disk a
//! report input is a JSON file holding one [`SessionWindows`], an array of them, or a
//! [`ReportInput`] object; a [`Calibration`] JSON (from `imurig-analyze fit`) is recognised by
//! its `convention` field and feeds the repeatability and fleet tables only (it carries no
//! window means, so no percent errors).
//!
//! A `fit` output directory is read through its `<sensor>_windows.csv` files (window means,
//! per-axis sample standard deviations, references, used flag): each becomes
//! [`SessionWindows`] per session, instrument and range, with `cov_of_mean = diag(std^2) / n`
//! (the CSV has no cross-axis covariances, so weights differ slightly from the fit command's)
//! and the reference norm as the percent-error denominator. The calibration JSONs next to such
//! CSVs are the pooled fits of the same windows and are not read again. Session files give the
//! exact figures; the CSV route is for when only a fit directory is at hand.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use imurig_core::fit::rig::RigOptions;
use imurig_core::fit::{Calibration, Instrument};
use imurig_core::segment::WindowKind;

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
    /// Spin windows: the angle turned at the reference rate, rad
    /// ([`imurig_core::fit::rig::turn_of`]), so that the report's fits average the
    /// horizontal Earth-rate floor over the turn as `fit` does; absent in older inputs (then
    /// the whole floor applies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn_rad: Option<f64>,
    /// How the reference moves with the rig's geometry errors
    /// ([`imurig_core::fit::window_noise::WindowContext::geometry`]), so that the report's
    /// fits share them between windows as `fit` does; absent in older inputs and for rigs
    /// whose chain the geometry model does not know.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometry: Option<[[f64; 3]; imurig_core::fit::window_noise::GEOMETRY_PARAMS]>,
    /// The window's whole error-model context as `fit` builds it
    /// (`imurig_pipeline::pipeline::methods::rig_context`: pose, time, LSB, sample and white
    /// noise, the geometry, tilt, Z-rate, wobble and Earth-rate columns), so that the report's
    /// fits model the window as `fit` does; absent in older inputs and in window tables (then
    /// `turn_rad` and `geometry` above are all there is). The report sets its `recording`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub context: Option<imurig_core::fit::window_noise::WindowContext>,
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
    /// The bias drift `fit` models for this sensor and instrument in this session (from the
    /// session's datasheet values, `imurig_pipeline::pipeline::noise_model::bias_drift`), so
    /// that the report's fits carry it as `fit`'s do; absent in older inputs, window tables
    /// and sessions that state none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bias_drift: Option<imurig_core::fit::window_noise::BiasDrift>,
    /// The rig the session was recorded on (`imurig.rig` name): the report combines the
    /// geometry of one rig's fits only; absent in older inputs and window tables.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<String>,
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

/// Decimated time series of one session for the timeline plot: rig angles, one sensor's
/// norms, and (when collected) the norms of every IMU.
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
    /// Accelerometer norm of every IMU of the session (named by sensor id), g; empty when
    /// only `sensor_id`'s norms were collected.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub accel_norms_g: Vec<NamedSeries>,
    /// Gyroscope norm of every IMU of the session (named by sensor id), deg/s.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gyro_norms_dps: Vec<NamedSeries>,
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
    /// The `rig` fit options (accelerometer, gyroscope) the sessions' own metadata gives
    /// (geometry budget, Earth-rate floor): what a report made from the session files would
    /// use, so that a report reduced from saved inputs fits exactly the same way. `None`:
    /// plain fits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig_options: Option<(RigOptions, RigOptions)>,
    /// Reduced chi-square of given calibrations, by group title (`imu0 accelerometer 2g`):
    /// read from a fit JSON's optional [`CHI2_KEYS`] field (the first given file of a group
    /// that has one).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub calibration_chi2: BTreeMap<String, f64>,
    /// Out-of-sample verification of calibrations (`imurig-analyze verify`'s
    /// `verification.json` given as an input): the report's before/after section.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub verification: Vec<imurig_pipeline::verify::BankVerification>,
    /// Magnetometer calibrations (`imurig-analyze mag`): the magnetometer table.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub magnetometers: Vec<imurig_core::mag::MagCalibration>,
    /// Temperature models (`imurig-analyze thermal`): the temperature table.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub thermal_models: Vec<imurig_core::thermal::ThermalModel>,
}

/// Fields of a fit JSON that may hold its reduced chi-square, in order of preference.
pub const CHI2_KEYS: [&str; 3] = ["reduced_chi2", "chi2_reduced", "chi2_per_dof"];

/// The reduced chi-square a fit JSON reports, if any (see [`CHI2_KEYS`]).
fn reduced_chi2_of(obj: &serde_json::Map<String, serde_json::Value>) -> Option<f64> {
    CHI2_KEYS
        .iter()
        .find_map(|k| obj.get(*k).and_then(serde_json::Value::as_f64))
}

impl ReportInput {
    /// Appends another input.
    pub fn extend(&mut self, other: ReportInput) {
        self.sessions.extend(other.sessions);
        self.calibrations.extend(other.calibrations);
        self.timelines.extend(other.timelines);
        self.notes.extend(other.notes);
        self.verification.extend(other.verification);
        self.magnetometers.extend(other.magnetometers);
        self.thermal_models.extend(other.thermal_models);
        for (k, v) in other.calibration_chi2 {
            self.calibration_chi2.entry(k).or_insert(v);
        }
        match (self.rig_options, other.rig_options) {
            (None, theirs) => self.rig_options = theirs,
            (Some(ours), Some(theirs)) if ours != theirs => self.notes.push(
                "the inputs state different rig fit options (geometry budget, Earth-rate \
                 floor): the first input's are used"
                    .to_string(),
            ),
            _ => {}
        }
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
        if obj.get("instrument").and_then(serde_json::Value::as_str) == Some("magnetometer") {
            input.magnetometers.push(
                serde_json::from_value(v.clone())
                    .map_err(|e| read_err(path, "a magnetometer calibration JSON", e))?,
            );
        } else if obj.contains_key("bias") && obj.contains_key("scale") {
            input.thermal_models.push(
                serde_json::from_value(v.clone())
                    .map_err(|e| read_err(path, "a temperature model JSON", e))?,
            );
        } else if obj.contains_key("convention") {
            let cal: Calibration = serde_json::from_value(v.clone())
                .map_err(|e| read_err(path, "a calibration JSON", e))?;
            if let Some(chi2) = reduced_chi2_of(obj) {
                let instrument = cal.instrument.name();
                let title = format!("{} {instrument} {}", cal.sensor_id, cal.range);
                input.calibration_chi2.insert(title, chi2);
            }
            input.calibrations.push(cal);
        } else if obj.contains_key("banks") && obj.contains_key("pass_sigma") {
            // verification.json (it also has `sessions` and `calibrations`, as paths)
            input.verification = serde_json::from_value(obj["banks"].clone())
                .map_err(|e| read_err(path, "a verification JSON (imurig-analyze verify)", e))?;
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

/// Reduced chi-square per group title from a fit directory's `summary.json`
/// (`calibrations[]` entries with `sensor_id`, `instrument`, `range` and a [`CHI2_KEYS`]
/// field). The index is optional: a missing or unreadable one gives nothing.
pub fn chi2_from_summary(dir: &Path) -> BTreeMap<String, f64> {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let mut out = BTreeMap::new();
    let entries = value
        .get("calibrations")
        .and_then(serde_json::Value::as_array);
    for e in entries.into_iter().flatten() {
        let Some(obj) = e.as_object() else { continue };
        let field = |k: &str| obj.get(k).and_then(serde_json::Value::as_str);
        if let (Some(id), Some(inst), Some(range), Some(chi2)) = (
            field("sensor_id"),
            field("instrument"),
            field("range"),
            reduced_chi2_of(obj),
        ) {
            out.insert(format!("{id} {inst} {range}"), chi2);
        }
    }
    out
}

/// `<sensor>_windows.csv` files of a directory, sorted.
pub fn windows_csvs_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|e| read_err(dir, "a readable directory", e))?;
    let mut files = Vec::new();
    for e in entries {
        let p = e
            .map_err(|e| read_err(dir, "a readable directory", e))?
            .path();
        if p.is_file()
            && p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.ends_with("_windows.csv"))
        {
            files.push(p);
        }
    }
    files.sort();
    Ok(files)
}

/// Parses a fit command's `<sensor>_windows.csv` (sensor id from the file name).
// Long on purpose: one column-by-column reading of the CSV layout that
// `imurig_pipeline::output::windows_csv` writes, in that layout's order, so the two can be
// compared side by side.
#[allow(clippy::too_many_lines)]
pub fn parse_windows_csv(path: &Path, text: &str) -> Result<ReportInput> {
    let sensor = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_suffix("_windows.csv"))
        .ok_or_else(|| read_err(path, "a file named <sensor>_windows.csv", path.display()))?
        .to_owned();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| read_err(path, "a CSV header", e))?
        .iter()
        .map(str::to_owned)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| read_err(path, &format!("a `{name}` column"), header.join(",")))
    };
    let c: Vec<usize> = [
        "session",
        "step",
        "window",
        "kind",
        "instrument",
        "range",
        "n",
        "mean_x",
        "mean_y",
        "mean_z",
        "std_x",
        "std_y",
        "std_z",
        "ref_x",
        "ref_y",
        "ref_z",
        "used",
    ]
    .iter()
    .map(|n| col(n))
    .collect::<Result<_>>()?;
    let mut groups: std::collections::BTreeMap<(String, String, String), SessionWindows> =
        std::collections::BTreeMap::new();
    let mut no_ref = 0usize;
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| read_err(path, "CSV rows", e))?;
        let get = |k: usize| rec.get(c[k]).unwrap_or("");
        let bad = |what: &str, got: &str| {
            read_err(path, &format!("{what} on data row {}", line + 1), got)
        };
        let num = |k: usize| -> Result<f64> {
            get(k).parse::<f64>().map_err(|_| bad("a number", get(k)))
        };
        if get(13).is_empty() {
            no_ref += 1;
            continue;
        }
        let instrument = match get(4) {
            "accelerometer" => Instrument::Accelerometer,
            "gyroscope" => Instrument::Gyroscope,
            other => return Err(bad("accelerometer or gyroscope", other)),
        };
        let kind = match get(3) {
            "static" => WindowKind::Static,
            "spin" => WindowKind::Spin,
            other => return Err(bad("static or spin", other)),
        };
        let n: u64 = get(6).parse().map_err(|_| bad("a sample count", get(6)))?;
        let mean = [num(7)?, num(8)?, num(9)?];
        let std = [num(10)?, num(11)?, num(12)?];
        let reference = [num(13)?, num(14)?, num(15)?];
        let nf = (n.max(1)) as f64;
        let mut cov = [[0.0; 3]; 3];
        for k in 0..3 {
            cov[k][k] = std[k] * std[k] / nf;
        }
        let label = if get(1).is_empty() {
            get(2).to_owned()
        } else {
            let step: u32 = get(1).parse().map_err(|_| bad("a plan step", get(1)))?;
            format!("{step:03}/{}", get(2))
        };
        let key = (get(0).to_owned(), get(4).to_owned(), get(5).to_owned());
        groups
            .entry(key)
            .or_insert_with(|| SessionWindows {
                session: get(0).to_owned(),
                sensor_id: sensor.clone(),
                instrument,
                range: get(5).to_owned(),
                windows: Vec::new(),
                bias_drift: None,
                rig: None,
            })
            .windows
            .push(WindowRecord {
                label,
                kind,
                n,
                mean,
                cov_of_mean: cov,
                reference,
                used: get(16) == "yes" && n > 0,
                reference_magnitude: None,
                turn_rad: None,
                geometry: None,
                context: None,
            });
    }
    let mut input = ReportInput {
        sessions: groups.into_values().collect(),
        ..ReportInput::default()
    };
    if no_ref > 0 {
        input.notes.push(format!(
            "{}: {no_ref} window row(s) without a rig reference left out",
            path.display()
        ));
    }
    Ok(input)
}

/// Reads JSON inputs and fit directories (see the module docs), one file at a time. The
/// calibrations they hold are passed to `calibration` in order as each file is read, and not
/// kept (the returned input's `calibrations` is empty): the report reduces them as they come
/// (`crate::given`), so that thousands of fit results do not accumulate whole. MCAP files
/// are not read here: they go through the session replay.
pub fn read_json_inputs(
    paths: &[PathBuf],
    calibration: &mut dyn FnMut(Calibration),
) -> Result<ReportInput> {
    let mut all = ReportInput::default();
    for p in paths {
        let mut files = Vec::new();
        let mut summary_chi2 = BTreeMap::new();
        if p.is_dir() {
            let csvs = windows_csvs_in(p)?;
            if csvs.is_empty() {
                files = json_files_in(p)?;
                summary_chi2 = chi2_from_summary(p);
            }
            for f in csvs {
                let text =
                    std::fs::read_to_string(&f).map_err(|e| read_err(&f, "a readable file", e))?;
                all.extend(parse_windows_csv(&f, &text)?);
            }
        } else if p.extension().is_some_and(|e| e == "csv") {
            let text = std::fs::read_to_string(p).map_err(|e| read_err(p, "a readable file", e))?;
            all.extend(parse_windows_csv(p, &text)?);
        } else {
            files.push(p.clone());
        }
        for f in files {
            let text =
                std::fs::read_to_string(&f).map_err(|e| read_err(&f, "a readable file", e))?;
            let mut one = parse_input_json(&f, &text)?;
            std::mem::take(&mut one.calibrations)
                .into_iter()
                .for_each(&mut *calibration);
            all.extend(one);
        }
        // After the files: a calibration JSON's own value comes first.
        for (k, v) in summary_chi2 {
            all.calibration_chi2.entry(k).or_insert(v);
        }
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fit_summary_gives_the_reduced_chi_square_of_each_calibration() {
        let dir = tempfile::tempdir().unwrap();
        assert!(chi2_from_summary(dir.path()).is_empty());
        std::fs::write(
            dir.path().join("summary.json"),
            r#"{"calibrations": [
                {"sensor_id": "imu0", "instrument": "accelerometer", "range": "2g",
                 "reduced_chi2": 0.8},
                {"sensor_id": "imu0", "instrument": "gyroscope", "range": "250dps"}
            ]}"#,
        )
        .unwrap();
        let m = chi2_from_summary(dir.path());
        assert_eq!(m.len(), 1);
        assert_eq!(m.get("imu0 accelerometer 2g"), Some(&0.8));
    }
}
