//! From session files to calibrations: replay every file (in parallel), pool the windows of
//! the same sensor, instrument and range over the sessions, and fit each group (in parallel)
//! with the chosen method. Output order is deterministic: sessions sorted by session id and
//! path, groups by sensor id, instrument and range, whatever the number of threads.
//!
//! **Error budget of the `rig` gyroscope fit.** The references leave out the horizontal Earth
//! rate (`7.292115e-5 cos(latitude)` rad/s, direction set by the unknown heading; see
//! `imurig_schemas::rig`). It enters every gyro window as an error of up to that size per axis,
//! so each static gyro window mean gets a standard-deviation floor of `cos(latitude) x
//! 7.292115e-5` per axis (a bound on any component, whatever the heading and pose); a spin
//! window sees that world-fixed vector turn with it, so its mean carries at most the
//! average over the turn, `min(1, 2 / turn angle)` of it
//! ([`RigOptions::world_rate_floor`]). The errors it causes
//! are correlated between windows (one fixed vector seen from each pose), which a per-window
//! floor cannot represent exactly; end to end over 8 seeds (`tests/replay_sessions.rs`) the
//! normalized gyro errors then have a spread of about 1.09 (1.07 without any horizontal Earth
//! rate), the accelerometer's about 1.04. The
//! accelerometer fit has no floor by default ([`RigOptions`]).
//!
//! **Geometry budget of the `rig` fit** (see the README, "Uncertainty budget"). Each session
//! may state its rig's geometry uncertainty in `imurig.rig` (format 1.1: `frame_std_deg`,
//! `spin_axis_std_deg`, `pointing_std_deg`; the recorder writes them from the rig file's
//! `[geometry]`). [`FitOptions::geometry`] overrides them (`--frame-std-deg`, ...). A session
//! that states none (1.0 files, imports) contributes 0. Pooled sessions use the largest value.
//! - `pointing_std_deg` -> [`RigOptions::reference_angle_std_rad`] of both fits: a random
//!   tilt of each pose's reference, shared by the pose's windows in every pooled run, in the
//!   weights; `run_pointing_std_deg` -> [`RigOptions::run_angle_std_rad`]: the part each run
//!   has on its own, shared only within the run.
//! - `frame_std_deg` -> [`RigOptions::frame_std_rad`] of the accelerometer fit: a rotation of
//!   the reference frame common to all windows, a systematic covariance term.
//! - sessions that state the rig's `inclinometer_accuracy_deg` (and `non_orthogonality_std_deg`):
//!   the rig geometry term ([`GeometryBudget::geometry_std_rad`], docs/NOISE.md "Rig
//!   geometry"), which carries the spin axis too (no separate tilt estimate, no frame term by
//!   default).
//! - gyroscope, otherwise: the spin-axis tilt is estimated with `S` and `b` by default
//!   ([`RigOptions::estimate_spin_tilt`], `imurig_core::fit::spin_tilt`), so its common-frame
//!   term is `frame_std` alone; with the estimate off it is `sqrt(frame_std^2 +
//!   spin_axis_std^2)` (the spin axis against the gravity frame adds to the frame error the
//!   gyro sees).
//!
//! The recorder's quick fit at the end of a session is [`quick_fit`].

pub mod choose;
pub mod methods;
pub mod motions;
pub mod noise_model;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use imurig_schemas::rig::earth_rate_horizontal_radps;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::replay::sensors::{accel_range_label, gyro_range_label};
use crate::replay::{ReplayOptions, ReplayedWindow, SessionReplay, replay_sessions};
use imurig_core::fit::rig::{RigOptions, WindowResidual};
use imurig_core::fit::{Calibration, Instrument, Method, Skipped};
use imurig_core::segment::WindowKind;

