//! Out-of-sample verification: a calibration against an independent fit of a verification
//! run (poses and spin rates the calibration never saw).
//!
//! For each sensor, instrument and range, `cal` is the calibration under test (`raw = S b`
//! convention, `C = S^-1`) and `ver` the fit of the verification session. Two cases:
//! - the sensor applied `cal` on board during the verification run (metadata
//!   `imurig.onboard_calibration`): `ver` fits the calibrated output directly, so the
//!   residual transfer is `E = S_ver` and the residual bias `e = b_ver`;
//! - otherwise the analyzer applies it: `E = C_cal S_ver`, `e = C_cal (b_ver - b_cal)`.
//!
//! A perfect calibration gives `E = I`, `e = 0`. Reported: the percent error of each axis
//! (`100 (E_ii - 1)`), the misalignment (off-diagonal `E_ij`, mrad) and the residual bias,
//! each with its predicted standard deviation `sqrt(std_cal^2 + std_ver^2)` (the two fits are
//! independent in noise; a systematic error common to both runs, such as the rig's frame,
//! makes this conservative) and the normalized error value / predicted std. A bank passes
//! when every normalized error is at most [`PASS_SIGMA`] in magnitude.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use imurig_core::fit::Calibration;

use crate::error::{Error, Result};
use crate::export::read_calibration;

/// Calibrations by (sensor, instrument, range), each with the file it came from.
pub type CalibrationSet = BTreeMap<(String, String, String), (PathBuf, Calibration)>;

/// Largest |normalized error| of a passing bank.
pub const PASS_SIGMA: f64 = 3.0;

/// One quantity with its predicted standard deviation and normalized error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Checked {
    /// The out-of-sample error.
    pub value: f64,
    /// Its predicted standard deviation.
    pub std: f64,
    /// `value / std` (0 when both are 0).
    pub z: f64,
}

impl Checked {
    fn new(value: f64, std: f64) -> Self {
        let z = if std > 0.0 {
            value / std
        } else if value == 0.0 {
            0.0
        } else {
            f64::INFINITY
        };
        Self { value, std, z }
    }
}

/// The verification of one bank.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BankVerification {
    /// Sensor id.
    pub sensor_id: String,
    /// `accelerometer` or `gyroscope`.
    pub instrument: String,
    /// Range label (`2g`, `250dps`).
    pub range: String,
    /// Units of `bias` (the instrument's SI unit).
    pub units: String,
    /// The calibration was applied on board during the verification run.
    pub onboard: bool,
    /// Before: the raw sensor's percent error per axis, `100 (S_cal_ii - 1)` (what the
    /// verification run would show without the calibration).
    pub raw_percent_error: [f64; 3],
    /// After: `100 (E_ii - 1)`, percent, per axis.
    pub percent_error: [Checked; 3],
    /// `E_ij` for `i != j` in mrad, order xy, xz, yx, yz, zx, zy.
    pub misalignment_mrad: [Checked; 6],
    /// Residual bias per axis, SI.
    pub bias: [Checked; 3],
    /// Largest |normalized error| over every quantity.
    pub max_abs_z: f64,
    /// `max_abs_z <= PASS_SIGMA`.
    pub pass: bool,
    /// The calibration file.
    pub calibration: PathBuf,
}

fn m3(a: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| a[i][j])
}

/// Compares one calibration with the fit of its verification run.
pub fn verify_bank(
    cal: &Calibration,
    ver: &Calibration,
    onboard: bool,
    cal_path: &Path,
) -> BankVerification {
    let (e, bias) = if onboard {
        (m3(&ver.s), Vector3::from(ver.b))
    } else {
        let c = m3(&cal.c);
        (
            c * m3(&ver.s),
            c * (Vector3::from(ver.b) - Vector3::from(cal.b)),
        )
    };
    let std = |i: usize, j: usize| cal.s_std[i][j].hypot(ver.s_std[i][j]);
    let percent_error =
        std::array::from_fn(|i| Checked::new(100.0 * (e[(i, i)] - 1.0), 100.0 * std(i, i)));
    let pairs = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)];
    let misalignment_mrad = pairs.map(|(i, j)| Checked::new(1e3 * e[(i, j)], 1e3 * std(i, j)));
    let bias = std::array::from_fn(|k| Checked::new(bias[k], cal.b_std[k].hypot(ver.b_std[k])));
    let max_abs_z = percent_error
        .iter()
        .chain(&misalignment_mrad)
        .chain(&bias)
        .map(|c| c.z.abs())
        .fold(0.0, f64::max);
    BankVerification {
        sensor_id: cal.sensor_id.clone(),
        instrument: cal.instrument.name().to_string(),
        range: cal.range.clone(),
        units: cal.units.clone(),
        onboard,
        raw_percent_error: std::array::from_fn(|i| 100.0 * (cal.s[i][i] - 1.0)),
        percent_error,
        misalignment_mrad,
        bias,
        max_abs_z,
        pass: max_abs_z <= PASS_SIGMA,
        calibration: cal_path.to_path_buf(),
    }
}

