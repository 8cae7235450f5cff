//! Magnetometer sessions in, magnetometer calibrations out.
//!
//! [`read_mag_session`] replays a session ([`crate::replay`]) for its windows and poses, then
//! reads the `/imu/<id>/mag` (`sensor_msgs/MagneticField`, tesla) and
//! `/imu/<id>/temperature` topics in a second pass: per static marker window of a sensor the
//! magnetometer readings whose log time falls in the (trimmed) window are accumulated
//! (mean, covariance), with the window's `sensor_from_world` from the pose's encoder angles,
//! the chain and the nominal mounting, as the accelerometer references are built
//! ([`imurig_schemas::rig`]). Every reading is also kept (thinned to at most
//! [`MAX_ELLIPSOID_READINGS`], evenly) for the rig-free ellipsoid fit.
//!
//! [`fit_mag_sessions`] pools the windows of each sensor over the sessions and runs the
//! rig-referenced fit ([`imurig_core::mag::rig`]) on the windows with poses, or the
//! ellipsoid fit ([`imurig_core::mag::ellipsoid`]) on the readings; [`write_mag_outputs`]
//! writes `<sensor>_magnetometer.json`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use imurig_core::WindowKind;
use imurig_core::mag::ellipsoid::fit_mag_ellipsoid;
use imurig_core::mag::rig::{MagRigOptions, fit_mag_rig};
use imurig_core::mag::{MagCalibration, MagObservation};
use imurig_core::stats::Welford3;
use imurig_schemas::messages::{MagneticField, Temperature};
use imurig_schemas::rig::{self, GimbalChain};
use imurig_schemas::topics::TopicKind;
use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};
use crate::replay::{ReplayOptions, ReplayedWindow, open_session, replay_session};

/// Readings kept per sensor for the ellipsoid fit.
pub const MAX_ELLIPSOID_READINGS: usize = 4000;

/// One static window's magnetometer statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct MagWindow {
    /// The observation for the fits (`sensor_from_world` identity when the window has no
    /// pose).
    pub observation: MagObservation,
    /// Whether `sensor_from_world` comes from a pose.
    pub has_pose: bool,
    /// Mean temperature of the window, deg C (None without temperature messages in it).
    pub temperature_c: Option<f64>,
    /// The replayed window (accelerometer and gyroscope statistics, references).
    pub window: ReplayedWindow,
}

/// One sensor's magnetometer data from one session.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MagSensorData {
    /// Session id.
    pub session: String,
    /// Sensor id.
    pub sensor_id: String,
    /// Static windows with magnetometer readings.
    pub windows: Vec<MagWindow>,
    /// Every reading (tesla), thinned to at most [`MAX_ELLIPSOID_READINGS`].
    pub readings_t: Vec<Vector3<f64>>,
    /// The rig's stated pointing error of a pose (`imurig.rig` `pointing_std_deg`), degrees.
    pub pointing_std_deg: Option<f64>,
}

fn mat(m: &rig::Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| m[r][c])
}

/// `sensor_from_world` of a replayed window with a pose.
fn window_rotation(
    w: &ReplayedWindow,
    chain: &GimbalChain,
    imu: Option<&imurig_schemas::ImuRecord>,
) -> Option<Matrix3<f64>> {
    let pose = w.pose.as_ref()?;
    let imu = imu?;
    let angles: Vec<(&str, f64)> = pose
        .joint_names
        .iter()
        .map(String::as_str)
        .zip(pose.encoder_angles_rad.iter().copied())
        .collect();
    let wff = chain.world_from_fixture(&angles).ok()?;
    Some(mat(&rig::sensor_from_world(&rig::mounting(imu), &wff)))
}

#[derive(Default)]
struct Acc {
    mag: Welford3,
    temp_sum: f64,
    temp_n: u64,
}