/// Settings of [`fit_sessions`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Fitting method.
    pub method: Method,
    /// Replay settings.
    pub replay: ReplayOptions,
    /// Options of the `rig` accelerometer fit.
    pub rig_accel: RigOptions,
    /// Options of the `rig` gyroscope fit (the Earth-rate floor is added to `world_rate_floor`).
    pub rig_gyro: RigOptions,
    /// Add the horizontal Earth-rate floor to the gyro windows (see the module docs).
    pub earth_rate_floor: bool,
    /// `ferraris`: signed number of turns of the `x_rot`, `y_rot`, `z_rot` windows about
    /// +x, +y, +z (right-handed); `None`: one turn each, its direction inferred from the data
    /// ([`imurig_core::fit::ferraris::infer_turn_directions`]).
    pub ferraris_turns: Option<[f64; 3]>,
    /// Geometry uncertainty overriding what the sessions state (see the module docs).
    pub geometry: GeometryOverride,
    /// `rig`: noise parameters from a `noise` result (`--noise FILE`); `None`: the sessions'
    /// datasheet values ([`noise_model`]).
    pub noise_file: Option<noise_model::NoiseFile>,
}

/// Geometry uncertainty given on the command line, degrees (1-sigma); `None` = what the
/// sessions state (0 where they state nothing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GeometryOverride {
    /// Common reference-frame rotation, per axis (`--frame-std-deg`).
    pub frame_std_deg: Option<f64>,
    /// Spin axis against the gravity frame, per axis (`--spin-axis-std-deg`).
    pub spin_axis_std_deg: Option<f64>,
    /// Pointing error of each pose, shared by its windows in every run
    /// (`--pointing-std-deg`).
    pub pointing_std_deg: Option<f64>,
    /// The part of each pose's pointing error a run has on its own
    /// (`--run-pointing-std-deg`).
    pub run_pointing_std_deg: Option<f64>,
    /// Zero offset of the loop inclinometer, per axis (`--inclinometer-std-deg`).
    pub inclinometer_accuracy_deg: Option<f64>,
    /// Each non-orthogonality of the axes (`--non-orthogonality-std-deg`).
    pub non_orthogonality_std_deg: Option<f64>,
    /// Relative uncertainty of the Z rate, ppm (`--z-rate-std-ppm`).
    pub z_rate_std_ppm: Option<f64>,
}

/// The geometry budget a fit uses, radians.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GeometryBudget {
    /// Common reference-frame rotation, per axis.
    pub frame_std_rad: f64,
    /// Spin axis against the gravity frame, per axis.
    pub spin_axis_std_rad: f64,
    /// Pointing error of each pose, shared by its windows in every run.
    pub pointing_std_rad: f64,
    /// The part of each pose's pointing error a run has on its own.
    pub run_pointing_std_rad: f64,
    /// Zero offset of the loop inclinometer, per axis.
    pub inclinometer_std_rad: f64,
    /// Each non-orthogonality of the axes.
    pub non_orthogonality_std_rad: f64,
    /// Relative 1-sigma of the Z rate (the rig's Z counts per degree): every spin rate.
    pub spin_rate_rel_std: f64,
    /// 1-sigma of each table-frame component of the base wobble at 250 deg/s.
    pub wobble_std_rad: f64,
}

/// The largest horizontal Earth rate over the sessions' latitudes, rad/s: the per-axis floor
/// of a gyroscope window mean (the heading, and so the horizontal part, is unknown).
pub fn earth_rate_floor(sessions: &[SessionReplay]) -> f64 {
    sessions
        .iter()
        .filter_map(|s| s.site.map(|x| earth_rate_horizontal_radps(x.latitude_deg)))
        .fold(0.0, f64::max)
}

