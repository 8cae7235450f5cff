//! The noise analysis's outputs: `noise.json` (the contract, docs/NOISE.md), `allan.csv` (every
//! curve point with its interval) and the stdout table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use imurig_core::noise::edf::NoiseType;
use imurig_core::noise::fit::{NoiseFit, Param};
use imurig_core::noise::json::{AxisNoise, NoiseEntry, NoiseFile};

use super::{NoiseReport, NoiseResult};
use crate::error::{Error, Result};

/// Axis names in order.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// The report as the `noise.json` contract (`source = allan`).
pub fn noise_file(report: &NoiseReport) -> NoiseFile {
    let mut f = NoiseFile::new("allan");
    f.entries = report
        .results
        .iter()
        .map(|r| NoiseEntry {
            sensor: r.sensor.clone(),
            instrument: r.instrument.name().to_owned(),
            range: r.range,
            sample_rate_hz: r.sample_rate_hz,
            duration_s: r.duration_s,
            axes: AXES
                .iter()
                .zip(&r.axes)
                .map(|(a, fit)| ((*a).to_owned(), AxisNoise::from(fit)))
                .collect(),
        })
        .collect();
    f
}

fn write_err(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::Output {
        path: path.display().to_string(),
        source: crate::error::SourceError::new(e),
    }
}

fn noise_name(t: NoiseType) -> &'static str {
    match t {
        NoiseType::WhitePm => "white_pm",
        NoiseType::WhiteFm => "white_fm",
        NoiseType::FlickerFm => "flicker_fm",
        NoiseType::RandomWalkFm => "random_walk_fm",
    }
}

/// The curves as CSV text: one row per sensor, instrument, range, axis and tau.
pub fn curves_csv(report: &NoiseReport) -> String {
    let mut s = String::from(
        "sensor,instrument,range,axis,unit,m,tau_s,adev,ci_lo,ci_hi,ci_level,edf,noise_type,terms,exact,model_adev\n",
    );
    for r in &report.results {
        for (axis, fit) in AXES.iter().zip(&r.axes) {
            for p in &fit.points {
                let _ = writeln!(
                    s,
                    "{},{},{},{axis},{},{},{:e},{:e},{:e},{:e},{},{:.3},{},{},{},{:e}",
                    r.sensor,
                    r.instrument.name(),
                    r.range,
                    r.instrument.unit(),
                    p.point.m,
                    p.point.tau_s,
                    p.point.adev,
                    p.lo,
                    p.hi,
                    imurig_core::noise::fit::CI_LEVEL,
                    p.edf,
                    noise_name(p.noise),
                    p.point.terms,
                    p.point.exact,
                    p.model
                );
            }
        }
    }
    s
}

/// Writes `noise.json` and `allan.csv` into `dir` (created); returns their paths.
pub fn write_outputs(report: &NoiseReport, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| write_err(dir, e))?;
    let json = dir.join("noise.json");
    let text =
        serde_json::to_string_pretty(&noise_file(report)).map_err(|e| write_err(&json, e))?;
    std::fs::write(&json, text + "\n").map_err(|e| write_err(&json, e))?;
    let csv = dir.join("allan.csv");
    std::fs::write(&csv, curves_csv(report)).map_err(|e| write_err(&csv, e))?;
    Ok(vec![json, csv])
}

fn cell(p: Option<Param>) -> String {
    p.map_or_else(
        || "-".to_owned(),
        |p| format!("{:.3e}±{:.1e}", p.value, p.std),
    )
}

fn row(r: &NoiseResult, axis: &str, f: &NoiseFit) -> String {
    format!(
        "{:<12} {:<5} {:>6} {:<4} {:>20} {:>20} {:>20} {:>20} {:>20} {:>8}",
        r.sensor,
        r.instrument.name(),
        r.range,
        axis,
        cell(f.n),
        cell(f.b),
        match (f.k, f.k_upper) {
            (None, Some(upper)) => format!("<= {upper:.3e}"),
            (k, _) => cell(k),
        },
        cell(f.q),
        cell(f.r),
        f.tau_c_s
            .map_or_else(|| "-".to_owned(), |t| format!("{t:.0}")),
    )
}

/// The stdout table: one row per axis, units and the density convention stated.
pub fn render_table(report: &NoiseReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Noise (IEEE 952) per axis, SI: u = m/s^2 (accel) or rad/s (gyro); N two-sided density \
         (Allan sigma at tau = 1 s), '-' = not resolved, '<= x' = not resolved, 95 % upper bound \
         (K_upper); ± one standard error"
    );
    let _ = writeln!(
        s,
        "{:<12} {:<5} {:>6} {:<4} {:>20} {:>20} {:>20} {:>20} {:>20} {:>8}",
        "sensor",
        "inst",
        "range",
        "axis",
        "N [u/sqrt(Hz)]",
        "B [u]",
        "K [u*sqrt(Hz)]",
        "Q [u*s]",
        "R [u/s]",
        "tau_c[s]"
    );
    for r in &report.results {
        for (axis, f) in AXES.iter().zip(&r.axes) {
            let _ = writeln!(s, "{}", row(r, axis, f));
        }
        let _ = writeln!(
            s,
            "{:<12} {:<5} {:>6}      window '{}': {} samples, {:.1} s at {:.2} Hz",
            "", "", "", r.window, r.n_samples, r.duration_s, r.sample_rate_hz
        );
    }
    s
}
