//! Plain-text tables for stdout: the fit summary (sensor, instrument, range, diagonal of `S`,
//! |b|, residual RMS, windows) and the segments of a session.

use std::fmt::Write as _;

use crate::pipeline::FitReport;
use crate::replay::{ReplayedWindow, SessionReplay, WindowOrigin};
use imurig_core::segment::{Disagreement, WindowKind};

/// The fit summary table; failed fits are listed below it.
pub fn fit_table(r: &FitReport) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<12} {:<13} {:<8} {:>9} {:>9} {:>9} {:>11} {:>11} {:>7}  units",
        "sensor", "instrument", "range", "S_xx", "S_yy", "S_zz", "|b|", "resid_rms", "windows"
    );
    for f in &r.fits {
        let c = &f.calibration;
        let b = c.b.iter().map(|v| v * v).sum::<f64>().sqrt();
        let _ = writeln!(
            s,
            "{:<12} {:<13} {:<8} {:>9.5} {:>9.5} {:>9.5} {:>11.4e} {:>11.4e} {:>7}  {}",
            f.key.sensor_id,
            f.key.instrument.as_str(),
            f.key.range,
            c.s[0][0],
            c.s[1][1],
            c.s[2][2],
            b,
            c.residual_rms,
            c.windows_used,
            c.units
        );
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
