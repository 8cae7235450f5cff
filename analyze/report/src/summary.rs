//! The report's first screen: the verdict line and the pooled calibration table (per sensor,
//! instrument and range: diag `S`, the largest misalignment and `b`, each with its standard
//! error, the reduced chi-square, the verdict, and a link to the calibration's JSON), plus
//! the calibration JSON files it links to (`DIR/fits/<group>.json`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::analysis::{GroupAnalysis, display_unit, instrument_name, to_display};
use crate::error::{Error, Result};
use crate::table::Table;
use crate::verdict::{FleetRow, fmt};

/// `value ± se`, the value rounded to the standard error's second significant digit (six
/// decimals when the error is zero or unknown).
pub fn pm_se(value: f64, se: f64) -> String {
    if !value.is_finite() {
        return "n/a".to_owned();
    }
    if !(se.is_finite() && se > 0.0) {
        return format!("{value:.6} ± n/a");
    }
    let d = (1 - se.log10().floor() as i32).clamp(0, 9) as usize;
    format!("{value:.d$} ± {se:.d$}")
}

/// The pooled calibration table: one row per group, numbers with their standard errors.
/// The verdict comes right after the group (visible on narrow screens); column 13 holds the
/// relative path of the group's calibration JSON (a link in HTML).
pub fn calibration_table(groups: &[GroupAnalysis], rows: &[FleetRow]) -> Table {
    let mut t = Table::new(
        "calibration",
        "Pooled calibration (fit on all sessions)",
        &[
            "sensor",
            "instrument",
            "range",
            "verdict",
            "S_xx",
            "S_yy",
            "S_zz",
            "misalignment max [mrad]",
            "b_x",
            "b_y",
            "b_z",
            "unit",
            "reduced chi2",
            "fit JSON",
        ],
    )
    .with_note(
        "raw = S * ref + b, calibrated = C * (raw - b), C = S^-1; each value ± its standard \
         error; b in mg (accelerometer) or deg/s (gyroscope); reduced chi2 \"-\" when the fit \
         does not report one. The verdict judges the calibration (residuals, chi-square, \
         uncertainty, repeatability); a raw sensor outside its datasheet tolerance is shown in \
         the fleet table as information.",
    )
    .with_links(13);
    for (g, r) in groups.iter().zip(rows) {
        let i = g.key.instrument();
        let mut row = vec![
            g.key.sensor_id.clone(),
            instrument_name(i).to_owned(),
            g.key.range.clone(),
            r.verdict.clone(),
        ];
        match &g.fleet_cal {
            Some(c) => {
                row.extend((0..3).map(|k| pm_se(c.s[k][k], c.s_std[k][k])));
                let off = (0..3)
                    .flat_map(|a| (0..3).map(move |b| (a, b)))
                    .filter(|(a, b)| a != b)
                    .max_by(|x, y| c.s[x.0][x.1].abs().total_cmp(&c.s[y.0][y.1].abs()));
                row.push(off.map_or_else(
                    || "n/a".to_owned(),
                    |(a, b)| pm_se(c.s[a][b].abs() * 1e3, c.s_std[a][b] * 1e3),
                ));
                row.extend((0..3).map(|k| pm_se(to_display(i, c.b[k]), to_display(i, c.b_std[k]))));
            }
            None => row.extend(std::iter::repeat_n("n/a".to_owned(), 7)),
        }
        row.push(display_unit(i).to_owned());
        row.push(
            r.reduced_chi2
                .map_or_else(|| "-".to_owned(), |v| fmt(Some(v), 2)),
        );
        row.push(if g.fleet_cal.is_some() {
            fit_json_rel(g)
        } else {
            String::new()
        });
        t.push(row);
    }
    t
}

/// `fits/<group slug>.json`, relative to the report directory.
pub fn fit_json_rel(g: &GroupAnalysis) -> String {
    format!("fits/{}.json", g.key.slug())
}

/// Writes each group's fleet calibration as `out/fits/<group>.json` (the `fit` command's
/// format, plus `reduced_chi2` when known); returns the files.
pub fn write_fit_jsons(groups: &[GroupAnalysis], out: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for g in groups {
        let Some(c) = &g.fleet_cal else { continue };
        let path = out.join(fit_json_rel(g));
        let mut v = serde_json::to_value(c).map_err(|e| Error::output(&path, e))?;
        if let (Some(obj), Some(chi2)) = (v.as_object_mut(), g.reduced_chi2) {
            obj.insert("reduced_chi2".to_owned(), chi2.into());
        }
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::output(&path, e))?;
        }
        let text = serde_json::to_string_pretty(&v).map_err(|e| Error::output(&path, e))?;
        std::fs::write(&path, text + "\n").map_err(|e| Error::output(&path, e))?;
        files.push(path);
    }
    Ok(files)
}

/// The verdict line above the table: how many calibrations pass and fail, and how many raw
/// sensors are outside their datasheet tolerance (information).
pub fn verdict_line(rows: &[FleetRow]) -> (bool, String) {
    let failed = rows.iter().filter(|r| !r.passed()).count();
    let outside = rows
        .iter()
        .filter(|r| !r.outside_datasheet.is_empty())
        .count();
    let mut text = format!(
        "{} of {} calibration(s) pass, {failed} FAIL.",
        rows.len() - failed,
        rows.len()
    );
    if outside > 0 {
        let _ = write!(
            text,
            " {outside} raw sensor(s) outside a datasheet tolerance (information: the \
             calibration corrects it; see the fleet table)."
        );
    }
    (failed == 0, text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_rounded_to_their_standard_error() {
        assert_eq!(pm_se(1.012_345_6, 1.2e-5), "1.012346 ± 0.000012");
        assert_eq!(pm_se(12.345, 0.5), "12.35 ± 0.50");
        assert_eq!(pm_se(12.345, 0.0), "12.345000 ± n/a");
        assert_eq!(pm_se(f64::NAN, 1.0), "n/a");
    }
}
