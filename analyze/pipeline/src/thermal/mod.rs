//! Temperature models from sessions recorded at several temperatures (a chamber schedule:
//! one session per set point).
//!
//! [`fit_thermal_sessions`] fits every session on its own ([`crate::fit_sessions`], the
//! usual methods and options), takes each sensor's mean temperature over the session from
//! its `/imu/<id>/temperature` topic ([`session_temperatures`]), and fits the polynomial
//! model of [`imurig_core::thermal`] per sensor, instrument and range over the sessions.
//! One session gives one temperature point: the sessions must each hold a steady
//! temperature (a chamber soak); grouping the windows of one session by temperature is not
//! done here. [`write_thermal_outputs`] writes `<sensor>_<instrument>_<range>_thermal.json`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use imurig_core::thermal::{ThermalModel, ThermalPoint, fit_thermal};
use imurig_schemas::messages::Temperature;
use imurig_schemas::topics::TopicKind;

use crate::error::{Error, Result};
use crate::pipeline::{FitOptions, fit_sessions};
use crate::replay::open_session;

/// Mean temperature per sensor id over a session, deg C (sensors without temperature
/// messages are absent).
pub fn session_temperatures(path: &Path) -> Result<BTreeMap<String, f64>> {
    let mut reader = open_session(path)?;
    let mut acc: BTreeMap<String, (f64, u64)> = BTreeMap::new();
    while let Some(msg) = reader.next_message()? {
        if let Some(TopicKind::ImuTemperature(id)) = msg.kind() {
            let t: Temperature = msg.decode()?;
            if t.temperature.is_finite() {
                let e = acc.entry(id.to_owned()).or_default();
                e.0 += t.temperature;
                e.1 += 1;
            }
        }
    }
    Ok(acc
        .into_iter()
        .map(|(id, (sum, n))| (id, sum / n as f64))
        .collect())
}

/// Fits the temperature models over `paths` (one temperature point per session), with
/// polynomials in `T - reference_c`. Keys with fewer than two temperature points are left
/// out; none at all is an error.
pub fn fit_thermal_sessions(
    paths: &[PathBuf],
    opts: &FitOptions,
    reference_c: f64,
) -> Result<Vec<ThermalModel>> {
    let mut points: BTreeMap<(String, String, String), Vec<ThermalPoint>> = BTreeMap::new();
    for p in paths {
        let temps = session_temperatures(p)?;
        let report = fit_sessions(std::slice::from_ref(p), opts)?;
        for f in report.fits {
            let c = f.calibration;
            let Some(&t) = temps.get(&c.sensor_id) else {
                continue;
            };
            let key = (
                c.sensor_id.clone(),
                c.instrument.name().to_owned(),
                c.range.clone(),
            );
            points.entry(key).or_default().push(ThermalPoint {
                temperature_c: t,
                calibration: c,
            });
        }
    }
    let models: Vec<ThermalModel> = points
        .values()
        .filter(|v| v.len() >= 2)
        .map(|v| fit_thermal(v, reference_c))
        .collect::<std::result::Result<_, _>>()?;
    if models.is_empty() {
        return Err(Error::invalid(
            "sessions",
            "calibrations of one sensor at two or more temperatures (temperature topics)",
            format!("{} sessions without such pairs", paths.len()),
        ));
    }
    Ok(models)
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
