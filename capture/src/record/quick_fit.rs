//! The quick fit shown at the end of a session: the analyzer's `rig` method on the finished
//! file ([`imurig_pipeline::quick_fit`]), one calibration per sensor, instrument and range.

use std::path::Path;

use imurig_core::Calibration;

/// Fit lines and problems (skipped windows, failed fits) for `path`; an unreadable file
/// gives one problem line.
pub fn quick_fit_lines(path: &Path) -> (Vec<Calibration>, Vec<String>) {
    match imurig_pipeline::quick_fit(path) {
        Ok(report) => {
            let lines = report.fits.iter().map(|f| f.calibration.clone()).collect();
            (lines, report.problems())
        }
        Err(e) => (Vec::new(), vec![format!("quick fit failed: {e}")]),
    }
}
