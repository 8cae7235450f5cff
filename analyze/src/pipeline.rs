//! From session files to calibrations: replay every file (in parallel), pool the windows of
//! the same sensor, instrument and range over the sessions, and fit each group (in parallel)
//! with the chosen method. Output order is deterministic: sessions sorted by session id and
//! path, groups by sensor id, instrument and range, whatever the number of threads.
//!
//! **Error budget of the `rig` gyroscope fit.** The references leave out the horizontal Earth
//! rate (`7.292115e-5 cos(latitude)` rad/s, direction set by the unknown heading; see
//! `imurig_schemas::rig`). It enters every gyro window as an error of up to that size, so each
//! gyro window mean gets a standard-deviation floor of `cos(latitude) x 7.292115e-5 / sqrt(2)`
//! per axis (the RMS of one component of a horizontal vector of unknown azimuth). The
//! accelerometer fit has no floor by default ([`RigOptions`]).
//!
//! The recorder's quick fit at the end of a session is [`quick_fit`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use imurig_schemas::rig::earth_rate_horizontal_radps;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::ferraris::{FACE_LABELS, FerrarisOptions, fit_ferraris_accel};
use crate::fit::gravity_norm::{GravityNormOptions, fit_accel_gravity_norm};
use crate::fit::rig::{RigObservation, RigOptions, WindowResidual, fit_rig};
use crate::fit::{Calibration, CalibrationMeta, Instrument, Method, Skipped, WindowMean};
use crate::replay::sensors::{accel_range_label, gyro_range_label};
use crate::replay::{ReplayOptions, ReplayedWindow, SessionReplay, replay_sessions};
use crate::segment::WindowKind;

/// Settings of [`fit_sessions`].
#[derive(Debug, Clone, PartialEq)]
pub struct FitOptions {
    /// Fitting method.
    pub method: Method,
    /// Replay settings.
    pub replay: ReplayOptions,
    /// Options of the `rig` accelerometer fit.
    pub rig_accel: RigOptions,
    /// Options of the `rig` gyroscope fit (the Earth-rate floor is added to `mean_std_floor`).
    pub rig_gyro: RigOptions,
    /// Add the horizontal Earth-rate floor to the gyro windows (see the module docs).
    pub earth_rate_floor: bool,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            method: Method::Rig,
            replay: ReplayOptions::default(),
            rig_accel: RigOptions::default(),
            rig_gyro: RigOptions::default(),
            earth_rate_floor: true,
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
}

