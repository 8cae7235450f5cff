//! The signal pass, for sessions without markers (archived imports) or when asked for:
//! two streaming reads. The first feeds every sensor's samples to a [`SignalSegmenter`]
//! (moving-variance static detector with the automatic threshold, steady-rate spin detector);
//! the second routes the samples into the windows found with a [`WindowBinner`]. Memory is the
//! segmenter's moving window plus the windows' accumulators.
//!
//! Times are the sensors' device stamps mapped onto the session clock
//! ([`super::sensors::DeviceClock`]): regular where the host receive times come in bursts. Signal windows carry no pose,
//! so they have no rig references: they serve `gravity-norm` and the comparison with markers.

use std::collections::BTreeMap;

use imurig_schemas::topics::TopicKind;
use imurig_schemas::{EventKind, ImuRecord, SessionEvent, SessionReader};

use crate::error::{Error, Result};
use crate::replay::events::ClosedWindow;
use crate::replay::sensors::{STANDARD_GRAVITY_MPS2, SensorState};
use crate::replay::types::{ReplayOptions, WindowOrigin};
use imurig_core::fit::WindowMean;
use imurig_core::sample::{ClipLimits, Sample};
use imurig_core::segment::WindowBinner;
use imurig_core::segment::{SegmenterConfig, SignalSegmenter};
use imurig_core::stats::WindowStats;

fn config_for(
    record: Option<&ImuRecord>,
    st: &SensorState,
    opts: &ReplayOptions,
) -> SegmenterConfig {
    let mut cfg = SegmenterConfig::default();
    if let Some(r) = record.filter(|r| r.sample_rate_hz > 0.0 && r.sample_rate_hz.is_finite()) {
        let n = (r.sample_rate_hz * opts.signal_window_s).round().max(11.0) as usize;
        cfg.window_samples = n | 1;
        cfg.nominal_period_ns = Some((1e9 / r.sample_rate_hz).round() as i64);
    }
    if st.accel_range_g > 0 && st.gyro_range_dps > 0 {
        let a = f64::from(st.accel_range_g) * STANDARD_GRAVITY_MPS2 * opts.clip_fraction;
        let g = f64::from(st.gyro_range_dps).to_radians() * opts.clip_fraction;
        cfg.clip = Some(ClipLimits {
            accel: (-a, a),
            gyro: (-g, g),
        });
    }
    cfg
}

/// Range changes per sensor: `(time, accel g, gyro dps)` after each change.
type RangeLog = BTreeMap<String, Vec<(i64, u16, u16)>>;

/// Runs both signal reads; `initial` are the sensors' states before the first message.
pub fn run_signal_pass(
    reader: &mut SessionReader,
    initial: &BTreeMap<String, SensorState>,
    imus: &BTreeMap<String, ImuRecord>,
    opts: &ReplayOptions,
) -> Result<Vec<ClosedWindow>> {
    let mut states = initial.clone();
    let mut segs: BTreeMap<String, SignalSegmenter> = BTreeMap::new();
    let mut ranges: RangeLog = BTreeMap::new();
    reader.rewind();
    loop {
        let msg = match reader.next_message() {
            Ok(Some(m)) => m,
            Ok(None) => break,
            Err(e) => return Err(e.into()),
        };
        match msg.kind() {
            Some(TopicKind::Imu(id)) => {
                let s = msg.imu_sample().map_err(Error::from)?;
                if !states.contains_key(id) {
                    states.insert(
                        id.to_owned(),
                        SensorState::new(id, None, opts.clip_fraction),
                    );
                }
                let Some(st) = states.get_mut(id) else {
                    continue;
                };
                if !segs.contains_key(id) {
                    segs.insert(
                        id.to_owned(),
                        SignalSegmenter::new(config_for(imus.get(id), st, opts))?,
                    );
                    ranges.entry(id.to_owned()).or_default().push((
                        i64::MIN,
                        st.accel_range_g,
                        st.gyro_range_dps,
                    ));
                }
                let Some(seg) = segs.get_mut(id) else {
                    continue;
                };
                let gap = st.sequence(msg.sequence);
                if gap > 0 {
                    seg.push_dropped(gap);
                }
                let t = st.clock.time(s.stamp_ns(), msg.log_time_ns as i64);
                seg.push(&Sample::new(t, s.accel_mps2, s.gyro_radps))?;
            }
            Some(TopicKind::SessionEvents) => {
                let ev: SessionEvent = msg.decode().map_err(Error::from)?;
                if ev.kind == EventKind::RangeChange {
                    for (id, st) in &mut states {
                        if ev.sensor_id.is_empty() || *id == ev.sensor_id {
                            st.set_ranges(ev.accel_range_g, ev.gyro_range_dps);
                            ranges.entry(id.clone()).or_default().push((
                                ev.stamp.as_ns(),
                                st.accel_range_g,
                                st.gyro_range_dps,
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    let mut binners: BTreeMap<String, WindowBinner> = BTreeMap::new();
    for (id, seg) in segs {
        let found = seg.finish()?;
        binners.insert(id, WindowBinner::new(found.windows, None));
    }
    bin_pass(reader, initial, binners, &ranges, opts)
}

/// Second read: statistics of the windows found.
fn bin_pass(
    reader: &mut SessionReader,
    initial: &BTreeMap<String, SensorState>,
    mut binners: BTreeMap<String, WindowBinner>,
    ranges: &RangeLog,
    opts: &ReplayOptions,
) -> Result<Vec<ClosedWindow>> {
    let mut states = initial.clone();
    reader.rewind();
    loop {
        let msg = match reader.next_message() {
            Ok(Some(m)) => m,
            Ok(None) => break,
            Err(e) => return Err(e.into()),
        };
        if let Some(TopicKind::Imu(id)) = msg.kind() {
            let s = msg.imu_sample().map_err(Error::from)?;
            let Some(bin) = binners.get_mut(id) else {
                continue;
            };
            if !states.contains_key(id) {
                states.insert(
                    id.to_owned(),
                    SensorState::new(id, None, opts.clip_fraction),
                );
            }
            let Some(st) = states.get_mut(id) else {
                continue;
            };
            let t = st.clock.time(s.stamp_ns(), msg.log_time_ns as i64);
            let gap = st.sequence(msg.sequence);
            if gap > 0 {
                bin.add_dropped(t, gap);
            }
            bin.push(&Sample::new(t, s.accel_mps2, s.gyro_radps));
        }
    }
    let mut out = Vec::new();
    for (id, bin) in binners {
        let log = ranges.get(&id).cloned().unwrap_or_default();
        for (w, stats) in bin.finish() {
            let (ar, gr) = log
                .iter()
                .rev()
                .find(|(t, _, _)| *t <= w.start_ns)
                .map_or((0, 0), |&(_, a, g)| (a, g));
            out.push(closed(&id, ar, gr, &w, &stats));
        }
    }
    Ok(out)
}

fn closed(
    id: &str,
    ar: u16,
    gr: u16,
    w: &imurig_core::segment::Window,
    stats: &WindowStats,
) -> ClosedWindow {
    ClosedWindow {
        sensor_id: id.to_owned(),
        accel_range_g: ar,
        gyro_range_dps: gr,
        step_index: 0,
        marker_span_ns: (w.start_ns, w.end_ns),
        mean: WindowMean::new(w, stats),
        spin_rate_radps: 0.0,
        pose: None,
        origin: WindowOrigin::Signals,
        turn: None,
    }
}
