//! Temperature models from sessions recorded at several temperatures: one session per
//! chamber set point, or one session that steps a chamber through several.
//!
//! [`fit_thermal_sessions`] replays every session, gives each window its sensor's
//! temperature from the `/imu/<id>/temperature` topic and groups one sensor's windows of one
//! session into temperature points ([`points`]: groups at most `step_c` wide). Each point is
//! fitted on its own ([`crate::pipeline::fit_replays`], the usual methods and options, only that
//! point's windows), and the polynomial model of [`imurig_core::thermal`] is fitted per
//! sensor, instrument and range over the points. A point whose fit is refused (too few
//! poses, typically windows recorded while the temperature ramped) is left out and noted.
//! [`write_thermal_outputs`] writes `<sensor>_<instrument>_<range>_thermal.json`.

pub mod points;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use imurig_core::thermal::{ThermalModel, ThermalPoint, fit_thermal};

use crate::error::{Error, Result};
use crate::pipeline::{FitOptions, fit_replays};
use crate::replay::{SessionReplay, replay_sessions};

use points::{TemperatureGroup, group_by_temperature, window_temperatures};

/// Default width of a temperature point, deg C: windows of one session within this of the
/// coldest of them are one calibration.
pub const DEFAULT_STEP_C: f64 = 2.0;

/// One temperature point: one sensor's windows of one session at nearly one temperature.
#[derive(Debug, Clone, PartialEq)]
pub struct PointSummary {
    /// Session id.
    pub session_id: String,
    /// Sensor id.
    pub sensor_id: String,
    /// Mean temperature of the windows, deg C.
    pub temperature_c: f64,
    /// Coldest and warmest window, deg C.
    pub span_c: (f64, f64),
    /// Windows in the point.
    pub windows: usize,
    /// Instruments and ranges calibrated at this point (`accelerometer 2g`, ...).
    pub fitted: Vec<String>,
}

/// What [`fit_thermal_sessions`] found.
#[derive(Debug, Clone)]
pub struct ThermalFit {
    /// One model per sensor, instrument and range with two or more points.
    pub models: Vec<ThermalModel>,
    /// Every temperature point, by session, sensor and temperature.
    pub points: Vec<PointSummary>,
    /// Points or windows left out, and why.
    pub notes: Vec<String>,
}

type Key = (String, String, String);

/// Fits the temperature models over `paths`: points of at most `step_c` per session and
/// sensor (see the module docs), polynomials in `T - reference_c`. Keys with fewer than two
/// points are left out; none at all is an error.
pub fn fit_thermal_sessions(
    paths: &[PathBuf],
    opts: &FitOptions,
    reference_c: f64,
    step_c: f64,
) -> Result<ThermalFit> {
    if !step_c.is_finite() || step_c <= 0.0 {
        return Err(Error::invalid(
            "temperature step",
            "a width in deg C above 0",
            step_c,
        ));
    }
    let mut sessions = Vec::with_capacity(paths.len());
    for r in replay_sessions(paths, &opts.replay) {
        sessions.push(r?);
    }
    crate::pipeline::check_sessions_once(&sessions)?;
    let mut fit = ThermalFit {
        models: Vec::new(),
        points: Vec::new(),
        notes: Vec::new(),
    };
    let mut points: BTreeMap<Key, Vec<ThermalPoint>> = BTreeMap::new();
    for s in &sessions {
        // the session without its windows, which each point fills with its own
        let mut shell = s.clone();
        shell.windows.clear();
        shell.signal_windows.clear();
        for (sensor, groups) in session_groups(s, step_c, &mut fit.notes)? {
            for g in groups {
                fit_point(s, &shell, &sensor, &g, opts, &mut points, &mut fit);
            }
        }
    }
    fit.models = points
        .values()
        .filter(|v| v.len() >= 2)
        .map(|v| fit_thermal(v, reference_c))
        .collect::<std::result::Result<_, _>>()?;
    if fit.models.is_empty() {
        return Err(Error::invalid(
            "sessions",
            "calibrations of one sensor at two or more temperatures (temperature topics)",
            format!(
                "{} sessions, {} temperature points, none of them two for one sensor",
                paths.len(),
                fit.points.len()
            ),
        ));
    }
    Ok(fit)
}

/// The temperature groups of each sensor of `s` that has temperatures.
fn session_groups(
    s: &SessionReplay,
    step_c: f64,
    notes: &mut Vec<String>,
) -> Result<BTreeMap<String, Vec<TemperatureGroup>>> {
    let temps = window_temperatures(&s.path, &s.windows)?;
    let mut items: BTreeMap<&str, Vec<(usize, f64)>> = BTreeMap::new();
    let mut missing: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    for (i, w) in s.windows.iter().enumerate() {
        let m = missing.entry(w.sensor_id.as_str()).or_default();
        m.1 += 1;
        match temps[i] {
            Some(t) => items.entry(w.sensor_id.as_str()).or_default().push((i, t)),
            None => m.0 += 1,
        }
    }
    for (id, (none, all)) in missing {
        if none > 0 && none < all {
            notes.push(format!(
                "session {}, {id}: {none} of {all} windows without a temperature message near them; left out",
                s.session_id
            ));
        }
    }
    Ok(items
        .into_iter()
        .map(|(id, v)| (id.to_owned(), group_by_temperature(v, step_c)))
        .collect())
}

/// Fits one temperature point (the windows of `g` in session `s`; `shell` is `s` without
/// windows) and adds its calibrations.
fn fit_point(
    s: &SessionReplay,
    shell: &SessionReplay,
    sensor: &str,
    g: &TemperatureGroup,
    opts: &FitOptions,
    points: &mut BTreeMap<Key, Vec<ThermalPoint>>,
    fit: &mut ThermalFit,
) {
    let mut one = shell.clone();
    one.windows = g.windows.iter().map(|&i| s.windows[i].clone()).collect();
    let report = fit_replays(vec![one], opts);
    let mut fitted = Vec::new();
    for f in report.fits {
        let c = f.calibration;
        fitted.push(format!("{} {}", c.instrument.name(), c.range));
        let key = (
            c.sensor_id.clone(),
            c.instrument.name().to_owned(),
            c.range.clone(),
        );
        points.entry(key).or_default().push(ThermalPoint {
            temperature_c: g.temperature_c,
            calibration: c,
        });
    }
    for k in report.skipped_fits {
        fit.notes.push(format!(
            "session {}, {sensor} at {:.1} deg C ({} windows): {} {} not fitted: {}",
            s.session_id,
            g.temperature_c,
            g.windows.len(),
            k.key.instrument.as_str(),
            k.key.range,
            k.reason
        ));
    }
    fit.points.push(PointSummary {
        session_id: s.session_id.clone(),
        sensor_id: sensor.to_owned(),
        temperature_c: g.temperature_c,
        span_c: g.span_c,
        windows: g.windows.len(),
        fitted,
    });
}

/// Writes `<sensor>_<instrument>_<range>_thermal.json` per model into `dir`.
pub fn write_thermal_outputs(dir: &Path, models: &[ThermalModel]) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::output(dir, e))?;
    let mut out = Vec::new();
    for m in models {
        let p = dir.join(format!(
            "{}_{}_{}_thermal.json",
            m.sensor_id, m.instrument, m.range
        ));
        let text = serde_json::to_string_pretty(m).map_err(|e| Error::output(&p, e))?;
        std::fs::write(&p, text + "\n").map_err(|e| Error::output(&p, e))?;
        out.push(p);
    }
    Ok(out)
}
