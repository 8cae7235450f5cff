//! The session timeline collector: one cheap streaming pass over a session file that keeps
//! about [`TARGET_POINTS`] points per session for the timeline plot ([`TimelineSeries`]):
//! gimbal joint angles from `/rig/joints`, inclinometer angles from
//! `/rig/inclinometer/<name>`, every IMU's accelerometer norm (g) and gyroscope norm (deg/s)
//! (one of them also as the series' main sensor), and the event windows (`STATIC_BEGIN..END`, `SPIN_BEGIN..END`, untrimmed) to shade.
//!
//! **Decimation.** Time is cut into bins of equal width from the first message of the file.
//! The width starts at 10 ms; whenever the bins exceed four times the target, neighbouring
//! bins are merged in pairs and the width doubles, so memory stays bounded (a few thousand
//! bins per series) whatever the session length. At the end, groups of bins are merged once
//! more so that at most [`TARGET_POINTS`] remain. Norms are bin means; angles are the last
//! reading of the bin (sample and hold), which stays right across a wrap. A bin without a
//! reading is NaN (the inclinometer beyond its range, a gap in a stream).
//!
//! **The spinning axis.** The `z` joint (the rate table) turns through thousands of degrees in
//! a spin; it is shown modulo 360 (in [-180, 180)) and left out while it turns faster than
//! [`FAST_JOINT_DPS`], so the panel shows where Z stands between spins; the spins themselves
//! appear in the gyroscope panel and as orange windows.
//!
//! The main sensor is the one asked for, else the first sensor id in sort order with a topic.

use std::path::Path;

use imurig_schemas::topics::TopicKind;
use imurig_schemas::{EventKind, InclinometerReading, JointState, SessionEvent};

use crate::error::{Error, Result};
use crate::input::{NamedSeries, TimelineSeries, TimelineWindow};
use imurig_core::segment::WindowKind;

/// Points kept per session (at most): about one per pixel of the plot's 1100 px width, so the
/// inline SVG of a session with several IMUs stays small.
pub const TARGET_POINTS: usize = 1000;

/// The `z` joint turning faster than this (deg/s) is left out of its angle series (spins and
/// their ramps): the panel shows where Z stands.
pub const FAST_JOINT_DPS: f64 = 5.0;

use imurig_schemas::units::STANDARD_GRAVITY_MPS2;

/// Initial bin width, ns.
const INITIAL_BIN_NS: u64 = 10_000_000;

#[derive(Debug, Clone, Copy, Default)]
struct Cell {
    sum: f64,
    n: u32,
    last: f64,
}

impl Cell {
    fn push(&mut self, v: f64) {
        self.sum += v;
        self.n += 1;
        self.last = v;
    }

