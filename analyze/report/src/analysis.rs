//! The numbers behind the report, per sensor, instrument and range ("group"):
//!
//! - **per-session fits** (`fit_rig` on each session's windows) and their **repeatability**:
//!   mean and sample standard deviation (n - 1) of every entry of `S`, `C` and `b`;
//! - the **pooled fit** on all sessions' windows (the fleet table's parameters and residuals);
//! - **percent errors** as the thesis defines them: per window and axis
//!   `100 * |mean - ideal| / magnitude`, raw and calibrated. With two or more sessions each
//!   session's windows are corrected with the calibration fitted on the *other* sessions
//!   (leave-one-session-out), so the calibrated column is an honest out-of-sample figure; with
//!   one session the calibration is fitted on the same windows (in-sample, labelled so).
//!
//! Accelerometer fits and rows use static windows only (data taken while spinning carries
//! centripetal acceleration); gyroscope fits use static and spin windows, and its percent-error
//! rows are the spins (a static gyro window's ideal is ~0, so a percent of it is meaningless).

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

pub use crate::bounded::MeanStd;
#[cfg(doc)]
use crate::given::GivenCalibrations;
use crate::given::GivenGroup;
pub use crate::group::{GroupKey, InstrumentOrd, RepeatStats, Repeatability};
use crate::input::{ReportInput, SessionWindows, WindowRecord};
use imurig_core::fit::rig::{RigFit, RigObservation, RigOptions, WindowResidual, fit_rig};
use imurig_core::fit::{Calibration, CalibrationMeta, Instrument};
use imurig_core::segment::{WindowFlags, WindowKind};

use imurig_schemas::units::STANDARD_GRAVITY_MPS2;

/// `accelerometer` or `gyroscope`.
pub fn instrument_name(i: Instrument) -> &'static str {
    i.name()
}

/// Display unit of biases and residuals: `mg` or `deg/s`.
pub fn display_unit(i: Instrument) -> &'static str {
    match i {
        Instrument::Accelerometer => "mg",
        Instrument::Gyroscope => "deg/s",
    }
}

/// SI (m/s^2 or rad/s) to the display unit (mg or deg/s).
pub fn to_display(i: Instrument, v: f64) -> f64 {
    match i {
        Instrument::Accelerometer => v / STANDARD_GRAVITY_MPS2 * 1000.0,
        Instrument::Gyroscope => v.to_degrees(),
    }
}

/// How the calibrated column of a percent-error row was obtained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CalSource {
    /// Fitted on the other sessions (listed).
    LeaveOneOut(Vec<String>),
    /// Fitted on the same windows.
    InSample,
    /// No calibration could be fitted (the reason).
    Unavailable(String),
}

impl CalSource {
    /// Text for the tables.
    pub fn describe(&self) -> String {
        match self {
            CalSource::LeaveOneOut(s) => format!("fit on {}", s.join("+")),
            CalSource::InSample => "in-sample".to_owned(),
            CalSource::Unavailable(why) => format!("none: {why}"),
        }
    }
}

/// One row of a percent-error table.
#[derive(Debug, Clone, PartialEq)]
pub struct PercentRow {
    /// Session id.
    pub session: String,
    /// Window label.
    pub label: String,
    /// Static or spin.
    pub kind: WindowKind,
    /// Denominator, SI.
    pub magnitude: f64,
    /// Raw percent error per axis.
    pub raw: [f64; 3],
    /// Calibrated percent error per axis.
    pub cal: Option<[f64; 3]>,
    /// Where the calibration came from.
    pub source: CalSource,
}

