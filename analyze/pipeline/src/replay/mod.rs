//! Session replay: streams session files (MCAP) and reduces every sensor's samples to window
//! statistics with the rig references, in bounded memory.
//!
//! - Windows come from the session events ([`events`]: `STATIC_BEGIN..END`,
//!   `SPIN_BEGIN..END`, trimmed by the settle/ramp and tail margins while streaming, see
//!   [`accumulate`]) or, for sessions without events or when asked for, from the signals alone
//!   ([`signals`]). A session without window markers falls back to signals and says so in
//!   [`SessionReplay::segmentation`].
//! - Per sensor ([`sensors`]): ranges from the IMU record and `RANGE_CHANGE` events, sequence
//!   gaps counted as dropped samples, readings near the nominal full scale counted as clipped.
//! - References ([`references`]) from `imurig_schemas::rig`, the pose's encoder angles, the
//!   mounting, local g and latitude.
//! - After the pass, static windows whose accelerometer variance is far above the sensor's
//!   typical static variance, and spins whose rate is not steady, are flagged `motion`.
//!
//! A truncated file is replayed up to its last complete chunk and the truncation is reported;
//! one cut before its first complete window is an error naming the file and the cut.
//! Files are replayed in parallel by [`replay_sessions`] (rayon); within a file one sequential
//! read serves every sensor (decompression dominates, so reading a chunk once is cheaper than
//! a reader per sensor); the fits then run per sensor in parallel (see [`crate::pipeline`]).
//!
//! ```no_run
//! use imurig_pipeline::replay::{ReplayOptions, replay_session};
//! let r = replay_session("session.mcap".as_ref(), &ReplayOptions::default())?;
//! for w in &r.windows {
//!     println!("{} {} n={}", w.sensor_id, w.mean.label, w.mean.accel.count());
//! }
//! # Ok::<(), imurig_pipeline::Error>(())
//! ```

pub mod accumulate;
pub mod events;
pub mod geometry;
pub mod references;
pub mod sensors;
pub mod signals;
pub mod source;
pub mod types;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use imurig_schemas::SessionReader;
use imurig_schemas::rig::GimbalChain;
use rayon::prelude::*;

use crate::error::{Error, Result};
use imurig_core::segment::{WindowKind, compare_windows};

pub use types::{
    PoseInfo, ReplayOptions, ReplayedWindow, SegmentSource, SegmentationUsed, SensorTotals,
    SessionReplay, WindowOrigin,
};

use events::ClosedWindow;
use sensors::SensorState;

/// Opens a session (exists, MCAP, `ros2` profile, known major version), any other ROS 2
/// MCAP file, or a rosbag2 directory ([`source::open_input`]), reading every IMU topic.
pub fn open_session(path: &Path) -> Result<SessionReader> {
    source::open_input(path, &[])
}

struct Context {
    session_id: String,
    site: Option<imurig_schemas::SiteRecord>,
    imus: BTreeMap<String, imurig_schemas::ImuRecord>,
    imu_noise: BTreeMap<String, imurig_schemas::ImuNoise>,
    chain: Option<GimbalChain>,
    geometry: imurig_schemas::RigGeometry,
    z_rate: Option<imurig_core::fit::SessionZRate>,
    rig_name: Option<String>,
    notes: Vec<String>,
}

/// The context of a file imurig did not write: no rig, standard gravity, the file name as
/// the session id.
fn foreign_context(path: &Path, reader: &SessionReader) -> Context {
    let name = path
        .file_stem()
        .map_or_else(|| "bag".into(), |s| s.to_string_lossy().into_owned());
    let topics = reader.imu_topics();
    Context {
        session_id: name,
        site: Some(imurig_schemas::SiteRecord {
            gravity_mps2: imurig_schemas::units::STANDARD_GRAVITY_MPS2,
            latitude_deg: 0.0,
        }),
        imus: BTreeMap::new(),
        imu_noise: BTreeMap::new(),
        chain: None,
        geometry: imurig_schemas::RigGeometry::default(),
        z_rate: None,
        rig_name: None,
        notes: vec![format!(
            "not an imurig session (no imurig.session record): read as plain ROS 2 data \
             (IMU topics: {}); no rig references, standard gravity {} m/s^2 and latitude 0 assumed",
            if topics.is_empty() {
                "none".to_owned()
            } else {
                topics.join(", ")
            },
            imurig_schemas::units::STANDARD_GRAVITY_MPS2
        )],
    }
}