    fn merge(a: Cell, b: Cell) -> Cell {
        Cell {
            sum: a.sum + b.sum,
            n: a.n + b.n,
            last: if b.n > 0 { b.last } else { a.last },
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reduce {
    Mean,
    Last,
}

#[derive(Debug, Clone)]
struct Series {
    name: String,
    reduce: Reduce,
    cells: Vec<Cell>,
}

impl Series {
    fn new(name: String, reduce: Reduce) -> Self {
        Self {
            name,
            reduce,
            cells: Vec::new(),
        }
    }

    fn push(&mut self, bin: usize, v: f64) {
        if !v.is_finite() {
            return;
        }
        if self.cells.len() <= bin {
            self.cells.resize(bin + 1, Cell::default());
        }
        self.cells[bin].push(v);
    }

    /// Merges groups of `factor` neighbouring bins.
    fn merge_by(&mut self, factor: usize) {
        self.cells = self
            .cells
            .chunks(factor)
            .map(|c| c.iter().copied().fold(Cell::default(), Cell::merge))
            .collect();
    }

    fn values(&self, bins: usize) -> Vec<f64> {
        (0..bins)
            .map(|k| match self.cells.get(k) {
                Some(c) if c.n > 0 => match self.reduce {
                    Reduce::Mean => c.sum / f64::from(c.n),
                    Reduce::Last => c.last,
                },
                _ => f64::NAN,
            })
            .collect()
    }
}

/// The decimating collector; feed it messages in file order.
#[derive(Debug, Clone)]
pub struct TimelineCollector {
    sensor_id: String,
    target: usize,
    t0_ns: Option<i64>,
    bin_ns: u64,
    joints: Vec<Series>,
    incl: Vec<Series>,
    accel: Series,
    gyro: Series,
    accel_all: Vec<Series>,
    gyro_all: Vec<Series>,
    windows: Vec<TimelineWindow>,
    open: [Option<(f64, String)>; 2],
}

fn wrap_deg(a: f64) -> f64 {
    (a + 180.0).rem_euclid(360.0) - 180.0
}

impl TimelineCollector {
    /// A collector for the norms of `sensor_id`, keeping at most `target` points (at least 2).
    pub fn new(sensor_id: &str, target: usize) -> Self {
        Self {
            sensor_id: sensor_id.to_owned(),
            target: target.max(2),
            t0_ns: None,
            bin_ns: INITIAL_BIN_NS,
            joints: Vec::new(),
            incl: Vec::new(),
            accel: Series::new("|accel|".into(), Reduce::Mean),
            gyro: Series::new("|gyro|".into(), Reduce::Mean),
            accel_all: Vec::new(),
            gyro_all: Vec::new(),
            windows: Vec::new(),
            open: [None, None],
        }
    }

    fn rel_ns(&mut self, t_ns: i64) -> i64 {
        let t0 = *self.t0_ns.get_or_insert(t_ns);
        (t_ns - t0).max(0)
    }

    fn bin(&mut self, t_ns: i64) -> usize {
        let rel = self.rel_ns(t_ns) as u64;
        let mut k = (rel / self.bin_ns) as usize;
        while k >= 4 * self.target {
            self.all_series().for_each(|s| s.merge_by(2));
            self.bin_ns *= 2;
            k = (rel / self.bin_ns) as usize;
        }
        k
    }

    fn all_series(&mut self) -> impl Iterator<Item = &mut Series> {
        self.joints
            .iter_mut()
            .chain(self.incl.iter_mut())
            .chain(self.accel_all.iter_mut())
            .chain(self.gyro_all.iter_mut())
            .chain([&mut self.accel, &mut self.gyro])
    }

    fn series<'a>(list: &'a mut Vec<Series>, name: &str) -> &'a mut Series {
        Self::series_by(list, name, Reduce::Last)
    }

    fn series_by<'a>(list: &'a mut Vec<Series>, name: &str, reduce: Reduce) -> &'a mut Series {
        let i = if let Some(i) = list.iter().position(|s| s.name == name) {
            i
        } else {
            list.push(Series::new(name.to_owned(), reduce));
            list.len() - 1
        };
        &mut list[i]
    }

    /// Any message: starts the clock at the file's first message.
    pub fn touch(&mut self, log_time_ns: u64) {
        self.rel_ns(log_time_ns as i64);
    }

    /// One IMU sample of the main sensor, SI.
    pub fn imu(&mut self, log_time_ns: u64, accel_mps2: [f64; 3], gyro_radps: [f64; 3]) {
        let id = self.sensor_id.clone();
        self.imu_of(log_time_ns, &id, accel_mps2, gyro_radps);
    }

    /// One IMU sample of sensor `sensor_id` (any IMU of the session), SI.
    pub fn imu_of(
        &mut self,
        log_time_ns: u64,
        sensor_id: &str,
        accel_mps2: [f64; 3],
        gyro_radps: [f64; 3],
    ) {
        let k = self.bin(log_time_ns as i64);
        let norm = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (a, w) = (
            norm(accel_mps2) / STANDARD_GRAVITY_MPS2,
            norm(gyro_radps).to_degrees(),
        );
        Self::series_by(&mut self.accel_all, sensor_id, Reduce::Mean).push(k, a);
        Self::series_by(&mut self.gyro_all, sensor_id, Reduce::Mean).push(k, w);
        if sensor_id == self.sensor_id {
            self.accel.push(k, a);
            self.gyro.push(k, w);
        }
    }

    /// One `/rig/joints` message.
    pub fn joints(&mut self, log_time_ns: u64, msg: &JointState) {
        let k = self.bin(log_time_ns as i64);
        for (i, name) in msg.name.iter().enumerate() {
            let Some(&pos) = msg.position.get(i) else {
                continue;
            };
            let deg = pos.to_degrees();
            if name == "z" {
                let rate = msg.velocity.get(i).map_or(0.0, |v| v.to_degrees());
                let s = Self::series(&mut self.joints, "z (mod 360)");
                if rate.abs() <= FAST_JOINT_DPS {
                    s.push(k, wrap_deg(deg));
                }
            } else {
                Self::series(&mut self.joints, name).push(k, deg);
            }
        }
    }

    /// One inclinometer reading of inclinometer `name`.
    pub fn inclinometer(&mut self, log_time_ns: u64, name: &str, r: &InclinometerReading) {
        let k = self.bin(log_time_ns as i64);
        let x = Self::series(&mut self.incl, &format!("{name} x"));
        if r.x_valid {
            x.push(k, r.angle_x_rad.to_degrees());
        }
        let y = Self::series(&mut self.incl, &format!("{name} y"));
        if r.y_valid {
            y.push(k, r.angle_y_rad.to_degrees());
        }
    }

    /// One session event (window markers; the rest is ignored).
    pub fn event(&mut self, ev: &SessionEvent) {
        let t_s = self.rel_ns(ev.stamp.as_ns()) as f64 * 1e-9;
        let (slot, kind, begin) = match ev.kind {
            EventKind::StaticBegin => (0, WindowKind::Static, true),
            EventKind::StaticEnd => (0, WindowKind::Static, false),
            EventKind::SpinBegin => (1, WindowKind::Spin, true),
            EventKind::SpinEnd => (1, WindowKind::Spin, false),
            _ => return,
        };
        if begin {
            self.open[slot] = Some((t_s, ev.pose_name.clone()));
        } else if let Some((start_s, label)) = self.open[slot].take() {
            self.windows.push(TimelineWindow {
                start_s,
                end_s: t_s.max(start_s),
                kind,
                label,
            });
        }
    }

    /// The decimated series of session `session`.
    pub fn finish(mut self, session: &str) -> TimelineSeries {
        let n = self.all_series().map(|s| s.cells.len()).max().unwrap_or(0);
        let factor = n.div_ceil(self.target).max(1);
        if factor > 1 {
            self.all_series().for_each(|s| s.merge_by(factor));
            self.bin_ns *= factor as u64;
        }
        let bins = n.div_ceil(factor);
        let w = self.bin_ns as f64 * 1e-9;
        let named = |list: &[Series]| {
            list.iter()
                .map(|s| NamedSeries {
                    name: s.name.clone(),
                    values: s.values(bins),
                })
                .collect()
        };
        TimelineSeries {
            session: session.to_owned(),
            sensor_id: self.sensor_id.clone(),
            t_s: (0..bins).map(|k| (k as f64 + 0.5) * w).collect(),
            joints_deg: named(&self.joints),
            inclinometer_deg: named(&self.incl),
            accel_norm_g: self.accel.values(bins),
            gyro_norm_dps: self.gyro.values(bins),
            accel_norms_g: named(&self.accel_all),
            gyro_norms_dps: named(&self.gyro_all),
            windows: self.windows,
        }
    }
}