/// Everything computed for one group.
#[derive(Debug, Clone)]
pub struct GroupAnalysis {
    /// The group.
    pub key: GroupKey,
    /// Sessions with window means (sorted).
    pub sessions: Vec<String>,
    /// Pooled fit on all sessions' windows.
    pub pooled: Option<RigFit>,
    /// The calibration the fleet table describes: the pooled fit, or the first given one.
    pub fleet_cal: Option<Calibration>,
    /// Repeatability over the per-session fits (from windows) or the given calibrations
    /// (present with at least one); failed fits are in `notes`.
    pub repeatability: Option<Repeatability>,
    /// Percent-error rows.
    pub percent: Vec<PercentRow>,
    /// True when the calibrated column is in-sample (single session).
    pub in_sample: bool,
    /// Residuals of the pooled fit (SI).
    pub residuals: Vec<WindowResidual>,
    /// Reduced chi-square of the fleet calibration: the pooled fit's, or the one a given
    /// fit JSON reports (`None` when neither has one; set by [`analyse`]).
    pub reduced_chi2: Option<f64>,
    /// Things the reader should know (failed fits, skipped windows).
    pub notes: Vec<String>,
}

fn fit_windows(
    key: &GroupKey,
    sessions: &[&SessionWindows],
    opts: &RigOptions,
) -> crate::Result<RigFit> {
    let instrument = key.instrument();
    let mut meta = CalibrationMeta::new(key.sensor_id.clone(), instrument, key.range.clone());
    meta.sessions = sessions.iter().map(|s| s.session.clone()).collect();
    // the drift the sessions state, as `fit` takes it (the largest over pooled sessions)
    let drift = sessions
        .iter()
        .filter_map(|s| s.bias_drift)
        .reduce(imurig_core::fit::window_noise::BiasDrift::largest);
    let opts = &RigOptions {
        bias_drift: drift.unwrap_or(opts.bias_drift),
        ..*opts
    };
    let obs: Vec<RigObservation> = sessions
        .iter()
        .enumerate()
        .flat_map(|(k, s)| {
            s.windows
                .iter()
                .filter(|w| fit_eligible(instrument, w))
                .map(move |w| RigObservation {
                    label: if sessions_len_gt1(sessions) {
                        format!("{}/{}", s.session, w.label)
                    } else {
                        w.label.clone()
                    },
                    mean: Vector3::from(w.mean),
                    cov_of_mean: from_rows(&w.cov_of_mean),
                    reference: Vector3::from(w.reference),
                    flags: WindowFlags::default(),
                    context: imurig_core::fit::window_noise::WindowContext {
                        recording: k as u32,
                        ..w.context
                            .unwrap_or(imurig_core::fit::window_noise::WindowContext {
                                turn_rad: w.turn_rad.unwrap_or(0.0),
                                geometry: w.geometry,
                                ..Default::default()
                            })
                    },
                })
        })
        .collect();
    let mut fit = fit_rig(&meta, &obs, opts)?;
    if let Some(g) = fit.calibration.rig_geometry.as_mut() {
        // the recordings' sessions, which the pointing each run has on its own is shared by
        g.recordings = sessions.iter().map(|s| s.session.clone()).collect();
        g.rig = imurig_pipeline::pipeline::methods::common_rig(
            sessions.iter().map(|s| s.rig.as_deref()),
        );
    }
    Ok(fit)
}

fn sessions_len_gt1(s: &[&SessionWindows]) -> bool {
    s.len() > 1
}

fn fit_eligible(instrument: Instrument, w: &WindowRecord) -> bool {
    w.used && (instrument == Instrument::Gyroscope || w.kind == WindowKind::Static)
}

fn row_eligible(instrument: Instrument, w: &WindowRecord) -> bool {
    w.used
        && match instrument {
            Instrument::Accelerometer => w.kind == WindowKind::Static,
            Instrument::Gyroscope => w.kind == WindowKind::Spin,
        }
}

fn from_rows(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        r[0][0], r[0][1], r[0][2], r[1][0], r[1][1], r[1][2], r[2][0], r[2][1], r[2][2],
    )
}

/// Percent error per axis of `value` against `reference` over `magnitude`.
pub fn percent_error(value: &[f64; 3], reference: &[f64; 3], magnitude: f64) -> [f64; 3] {
    std::array::from_fn(|i| 100.0 * (value[i] - reference[i]).abs() / magnitude)
}

