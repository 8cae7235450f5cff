//! The quick fit shown at the end of a session: the analyzer's `rig` method on the finished
//! file ([`imurig_pipeline::quick_fit`]), reduced to one line per sensor, instrument and range.

use std::path::Path;

use super::summary::FitLine;

/// Fit lines and problems (skipped windows, failed fits) for `path`; an unreadable file
/// gives one problem line.
pub fn quick_fit_lines(path: &Path) -> (Vec<FitLine>, Vec<String>) {
    match imurig_pipeline::quick_fit(path) {
        Ok(report) => {
            let lines = report
                .fits
                .iter()
                .map(|f| {
                    let c = &f.calibration;
                    FitLine {
                        sensor_id: c.sensor_id.clone(),
                        instrument: f.key.instrument.as_str().to_string(),
                        range: c.range.clone(),
                        windows: c.windows_used,
                        residual_rms: c.residual_rms,
                        units: c.units.clone(),
                        s_diag: [c.s[0][0], c.s[1][1], c.s[2][2]],
                        b: c.b,
                    }
                })
                .collect();
            (lines, report.problems())
        }
        Err(e) => (Vec::new(), vec![format!("quick fit failed: {e}")]),
    }
}
