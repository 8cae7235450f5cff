//! The streaming pass of the noise analysis over one session: static windows (or the whole
//! recording when the session has no static markers) into Allan accumulators per sensor,
//! instrument and axis. Only the open windows and the longest closed window per sensor are
//! held.

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::Path;

use imurig_core::noise::allan::{AllanAccumulator, AllanPoint};
use imurig_schemas::topics::TopicKind;
use imurig_schemas::{EventKind, SessionEvent};

use super::NoiseOptions;
use crate::error::{Error, Result};

/// The Allan curves of one sensor over one window.
#[derive(Debug, Clone)]
pub struct WindowCurves {
    /// Sensor id.
    pub sensor: String,
    /// Window label (pose name, or `whole recording`).
    pub label: String,
    /// Accelerometer range, g (0 = unknown).
    pub accel_range_g: u16,
    /// Gyroscope range, deg/s (0 = unknown).
    pub gyro_range_dps: u16,
    /// Samples used.
    pub n_samples: u64,
    /// Mean rate, Hz.
    pub rate_hz: f64,
    /// Span, s.
    pub duration_s: f64,
    /// Accelerometer curves x, y, z (`None`: the session does not provide it).
    pub accel: Option<[Vec<AllanPoint>; 3]>,
    /// Gyroscope curves.
    pub gyro: Option<[Vec<AllanPoint>; 3]>,
}

/// What one pass found.
#[derive(Debug, Default)]
pub struct Pass {
    /// The longest usable window per sensor.
    pub windows: Vec<WindowCurves>,
    /// What was left out and why.
    pub notes: Vec<String>,
}

/// One instrument's accumulators and its count of non-finite samples.
#[derive(Debug, Clone)]
struct Instrument {
    axes: [AllanAccumulator; 3],
    non_finite: u64,
}

impl Instrument {
    fn new(m: usize) -> Self {
        Self {
            axes: std::array::from_fn(|_| AllanAccumulator::new(m)),
            non_finite: 0,
        }
    }

    fn push(&mut self, v: [f64; 3]) {
        if v.iter().all(|x| x.is_finite()) {
            for (a, x) in self.axes.iter_mut().zip(v) {
                // finite by the check above: push cannot fail
                let _ = a.push(x);
            }
        } else {
            self.non_finite += 1;
        }
    }
}

/// One sensor's accumulation over one window.
#[derive(Debug, Clone)]
struct Acc {
    label: String,
    ranges: (u16, u16),
    start_ns: i64,
    span: Option<(i64, i64)>,
    n: u64,
    accel: Instrument,
    gyro: Instrument,
    range_changed: bool,
}

impl Acc {
    fn new(label: &str, ranges: (u16, u16), start_ns: i64, m: usize) -> Self {
        Self {
            label: label.to_owned(),
            ranges,
            start_ns,
            span: None,
            n: 0,
            accel: Instrument::new(m),
            gyro: Instrument::new(m),
            range_changed: false,
        }
    }

    fn push(&mut self, t_ns: i64, accel: [f64; 3], gyro: [f64; 3]) {
        if t_ns < self.start_ns {
            return;
        }
        self.span = Some(
            self.span
                .map_or((t_ns, t_ns), |(a, b)| (a.min(t_ns), b.max(t_ns))),
        );
        self.n += 1;
        self.accel.push(accel);
        self.gyro.push(gyro);
    }

    /// The curves, or why this window cannot be used (`Err(note)`), or a hard error for
    /// partly non-finite data.
    fn finish(
        self,
        sensor: &str,
        path: &Path,
        min_samples: u64,
    ) -> Result<std::result::Result<WindowCurves, String>> {
        let what = format!("{sensor} window '{}'", self.label);
        if self.range_changed {
            return Ok(Err(format!(
                "{what}: the range changed inside it; left out"
            )));
        }
        let (a, b) = self.span.unwrap_or((0, 0));
        let duration_s = (b - a) as f64 * 1e-9;
        if self.n < min_samples || duration_s <= 0.0 {
            return Ok(Err(format!(
                "{what}: too short for an Allan analysis ({} samples over {duration_s:.1} s, expected at least {min_samples}); left out",
                self.n
            )));
        }
        let rate_hz = (self.n - 1) as f64 / duration_s;
        let curves = |ins: Instrument, name: &str| -> Result<Option<[Vec<AllanPoint>; 3]>> {
            if ins.non_finite == self.n {
                return Ok(None);
            }
            if ins.non_finite > 0 {
                return Err(Error::BadSession {
                    path: path.display().to_string(),
                    message: format!(
                        "{what}: {} of {} {name} samples are not finite (NaN or infinite); the Allan analysis needs an unbroken record",
                        ins.non_finite, self.n
                    ),
                });
            }
            Ok(Some(ins.axes.map(|a| a.curve(1.0 / rate_hz))))
        };
        let accel = curves(self.accel, "accelerometer")?;
        let gyro = curves(self.gyro, "gyroscope")?;
        Ok(Ok(WindowCurves {
            sensor: sensor.to_owned(),
            label: self.label,
            accel_range_g: self.ranges.0,
            gyro_range_dps: self.ranges.1,
            n_samples: self.n,
            rate_hz,
            duration_s,
            accel,
            gyro,
        }))
    }
}

