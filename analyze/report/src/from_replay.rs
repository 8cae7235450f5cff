//! The adapter from the session replay ([`imurig_pipeline::replay`]) to the report's input: every
//! replayed window with a rig reference becomes a [`WindowRecord`] of its sensor, instrument and
//! range (accelerometer: static windows; gyroscope: static and spin windows), labelled
//! `step/label` so that rows match across sessions of the same plan.
//!
//! The denominators of the percent errors are the thesis's: local g (the session's site record;
//! the reference norm without one) for static windows and the commanded rate for spins. The
//! gyroscope fits get the same horizontal Earth-rate floor as `imurig-analyze fit` (see
//! [`imurig_pipeline::pipeline`]), so the report's per-session fits match the fit command's.
//!
//! The replay keeps no samples (memory is bounded by the number of windows), so the time
//! series of the timeline plots come from a second, decimating pass over each file
//! ([`add_timelines`], see [`crate::timeline`]).

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressDrawTarget};

use crate::error::Result;
use crate::input::{ReportInput, SessionWindows, WindowRecord};
use imurig_core::fit::Instrument;
use imurig_core::fit::rig::RigOptions;
use imurig_core::fit::rig::{RigObservation, turn_of};
use imurig_core::fit::window_noise::{BiasDrift, WindowContext};
use imurig_core::segment::WindowKind;
use imurig_core::stats::Welford3;
use imurig_pipeline::pipeline::methods;
use imurig_pipeline::pipeline::{
    FitKey, FitOptions, GeometryBudget, InstrumentKey, earth_rate_floor, noise_model,
};
use imurig_pipeline::replay::sensors::{accel_range_label, gyro_range_label};
use imurig_pipeline::replay::{ReplayOptions, ReplayedWindow, SessionReplay, replay_sessions};

fn rows(m: &nalgebra::Matrix3<f64>) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

fn record(
    label: String,
    kind: WindowKind,
    stats: &Welford3,
    reference: [f64; 3],
    used: bool,
    magnitude: Option<f64>,
    turn_rad: Option<f64>,
) -> WindowRecord {
    let m = stats.mean();
    WindowRecord {
        label,
        kind,
        n: stats.count(),
        mean: [m[0], m[1], m[2]],
        cov_of_mean: rows(&stats.covariance_of_mean()),
        reference,
        used: used && stats.count() > 0,
        reference_magnitude: magnitude,
        turn_rad,
        geometry: None,
        context: None,
    }
}

/// The bias drift `fit` models for `sensor`'s `instrument` at `range` in session `s` alone
/// (the session's datasheet values; no noise file); `None` when it states none.
fn drift_of(
    s: &SessionReplay,
    sensor: &str,
    instrument: Instrument,
    range: &str,
) -> Option<BiasDrift> {
    let key = FitKey {
        sensor_id: sensor.to_owned(),
        instrument: match instrument {
            Instrument::Gyroscope => InstrumentKey::Gyroscope,
            Instrument::Accelerometer => InstrumentKey::Accelerometer,
        },
        range: range.to_owned(),
    };
    let (drift, _) = noise_model::bias_drift(&key, &[s], None);
    (!drift.is_zero()).then_some(drift)
}

/// The error-model context `fit` gives window `w` of session `s` alone
/// ([`methods::rig_context`], the white noise from the session's datasheet values).
fn context(
    s: &SessionReplay,
    w: &ReplayedWindow,
    instrument: Instrument,
    reference: [f64; 3],
) -> WindowContext {
    let (key_instrument, base, range) = match instrument {
        Instrument::Gyroscope => (
            InstrumentKey::Gyroscope,
            RigObservation::gyro(&w.mean, reference.into()).context,
            gyro_range_label(w.gyro_range_dps),
        ),
        Instrument::Accelerometer => (
            InstrumentKey::Accelerometer,
            RigObservation::accel(&w.mean, reference.into()).context,
            accel_range_label(w.accel_range_g),
        ),
    };
    let key = FitKey {
        sensor_id: w.sensor_id.clone(),
        instrument: key_instrument,
        range,
    };
    let pooled = [s];
    let white = noise_model::white_density(&key, &pooled, None);
    methods::rig_context(w, key_instrument, &pooled, white, base)
}

