//! The marker pass: one streaming read of a session that opens a window at `STATIC_BEGIN` /
//! `SPIN_BEGIN`, accumulates every sensor's samples into it (see [`super::accumulate`] for the
//! margins), and closes it at the matching `*_END`. `POSE_REACHED` sets the pose used for the
//! references (encoder angles), `RANGE_CHANGE` the ranges of the following windows.
//!
//! Memory is bounded by the number of windows (each keeps a few accumulators) plus, per open
//! window and sensor, the tail ring buffer; the reader itself holds one chunk.

use std::collections::BTreeMap;

use imurig_schemas::topics::TopicKind;
use imurig_schemas::{EventKind, SessionEvent, SessionReader};

use crate::replay::accumulate::WindowAccumulator;
use crate::replay::sensors::SensorState;
use crate::replay::types::{PoseInfo, ReplayOptions, WindowOrigin};
use imurig_core::fit::WindowMean;
use imurig_core::fit::ferraris::RotationIntegral;
use imurig_core::sample::Sample;
use imurig_core::segment::{Window, WindowKind};

/// A window closed by its end marker, before references are attached.
#[derive(Debug, Clone)]
pub struct ClosedWindow {
    /// Sensor id.
    pub sensor_id: String,
    /// Ranges when the window opened.
    pub accel_range_g: u16,
    /// Ranges when the window opened.
    pub gyro_range_dps: u16,
    /// Plan step of the begin marker.
    pub step_index: u32,
    /// Untrimmed span.
    pub marker_span_ns: (i64, i64),
    /// Statistics.
    pub mean: WindowMean,
    /// Commanded rate (0 for static).
    pub spin_rate_radps: f64,
    /// Pose at the begin marker.
    pub pose: Option<PoseInfo>,
    /// Always markers here.
    pub origin: WindowOrigin,
    /// Spin windows: the gyro integral over the whole, untrimmed window (for Ferraris turns),
    /// labelled with the marker's pose name.
    pub turn: Option<RotationIntegral>,
}

struct OpenWindow {
    kind: WindowKind,
    begin_ns: i64,
    step_index: u32,
    label: String,
    rate_radps: f64,
    pose: Option<PoseInfo>,
    per_sensor: BTreeMap<String, (WindowAccumulator, u16, u16, Option<RotationIntegral>)>,
    /// The marker's pose name (the turn label for Ferraris).
    name: String,
}

/// Result of the marker pass.
#[derive(Debug, Default)]
pub struct MarkerPass {
    /// Closed windows in closing order.
    pub windows: Vec<ClosedWindow>,
    /// Window markers seen (begin or end).
    pub markers_seen: usize,
    /// Notes for the operator.
    pub notes: Vec<String>,
    /// Log times of the first and last message of any topic, ns.
    pub log_span_ns: Option<(i64, i64)>,
}

fn base_name(ev: &SessionEvent, pose: Option<&PoseInfo>) -> String {
    if ev.pose_name.is_empty() {
        pose.map_or_else(|| format!("step{}", ev.step_index), |p| p.name.clone())
    } else {
        ev.pose_name.clone()
    }
}

fn label_of(kind: WindowKind, ev: &SessionEvent, pose: Option<&PoseInfo>) -> String {
    let name = base_name(ev, pose);
    match kind {
        WindowKind::Static => name,
        WindowKind::Spin if ev.spin_rate_radps == 0.0 => name,
        WindowKind::Spin => format!("{name}@{:+.0}dps", ev.spin_rate_radps.to_degrees()),
    }
}

fn secs(ns: i64) -> f64 {
    ns as f64 * 1e-9
}

impl MarkerPass {
    fn open(
        &mut self,
        slot: &mut Option<OpenWindow>,
        kind: WindowKind,
        ev: &SessionEvent,
        pose: Option<&PoseInfo>,
    ) {
        let t = ev.stamp.as_ns();
        if let Some(old) = slot.take() {
            self.notes.push(format!(
                "{kind:?} window '{}' (step {}) opened at {:.3} s has no end marker before the next begin at {:.3} s; left out",
                old.label,
                old.step_index,
                secs(old.begin_ns),
                secs(t)
            ));
        }
        *slot = Some(OpenWindow {
            kind,
            begin_ns: t,
            step_index: ev.step_index,
            label: label_of(kind, ev, pose),
            rate_radps: if kind == WindowKind::Spin {
                ev.spin_rate_radps
            } else {
                0.0
            },
            pose: pose.cloned(),
            per_sensor: BTreeMap::new(),
            name: base_name(ev, pose),
        });
    }

    fn close(
        &mut self,
        slot: &mut Option<OpenWindow>,
        kind: WindowKind,
        ev: &SessionEvent,
        opts: &ReplayOptions,
    ) {
        let t = ev.stamp.as_ns();
        let Some(w) = slot.take() else {
            self.notes.push(format!(
                "{kind:?} end marker at {:.3} s (step {}) without a begin; ignored",
                secs(t),
                ev.step_index
            ));
            return;
        };
        let m = &opts.margins;
        for (sensor, (acc, ar, gr, turn)) in w.per_sensor {
            let (stats, (start, end)) = acc.close(t);
            let mut window = Window::new(kind, start, end.max(start), w.label.clone());
            if end - start < m.min_duration_ns {
                window.flags.short = true;
            }
            self.windows.push(ClosedWindow {
                sensor_id: sensor,
                accel_range_g: ar,
                gyro_range_dps: gr,
                step_index: w.step_index,
                marker_span_ns: (w.begin_ns, t),
                mean: WindowMean::new(&window, &stats),
                spin_rate_radps: w.rate_radps,
                pose: w.pose.clone(),
                origin: WindowOrigin::Markers,
                turn,
            });
        }
    }