/// Reads the timeline of one session file: the norms of every IMU, `sensor` (else the first
/// IMU in id order) as the main one, at most `target` points. `None` when the file has no IMU topic.
pub fn collect_timeline(
    path: &Path,
    sensor: Option<&str>,
    target: usize,
) -> Result<Option<TimelineSeries>> {
    let mut reader = imurig_pipeline::replay::open_session(path)?;
    let session = reader.session().map_err(Error::from)?.session_id;
    let mut ids: Vec<String> = reader
        .channels()
        .values()
        .filter_map(|c| match c.kind() {
            Some(TopicKind::Imu(id)) => Some(id.to_owned()),
            _ => None,
        })
        .collect();
    ids.sort();
    let chosen = match sensor {
        Some(s) => ids.iter().find(|i| *i == s).cloned(),
        None => ids.first().cloned(),
    };
    let Some(sensor_id) = chosen else {
        return Ok(None);
    };
    let mut c = TimelineCollector::new(&sensor_id, target);
    let run = (|| -> imurig_schemas::Result<()> {
        while let Some(m) = reader.next_message()? {
            c.touch(m.log_time_ns);
            match m.kind() {
                Some(TopicKind::Imu(id)) => {
                    let s = m.imu_sample()?;
                    c.imu_of(m.log_time_ns, id, s.accel_mps2, s.gyro_radps);
                }
                Some(TopicKind::RigJoints) => c.joints(m.log_time_ns, &m.decode()?),
                Some(TopicKind::Inclinometer(name)) => {
                    let name = name.to_owned();
                    c.inclinometer(m.log_time_ns, &name, &m.decode()?);
                }
                Some(TopicKind::SessionEvents) => c.event(&m.decode()?),
                _ => {}
            }
        }
        Ok(())
    })();
    run.map_err(Error::from)?;
    Ok(Some(c.finish(&session)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use imurig_schemas::Header;

    fn joints(t_s: f64, x_deg: f64, z_deg: f64, z_rate_dps: f64) -> JointState {
        JointState {
            header: Header::new((t_s * 1e9) as i64, "rig"),
            name: vec!["z".into(), "x".into(), "y".into()],
            position: vec![z_deg.to_radians(), x_deg.to_radians(), 0.0],
            velocity: vec![z_rate_dps.to_radians(), 0.0, 0.0],
            effort: Vec::new(),
        }
    }

    #[test]
    fn a_long_session_is_decimated_to_the_target_with_means_and_holds() {
        let mut c = TimelineCollector::new("imu0", 500);
        // 600 s at 100 Hz: accel norm 1 g then 2 g; joints at 50 Hz; x steps at 300 s.
        for k in 0..60_000u64 {
            let t = k * 10_000_000;
            let a = if k < 30_000 {
                STANDARD_GRAVITY_MPS2
            } else {
                2.0 * STANDARD_GRAVITY_MPS2
            };
            c.imu(t, [0.0, 0.0, a], [0.0, 0.0, 0.1]);
            // A second IMU at half the acceleration: its norms are kept too.
            c.imu_of(t, "imu1", [0.0, 0.0, a / 2.0], [0.0, 0.0, 0.0]);
            if k % 2 == 0 {
                let ts = t as f64 * 1e-9;
                let x = if ts < 300.0 { 0.0 } else { 90.0 };
                // z spins at 200 deg/s from 400 s on: left out there.
                let (z, rate) = if ts < 400.0 {
                    (190.0, 0.0)
                } else {
                    (200.0 * ts, 200.0)
                };
                c.joints(t, &joints(ts, x, z, rate));
            }
        }
        let ev = |kind, t_s: f64| {
            let mut e = SessionEvent::new((t_s * 1e9) as i64, kind, 0);
            e.pose_name = "Z+".into();
            e
        };
        c.event(&ev(EventKind::StaticBegin, 10.0));
        c.event(&ev(EventKind::StaticEnd, 20.0));
        let s = c.finish("s1");
        assert!(s.t_s.len() <= 500 && s.t_s.len() >= 250, "{}", s.t_s.len());
        assert_eq!(s.accel_norm_g.len(), s.t_s.len());
        assert!((s.accel_norm_g[0] - 1.0).abs() < 1e-12);
        assert!((s.accel_norm_g[s.t_s.len() - 1] - 2.0).abs() < 1e-12);
        let names: Vec<&str> = s.accel_norms_g.iter().map(|n| n.name.as_str()).collect();
        assert_eq!(names, ["imu0", "imu1"]);
        assert_eq!(s.accel_norms_g[0].values, s.accel_norm_g);
        assert!((s.accel_norms_g[1].values[0] - 0.5).abs() < 1e-12);
        assert_eq!(s.gyro_norms_dps.len(), 2);
        let x = &s.joints_deg.iter().find(|n| n.name == "x").unwrap().values;
        let i300 = s.t_s.iter().position(|&t| t > 301.0).unwrap();
        assert!(x[0].abs() < 1e-9 && (x[i300] - 90.0).abs() < 1e-9);
        let z = &s
            .joints_deg
            .iter()
            .find(|n| n.name == "z (mod 360)")
            .unwrap()
            .values;
        // 190 deg wraps to -170; spinning bins are NaN.
        assert!((z[0] + 170.0).abs() < 1e-9, "{}", z[0]);
        assert!(z[s.t_s.len() - 1].is_nan());
        assert_eq!(s.windows.len(), 1);
        assert!((s.windows[0].start_s - 10.0).abs() < 1e-9);
        assert!((s.windows[0].end_s - 20.0).abs() < 1e-9);
        // Time stamps are increasing bin centres covering the session.
        assert!(s.t_s.windows(2).all(|w| w[1] > w[0]));
        assert!(*s.t_s.last().unwrap() > 590.0);
    }
}
