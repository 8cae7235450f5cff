//! The fit of one group (sensor, instrument, range) by each method, from pooled windows.

use std::collections::{BTreeMap, BTreeSet};

use nalgebra::Vector3;

use crate::pipeline::{
    FitKey, FitOptions, FittedCalibration, GeometryBudget, InstrumentKey, SkippedFit, noise_model,
    pooled_label,
};
use crate::replay::{ReplayedWindow, SessionReplay};
use imurig_core::fit::ferraris::{
    FACE_LABELS, FerrarisOptions, RotationIntegral, TURN_LABELS, fit_ferraris, fit_ferraris_accel,
    infer_turn_directions,
};
use imurig_core::fit::gravity_norm::{
    GravityNormOptions, GyroBias, GyroGravityNormOptions, GyroMotion, fit_accel_gravity_norm,
    fit_gyro_gravity_norm,
};
use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::window_noise::WindowContext;
use imurig_core::fit::{Calibration, CalibrationMeta, Method, Skipped, WindowMean};
use imurig_core::segment::WindowKind;

pub(crate) fn relabel(w: &ReplayedWindow) -> WindowMean {
    let mut m = w.mean.clone();
    m.label = pooled_label(w);
    m
}

pub(crate) fn gravity_of(ws: &[&ReplayedWindow], sessions: &[SessionReplay]) -> Option<f64> {
    let ids: BTreeSet<&str> = ws.iter().map(|w| w.session.as_str()).collect();
    let gs: Vec<f64> = sessions
        .iter()
        .filter(|s| ids.contains(s.session_id.as_str()))
        .filter_map(|s| s.site.map(|x| x.gravity_mps2))
        .collect();
    let first = *gs.first()?;
    gs.iter().all(|g| (g - first).abs() < 1e-9).then_some(first)
}

pub(crate) fn fit_group(
    key: &FitKey,
    ws: &[&ReplayedWindow],
    sessions: &[SessionReplay],
    opts: &FitOptions,
    earth_floor: f64,
) -> std::result::Result<FittedCalibration, SkippedFit> {
    let meta = meta_of(key, ws);
    let skip = |reason: String, skipped: Vec<Skipped>| SkippedFit {
        key: key.clone(),
        reason,
        skipped_windows: skipped,
    };
    match opts.method {
        Method::Rig => {
            let ids: BTreeSet<&str> = ws.iter().map(|w| w.session.as_str()).collect();
            let pooled: Vec<&SessionReplay> = sessions
                .iter()
                .filter(|s| ids.contains(s.session_id.as_str()))
                .collect();
            let budget = GeometryBudget::of(&pooled, &opts.geometry);
            fit_group_rig(key, ws, &meta, opts, earth_floor, &budget, &pooled)
                .map_err(|(r, s)| skip(r, s))
        }
        Method::GravityNorm => {
            if key.instrument == InstrumentKey::Gyroscope {
                return Err(skip(
                    "internal: gravity-norm gyroscope groups are fitted after the accelerometer"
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
                    inferred_turns: None,
                }),
                Err(e) => Err(skip(e.to_string(), Vec::new())),
            }
        }
        Method::Ferraris => fit_group_ferraris(key, ws, sessions, opts, &meta),
    }
}