fn rows_of(
    instrument: Instrument,
    s: &SessionWindows,
    cal: Option<&Calibration>,
    source: &CalSource,
) -> Vec<PercentRow> {
    s.windows
        .iter()
        .filter(|w| row_eligible(instrument, w))
        .map(|w| {
            let m = w.magnitude();
            PercentRow {
                session: s.session.clone(),
                label: w.label.clone(),
                kind: w.kind,
                magnitude: m,
                raw: percent_error(&w.mean, &w.reference, m),
                cal: cal.map(|c| percent_error(&c.apply(w.mean), &w.reference, m)),
                source: source.clone(),
            }
        })
        .collect()
}

/// The percent-error rows of a group's sessions: calibrated in-sample with one session (by
/// the pooled fit), else leave-one-session-out; failed fits are noted in `notes`.
fn percent_rows(
    key: &GroupKey,
    sessions: &[&SessionWindows],
    pooled: Option<&RigFit>,
    opts: &RigOptions,
    notes: &mut Vec<String>,
) -> Vec<PercentRow> {
    let instrument = key.instrument();
    let in_sample = sessions.len() == 1;
    let mut percent = Vec::new();
    for (k, s) in sessions.iter().enumerate() {
        if in_sample {
            let cal = pooled.map(|f| &f.calibration);
            let source = if cal.is_some() {
                CalSource::InSample
            } else {
                CalSource::Unavailable("fit failed".to_owned())
            };
            percent.extend(rows_of(instrument, s, cal, &source));
        } else {
            let others: Vec<&SessionWindows> = sessions
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, s)| *s)
                .collect();
            match fit_windows(key, &others, opts) {
                Ok(f) => {
                    let source =
                        CalSource::LeaveOneOut(others.iter().map(|o| o.session.clone()).collect());
                    percent.extend(rows_of(instrument, s, Some(&f.calibration), &source));
                }
                Err(e) => {
                    notes.push(format!(
                        "{}: leave-one-out fit on the other sessions failed: {e}",
                        s.session
                    ));
                    let source = CalSource::Unavailable("leave-one-out fit failed".to_owned());
                    percent.extend(rows_of(instrument, s, None, &source));
                }
            }
        }
    }
    percent
}

/// Analyses one group: its window means per session (`sessions`) and the calibrations
/// given for it (used when it has no window means).
pub fn analyse_group(
    key: GroupKey,
    sessions: &[&SessionWindows],
    given: Option<GivenGroup>,
    opts: &RigOptions,
) -> GroupAnalysis {
    let mut notes = Vec::new();
    let mut repeat = Repeatability::default();
    // The fleet calibration when the pooled fit fails: the first per-session fit.
    let mut first_fit = None;
    for s in sessions {
        let skipped = s.windows.iter().filter(|w| !w.used).count();
        if skipped > 0 {
            notes.push(format!(
                "{}: {skipped} flagged window(s) left out",
                s.session
            ));
        }
        match fit_windows(&key, &[*s], opts) {
            Ok(f) => {
                repeat.add(&f.calibration);
                first_fit.get_or_insert(f.calibration);
            }
            Err(e) => notes.push(format!("{}: per-session fit failed: {e}", s.session)),
        }
    }
    match given {
        Some(g) if sessions.is_empty() => {
            repeat = g.repeat;
            first_fit = Some(g.first);
        }
        Some(g) => notes.push(format!(
            "{} given calibration(s) ignored: window means of this sensor take precedence",
            g.repeat.n()
        )),
        None => {}
    }
    let pooled = if sessions.is_empty() {
        None
    } else {
        match fit_windows(&key, sessions, opts) {
            Ok(f) => Some(f),
            Err(e) => {
                notes.push(format!("pooled fit failed: {e}"));
                None
            }
        }
    };
    let in_sample = sessions.len() == 1;
    let percent = percent_rows(&key, sessions, pooled.as_ref(), opts, &mut notes);
    let repeatability = (repeat.n() > 0).then_some(repeat);
    let fleet_cal = pooled.as_ref().map(|f| f.calibration.clone()).or(first_fit);
    let residuals = pooled
        .as_ref()
        .map(|f| f.residuals.clone())
        .unwrap_or_default();
    GroupAnalysis {
        key,
        sessions: sessions.iter().map(|s| s.session.clone()).collect(),
        pooled,
        fleet_cal,
        repeatability,
        percent,
        in_sample,
        residuals,
        reduced_chi2: None,
        notes,
    }
}

