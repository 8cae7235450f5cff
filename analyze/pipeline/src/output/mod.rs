//! Writing results: one calibration JSON per sensor, instrument and range
//! (`<sensor>_<instrument>_<range>.json`, the [`crate::Calibration`] serde form), `summary.json`
//! ([`summary`]), one window-means CSV per sensor ([`windows_csv`]) and the stdout table
//! ([`table`]). Everything is written in a deterministic order with fixed formatting, so two
//! runs on the same input give byte-identical files.

pub mod display;
pub mod summary;
pub mod table;
pub mod windows_csv;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::pipeline::{FitKey, FitReport};

pub use summary::{Summary, summary_of};
pub use table::{fit_table, segments_table};

/// File name of one calibration.
pub fn calibration_file_name(key: &FitKey) -> String {
    format!(
        "{}_{}_{}.json",
        key.sensor_id,
        key.instrument.as_str(),
        key.range
    )
}

pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).map_err(|e| Error::Output {
        path: path.display().to_string(),
        source: crate::error::SourceError::new(e),
    })
}

pub(crate) fn to_json<T: serde::Serialize>(path: &Path, v: &T) -> Result<Vec<u8>> {
    let mut s = serde_json::to_string_pretty(v).map_err(|e| Error::Output {
        path: path.display().to_string(),
        source: crate::error::SourceError::new(e),
    })?;
    s.push('\n');
    Ok(s.into_bytes())
}

/// Writes every output file of a fit into `dir` (created if needed); returns the paths written.
pub fn write_outputs(report: &FitReport, dir: &Path) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output {
        path: dir.display().to_string(),
        source: crate::error::SourceError::new(e),
    })?;
    let mut written = Vec::new();
    for f in &report.fits {
        let p = dir.join(calibration_file_name(&f.key));
        write_file(&p, &to_json(&p, &f.calibration)?)?;
        written.push(p);
    }
    for (sensor, bytes) in windows_csv::windows_csv(report)? {
        let p = dir.join(format!("{sensor}_windows.csv"));
        write_file(&p, &bytes)?;
        written.push(p);
    }
    let p = dir.join("summary.json");
    write_file(&p, &to_json(&p, &summary_of(report))?)?;
    written.push(p);
    Ok(written)
}