/// The `ferraris` fit of one group; the gyroscope's turn directions are inferred from the
/// data unless [`FitOptions::ferraris_turns`] gives them.
fn fit_group_ferraris(
    key: &FitKey,
    ws: &[&ReplayedWindow],
    sessions: &[SessionReplay],
    opts: &FitOptions,
    meta: &CalibrationMeta,
) -> std::result::Result<FittedCalibration, SkippedFit> {
    let skip = |reason: String| SkippedFit {
        key: key.clone(),
        reason,
        skipped_windows: Vec::new(),
    };
    let Some(g) = gravity_of(ws, sessions) else {
        return Err(skip(
            "no single local g: the sessions lack an imurig.site record or disagree".to_owned(),
        ));
    };
    let faces = ferraris_faces(ws);
    let mut o = FerrarisOptions {
        gravity_mps2: g,
        turns: opts.ferraris_turns.unwrap_or([1.0; 3]),
    };
    let mut inferred = None;
    let result = if key.instrument == InstrumentKey::Gyroscope {
        let turns = ferraris_turns(ws);
        if opts.ferraris_turns.is_none() {
            let t = infer_turn_directions(&faces, &turns, 1.0).map_err(|e| {
                skip(format!(
                    "cannot infer the turn directions (give --turns): {e}"
                ))
            })?;
            o.turns = t;
            inferred = Some(t);
        }
        let accel_meta = CalibrationMeta::new(
            &key.sensor_id,
            imurig_core::fit::Instrument::Accelerometer,
            "unused",
        );
        fit_ferraris(&accel_meta, meta, &faces, &turns, &o).map(|f| f.gyro)
    } else {
        fit_ferraris_accel(meta, &faces, &o)
    };
    match result {
        Ok(c) => Ok(FittedCalibration {
            key: key.clone(),
            calibration: c,
            reduced_chi2: None,
            condition: None,
            residuals: Vec::new(),
            skipped_windows: Vec::new(),
            inferred_turns: inferred,
        }),
        Err(e) => Err(skip(e.to_string())),
    }
}

/// The usable spin windows whose marker name is a Ferraris turn label (`x_rot`, ...), as turn
/// integrals over the whole untrimmed window (the longest per label).
fn ferraris_turns(ws: &[&ReplayedWindow]) -> Vec<RotationIntegral> {
    let mut best: BTreeMap<&str, &RotationIntegral> = BTreeMap::new();
    for w in ws {
        let Some(t) = w.turn.as_ref() else { continue };
        if !TURN_LABELS.contains(&t.label.as_str()) || w.mean.flags.dropped > 0 {
            continue;
        }
        if best
            .get(t.label.as_str())
            .is_none_or(|b| t.samples > b.samples)
        {
            best.insert(t.label.as_str(), t);
        }
    }
    best.into_values().cloned().collect()
}