impl GeometryBudget {
    /// The budget of a fit pooling `sessions`: the override where given, else the largest
    /// value the sessions state (0 when none states it).
    pub fn of(sessions: &[&SessionReplay], over: &GeometryOverride) -> Self {
        let largest = |o: Option<f64>, f: fn(&imurig_schemas::RigGeometry) -> Option<f64>| {
            o.unwrap_or_else(|| {
                sessions
                    .iter()
                    .filter_map(|s| f(&s.geometry))
                    .fold(0.0, f64::max)
            })
            .max(0.0)
        };
        let pick = |o, f| largest(o, f).to_radians();
        Self {
            frame_std_rad: pick(over.frame_std_deg, |g| g.frame_std_deg),
            spin_axis_std_rad: pick(over.spin_axis_std_deg, |g| g.spin_axis_std_deg),
            pointing_std_rad: pick(over.pointing_std_deg, |g| g.pointing_std_deg),
            run_pointing_std_rad: pick(over.run_pointing_std_deg, |g| g.run_pointing_std_deg),
            inclinometer_std_rad: pick(over.inclinometer_accuracy_deg, |g| {
                g.inclinometer_accuracy_deg
            }),
            non_orthogonality_std_rad: pick(over.non_orthogonality_std_deg, |g| {
                g.non_orthogonality_std_deg
            }),
            spin_rate_rel_std: largest(over.z_rate_std_ppm, |g| g.z_rate_std_ppm) * 1e-6,
            wobble_std_rad: pick(None, |g| g.wobble_std_deg),
        }
    }

    /// The prior 1-sigma of the rig geometry parameters, rad, in the order of
    /// [`crate::replay::geometry`]: inclinometer offsets, spin-axis tilt, non-orthogonalities.
    /// All 0 when the sessions state no inclinometer accuracy (files from before the
    /// geometry model: their `frame_std_deg` and `pointing_std_deg` carry the old budget).
    pub fn geometry_std_rad(&self) -> [f64; imurig_core::fit::window_noise::GEOMETRY_PARAMS] {
        if self.inclinometer_std_rad == 0.0 && self.non_orthogonality_std_rad == 0.0 {
            return [0.0; imurig_core::fit::window_noise::GEOMETRY_PARAMS];
        }
        let (i, t, n) = (
            self.inclinometer_std_rad,
            self.spin_axis_std_rad,
            self.non_orthogonality_std_rad,
        );
        [i, i, t, t, n, n]
    }
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            method: Method::Rig,
            replay: ReplayOptions::default(),
            rig_accel: RigOptions::default(),
            rig_gyro: RigOptions {
                estimate_spin_tilt: true,
                ..RigOptions::default()
            },
            earth_rate_floor: true,
            ferraris_turns: None,
            geometry: GeometryOverride::default(),
            noise_file: None,
        }
    }
}

/// Identifies one fit.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct FitKey {
    /// Sensor id.
    pub sensor_id: String,
    /// Instrument.
    pub instrument: InstrumentKey,
    /// Range label (`2g`, `250dps`).
    pub range: String,
}

/// [`Instrument`] with an order (accelerometer first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InstrumentKey {
    /// Accelerometer.
    Accelerometer,
    /// Gyroscope.
    Gyroscope,
}

impl InstrumentKey {
    /// The instrument.
    pub fn instrument(self) -> Instrument {
        match self {
            Self::Accelerometer => Instrument::Accelerometer,
            Self::Gyroscope => Instrument::Gyroscope,
        }
    }

    /// `accelerometer` or `gyroscope`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Accelerometer => "accelerometer",
            Self::Gyroscope => "gyroscope",
        }
    }
}

/// A successful fit with its diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedCalibration {
    /// Which fit.
    pub key: FitKey,
    /// The result.
    pub calibration: Calibration,
    /// Reduced chi-square (rig method).
    pub reduced_chi2: Option<f64>,
    /// Condition number of the design (rig method).
    pub condition: Option<f64>,
    /// Per-window residuals (rig method).
    pub residuals: Vec<WindowResidual>,
    /// Windows left out (flagged, or without reference).
    pub skipped_windows: Vec<Skipped>,
    /// `ferraris` gyroscope: the signed turns inferred from the data (when not given).
    pub inferred_turns: Option<[f64; 3]>,
}