impl FitReport {
    /// Data lost or skipped (truncated files, dropped samples, skipped windows, failed fits),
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
/// A file that cannot be read is an error ([`Error::BadSession`], naming the file).
pub fn fit_sessions(paths: &[PathBuf], opts: &FitOptions) -> Result<FitReport> {
    let mut sessions = Vec::with_capacity(paths.len());
    for r in replay_sessions(paths, &opts.replay) {
        sessions.push(r?);
    }
    Ok(fit_replays(sessions, opts))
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
    let latitude_floor = sessions
        .iter()
        .filter_map(|s| s.site.map(|x| earth_rate_horizontal_radps(x.latitude_deg)))
        .fold(0.0, f64::max);
    let groups: Vec<(FitKey, Vec<&ReplayedWindow>)> = groups.into_iter().collect();
    let sessions_ref = &sessions;
    let results: Vec<std::result::Result<FittedCalibration, SkippedFit>> = groups
        .par_iter()
        .map(|(key, ws)| fit_group(key, ws, sessions_ref, opts, latitude_floor))
        .collect();
    let mut fits = Vec::new();
    let mut skipped_fits = Vec::new();
    for r in results {
        match r {
            Ok(f) => fits.push(f),
            Err(s) => skipped_fits.push(s),
        }
    }
    FitReport {
        method: opts.method,
        sessions,
        fits,
        skipped_fits,
    }
}

/// Label of a window inside a pooled fit: `session/step/label`.
pub fn pooled_label(w: &ReplayedWindow) -> String {
    match w.step_index {
        Some(step) => format!("{}/{step:03}/{}", w.session, w.mean.label),
        None => format!("{}/{}", w.session, w.mean.label),
    }
}

fn relabel(w: &ReplayedWindow) -> WindowMean {
    let mut m = w.mean.clone();
    m.label = pooled_label(w);
    m
}

fn gravity_of(ws: &[&ReplayedWindow], sessions: &[SessionReplay]) -> Option<f64> {
    let ids: BTreeSet<&str> = ws.iter().map(|w| w.session.as_str()).collect();
    let gs: Vec<f64> = sessions
        .iter()
        .filter(|s| ids.contains(s.session_id.as_str()))
        .filter_map(|s| s.site.map(|x| x.gravity_mps2))
        .collect();
    let first = *gs.first()?;
    gs.iter().all(|g| (g - first).abs() < 1e-9).then_some(first)
}

fn fit_group(
    key: &FitKey,
    ws: &[&ReplayedWindow],
    sessions: &[SessionReplay],
    opts: &FitOptions,
    earth_floor: f64,
) -> std::result::Result<FittedCalibration, SkippedFit> {
    let session_ids: BTreeSet<String> = ws.iter().map(|w| w.session.clone()).collect();
    let mut meta = CalibrationMeta::new(&key.sensor_id, key.instrument.instrument(), &key.range);
    meta.sessions = session_ids.into_iter().collect();
    let skip = |reason: String, skipped: Vec<Skipped>| SkippedFit {
        key: key.clone(),
        reason,
        skipped_windows: skipped,
    };
    match opts.method {
        Method::Rig => {
            fit_group_rig(key, ws, &meta, opts, earth_floor).map_err(|(r, s)| skip(r, s))
        }
        Method::GravityNorm => {
            if key.instrument == InstrumentKey::Gyroscope {
                return Err(skip(
                    "gravity-norm gyroscope fits need the samples between poses, which this \
                     command does not collect yet; use --method rig for the gyroscope"
                        .to_owned(),
                    Vec::new(),
                ));
            }
            let Some(g) = gravity_of(ws, sessions) else {
                return Err(skip(
                    "no single local g: the sessions lack an imurig.site record or disagree"
                        .to_owned(),
                    Vec::new(),
                ));
            };
            let poses: Vec<WindowMean> = ws.iter().map(|w| relabel(w)).collect();
            let o = GravityNormOptions {
                gravity_mps2: g,
                ..GravityNormOptions::default()
            };
            match fit_accel_gravity_norm(&meta, &poses, &o) {
                Ok(f) => Ok(FittedCalibration {
                    key: key.clone(),
                    calibration: f.calibration,
                    reduced_chi2: None,
                    condition: None,
                    residuals: Vec::new(),
                    skipped_windows: f.skipped,
                }),
                Err(e) => Err(skip(e.to_string(), Vec::new())),
            }
        }
        Method::Ferraris => {
            if key.instrument == InstrumentKey::Gyroscope {
                return Err(skip(
                    "the ferraris gyroscope fit needs full 360-degree turns, which rig sessions \
                     do not mark; use --method rig for the gyroscope"
                        .to_owned(),
                    Vec::new(),
                ));
            }
            let Some(g) = gravity_of(ws, sessions) else {
                return Err(skip(
                    "no single local g: the sessions lack an imurig.site record or disagree"
                        .to_owned(),
                    Vec::new(),
                ));
            };
            let faces = ferraris_faces(ws);
            let o = FerrarisOptions {
                gravity_mps2: g,
                ..FerrarisOptions::default()
            };
            match fit_ferraris_accel(&meta, &faces, &o) {
                Ok(c) => Ok(FittedCalibration {
                    key: key.clone(),
                    calibration: c,
                    reduced_chi2: None,
                    condition: None,
                    residuals: Vec::new(),
                    skipped_windows: Vec::new(),
                }),
                Err(e) => Err(skip(e.to_string(), Vec::new())),
            }
        }
    }
}

/// Picks, for each face (sensor axis up or down, from the rig reference within 5 deg), the
/// usable static window with the most samples, labelled with the Ferraris face names.
fn ferraris_faces(ws: &[&ReplayedWindow]) -> Vec<WindowMean> {
    let mut best: BTreeMap<usize, &ReplayedWindow> = BTreeMap::new();
    let cos5 = 5f64.to_radians().cos();
    for w in ws {
        let (Some(r), true) = (w.accel_reference, w.mean.is_usable()) else {
            continue;
        };
        let r = Vector3::from(r);
        let n = r.norm();
        if n == 0.0 {
            continue;
        }
        for axis in 0..3 {
            let c = r[axis] / n;
            let face = if c >= cos5 {
                2 * axis
            } else if c <= -cos5 {
                2 * axis + 1
            } else {
                continue;
            };
            let better = best
                .get(&face)
                .is_none_or(|b| w.mean.accel.count() > b.mean.accel.count());
            if better {
                best.insert(face, w);
            }
        }
    }
    best.into_iter()
        .map(|(face, w)| {
            let mut m = w.mean.clone();
            FACE_LABELS[face].clone_into(&mut m.label);
            m
        })
        .collect()
}

type GroupError = (String, Vec<Skipped>);

fn fit_group_rig(
    key: &FitKey,
    ws: &[&ReplayedWindow],
    meta: &CalibrationMeta,
    opts: &FitOptions,
    earth_floor: f64,
) -> std::result::Result<FittedCalibration, GroupError> {
    let mut obs = Vec::new();
    let mut no_ref = Vec::new();
    for w in ws {
        let m = relabel(w);
        let reference = match key.instrument {
            InstrumentKey::Accelerometer => w.accel_reference,
            InstrumentKey::Gyroscope => w.gyro_reference,
        };
        let Some(r) = reference else {
            no_ref.push(Skipped {
                label: m.label.clone(),
                reasons: vec![format!(
                    "no reference: {}",
                    w.reference_note.as_deref().unwrap_or("unknown")
                )],
            });
            continue;
        };
        let o = match key.instrument {
            InstrumentKey::Accelerometer => RigObservation::accel(&m, Vector3::from(r)),
            InstrumentKey::Gyroscope => RigObservation::gyro(&m, Vector3::from(r)),
        };
        obs.push(o);
    }
    let mut ro = match key.instrument {
        InstrumentKey::Accelerometer => opts.rig_accel,
        InstrumentKey::Gyroscope => {
            let mut o = opts.rig_gyro;
            if opts.earth_rate_floor {
                let f = earth_floor / 2f64.sqrt();
                for v in &mut o.mean_std_floor {
                    *v = (*v * *v + f * f).sqrt();
                }
            }
            o
        }
    };
    if ro.max_condition <= 0.0 {
        ro.max_condition = RigOptions::default().max_condition;
    }
    match fit_rig(meta, &obs, &ro) {
        Ok(f) => {
            let mut skipped = no_ref;
            skipped.extend(f.skipped);
            Ok(FittedCalibration {
                key: key.clone(),
                calibration: f.calibration,
                reduced_chi2: f.reduced_chi2,
                condition: Some(f.condition),
                residuals: f.residuals,
                skipped_windows: skipped,
            })
        }
        Err(e) => {
            let no_ref_count = no_ref.len();
            let no_ref_is_empty = no_ref.is_empty();
            let mut skipped = no_ref;
            for o in &obs {
                if !o.flags.is_clean() {
                    skipped.push(Skipped {
                        label: o.label.clone(),
                        reasons: o.flags.reasons(),
                    });
                }
            }
            let mut reason = e.to_string();
            if let Some(first) = skipped.first().filter(|_| !no_ref_is_empty) {
                reason = format!(
                    "{reason}; {} windows have no rig reference ({})",
                    no_ref_count,
                    first.reasons.join(", ")
                );
            }
            Err((reason, skipped))
        }
    }
}

/// Convenience for callers holding an [`Error`] from this module: true when it is bad input.
pub fn is_bad_input(e: &Error) -> bool {
    matches!(e, Error::BadSession { .. })
}
