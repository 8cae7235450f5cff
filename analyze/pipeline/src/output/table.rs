//! Plain-text tables for stdout: the fit summary (per sensor, instrument and range: windows,
//! residual RMS, reduced chi-square, the diagonal of `S` and `b` with standard errors, in the
//! unit style of [`super::display`]) and the segments of a session.

use std::fmt::Write as _;

use crate::pipeline::FitReport;
use crate::replay::{ReplayedWindow, SessionReplay, WindowOrigin};
use imurig_core::segment::{Disagreement, WindowKind};

/// The fit table: one block per calibration in the printed unit style of [`super::display`]
/// (diagonal of `S` and `b` with standard errors, labelled units); failed fits are listed
/// below.
pub fn fit_table(r: &FitReport) -> String {
    let mut s = String::new();
    if !r.fits.is_empty() {
        let _ = writeln!(
            s,
            "fitted S (diagonal) and b, +/- standard error; b and residuals in mg (accelerometer) or deg/s (gyroscope); files are SI"
        );
    }
    for f in &r.fits {
        s.push_str(&super::display::calibration_block(&f.calibration));
    }
    for f in &r.skipped_fits {
        let _ = writeln!(
            s,
            "{:<12} {:<13} {:<8} no fit: {}",
            f.key.sensor_id,
            f.key.instrument.as_str(),
            f.key.range,
            f.reason
        );
    }
    s
}

fn window_line(s: &mut String, w: &ReplayedWindow) {
    let start = w.mean.span_ns.0 as f64 * 1e-9;
    let end = w.mean.span_ns.1 as f64 * 1e-9;
    let flags = w.mean.flags.reasons().join(", ");
    let _ = writeln!(
        s,
        "{:<12} {:<7} {:<8} {:<24} {:>10.3} {:>10.3} {:>8.3} {:>8}  {}",
        w.sensor_id,
        match w.kind() {
            WindowKind::Static => "static",
            WindowKind::Spin => "spin",
        },
        match w.origin {
            WindowOrigin::Markers => "markers",
            WindowOrigin::Signals => "signals",
        },
        w.mean.label,
        start,
        end,
        end - start,
        w.mean.accel.count(),
        if flags.is_empty() { "-" } else { &flags }
    );
}

fn describe(d: &Disagreement) -> String {
    let span = |w: &imurig_core::segment::Window| {
        format!(
            "{} [{:.3}, {:.3}] s",
            w.label,
            w.start_ns as f64 * 1e-9,
            w.end_ns as f64 * 1e-9
        )
    };
    match d {
        Disagreement::NoSignalWindow { marker } => {
            format!("marker window {} has no signal window", span(marker))
        }
        Disagreement::NoMarkerWindow { signal } => {
            format!("signal window {} has no marker window", span(signal))
        }
        Disagreement::Boundary {
            marker,
            start_shift_ns,
            end_shift_ns,
            ..
        } => format!(
            "marker window {}: signal boundaries differ by {:+.3} s (start) and {:+.3} s (end)",
            span(marker),
            *start_shift_ns as f64 * 1e-9,
            *end_shift_ns as f64 * 1e-9
        ),
        Disagreement::Split { marker, pieces } => {
            format!(
                "marker window {} holds {pieces} signal windows",
                span(marker)
            )
        }
    }
}

/// The segments table of one session, with the signal windows and disagreements when both
/// sources were asked for.
pub fn segments_table(r: &SessionReplay) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# {} (session {})", r.path.display(), r.session_id);
    let _ = writeln!(
        s,
        "{:<12} {:<7} {:<8} {:<24} {:>10} {:>10} {:>8} {:>8}  flags",
        "sensor", "kind", "from", "label", "start_s", "end_s", "dur_s", "n"
    );
    for w in r.windows.iter().chain(&r.signal_windows) {
        window_line(&mut s, w);
    }
    for (sensor, ds) in &r.disagreements {
        if ds.is_empty() {
            let _ = writeln!(s, "{sensor}: markers and signals agree");
        }
        for d in ds {
            let _ = writeln!(s, "{sensor}: {}", describe(d));
        }
    }
    s
}
