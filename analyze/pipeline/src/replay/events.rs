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

/// What an open window gathers of one sensor.
struct SensorWindow {
    sensor_id: String,
    acc: WindowAccumulator,
    /// Ranges when the window opened.
    accel_range_g: u16,
    gyro_range_dps: u16,
    /// Spins: the gyro integral.
    turn: Option<RotationIntegral>,
}

struct OpenWindow {
    kind: WindowKind,
    begin_ns: i64,
    step_index: u32,
    label: String,
    rate_radps: f64,
    pose: Option<PoseInfo>,
    /// Per sensor slot of the pass (see [`Sensors`]): its id and what the window gathers.
    per_sensor: Vec<Option<SensorWindow>>,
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
            per_sensor: Vec::new(),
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
        // In sensor id order, whatever the order the sensors' first samples came in.
        let mut per_sensor: Vec<SensorWindow> = w.per_sensor.into_iter().flatten().collect();
        per_sensor.sort_by(|a, b| a.sensor_id.cmp(&b.sensor_id));
        for sw in per_sensor {
            let (stats, (start, end)) = sw.acc.close(t);
            let mut window = Window::new(kind, start, end.max(start), w.label.clone());
            if end - start < m.min_duration_ns {
                window.flags.short = true;
            }
            self.windows.push(ClosedWindow {
                sensor_id: sw.sensor_id,
                accel_range_g: sw.accel_range_g,
                gyro_range_dps: sw.gyro_range_dps,
                step_index: w.step_index,
                marker_span_ns: (w.begin_ns, t),
                mean: WindowMean::new(&window, &stats),
                spin_rate_radps: w.rate_radps,
                pose: w.pose.clone(),
                origin: WindowOrigin::Markers,
                turn: sw.turn,
            });
        }
    }

    #[allow(clippy::too_many_arguments)] // one sample and its context
    fn sample(
        slot: &mut Option<OpenWindow>,
        index: usize,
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
        if w.per_sensor.len() <= index {
            w.per_sensor.resize_with(index + 1, || None);
        }
        let entry = w.per_sensor[index].get_or_insert_with(|| SensorWindow {
            sensor_id: st.id.clone(),
            acc: WindowAccumulator::new(begin, head, tail),
            accel_range_g: st.accel_range_g,
            gyro_range_dps: st.gyro_range_dps,
            turn: spin.then(|| RotationIntegral::new(name.clone())),
        });
        entry.acc.push(s, clipped, gap);
        if let Some(turn) = &mut entry.turn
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

/// The sensors during the pass: one dense slot each, found from the message's channel id
/// without string work per sample (the pass's per-message cost).
struct Sensors {
    states: Vec<SensorState>,
    /// Slot per channel id (`None`: not seen yet).
    by_channel: Vec<Option<usize>>,
    clip_fraction: f64,
}

impl Sensors {
    /// The slot of IMU `id` on `channel`, made on its first message.
    fn slot(&mut self, channel: u16, id: &str) -> usize {
        let c = usize::from(channel);
        if let Some(Some(k)) = self.by_channel.get(c) {
            return *k;
        }
        let k = self
            .states
            .iter()
            .position(|s| s.id == id)
            .unwrap_or_else(|| {
                self.states
                    .push(SensorState::new(id, None, self.clip_fraction));
                self.states.len() - 1
            });
        if self.by_channel.len() <= c {
            self.by_channel.resize(c + 1, None);
        }
        self.by_channel[c] = Some(k);
        k
    }

    /// A `RANGE_CHANGE` event: the ranges of its sensor (a new one if unknown so far), or of
    /// every sensor when it names none.
    fn range_change(&mut self, ev: &SessionEvent) {
        let (a, g) = (ev.accel_range_g, ev.gyro_range_dps);
        for st in &mut self.states {
            if ev.sensor_id.is_empty() || st.id == ev.sensor_id {
                st.set_ranges(a, g);
            }
        }
        if !ev.sensor_id.is_empty() && !self.states.iter().any(|s| s.id == ev.sensor_id) {
            let mut st = SensorState::new(&ev.sensor_id, None, self.clip_fraction);
            st.set_ranges(a, g);
            self.states.push(st);
        }
    }
}

/// Runs the marker pass over the whole (complete part of the) file. `sensors` holds a state
/// per IMU record and gains one per new `/imu/<id>` topic.
pub fn run_marker_pass(
    reader: &mut SessionReader,
    sensors: &mut BTreeMap<String, SensorState>,
    opts: &ReplayOptions,
) -> imurig_schemas::Result<MarkerPass> {
    let mut slots = Sensors {
        states: std::mem::take(sensors).into_values().collect(),
        by_channel: Vec::new(),
        clip_fraction: opts.clip_fraction,
    };
    let pass = marker_pass(reader, &mut slots, opts);
    *sensors = slots
        .states
        .into_iter()
        .map(|s| (s.id.clone(), s))
        .collect();
    pass
}

fn marker_pass(
    reader: &mut SessionReader,
    sensors: &mut Sensors,
    opts: &ReplayOptions,
) -> imurig_schemas::Result<MarkerPass> {
    let mut pass = MarkerPass::default();
    let mut pose: Option<PoseInfo> = None;
    let mut open_static: Option<OpenWindow> = None;
    let mut open_spin: Option<OpenWindow> = None;
    while let Some(msg) = reader.next_message()? {
        let log_ns = msg.log_time_ns as i64;
        pass.log_span_ns = Some(span_with(pass.log_span_ns, log_ns));
        match msg.kind() {
            Some(TopicKind::Imu(id)) => {
                let s = msg.imu_sample()?;
                let k = sensors.slot(msg.channel.id, id);
                let st = &mut sensors.states[k];
                let sample = Sample::new(msg.log_time_ns as i64, s.accel_mps2, s.gyro_radps);
                let device_t = st.clock.time(s.stamp_ns(), sample.t_ns);
                let gap = st.sequence(msg.sequence);
                st.samples += 1;
                st.span_ns = Some(span_with(st.span_ns, log_ns));
                let clipped = st.is_clipped(&sample);
                if clipped {
                    st.clipped += 1;
                }
                MarkerPass::sample(
                    &mut open_static,
                    k,
                    st,
                    &sample,
                    device_t,
                    clipped,
                    gap,
                    opts,
                );
                MarkerPass::sample(&mut open_spin, k, st, &sample, device_t, clipped, gap, opts);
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
                    EventKind::RangeChange => sensors.range_change(&ev),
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