fn read_context(path: &Path, reader: &SessionReader) -> Result<Context> {
    if reader.is_foreign() {
        return Ok(foreign_context(path, reader));
    }
    let session = reader.session().map_err(Error::from)?;
    let mut notes = Vec::new();
    let site = match reader.site() {
        Ok(s) => Some(s),
        Err(e) => {
            notes.push(format!("no usable site record: {e}"));
            None
        }
    };
    let imus = reader.imu_records().map_err(Error::from)?;
    let mut imu_noise = BTreeMap::new();
    for id in imus.keys() {
        let Some(map) = reader.metadata(&imurig_schemas::metadata::names::imu(id)) else {
            continue;
        };
        match imurig_schemas::ImuNoise::from_map(id, map) {
            Ok(n) => {
                imu_noise.insert(id.clone(), n);
            }
            Err(e) => notes.push(format!("datasheet noise keys ignored: {e}")),
        }
    }
    let rig = reader.rig().ok();
    let rig_name = rig.as_ref().map(|r| r.name.clone());
    let chain = if let Some(rig) = rig {
        match GimbalChain::from_rig(&rig) {
            Ok(c) => Some(c),
            Err(e) => {
                notes.push(format!("rig record: {e}"));
                None
            }
        }
    } else {
        notes.push("no imurig.rig record: assuming the default chain z, x, y".to_owned());
        Some(GimbalChain::nominal())
    };
    let geometry = match reader.rig_geometry() {
        Ok(g) => g,
        Err(e) => {
            notes.push(format!("rig geometry keys ignored: {e}"));
            imurig_schemas::RigGeometry::default()
        }
    };
    let z_rate = session_z_rate(reader, &session.session_id, &mut notes);
    Ok(Context {
        session_id: session.session_id,
        site,
        imus,
        imu_noise,
        chain,
        geometry,
        z_rate,
        rig_name,
        notes,
    })
}

fn compare_all(
    markers: &[ReplayedWindow],
    signals: &[ReplayedWindow],
    tolerance_ns: i64,
) -> BTreeMap<String, Vec<imurig_core::segment::Disagreement>> {
    let ids: std::collections::BTreeSet<&String> = markers
        .iter()
        .chain(signals)
        .map(|w| &w.sensor_id)
        .collect();
    let mut out = BTreeMap::new();
    for id in ids {
        let pick = |ws: &[ReplayedWindow]| {
            ws.iter()
                .filter(|w| &w.sensor_id == id)
                .map(|w| to_window(&w.mean))
                .collect::<Vec<_>>()
        };
        // A signal window reaching beyond its marker window (rest before the begin marker,
        // margins cut from the marker) is expected; only a signal window that starts later or
        // ends earlier than the marker one says the marker claims rest or a steady spin where
        // the signals disagree.
        let d: Vec<_> = compare_windows(&pick(markers), &pick(signals), tolerance_ns)
            .into_iter()
            .filter(|d| match d {
                imurig_core::segment::Disagreement::Boundary {
                    start_shift_ns,
                    end_shift_ns,
                    ..
                } => *start_shift_ns > tolerance_ns || *end_shift_ns < -tolerance_ns,
                _ => true,
            })
            .collect();
        out.insert(id.clone(), d);
    }
    out
}

/// Fails with [`Error::BadSession`] on a sensor id (an `imurig.imu.<id>` record or an
/// `/imu/<id>` topic) outside the safe set of [`imurig_schemas::topics::check_name`]: ids
/// become file names (`<id>_windows.csv`, exports) and table rows.
fn check_sensor_names(path: &Path, reader: &SessionReader) -> Result<()> {
    use imurig_schemas::topics::{IMU_PREFIX, check_name};
    let records = reader
        .metadata_records()
        .iter()
        .filter_map(|(n, _)| n.strip_prefix(imurig_schemas::metadata::names::IMU_PREFIX));
    let topics = reader.channels().values().filter_map(|c| {
        let rest = c.topic.strip_prefix(IMU_PREFIX)?;
        Some(
            rest.strip_suffix("/mag")
                .or_else(|| rest.strip_suffix("/temperature"))
                .unwrap_or(rest),
        )
    });
    for id in records.chain(topics) {
        check_name(id).map_err(|e| Error::BadSession {
            path: path.display().to_string(),
            message: format!("sensor id: {e}"),
        })?;
    }
    Ok(())
}