/// Reads one session's magnetometer (and temperature) data per sensor (see the module docs).
pub fn read_mag_session(path: &Path, opts: &ReplayOptions) -> Result<Vec<MagSensorData>> {
    let replay = replay_session(path, opts)?;
    let mut reader = open_session(path)?;
    let chain = reader
        .rig()
        .ok()
        .and_then(|r| GimbalChain::from_rig(&r).ok())
        .unwrap_or_else(GimbalChain::nominal);
    let statics: Vec<&ReplayedWindow> = replay
        .windows
        .iter()
        .filter(|w| w.kind() == WindowKind::Static && w.mean.flags.is_clean())
        .collect();
    let mut by_sensor: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (i, w) in statics.iter().enumerate() {
        by_sensor.entry(w.sensor_id.clone()).or_default().push(i);
    }
    let mut acc: Vec<Acc> = statics.iter().map(|_| Acc::default()).collect();
    let mut readings: BTreeMap<String, Vec<Vector3<f64>>> = BTreeMap::new();
    let find = |id: &str, t: i64| -> Option<usize> {
        by_sensor.get(id)?.iter().copied().find(|&i| {
            let (a, b) = statics[i].mean.span_ns;
            a <= t && t <= b
        })
    };
    while let Some(msg) = reader.next_message()? {
        let t = msg.log_time_ns as i64;
        match msg.kind() {
            Some(TopicKind::ImuMag(id)) => {
                let m: MagneticField = msg.decode()?;
                let v = m.magnetic_field;
                let v = [v.x, v.y, v.z];
                readings
                    .entry(id.to_owned())
                    .or_default()
                    .push(Vector3::from(v));
                if let Some(i) = find(id, t) {
                    acc[i].mag.push(v);
                }
            }
            Some(TopicKind::ImuTemperature(id)) => {
                let m: Temperature = msg.decode()?;
                if let Some(i) = find(id, t)
                    && m.temperature.is_finite()
                {
                    acc[i].temp_sum += m.temperature;
                    acc[i].temp_n += 1;
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    for (id, all) in readings {
        let idx = by_sensor.get(&id).cloned().unwrap_or_default();
        let windows = idx
            .iter()
            .filter(|&&i| acc[i].mag.count() > 1)
            .map(|&i| {
                let w = statics[i];
                let rot = window_rotation(w, &chain, replay.imus.get(&id));
                let a = &acc[i];
                MagWindow {
                    observation: MagObservation {
                        label: w.mean.label.clone(),
                        mean_t: a.mag.mean(),
                        cov_of_mean: a.mag.covariance_of_mean(),
                        count: a.mag.count(),
                        sensor_from_world: rot.unwrap_or_else(Matrix3::identity),
                    },
                    has_pose: rot.is_some(),
                    temperature_c: (a.temp_n > 0).then(|| a.temp_sum / a.temp_n as f64),
                    window: w.clone(),
                }
            })
            .collect();
        out.push(MagSensorData {
            session: replay.session_id.clone(),
            sensor_id: id,
            windows,
            readings_t: thin(&all, MAX_ELLIPSOID_READINGS),
            pointing_std_deg: mag_pointing_deg(&replay.geometry),
        });
    }
    Ok(out)
}

/// At most `max` of `v`, evenly spaced.
fn thin(v: &[Vector3<f64>], max: usize) -> Vec<Vector3<f64>> {
    if v.len() <= max {
        return v.to_vec();
    }
    (0..max).map(|k| v[k * v.len() / max]).collect()
}

/// Fewest posed static windows for the rig fit (14 unknowns, 3 equations each).
pub const MIN_RIG_WINDOWS: usize = 6;

/// Which magnetometer fit to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MagFitMethod {
    /// Rig-referenced on the posed windows when there are at least [`MIN_RIG_WINDOWS`],
    /// else the ellipsoid.
    Auto,
    /// Rig-referenced (windows with poses).
    Rig,
    /// Rig-free ellipsoid on the readings.
    Ellipsoid,
}

/// The per-window pointing error the magnetometer fit takes from a session's geometry
/// budget, degrees: the pose's own error and, where the session states them, the rig's
/// geometry errors (inclinometer offset, spin axis, non-orthogonalities) combined in
/// quadrature. The magnetometer fit has no geometry model of its own (the accelerometer and
/// gyroscope fits map these errors through every window's joint angles, docs/NOISE.md, "Rig
/// geometry"), so it takes them as an independent error of every window, the conservative
/// side for its `S` and `b`.
fn mag_pointing_deg(g: &imurig_schemas::RigGeometry) -> Option<f64> {
    let parts = [
        g.pointing_std_deg,
        g.inclinometer_accuracy_deg,
        g.inclinometer_accuracy_deg.and(g.spin_axis_std_deg),
        g.non_orthogonality_std_deg,
    ];
    if parts.iter().all(Option::is_none) {
        return None;
    }
    Some(parts.iter().flatten().map(|v| v * v).sum::<f64>().sqrt())
}

/// Options of [`fit_mag_sessions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MagFitOptions {
    /// Which fit.
    pub method: MagFitMethod,
    /// Rig fit options, with the site's field intensity (also used by the ellipsoid fit).
    pub rig: MagRigOptions,
    /// Use the sessions' stated pointing error (`pointing_std_deg` of the rig record, the
    /// largest over the sessions) when it exceeds `rig.reference_angle_std_rad`.
    pub session_pointing: bool,
}

/// Fits every sensor with magnetometer data in `paths`, pooled over the sessions; results
/// sorted by sensor id. A sensor that cannot be fitted is an error naming it.
pub fn fit_mag_sessions(
    paths: &[PathBuf],
    replay: &ReplayOptions,
    opts: &MagFitOptions,
) -> Result<Vec<MagCalibration>> {
    let mut pooled: BTreeMap<String, Vec<MagSensorData>> = BTreeMap::new();
    for p in paths {
        for d in read_mag_session(p, replay)? {
            pooled.entry(d.sensor_id.clone()).or_default().push(d);
        }
    }
    let mut out = Vec::new();
    for (id, data) in pooled {
        let mut sessions: Vec<String> = data.iter().map(|d| d.session.clone()).collect();
        sessions.dedup();
        let windows: Vec<&MagWindow> = data.iter().flat_map(|d| &d.windows).collect();
        let posed_windows: Vec<&MagWindow> =
            windows.iter().copied().filter(|w| w.has_pose).collect();
        let posed = posed_windows.len() >= MIN_RIG_WINDOWS;
        let use_rig = match opts.method {
            MagFitMethod::Auto => posed,
            MagFitMethod::Rig => true,
            MagFitMethod::Ellipsoid => false,
        };
        let mut cal = if use_rig {
            if !posed {
                return Err(Error::invalid(
                    &format!("magnetometer of {id}"),
                    &format!(
                        "at least {MIN_RIG_WINDOWS} clean static windows with rig poses for \
                         the rig fit (else use the ellipsoid fit)"
                    ),
                    format!("{} of {} with a pose", posed_windows.len(), windows.len()),
                ));
            }
            // only windows with a pose: the others have no orientation
            let obs: Vec<MagObservation> = posed_windows
                .iter()
                .map(|w| w.observation.clone())
                .collect();
            let mut rig = opts.rig;
            if opts.session_pointing {
                let stated = data
                    .iter()
                    .filter_map(|d| d.pointing_std_deg)
                    .fold(0.0, f64::max)
                    .to_radians();
                rig.reference_angle_std_rad = rig.reference_angle_std_rad.max(stated);
            }
            fit_mag_rig(&id, &obs, &rig)?
        } else {
            let readings: Vec<Vector3<f64>> = data
                .iter()
                .flat_map(|d| d.readings_t.iter().copied())
                .collect();
            fit_mag_ellipsoid(&id, &readings, opts.rig.field_intensity_t)?
        };
        cal.sessions = sessions;
        out.push(cal);
    }
    Ok(out)
}

/// Writes `<sensor>_magnetometer.json` per calibration into `dir`; returns the paths.
pub fn write_mag_outputs(dir: &Path, cals: &[MagCalibration]) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::output(dir, e))?;
    let mut paths = Vec::new();
    for c in cals {
        let p = dir.join(format!("{}_magnetometer.json", c.sensor_id));
        let text = serde_json::to_string_pretty(c).map_err(|e| Error::output(&p, e))?;
        std::fs::write(&p, text + "\n").map_err(|e| Error::output(&p, e))?;
        paths.push(p);
    }
    Ok(paths)
}