/// Groups the input's window means and the given calibrations' groups (moved into the
/// analysis, see [`GivenCalibrations::into_parts`]) and analyses every group (in parallel,
/// output sorted by group), with the accelerometer or gyroscope fit options
/// (`input.calibrations` is not read: the caller reduces them into `given`).
/// `progress` is called once per finished group.
pub fn analyse(
    input: &ReportInput,
    mut given: BTreeMap<GroupKey, GivenGroup>,
    rig_accel: &RigOptions,
    rig_gyro: &RigOptions,
    progress: &(dyn Fn() + Sync),
) -> crate::Result<Vec<GroupAnalysis>> {
    let key_of = GroupKey::of_windows;
    let items = input
        .sessions
        .iter()
        .map(|s| (key_of(s), s.session.as_str(), ()));
    if let Some((key, id, (), ())) = imurig_pipeline::pipeline::repeated_session(items) {
        return Err(crate::Error::invalid(
            "report input",
            "one window set per session, sensor, instrument and range",
            format!("session {id} twice for {}", key.title()),
        ));
    }
    let mut windows: BTreeMap<GroupKey, Vec<&SessionWindows>> = BTreeMap::new();
    for s in &input.sessions {
        windows.entry(key_of(s)).or_default().push(s);
    }
    let mut keys: Vec<GroupKey> = windows.keys().chain(given.keys()).cloned().collect();
    keys.sort();
    keys.dedup();
    let groups: Vec<(GroupKey, Option<GivenGroup>)> = keys
        .into_iter()
        .map(|k| {
            let g = given.remove(&k);
            (k, g)
        })
        .collect();
    let empty_w: Vec<&SessionWindows> = Vec::new();
    Ok(groups
        .into_par_iter()
        .map(|(k, gc)| {
            let mut sw = windows.get(&k).unwrap_or(&empty_w).clone();
            sw.sort_by(|a, b| a.session.cmp(&b.session));
            let opts = match k.instrument {
                InstrumentOrd::Accelerometer => rig_accel,
                InstrumentOrd::Gyroscope => rig_gyro,
            };
            let mut g = analyse_group(k, &sw, gc, opts);
            g.reduced_chi2 = match &g.pooled {
                Some(f) => f.reduced_chi2,
                None => input.calibration_chi2.get(&g.key.title()).copied(),
            };
            progress();
            g
        })
        .collect())
}

/// `geometry` (what the given calibrations say of the rig) with, when no given calibration
/// carries the rig's geometry, that of the report's own pooled fits (one per group with
/// window means), combined per rig like the given calibrations'
/// ([`imurig_core::fit::geometry_fusion::GeometryFusion`]).
pub fn or_pooled_geometry(
    mut geometry: crate::rig_geometry::GivenGeometry,
    groups: &[GroupAnalysis],
) -> crate::rig_geometry::GivenGeometry {
    if geometry.estimates.is_empty() {
        let mut fusions: std::collections::BTreeMap<Option<String>, _> =
            std::collections::BTreeMap::new();
        for e in groups
            .iter()
            .filter_map(|g| g.pooled.as_ref())
            .filter_map(|f| f.calibration.rig_geometry.as_ref())
        {
            let fusion: &mut imurig_core::fit::geometry_fusion::GeometryFusion =
                fusions.entry(e.rig.clone()).or_default();
            if !fusion.add(e) {
                geometry.left_out += 1;
            }
        }
        geometry.estimates = crate::rig_geometry::per_rig(&fusions);
    }
    geometry
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_error_follows_the_thesis_definition() {
        let p = percent_error(&[0.1, -0.2, 9.9], &[0.0, 0.0, 9.8], 9.8);
        assert!((p[0] - 100.0 * 0.1 / 9.8).abs() < 1e-12);
        assert!((p[1] - 100.0 * 0.2 / 9.8).abs() < 1e-12);
        assert!((p[2] - 100.0 * 0.1 / 9.8).abs() < 1e-9);
    }
}