fn spinner(opts: &NoiseOptions, path: &Path) -> Option<indicatif::ProgressBar> {
    if !opts.progress || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{spinner} {msg} {pos} messages ({elapsed})")
    {
        bar.set_style(style);
    }
    bar.set_message(format!("noise: reading {}", path.display()));
    Some(bar)
}

/// Keeps `w` for its sensor when it is longer than the one held.
fn keep_longest(best: &mut BTreeMap<String, WindowCurves>, w: WindowCurves) {
    match best.get(&w.sensor) {
        Some(old) if old.n_samples >= w.n_samples => {}
        _ => {
            best.insert(w.sensor.clone(), w);
        }
    }
}

/// Applies a `RANGE_CHANGE` event; an accumulation under way for a sensor whose range
/// changes is spoiled.
fn range_change(
    ev: &SessionEvent,
    ranges: &mut BTreeMap<String, (u16, u16)>,
    open: Option<&mut BTreeMap<String, Acc>>,
    whole: Option<&mut BTreeMap<String, Acc>>,
) {
    let new = (ev.accel_range_g, ev.gyro_range_dps);
    let mut changed = Vec::new();
    for (id, r) in ranges.iter_mut() {
        if (ev.sensor_id.is_empty() || *id == ev.sensor_id) && *r != new {
            *r = new;
            changed.push(id.clone());
        }
    }
    for accs in [open, whole].into_iter().flatten() {
        for id in &changed {
            if let Some(a) = accs.get_mut(id) {
                a.range_changed = true;
            }
        }
    }
}

/// One streaming pass over `path`.
// long: one message loop dispatches samples and the four event kinds the analysis needs
pub fn run(path: &Path, opts: &NoiseOptions) -> Result<Pass> {
    let mut reader = crate::replay::source::open_input(path, &opts.imu_topics)?;
    let mut ranges: BTreeMap<String, (u16, u16)> = reader
        .imu_records()?
        .into_iter()
        .map(|(id, r)| (id, (r.accel_range_g, r.gyro_range_dps)))
        .collect();
    let settle_ns = (opts.settle_s.max(0.0) * 1e9) as i64;
    let m = opts.exact_max_m;
    let mut pass = Pass::default();
    let mut best: BTreeMap<String, WindowCurves> = BTreeMap::new();
    // the whole recording, while no static marker has been seen
    let mut whole: Option<BTreeMap<String, Acc>> = Some(BTreeMap::new());
    let mut open: Option<(String, i64, BTreeMap<String, Acc>)> = None;
    let bar = spinner(opts, path);
    let mut count = 0u64;
    while let Some(msg) = reader.next_message()? {
        count += 1;
        if let Some(b) = &bar
            && count.is_multiple_of(1 << 16)
        {
            b.set_position(count);
        }
        let t = msg.log_time_ns as i64;
        // the reader's kind: original sensor names of format 2.0 topics, foreign IMU topics
        match msg.kind() {
            Some(TopicKind::Imu(id)) => {
                let s = msg.imu_sample()?;
                let r = *ranges.entry(id.to_owned()).or_insert((0, 0));
                if let Some(w) = &mut whole {
                    w.entry(id.to_owned())
                        .or_insert_with(|| Acc::new("whole recording", r, i64::MIN, m))
                        .push(t, s.accel_mps2, s.gyro_radps);
                }
                if let Some((label, start, accs)) = &mut open {
                    accs.entry(id.to_owned())
                        .or_insert_with(|| Acc::new(label, r, *start, m))
                        .push(t, s.accel_mps2, s.gyro_radps);
                }
            }
            Some(TopicKind::SessionEvents) => {
                let ev: SessionEvent = msg.decode()?;
                match ev.kind {
                    EventKind::StaticBegin => {
                        whole = None;
                        let label = if ev.pose_name.is_empty() {
                            format!("step{}", ev.step_index)
                        } else {
                            ev.pose_name.clone()
                        };
                        if open.is_some() {
                            pass.notes.push(format!(
                                "static window before '{label}' has no end marker; left out"
                            ));
                        }
                        open = Some((label, ev.stamp.as_ns() + settle_ns, BTreeMap::new()));
                    }
                    EventKind::StaticEnd => {
                        for (id, acc) in open.take().map(|o| o.2).unwrap_or_default() {
                            match acc.finish(&id, path, opts.min_samples)? {
                                Ok(w) => keep_longest(&mut best, w),
                                Err(note) => pass.notes.push(note),
                            }
                        }
                    }
                    EventKind::RangeChange => {
                        range_change(
                            &ev,
                            &mut ranges,
                            open.as_mut().map(|o| &mut o.2),
                            whole.as_mut(),
                        );
                    }
                    _ => {}
                }
            }
            _ => {}
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some((label, _, _)) = open {
        pass.notes.push(format!(
            "static window '{label}' never ended (file ends); left out"
        ));
    }
    for (id, acc) in whole.unwrap_or_default() {
        match acc.finish(&id, path, opts.min_samples)? {
            Ok(w) => keep_longest(&mut best, w),
            Err(note) => pass.notes.push(note),
        }
    }
    if let Some(t) = reader.truncated() {
        pass.notes.push(format!(
            "{}: truncated at byte {} ({}); analysed up to the cut",
            path.display(),
            t.offset,
            t.reason
        ));
    }
    pass.windows = best.into_values().collect();
    Ok(pass)
}