/// A fit that could not be made, and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SkippedFit {
    /// Which fit.
    #[serde(flatten)]
    pub key: FitKey,
    /// Why.
    pub reason: String,
    /// Windows left out of it.
    pub skipped_windows: Vec<Skipped>,
}

/// Everything [`fit_sessions`] produced.
#[derive(Debug, Clone)]
pub struct FitReport {
    /// Method used.
    pub method: Method,
    /// The sessions, sorted by session id and path.
    pub sessions: Vec<SessionReplay>,
    /// Successful fits, sorted by key.
    pub fits: Vec<FittedCalibration>,
    /// Fits that failed, sorted by key.
    pub skipped_fits: Vec<SkippedFit>,
    /// Information that is not a loss, e.g. an instrument a session did not record.
    pub notes: Vec<String>,
}

impl FitReport {
    /// Calibrations whose `S` has a negative or near-zero diagonal entry (below a fifth of
    /// the median diagonal magnitude: unit-free, so raw counts work too), one line each with
    /// what to check. Such a calibration is not written unless the user allows it
    /// (`--allow-flip`).
    pub fn flipped_axes(&self) -> Vec<String> {
        let mut out = Vec::new();
        for f in &self.fits {
            let s = &f.calibration.s;
            let mut d = [s[0][0].abs(), s[1][1].abs(), s[2][2].abs()];
            d.sort_by(f64::total_cmp);
            let median = d[1];
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let v = s[i][i];
                if v.is_nan() || v <= 0.2 * median {
                    out.push(format!(
                        "{} {} {}: S[{i}][{i}] = {v:.4} (median |diagonal| {median:.4}): the {axis} \
                         axis reads flipped or dead; check the mounting in the rig file (axis signs), \
                         the sensor's wiring and axis order, and for ferraris the turn directions \
                         (--turns); --allow-flip writes it anyway",
                        f.key.sensor_id,
                        f.key.instrument.as_str(),
                        f.key.range
                    ));
                }
            }
        }
        out
    }

    /// Data lost or skipped (truncated files, streams that stopped mid-session, dropped
    /// samples, skipped windows, failed fits),
    /// one line each; empty when everything was used. A non-empty list means exit code 3.
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        for s in &self.sessions {
            if let Some(t) = &s.truncated {
                out.push(format!(
                    "{}: truncated at byte {} of {} ({}); replayed {} complete chunks",
                    s.path.display(),
                    t.offset,
                    t.file_len,
                    t.reason,
                    t.complete_chunks
                ));
            }
            for stop in s.stopped_streams() {
                out.push(format!("{}: {stop}", s.path.display()));
            }
            for (id, tot) in &s.sensors {
                if tot.dropped > 0 {
                    out.push(format!(
                        "{}: sensor {id}: {} samples dropped (sequence gaps)",
                        s.path.display(),
                        tot.dropped
                    ));
                }
            }
        }
        for f in &self.fits {
            for w in &f.skipped_windows {
                out.push(format!(
                    "{} {} {}: window {} skipped: {}",
                    f.key.sensor_id,
                    f.key.instrument.as_str(),
                    f.key.range,
                    w.label,
                    w.reasons.join(", ")
                ));
            }
        }
        for f in &self.skipped_fits {
            out.push(format!(
                "{} {} {}: no fit: {}",
                f.key.sensor_id,
                f.key.instrument.as_str(),
                f.key.range,
                f.reason
            ));
        }
        out
    }
}

/// Fits with the default options (rig method, event windows) on one finished session: the
/// recorder's quick fit. Errors only on a file that cannot be read as a session.
pub fn quick_fit(path: &Path) -> Result<FitReport> {
    fit_sessions(&[path.to_owned()], &FitOptions::default())
}