    #[allow(clippy::too_many_arguments)] // one sample and its context
    fn sample(
        slot: &mut Option<OpenWindow>,
        st: &SensorState,
        s: &Sample,
        device_t_ns: i64,
        clipped: bool,
        gap: u64,
        opts: &ReplayOptions,
    ) {
        let Some(w) = slot else { return };
        let m = &opts.margins;
        let (head, tail) = match w.kind {
            WindowKind::Static => (m.static_settle_ns, m.static_tail_ns),
            WindowKind::Spin => (m.spin_ramp_ns, m.spin_tail_ns),
        };
        let begin = w.begin_ns;
        let spin = w.kind == WindowKind::Spin;
        let name = &w.name;
        let entry = w.per_sensor.entry(st.id.clone()).or_insert_with(|| {
            (
                WindowAccumulator::new(begin, head, tail),
                st.accel_range_g,
                st.gyro_range_dps,
                spin.then(|| RotationIntegral::new(name.clone())),
            )
        });
        entry.0.push(s, clipped, gap);
        if let Some(turn) = &mut entry.3
            && s.t_ns >= begin
        {
            turn.push(device_t_ns, s.gyro);
        }
    }
}

/// `span` widened to hold `t` (log times are not guaranteed to be sorted across chunks).
fn span_with(span: Option<(i64, i64)>, t: i64) -> (i64, i64) {
    span.map_or((t, t), |(a, b)| (a.min(t), b.max(t)))
}

/// Runs the marker pass over the whole (complete part of the) file. `sensors` holds a state
/// per IMU record and gains one per new `/imu/<id>` topic.
pub fn run_marker_pass(
    reader: &mut SessionReader,
    sensors: &mut BTreeMap<String, SensorState>,
    opts: &ReplayOptions,
) -> imurig_schemas::Result<MarkerPass> {
    let mut pass = MarkerPass::default();
    let mut pose: Option<PoseInfo> = None;
    let mut open_static: Option<OpenWindow> = None;
    let mut open_spin: Option<OpenWindow> = None;
    let clip_fraction = opts.clip_fraction;
    while let Some(msg) = reader.next_message()? {
        let log_ns = msg.log_time_ns as i64;
        pass.log_span_ns = Some(span_with(pass.log_span_ns, log_ns));
        match msg.kind() {
            Some(TopicKind::Imu(id)) => {
                let s = msg.imu_sample()?;
                if !sensors.contains_key(id) {
                    sensors.insert(id.to_owned(), SensorState::new(id, None, clip_fraction));
                }
                let Some(st) = sensors.get_mut(id) else {
                    continue;
                };
                let sample = Sample::new(msg.log_time_ns as i64, s.accel_mps2, s.gyro_radps);
                let device_t = st.clock.time(s.stamp_ns(), sample.t_ns);
                let gap = st.sequence(msg.sequence);
                st.samples += 1;
                st.span_ns = Some(span_with(st.span_ns, log_ns));
                let clipped = st.is_clipped(&sample);
                if clipped {
                    st.clipped += 1;
                }
                MarkerPass::sample(&mut open_static, st, &sample, device_t, clipped, gap, opts);
                MarkerPass::sample(&mut open_spin, st, &sample, device_t, clipped, gap, opts);
            }
            Some(TopicKind::SessionEvents) => {
                let ev: SessionEvent = msg.decode()?;
                match ev.kind {
                    EventKind::PoseReached => {
                        pose = Some(PoseInfo {
                            name: ev.pose_name.clone(),
                            step_index: ev.step_index,
                            joint_names: ev.joint_names.clone(),
                            target_angles_rad: ev.target_angles_rad.clone(),
                            encoder_angles_rad: ev.encoder_angles_rad.clone(),
                            inclinometer_angles_rad: ev.inclinometer_angles_rad.clone(),
                        });
                    }
                    EventKind::StaticBegin => {
                        pass.markers_seen += 1;
                        pass.open(&mut open_static, WindowKind::Static, &ev, pose.as_ref());
                    }
                    EventKind::StaticEnd => {
                        pass.markers_seen += 1;
                        pass.close(&mut open_static, WindowKind::Static, &ev, opts);
                    }
                    EventKind::SpinBegin => {
                        pass.markers_seen += 1;
                        pass.open(&mut open_spin, WindowKind::Spin, &ev, pose.as_ref());
                    }
                    EventKind::SpinEnd => {
                        pass.markers_seen += 1;
                        pass.close(&mut open_spin, WindowKind::Spin, &ev, opts);
                    }
                    EventKind::RangeChange => {
                        for (id, st) in sensors.iter_mut() {
                            if ev.sensor_id.is_empty() || *id == ev.sensor_id {
                                st.set_ranges(ev.accel_range_g, ev.gyro_range_dps);
                            }
                        }
                        if !ev.sensor_id.is_empty() && !sensors.contains_key(&ev.sensor_id) {
                            let mut st = SensorState::new(&ev.sensor_id, None, clip_fraction);
                            st.set_ranges(ev.accel_range_g, ev.gyro_range_dps);
                            sensors.insert(ev.sensor_id.clone(), st);
                        }
                    }
                    EventKind::Fault => pass.notes.push(format!(
                        "FAULT at {:.3} s (step {}): {}",
                        secs(ev.stamp.as_ns()),
                        ev.step_index,
                        ev.message
                    )),
                    _ => {}
                }
            }
            _ => {}
        }
    }
    for w in [open_static, open_spin].into_iter().flatten() {
        pass.notes.push(format!(
            "{:?} window '{}' (step {}) opened at {:.3} s never ended (file ends); left out",
            w.kind,
            w.label,
            w.step_index,
            secs(w.begin_ns)
        ));
    }
    Ok(pass)
}