/// Every calibration JSON in `dir`, keyed by (sensor, instrument, range).
pub fn read_calibrations(dir: &Path) -> Result<CalibrationSet> {
    let entries = std::fs::read_dir(dir).map_err(|e| {
        Error::invalid(
            "--fits",
            "a directory of calibration files (`imurig-analyze fit --out`)",
            format!("{}: {e}", dir.display()),
        )
    })?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(std::result::Result::ok)
        .map(|e| e.path())
        // `fit` names them <sensor>_<instrument>_<range>.json; summary.json and
        // verification.json sit next to them.
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && p.file_stem()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.contains("_accelerometer_") || n.contains("_gyroscope_"))
        })
        .collect();
    paths.sort();
    let mut out = BTreeMap::new();
    for p in paths {
        let c = read_calibration(&p)?;
        out.insert(
            (
                c.sensor_id.clone(),
                c.instrument.name().to_string(),
                c.range.clone(),
            ),
            (p, c),
        );
    }
    Ok(out)
}

/// The verification of every bank present in both `cal` and `ver`; banks only in one of
/// them are listed in the second value (`"<sensor> <instrument> <range>: why"`).
pub fn verify_all(
    cal: &CalibrationSet,
    ver: &CalibrationSet,
    onboard: &BTreeMap<String, Vec<String>>,
) -> (Vec<BankVerification>, Vec<String>) {
    let mut done = Vec::new();
    let mut missing = Vec::new();
    for (key, (path, c)) in cal {
        let (sensor, instrument, range) = key;
        let Some((_, v)) = ver.get(key) else {
            missing.push(format!(
                "{sensor} {instrument} {range}: not in the verification run's fits"
            ));
            continue;
        };
        // The recorder lists the banks it wrote by range label (`2g`, `250dps`).
        let on = onboard
            .get(sensor)
            .is_some_and(|banks| banks.iter().any(|b| b == range));
        done.push(verify_bank(c, v, on, path));
    }
    for (sensor, instrument, range) in ver.keys().filter(|k| !cal.contains_key(*k)) {
        missing.push(format!(
            "{sensor} {instrument} {range}: fitted in the verification run but no calibration given"
        ));
    }
    (done, missing)
}

/// Which banks (range labels) each sensor applied on board in `sessions`: the recorder's
/// metadata `imurig.onboard_calibration` (`record --write-cal`).
pub fn onboard_applied(sessions: &[PathBuf]) -> Result<BTreeMap<String, Vec<String>>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for p in sessions {
        let r = imurig_schemas::SessionReader::open(p)?;
        if let Some(m) = r.metadata(imurig_schemas::metadata::names::ONBOARD_CALIBRATION) {
            for (sensor, banks) in m {
                out.entry(sensor.clone())
                    .or_default()
                    .extend(banks.split(',').map(|b| b.trim().to_string()));
            }
        }
    }
    Ok(out)
}

/// Writes `verification.json` (layout in `docs/CONTRACTS.md`).
pub fn write_verification(
    path: &Path,
    calibrations: &Path,
    sessions: &[PathBuf],
    banks: &[BankVerification],
    not_verified: &[String],
) -> Result<()> {
    let json = serde_json::json!({
        "calibrations": calibrations,
        "sessions": sessions,
        "pass_sigma": PASS_SIGMA,
        "banks": banks,
        "not_verified": not_verified,
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| Error::output(path, e))?;
    std::fs::write(path, text).map_err(|e| Error::output(path, e))
}

/// The stdout table of a verification.
pub fn verify_table(rows: &[BankVerification]) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "{:<12} {:<13} {:<7} {:<8} {:>26}  {:>9}  {:>9}  {}\n",
        "sensor",
        "instrument",
        "range",
        "applied",
        "percent error x/y/z (z-score)",
        "max mis",
        "max |z|",
        "verdict"
    );
    for r in rows {
        let pe: Vec<String> = r
            .percent_error
            .iter()
            .map(|c| format!("{:+.3}({:+.1})", c.value, c.z))
            .collect();
        let mis = r
            .misalignment_mrad
            .iter()
            .map(|c| c.value.abs())
            .fold(0.0, f64::max);
        let raw = r
            .raw_percent_error
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "{:<12} {:<13} {:<7} {:<8} {:>8.3}% {:>26}  {:>6.3} mrad {:>6.2}  {}",
            r.sensor_id,
            r.instrument,
            r.range,
            if r.onboard { "on board" } else { "analyzer" },
            raw,
            pe.join(" "),
            mis,
            r.max_abs_z,
            if r.pass { "PASS" } else { "FAIL" }
        );
    }
    let _ = writeln!(
        s,
        "raw max = largest percent error of the raw sensor (before); percent error = 100 (E_ii - 1) \
         of the calibrated transfer E on the verification run (after); z = error / predicted \
         std; PASS when every |z| <= {PASS_SIGMA}"
    );
    s
}