/// Replays `paths` in parallel and fits every sensor, instrument and range, pooling sessions.
/// A file that cannot be read is an error ([`Error::Session`] or [`Error::BadSession`],
/// naming the file).
/// A session given twice (by its `imurig.session` `session_id`) is refused
/// ([`check_sessions_once`]).
pub fn fit_sessions(paths: &[PathBuf], opts: &FitOptions) -> Result<FitReport> {
    let mut sessions = Vec::with_capacity(paths.len());
    for r in replay_sessions(paths, &opts.replay) {
        sessions.push(r?);
    }
    check_sessions_once(&sessions)?;
    Ok(fit_replays(sessions, opts))
}

/// The first session id met twice among `items` within the same group `G` (the same session
/// in two groups is fine), with the two items carrying it. `fit` ([`check_sessions_once`])
/// and `report` (per sensor, instrument and range) refuse a session given twice through it:
/// pooled twice, its windows would count double and shrink the uncertainty for nothing.
pub fn repeated_session<'a, G: Ord, T>(
    items: impl IntoIterator<Item = (G, &'a str, T)>,
) -> Option<(G, &'a str, T, T)> {
    let mut seen: BTreeMap<(G, &'a str), T> = BTreeMap::new();
    for (group, id, item) in items {
        match seen.entry((group, id)) {
            std::collections::btree_map::Entry::Occupied(e) => {
                let ((group, id), first) = e.remove_entry();
                return Some((group, id, first, item));
            }
            std::collections::btree_map::Entry::Vacant(e) => {
                e.insert(item);
            }
        }
    }
    None
}

/// Refuses replayed sessions that hold the same session twice (the same file given twice, or
/// a copy): [`Error::InvalidInput`] naming the session id and both files.
pub fn check_sessions_once(sessions: &[SessionReplay]) -> Result<()> {
    let items = sessions
        .iter()
        .map(|s| ((), s.session_id.as_str(), s.path.as_path()));
    match repeated_session(items) {
        None => Ok(()),
        Some(((), id, first, second)) => Err(Error::invalid(
            "sessions",
            "each session once (told apart by the session_id of imurig.session)",
            format!(
                "session {id} twice: {} and {}",
                first.display(),
                second.display()
            ),
        )),
    }
}

/// Fits already replayed sessions.
pub fn fit_replays(mut sessions: Vec<SessionReplay>, opts: &FitOptions) -> FitReport {
    sessions.sort_by(|a, b| (&a.session_id, &a.path).cmp(&(&b.session_id, &b.path)));
    let mut groups: BTreeMap<FitKey, Vec<&ReplayedWindow>> = BTreeMap::new();
    for s in &sessions {
        for w in &s.windows {
            let accel = FitKey {
                sensor_id: w.sensor_id.clone(),
                instrument: InstrumentKey::Accelerometer,
                range: accel_range_label(w.accel_range_g),
            };
            let gyro = FitKey {
                sensor_id: w.sensor_id.clone(),
                instrument: InstrumentKey::Gyroscope,
                range: gyro_range_label(w.gyro_range_dps),
            };
            if w.kind() == WindowKind::Static {
                groups.entry(accel).or_default().push(w);
            }
            groups.entry(gyro).or_default().push(w);
        }
    }
    let (groups, pre_skipped, notes) = split_non_finite(groups);
    let latitude_floor = earth_rate_floor(&sessions);
    // Gravity-norm gyroscope fits need the accelerometer fits first: a second stage.
    let second_stage =
        |k: &FitKey| opts.method == Method::GravityNorm && k.instrument == InstrumentKey::Gyroscope;
    let (later, first): (Vec<_>, Vec<_>) = groups.into_iter().partition(|(k, _)| second_stage(k));
    let sessions_ref = &sessions;
    let mut results: Vec<std::result::Result<FittedCalibration, SkippedFit>> = first
        .par_iter()
        .map(|(key, ws)| methods::fit_group(key, ws, sessions_ref, opts, latitude_floor))
        .collect();
    if !later.is_empty() {
        let accel: BTreeMap<&str, &Calibration> = results
            .iter()
            .filter_map(|r| r.as_ref().ok())
            .filter(|f| f.key.instrument == InstrumentKey::Accelerometer)
            .map(|f| (f.key.sensor_id.as_str(), &f.calibration))
            .rev() // the first accelerometer range of a sensor wins
            .collect();
        let (motions, notes) = motions::collect_motions(sessions_ref);
        let second: Vec<_> = later
            .par_iter()
            .map(|(key, ws)| {
                methods::fit_group_gravity_norm_gyro(
                    key,
                    ws,
                    accel.get(key.sensor_id.as_str()).copied(),
                    &motions,
                )
                .map_err(|mut s| {
                    for n in &notes {
                        s.reason = format!("{}; {n}", s.reason);
                    }
                    s
                })
            })
            .collect();
        results.extend(second);
    }
    let mut fits = Vec::new();
    let mut skipped_fits = Vec::new();
    for r in results {
        match r {
            Ok(mut f) => {
                if let Some(p) = pre_skipped.get(&f.key) {
                    f.skipped_windows.extend(p.iter().cloned());
                }
                fits.push(f);
            }
            Err(mut s) => {
                if let Some(p) = pre_skipped.get(&s.key) {
                    s.skipped_windows.extend(p.iter().cloned());
                }
                skipped_fits.push(s);
            }
        }
    }
    fits.sort_by(|a, b| a.key.cmp(&b.key));
    skipped_fits.sort_by(|a, b| a.key.cmp(&b.key));
    FitReport {
        method: opts.method,
        sessions,
        fits,
        skipped_fits,
        notes,
    }
}

type Groups<'a> = BTreeMap<FitKey, Vec<&'a ReplayedWindow>>;

fn finite_for(w: &ReplayedWindow, instrument: InstrumentKey) -> bool {
    let acc = match instrument {
        InstrumentKey::Accelerometer => &w.mean.accel,
        InstrumentKey::Gyroscope => &w.mean.gyro,
    };
    acc.count() == 0
        || (acc.mean().iter().all(|v| v.is_finite())
            && acc.covariance().iter().all(|v| v.is_finite()))
}

/// Leaves out windows with non-finite statistics (NaN or infinite samples) as skipped windows;
/// a group none of whose windows has finite data is an instrument the sessions did not record
/// (imports write NaN for absent columns): no fit, a note.
fn split_non_finite(
    groups: Groups<'_>,
) -> (Groups<'_>, BTreeMap<FitKey, Vec<Skipped>>, Vec<String>) {
    let mut kept = BTreeMap::new();
    let mut skipped: BTreeMap<FitKey, Vec<Skipped>> = BTreeMap::new();
    let mut notes = Vec::new();
    for (key, ws) in groups {
        let (good, bad): (Vec<_>, Vec<_>) =
            ws.into_iter().partition(|w| finite_for(w, key.instrument));
        if good.is_empty() {
            notes.push(format!(
                "{} {} {}: not recorded (no finite samples); no fit",
                key.sensor_id,
                key.instrument.as_str(),
                key.range
            ));
            continue;
        }
        if !bad.is_empty() {
            skipped.insert(
                key.clone(),
                bad.iter()
                    .map(|w| Skipped {
                        label: pooled_label(w),
                        reasons: vec!["non-finite samples (NaN or infinite)".to_owned()],
                    })
                    .collect(),
            );
        }
        kept.insert(key, good);
    }
    (kept, skipped, notes)
}

/// Label of a window inside a pooled fit: `session/step/label`.
pub fn pooled_label(w: &ReplayedWindow) -> String {
    match w.step_index {
        Some(step) => format!("{}/{step:03}/{}", w.session, w.mean.label),
        None => format!("{}/{}", w.session, w.mean.label),
    }
}

/// Convenience for callers holding an [`Error`] from this module: true when it is bad input.
pub fn is_bad_input(e: &Error) -> bool {
    matches!(e, Error::BadSession { .. } | Error::Session(_))
}