/// Picks, for each face (sensor axis up or down: from the rig reference within 5 deg, or,
/// without a reference, from a window already labelled with a face name such as `x_p`), the
/// usable static window with the most samples, labelled with the Ferraris face names.
fn ferraris_faces(ws: &[&ReplayedWindow]) -> Vec<WindowMean> {
    let mut best: BTreeMap<usize, &ReplayedWindow> = BTreeMap::new();
    let cos5 = 5f64.to_radians().cos();
    for w in ws {
        if w.kind() != WindowKind::Static || !w.mean.is_usable() {
            continue;
        }
        let Some(r) = w.accel_reference else {
            if let Some(face) = FACE_LABELS.iter().position(|l| *l == w.mean.label) {
                let better = best
                    .get(&face)
                    .is_none_or(|b| w.mean.accel.count() > b.mean.accel.count());
                if better {
                    best.insert(face, w);
                }
            }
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

/// The `rig` fit options for one instrument: the caller's options plus the horizontal
/// Earth-rate floor (gyroscope, when enabled) and the sessions' geometry budget (common frame,
/// spin axis, per-window pointing). `imurig-analyze fit` and `report` both use this, so their
/// standard errors agree.
pub fn rig_options(
    instrument: InstrumentKey,
    opts: &FitOptions,
    earth_floor: f64,
    budget: &GeometryBudget,
) -> RigOptions {
    let mut ro = match instrument {
        InstrumentKey::Accelerometer => {
            let mut o = opts.rig_accel;
            o.frame_std_rad = o.frame_std_rad.hypot(budget.frame_std_rad);
            o
        }
        InstrumentKey::Gyroscope => {
            let mut o = opts.rig_gyro;
            if opts.earth_rate_floor {
                // in full on static windows, averaged over the turn on spins
                o.world_rate_floor = o.world_rate_floor.hypot(earth_floor);
            }
            // The fit adds the spin-axis budget to the frame term unless it estimates the tilt.
            o.frame_std_rad = o.frame_std_rad.hypot(budget.frame_std_rad);
            o.spin_axis_std_rad = o.spin_axis_std_rad.hypot(budget.spin_axis_std_rad);
            o.spin_rate_rel_std = o.spin_rate_rel_std.hypot(budget.spin_rate_rel_std);
            o.wobble_std_rad = o.wobble_std_rad.hypot(budget.wobble_std_rad);
            o
        }
    };
    ro.reference_angle_std_rad = ro.reference_angle_std_rad.hypot(budget.pointing_std_rad);
    ro.run_angle_std_rad = ro.run_angle_std_rad.hypot(budget.run_pointing_std_rad);
    let prior = budget.geometry_std_rad();
    for (o, p) in ro.geometry_std_rad.iter_mut().zip(prior) {
        *o = o.hypot(p);
    }
    if ro.max_condition <= 0.0 {
        ro.max_condition = RigOptions::default().max_condition;
    }
    ro
}

fn fit_group_rig(
    key: &FitKey,
    ws: &[&ReplayedWindow],
    meta: &CalibrationMeta,
    opts: &FitOptions,
    earth_floor: f64,
    budget: &GeometryBudget,
    pooled: &[&SessionReplay],
) -> std::result::Result<FittedCalibration, GroupError> {
    let mut obs = Vec::new();
    let mut no_ref = Vec::new();
    let white = noise_model::white_density(key, pooled, opts.noise_file.as_ref());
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
        let mut o = match key.instrument {
            InstrumentKey::Accelerometer => RigObservation::accel(&m, Vector3::from(r)),
            InstrumentKey::Gyroscope => RigObservation::gyro(&m, Vector3::from(r)),
        };
        o.context = rig_context(w, key.instrument, pooled, white, o.context);
        obs.push(o);
    }
    let mut ro = rig_options(key.instrument, opts, earth_floor, budget);
    let (drift, noise_source) = noise_model::bias_drift(key, pooled, opts.noise_file.as_ref());
    ro.bias_drift = drift;
    match fit_rig(meta, &obs, &ro) {
        Ok(f) => {
            let mut skipped = no_ref;
            skipped.extend(f.skipped);
            let mut calibration = f.calibration;
            calibration.noise_source = Some(noise_source);
            if let Some(g) = calibration.rig_geometry.as_mut() {
                // the recordings' sessions, which the pointing each run has on its own is
                // shared by (WindowContext::recording indexes `pooled`)
                g.recordings = pooled.iter().map(|s| s.session_id.clone()).collect();
                g.rig = common_rig(pooled.iter().map(|s| s.rig_name.as_deref()));
            }
            if key.instrument == InstrumentKey::Gyroscope {
                // the spins' rates came from the sessions' measured Z ratios
                calibration.z_rate = pooled
                    .iter()
                    .filter(|s| calibration.sessions.contains(&s.session_id))
                    .filter_map(|s| s.z_rate.clone())
                    .collect();
            }
            Ok(FittedCalibration {
                key: key.clone(),
                calibration,
                reduced_chi2: f.reduced_chi2,
                condition: Some(f.condition),
                residuals: f.residuals,
                skipped_windows: skipped,
                inferred_turns: None,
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

/// The one rig name all `names` give (`None` when one is unknown or two differ).
pub fn common_rig<'a>(mut names: impl Iterator<Item = Option<&'a str>>) -> Option<String> {
    let first = names.next()??;
    names.all(|n| n == Some(first)).then(|| first.to_owned())
}

/// The error-model context of window `w` in a `rig` fit of `instrument` pooling `pooled`:
/// `base` (the observation's sample statistics and turn) with the recording, time, pose and
/// LSB ([`noise_model::window_context`]), the white noise `white` (per axis, from the noise
/// source: [`noise_model::white_density`]) as a per-sample variance, and the replay's
/// geometry, tilt, Z-rate, wobble and Earth-rate columns. `fit` and the report's own fits
/// both build their contexts here.
pub fn rig_context(
    w: &ReplayedWindow,
    instrument: InstrumentKey,
    pooled: &[&SessionReplay],
    white: [f64; 3],
    base: WindowContext,
) -> WindowContext {
    let mut c = noise_model::window_context(w, instrument, pooled, base);
    let rate = sample_rate_hz(&w.mean, instrument);
    c.white_var = white.map(|n| n * n * rate);
    c.sensor_from_fixture = w.sensor_from_fixture;
    if instrument == InstrumentKey::Gyroscope {
        c.spin_tilt = w.gyro_tilt;
        c.geometry = w.gyro_geometry;
        c.spin_rate_reference = w.gyro_rate_part;
        c.wobble = w.gyro_wobble;
        c.earth_horizontal = w.gyro_earth;
    } else {
        c.geometry = w.accel_geometry;
    }
    c
}

/// The window's sample rate from its sample count and span, Hz (0 when it cannot tell).
fn sample_rate_hz(m: &WindowMean, instrument: InstrumentKey) -> f64 {
    let n = match instrument {
        InstrumentKey::Accelerometer => m.accel.count(),
        InstrumentKey::Gyroscope => m.gyro.count(),
    };
    let span_s = (m.span_ns.1 - m.span_ns.0) as f64 * 1e-9;
    if n < 2 || span_s <= 0.0 {
        return 0.0;
    }
    (n - 1) as f64 / span_s
}

pub(crate) fn meta_of(key: &FitKey, ws: &[&ReplayedWindow]) -> CalibrationMeta {
    let session_ids: BTreeSet<String> = ws.iter().map(|w| w.session.clone()).collect();
    let mut meta = CalibrationMeta::new(&key.sensor_id, key.instrument.instrument(), &key.range);
    meta.sessions = session_ids.into_iter().collect();
    meta
}

/// Gravity-norm gyroscope fit of one group: the bias from the group's static windows, `C_g`
/// from the motions between consecutive static windows of the group, with the sensor's
/// gravity-norm accelerometer calibration giving the gravity directions.
pub(crate) fn fit_group_gravity_norm_gyro(
    key: &FitKey,
    ws: &[&ReplayedWindow],
    accel: Option<&Calibration>,
    motions: &BTreeMap<String, Vec<GyroMotion>>,
) -> std::result::Result<FittedCalibration, SkippedFit> {
    let skip = |reason: String| SkippedFit {
        key: key.clone(),
        reason,
        skipped_windows: Vec::new(),
    };
    let Some(accel) = accel else {
        return Err(skip(
            "no gravity-norm accelerometer calibration of this sensor to find gravity directions"
                .to_owned(),
        ));
    };
    let statics: Vec<WindowMean> = ws
        .iter()
        .filter(|w| w.kind() == WindowKind::Static)
        .map(|w| relabel(w))
        .collect();
    let labels: BTreeSet<&str> = statics.iter().map(|w| w.label.as_str()).collect();
    let Some(bias) = GyroBias::pooled(&statics) else {
        return Err(skip("no usable static window for the gyro bias".to_owned()));
    };
    let ms: Vec<GyroMotion> = motions
        .get(&key.sensor_id)
        .map(|v| {
            v.iter()
                .filter(|m| labels.contains(m.from.as_str()) && labels.contains(m.to.as_str()))
                .cloned()
                .collect()
        })
        .unwrap_or_default();
    let meta = meta_of(key, ws);
    match fit_gyro_gravity_norm(&meta, accel, &bias, &ms, &GyroGravityNormOptions::default()) {
        Ok(f) => Ok(FittedCalibration {
            key: key.clone(),
            calibration: f.calibration,
            reduced_chi2: None,
            condition: None,
            residuals: Vec::new(),
            skipped_windows: Vec::new(),
            inferred_turns: None,
        }),
        Err(e) => Err(skip(e.to_string())),
    }
}