/// A foreign file states no unit but `sensor_msgs/msg/Imu`'s m/s^2: a sensor whose median
/// static |a| is above 8 g (or below g / 8) cannot be in m/s^2, and fitting it would export
/// offsets of thousands. Fails with [`Error::BadSession`] naming the likely unit.
fn check_foreign_units(path: &Path, windows: &[ReplayedWindow]) -> Result<()> {
    let g = imurig_schemas::units::STANDARD_GRAVITY_MPS2;
    let mut by_sensor: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for w in windows.iter().filter(|w| w.kind() == WindowKind::Static) {
        by_sensor
            .entry(&w.sensor_id)
            .or_default()
            .push(w.mean.accel.mean().norm());
    }
    for (id, mut v) in by_sensor {
        v.sort_by(f64::total_cmp);
        let a = v[v.len() / 2];
        let hint = if a > 8.0 * g && a > 50.0 {
            format!(
                "looks like raw counts (about {a:.0} per g); convert with imurig-analyze import --accel-unit counts:LSB_PER_G"
            )
        } else if a > 8.0 * g || a < g / 8.0 {
            "check the unit; convert with imurig-analyze import --accel-unit".to_owned()
        } else {
            continue;
        };
        return Err(Error::BadSession {
            path: path.display().to_string(),
            message: format!(
                "sensor {id}: the median static |a| is {a:.4} in sensor_msgs/msg/Imu's m/s^2 (expected about {g}): {hint}"
            ),
        });
    }
    Ok(())
}