/// Converts replayed sessions (windows and site records) into a report input.
pub fn from_replays(sessions: &[SessionReplay]) -> ReportInput {
    let mut input = ReportInput::default();
    for s in sessions {
        let mut groups: std::collections::BTreeMap<(String, u8, String), SessionWindows> =
            std::collections::BTreeMap::new();
        let g_local = s.site.map(|x| x.gravity_mps2);
        let mut no_ref = 0usize;
        for w in &s.windows {
            let label = match w.step_index {
                Some(step) => format!("{step:03}/{}", w.mean.label),
                None => w.mean.label.clone(),
            };
            let used = w.mean.is_usable();
            let mut push = |instrument: Instrument, range: String, rec: WindowRecord| {
                let tag = u8::from(instrument == Instrument::Gyroscope);
                groups
                    .entry((w.sensor_id.clone(), tag, range.clone()))
                    .or_insert_with(|| SessionWindows {
                        session: s.session_id.clone(),
                        sensor_id: w.sensor_id.clone(),
                        instrument,
                        bias_drift: drift_of(s, &w.sensor_id, instrument, &range),
                        range,
                        windows: Vec::new(),
                        rig: s.rig_name.clone(),
                    })
                    .windows
                    .push(rec);
            };
            if w.kind() == WindowKind::Static {
                match w.accel_reference {
                    Some(r) => {
                        let mut rec = record(
                            label.clone(),
                            w.kind(),
                            &w.mean.accel,
                            r,
                            used,
                            g_local,
                            None,
                        );
                        rec.geometry = w.accel_geometry;
                        rec.context = Some(context(s, w, Instrument::Accelerometer, r));
                        push(
                            Instrument::Accelerometer,
                            accel_range_label(w.accel_range_g),
                            rec,
                        );
                    }
                    None => no_ref += 1,
                }
            }
            if let Some(r) = w.gyro_reference {
                let spin = w.kind() == WindowKind::Spin;
                let magnitude = spin.then(|| w.spin_rate_radps.abs());
                let turn = spin.then(|| turn_of(&w.mean, nalgebra::Vector3::from(r)));
                let mut rec = record(label, w.kind(), &w.mean.gyro, r, used, magnitude, turn);
                rec.geometry = w.gyro_geometry;
                rec.context = Some(context(s, w, Instrument::Gyroscope, r));
                push(
                    Instrument::Gyroscope,
                    gyro_range_label(w.gyro_range_dps),
                    rec,
                );
            }
        }
        if no_ref > 0 {
            input.notes.push(format!(
                "{}: {no_ref} static window(s) without a rig reference left out",
                s.session_id
            ));
        }
        input
            .notes
            .extend(s.notes.iter().map(|n| format!("{}: {n}", s.session_id)));
        if let Some(t) = &s.truncated {
            input.notes.push(format!(
                "{}: file truncated at byte {} of {}: {}",
                s.session_id, t.offset, t.file_len, t.reason
            ));
        }
        input.notes.extend(
            s.stopped_streams()
                .into_iter()
                .map(|n| format!("{}: {n}", s.session_id)),
        );
        input.sessions.extend(groups.into_values());
    }
    input
}

/// The `rig` fit options (accelerometer, gyroscope) that `imurig-analyze fit` uses for these
/// sessions: the same function builds them ([`imurig_pipeline::pipeline::methods::rig_options`]: Earth-rate
/// floor and the sessions' geometry budget), so the report's fits agree with `fit`'s.
pub fn rig_options(sessions: &[SessionReplay]) -> (RigOptions, RigOptions) {
    let opts = FitOptions::default();
    let refs: Vec<&SessionReplay> = sessions.iter().collect();
    let budget = GeometryBudget::of(&refs, &opts.geometry);
    let floor = earth_rate_floor(sessions);
    (
        methods::rig_options(InstrumentKey::Accelerometer, &opts, floor, &budget),
        methods::rig_options(InstrumentKey::Gyroscope, &opts, floor, &budget),
    )
}

/// Replays session files (in parallel) and converts them; the first unreadable file is an
/// error.
pub fn replay_inputs(
    paths: &[PathBuf],
    progress: bool,
) -> Result<(ReportInput, (RigOptions, RigOptions))> {
    let pb = if progress {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    pb.set_message(format!("replaying {} session file(s)", paths.len()));
    pb.enable_steady_tick(std::time::Duration::from_millis(200));
    let mut sessions = Vec::with_capacity(paths.len());
    for r in replay_sessions(paths, &ReplayOptions::default()) {
        sessions.push(r?);
    }
    pb.finish_and_clear();
    sessions.sort_by(|a, b| (&a.session_id, &a.path).cmp(&(&b.session_id, &b.path)));
    Ok((from_replays(&sessions), rig_options(&sessions)))
}

/// Adds one timeline per session file (in parallel, in input order), showing the first IMU in
/// id order; a file whose timeline cannot be read gets a note instead.
pub fn add_timelines(input: &mut ReportInput, paths: &[PathBuf]) {
    use rayon::prelude::*;
    let results: Vec<_> = paths
        .par_iter()
        .map(|p| crate::timeline::collect_timeline(p, None, crate::timeline::TARGET_POINTS))
        .collect();
    let mut timelines = Vec::new();
    for (p, r) in paths.iter().zip(results) {
        match r {
            Ok(Some(t)) => timelines.push(t),
            Ok(None) => {}
            Err(e) => input
                .notes
                .push(format!("{}: no timeline: {e}", p.display())),
        }
    }
    timelines.sort_by(|a, b| a.session.cmp(&b.session));
    input.timelines.extend(timelines);
}