/// Fails with [`Error::BadSession`] when no sensor has a single sample (no IMU topic, or a
/// file truncated before its first complete chunk).
fn check_has_samples(
    path: &Path,
    reader: &SessionReader,
    states: &BTreeMap<String, SensorState>,
) -> Result<()> {
    if states.values().any(|st| st.samples > 0) {
        return Ok(());
    }
    let mut message = if states.is_empty() {
        "expected IMU samples on /imu/<sensor_id> topics, got no IMU topic".to_owned()
    } else {
        format!(
            "expected IMU samples, got none on {}",
            states
                .keys()
                .map(|id| imurig_schemas::topics::imu(id))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    if let Some(t) = reader.truncated() {
        let _ = write!(
            message,
            " (the file is truncated at byte {}: {})",
            t.offset, t.reason
        );
    }
    Err(Error::BadSession {
        path: path.display().to_string(),
        message,
    })
}

/// A truncated file that holds too little to fit: names the file, where it is cut and why
/// that is not enough.
fn cut_short(
    path: &Path,
    t: &imurig_schemas::TruncationInfo,
    why: impl std::fmt::Display,
) -> Error {
    Error::BadSession {
        path: path.display().to_string(),
        message: format!(
            "truncated at byte {} of {} ({}) after {} complete chunk(s): {why}",
            t.offset, t.file_len, t.reason, t.complete_chunks
        ),
    }
}

/// The options for one session: the recorder's spin windows begin after the ramp and its
/// settle time (`spin_settled_s`), so they get no ramp margin unless one was asked for.
fn session_options(opts: &ReplayOptions, geometry: &imurig_schemas::RigGeometry) -> ReplayOptions {
    let mut o = opts.clone();
    if opts.spin_ramp_from_session && geometry.spin_settled_s.is_some() {
        o.margins.spin_ramp_ns = 0;
    }
    o
}

/// Which windows a session's fit uses: the markers, unless signals were asked for or the
/// session has no markers.
fn segmentation_used(source: SegmentSource, markers_seen: usize) -> SegmentationUsed {
    if source == SegmentSource::Signals {
        SegmentationUsed::Signals {
            reason: "asked for (--from signals)".to_owned(),
        }
    } else if markers_seen == 0 {
        SegmentationUsed::Signals {
            reason: "the session has no window markers (STATIC_/SPIN_BEGIN/END)".to_owned(),
        }
    } else {
        SegmentationUsed::Markers
    }
}

/// The Z ratio the session measured in its `[z_rate]` step, with the rig file's (the
/// `imurig.rig` record's `z_rate_std_ppm` is the file's standard error); `None` without the
/// step, or with a record that does not parse (a note says so).
fn session_z_rate(
    reader: &SessionReader,
    session_id: &str,
    notes: &mut Vec<String>,
) -> Option<imurig_core::fit::SessionZRate> {
    let z = match reader.z_rate() {
        Ok(z) => z?,
        Err(e) => {
            notes.push(format!("z rate record ignored: {e}"));
            return None;
        }
    };
    let file_std_ppm = reader
        .metadata(imurig_schemas::metadata::names::RIG)
        .and_then(|m| imurig_schemas::RigGeometry::from_map(m).ok())
        .and_then(|g| g.z_rate_std_ppm)
        .unwrap_or(0.0);
    Some(imurig_core::fit::SessionZRate {
        session: session_id.to_owned(),
        counts_per_degree: z.counts_per_degree,
        std_ppm: z.std_ppm,
        configured: z.configured,
        configured_std_ppm: file_std_ppm,
    })
}

/// Replays one session file.
pub fn replay_session(path: &Path, opts: &ReplayOptions) -> Result<SessionReplay> {
    let mut reader = source::open_input(path, &opts.imu_topics)?;
    check_sensor_names(path, &reader)?;
    let Context {
        session_id,
        site,
        imus,
        imu_noise,
        chain,
        geometry,
        z_rate,
        rig_name,
        mut notes,
    } = read_context(path, &reader)?;
    let opts = &session_options(opts, &geometry);
    let initial: BTreeMap<String, SensorState> = imus
        .iter()
        .map(|(id, r)| {
            (
                id.clone(),
                SensorState::new(id, Some(r), opts.clip_fraction),
            )
        })
        .collect();
    let mut states = initial.clone();
    // The marker pass always runs: it also counts samples, gaps and clipping per sensor.
    let pass = events::run_marker_pass(&mut reader, &mut states, opts)?;
    notes.extend(pass.notes);
    let log_span_ns = pass.log_span_ns;
    let segmentation = segmentation_used(opts.source, pass.markers_seen);
    check_has_samples(path, &reader, &states)?;
    let marker_windows = pass.windows;
    let want_signals =
        opts.source != SegmentSource::Markers || segmentation != SegmentationUsed::Markers;
    let signal_windows = if want_signals {
        signals::run_signal_pass(&mut reader, &initial, &imus, opts).map_err(|e| {
            match reader.truncated() {
                Some(t) => cut_short(path, t, format!("no window found before the cut: {e}")),
                None => e,
            }
        })?
    } else {
        Vec::new()
    };
    let build = |ws: Vec<ClosedWindow>| -> Vec<ReplayedWindow> {
        let mut out: Vec<ReplayedWindow> = ws
            .into_iter()
            .map(|w| to_replayed(w, &session_id, chain.as_ref(), site.as_ref(), &imus))
            .collect();
        flag_motion_windows(&mut out, opts);
        out.sort_by_key(ReplayedWindow::sort_key);
        out
    };
    let marker_windows = build(marker_windows);
    let signal_windows = build(signal_windows);
    let disagreements = if opts.source == SegmentSource::Both {
        compare_all(&marker_windows, &signal_windows, opts.compare_tolerance_ns)
    } else {
        BTreeMap::new()
    };
    let (windows, signal_windows) = if segmentation == SegmentationUsed::Markers {
        (marker_windows, signal_windows)
    } else {
        (signal_windows, Vec::new())
    };
    if let Some(t) = reader.truncated()
        && windows.is_empty()
    {
        return Err(cut_short(
            path,
            t,
            "no complete window before the cut, nothing to fit",
        ));
    }
    if reader.is_foreign() {
        check_foreign_units(path, &windows)?;
    }
    let sensors = states
        .into_iter()
        .map(|(id, st)| (id, st.totals()))
        .collect();
    Ok(SessionReplay {
        path: path.to_owned(),
        session_id,
        site,
        geometry,
        z_rate,
        rig_name,
        imus,
        imu_noise,
        segmentation,
        windows,
        signal_windows,
        disagreements,
        sensors,
        log_span_ns,
        truncated: reader.truncated().cloned(),
        notes,
    })
}

fn to_window(m: &imurig_core::fit::WindowMean) -> imurig_core::segment::Window {
    let mut w =
        imurig_core::segment::Window::new(m.kind, m.span_ns.0, m.span_ns.1, m.label.clone());
    w.flags = m.flags;
    w
}

fn to_replayed(
    w: ClosedWindow,
    session: &str,
    chain: Option<&GimbalChain>,
    site: Option<&imurig_schemas::SiteRecord>,
    imus: &BTreeMap<String, imurig_schemas::ImuRecord>,
) -> ReplayedWindow {
    let markers = w.origin == WindowOrigin::Markers;
    let refs = if markers {
        references::references(
            w.mean.kind,
            w.pose.as_ref(),
            w.spin_rate_radps,
            chain,
            site,
            imus.get(&w.sensor_id),
        )
    } else {
        references::References::none("signal windows have no pose")
    };
    ReplayedWindow {
        session: session.to_owned(),
        sensor_id: w.sensor_id,
        accel_range_g: w.accel_range_g,
        gyro_range_dps: w.gyro_range_dps,
        origin: w.origin,
        step_index: markers.then_some(w.step_index),
        marker_span_ns: markers.then_some(w.marker_span_ns),
        mean: w.mean,
        spin_rate_radps: w.spin_rate_radps,
        pose: w.pose,
        accel_reference: refs.accel,
        gyro_reference: refs.gyro,
        gyro_tilt: refs.gyro_tilt,
        gyro_rate_part: refs.gyro_rate_part,
        gyro_wobble: refs.gyro_wobble,
        gyro_earth: refs.gyro_earth,
        accel_geometry: refs.accel_geometry,
        gyro_geometry: refs.gyro_geometry,
        sensor_from_fixture: refs.sensor_from_fixture,
        reference_note: refs.note,
        turn: w.turn,
    }
}

/// Flags `motion` on static windows whose accelerometer variance magnitude exceeds
/// `static_motion_multiple` x the median of the sensor's static windows (same accelerometer
/// range), and on spins whose gyro standard deviation exceeds `spin_rel_std` x the rate.
fn flag_motion_windows(ws: &mut [ReplayedWindow], opts: &ReplayOptions) {
    let mut medians: BTreeMap<(String, u16), f64> = BTreeMap::new();
    let mut groups: BTreeMap<(String, u16), Vec<f64>> = BTreeMap::new();
    for w in ws
        .iter()
        .filter(|w| w.kind() == WindowKind::Static && w.mean.accel.count() > 1)
    {
        groups
            .entry((w.sensor_id.clone(), w.accel_range_g))
            .or_default()
            .push(w.mean.accel.variance().norm());
    }
    for (k, mut v) in groups {
        v.sort_by(f64::total_cmp);
        medians.insert(k, v[v.len() / 2]);
    }
    for w in ws.iter_mut() {
        match w.kind() {
            WindowKind::Static => {
                if let Some(&m) = medians.get(&(w.sensor_id.clone(), w.accel_range_g))
                    && w.mean.accel.count() > 1
                    && w.mean.accel.variance().norm() > opts.static_motion_multiple * m
                {
                    w.mean.flags.motion = true;
                }
            }
            WindowKind::Spin => {
                let rate = w.mean.gyro.mean().norm();
                let std = w.mean.gyro.variance().norm().sqrt();
                if w.mean.gyro.count() > 1 && std > opts.spin_rel_std * rate {
                    w.mean.flags.motion = true;
                }
            }
        }
    }
}

/// Replays several files in parallel (rayon's current pool); results in input order.
pub fn replay_sessions(paths: &[PathBuf], opts: &ReplayOptions) -> Vec<Result<SessionReplay>> {
    paths.par_iter().map(|p| replay_session(p, opts)).collect()
}
