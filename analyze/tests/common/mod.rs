//! In-test session generator: writes a session with known `S` and `b` per sensor, an
//! eleven-position pose set plus spins at two rates in both directions about three sensor axes,
//! session events (`POSE_REACHED` with encoder angles, `STATIC_`/`SPIN_BEGIN`/`END`), gaussian
//! noise and optional dropped samples. Kinematics are computed here with nalgebra, independently of
//! `imurig_schemas::rig`, following the simulator (`world_from_fork = Rz(z) Rx(x) Ry(y)`,
//! Earth rate `(0, cos(lat), sin(lat)) * 7.292115e-5` with world y north).
#![allow(dead_code)]
// Test support: a failed write is a failed test.
#![allow(clippy::expect_used)]

use std::path::Path;

use imurig_schemas::metadata::names;
use imurig_schemas::{
    EventKind, Header, Imu, ImuRecord, RigRecord, SessionEvent, SessionRecord, SessionWriter,
    SiteRecord, Source,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub const EARTH_RATE: f64 = 7.292_115e-5;

/// One simulated sensor.
#[derive(Debug, Clone)]
pub struct SensorTruth {
    pub id: String,
    pub s_a: Matrix3<f64>,
    pub b_a: Vector3<f64>,
    pub s_g: Matrix3<f64>,
    pub b_g: Vector3<f64>,
    /// Per-sample noise std, m/s^2 and rad/s.
    pub noise_a: f64,
    pub noise_g: f64,
    /// `sensor_from_fixture`.
    pub mounting: Matrix3<f64>,
    pub accel_range_g: u16,
    pub gyro_range_dps: u16,
}

/// Two sensors with different errors, mountings and ranges.
pub fn default_sensors() -> Vec<SensorTruth> {
    vec![
        SensorTruth {
            id: "imu0".into(),
            s_a: Matrix3::new(1.02, 0.01, -0.02, 0.005, 0.98, 0.01, 0.0, 0.015, 1.01),
            b_a: Vector3::new(0.12, -0.08, 0.2),
            s_g: Matrix3::new(1.03, 0.004, -0.01, 0.002, 0.97, 0.008, -0.006, 0.003, 1.01),
            b_g: Vector3::new(0.004, -0.003, 0.002),
            noise_a: 0.02,
            noise_g: 0.002,
            mounting: Matrix3::identity(),
            accel_range_g: 2,
            gyro_range_dps: 250,
        },
        SensorTruth {
            id: "imu1".into(),
            s_a: Matrix3::new(0.99, -0.01, 0.0, 0.02, 1.01, -0.005, 0.01, 0.0, 0.97),
            b_a: Vector3::new(-0.2, 0.05, 0.1),
            s_g: Matrix3::new(0.98, -0.005, 0.0, 0.01, 1.02, 0.0, 0.004, -0.002, 0.99),
            b_g: Vector3::new(-0.002, 0.001, 0.005),
            noise_a: 0.03,
            noise_g: 0.003,
            // Sensor x along fixture y, sensor y along fixture -x.
            mounting: *Rotation3::from_axis_angle(&Vector3::z_axis(), -90f64.to_radians()).matrix(),
            accel_range_g: 4,
            gyro_range_dps: 500,
        },
    ]
}

/// A dropped run of samples.
#[derive(Debug, Clone)]
pub struct Drop {
    pub sensor: String,
    /// Index of the static pose in whose window the samples are dropped.
    pub pose: usize,
    pub count: u64,
}

#[derive(Debug, Clone)]
pub struct SessionSpec {
    pub session_id: String,
    pub run_index: u32,
    pub seed: u64,
    pub sensors: Vec<SensorTruth>,
    pub rate_hz: f64,
    pub gravity: f64,
    pub latitude_deg: f64,
    pub static_s: f64,
    pub spin_s: f64,
    pub with_events: bool,
    pub drop: Option<Drop>,
    /// After the static window of this pose, a `RANGE_CHANGE` for every sensor (accel g, gyro
    /// dps). The data are not rescaled: the test checks the bookkeeping.
    pub range_change: Option<(usize, u16, u16)>,
    /// NaN accelerometer readings (count samples) in one static window of one sensor.
    pub nan: Option<Drop>,
    /// Host receive times in 16 ms bursts (as a serial driver delivers them); header stamps
    /// stay regular.
    pub bursty_log_time: bool,
    /// The stream of this sensor stops at this time, s from the start (its samples are not
    /// written from then on; the session and the other sensors go on).
    pub stream_stop: Option<(String, f64)>,
}

impl SessionSpec {
    pub fn new(session_id: &str, seed: u64) -> Self {
        Self {
            session_id: session_id.into(),
            run_index: 0,
            seed,
            sensors: default_sensors(),
            rate_hz: 100.0,
            gravity: 9.80391,
            latitude_deg: 44.49,
            static_s: 6.0,
            spin_s: 8.0,
            with_events: true,
            drop: None,
            range_change: None,
            nan: None,
            bursty_log_time: false,
            stream_stop: None,
        }
    }
}

/// Eleven poses (name, z, x, y in degrees).
pub const POSES: [(&str, f64, f64, f64); 11] = [
    ("z_up", 0.0, 0.0, 0.0),
    ("x_up", 0.0, 0.0, -90.0),
    ("z_down", 0.0, 0.0, 180.0),
    ("x_down", 0.0, 0.0, 90.0),
    ("y_down", 0.0, -90.0, 0.0),
    ("y_up", 0.0, 90.0, 0.0),
    ("t1", 0.0, 45.0, 0.0),
    ("t2", 0.0, -45.0, 0.0),
    ("t3", 0.0, 0.0, 45.0),
    ("t4", 0.0, 0.0, -45.0),
    ("t5", 0.0, 45.0, 45.0),
];

/// Poses after which the table spins (fixture z, y, x vertical in turn).
pub const SPIN_POSES: [usize; 3] = [0, 5, 3];
/// Spin rates, deg/s (each in both directions).
pub const SPIN_RATES_DPS: [f64; 2] = [100.0, 200.0];

const JOINTS: [&str; 3] = ["z", "x", "y"];

fn world_from_fixture(z: f64, x: f64, y: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), z)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), x)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), y)
}

struct Gen<'a> {
    w: SessionWriter,
    spec: &'a SessionSpec,
    rng: ChaCha8Rng,
    t_ns: i64,
    seq: Vec<u32>,
    /// Remaining samples to drop per sensor.
    dropping: Vec<u64>,
    /// Remaining NaN accelerometer samples per sensor.
    nans: Vec<u64>,
    step: u32,
}

impl Gen<'_> {
    fn period_ns(&self) -> i64 {
        (1e9 / self.spec.rate_hz).round() as i64
    }

    fn earth(&self) -> Vector3<f64> {
        let lat = self.spec.latitude_deg.to_radians();
        Vector3::new(0.0, lat.cos(), lat.sin()) * EARTH_RATE
    }

    /// One sample per sensor at the current time for the given orientation and rate (world).
    fn sample(&mut self, wff: &Rotation3<f64>, omega_world: &Vector3<f64>) {
        let f_world = Vector3::new(0.0, 0.0, self.spec.gravity);
        let w_world = omega_world + self.earth();
        for (k, s) in self.spec.sensors.iter().enumerate() {
            let sfw = s.mounting * wff.inverse().matrix();
            let noise = |rng: &mut ChaCha8Rng, sd: f64| {
                Vector3::from_fn(|_, _| {
                    let z: f64 = StandardNormal.sample(rng);
                    z * sd
                })
            };
            let mut a = s.s_a * (sfw * f_world) + s.b_a + noise(&mut self.rng, s.noise_a);
            if self.nans[k] > 0 {
                self.nans[k] -= 1;
                a[0] = f64::NAN;
            }
            let g = s.s_g * (sfw * w_world) + s.b_g + noise(&mut self.rng, s.noise_g);
            let seq = self.seq[k];
            self.seq[k] = seq.wrapping_add(1);
            if self.dropping[k] > 0 {
                self.dropping[k] -= 1;
                continue;
            }
            if let Some((id, at_s)) = &self.spec.stream_stop
                && *id == s.id
                && self.t_ns as f64 >= at_s * 1e9
            {
                continue;
            }
            let imu = Imu::new(
                Header::new(self.t_ns, s.id.clone()),
                [a[0], a[1], a[2]],
                [g[0], g[1], g[2]],
            );
            let burst = 16_000_000;
            let log = if self.spec.bursty_log_time {
                (self.t_ns / burst + 1) * burst
            } else {
                self.t_ns
            };
            self.w
                .write_imu(&s.id, log as u64, seq, &imu)
                .expect("write imu");
        }
        self.t_ns += self.period_ns();
    }

    fn event(&mut self, kind: EventKind, f: impl FnOnce(&mut SessionEvent)) {
        if !self.spec.with_events {
            return;
        }
        let mut ev = SessionEvent::new(self.t_ns, kind, self.step);
        f(&mut ev);
        self.w
            .write_event(self.t_ns as u64, &ev)
            .expect("write event");
    }

    fn hold(&mut self, wff: &Rotation3<f64>, omega: &Vector3<f64>, secs: f64) {
        let n = (secs * self.spec.rate_hz).round() as usize;
        for _ in 0..n {
            self.sample(wff, omega);
        }
    }

    /// Linear move of the joint angles (rad) over `secs`, with the matching body rate.
    fn mv(&mut self, from: [f64; 3], to: [f64; 3], secs: f64) {
        let n = (secs * self.spec.rate_hz).round() as usize;
        let dt = secs / n as f64;
        for i in 0..n {
            let u = i as f64 / n as f64;
            let a: Vec<f64> = (0..3).map(|k| from[k] + (to[k] - from[k]) * u).collect();
            let r0 = world_from_fixture(a[0], a[1], a[2]);
            let b: Vec<f64> = (0..3)
                .map(|k| from[k] + (to[k] - from[k]) * (u + 1.0 / n as f64))
                .collect();
            let r1 = world_from_fixture(b[0], b[1], b[2]);
            let omega = (r1 * r0.inverse()).scaled_axis() / dt;
            self.sample(&r0, &omega);
        }
    }
}

/// Writes the session; returns the path.
// Long on purpose: one linear script of the session, record after record in file order, so a
// test reads it as the session it writes.
#[allow(clippy::too_many_lines)]
pub fn write_session(spec: &SessionSpec, path: &Path) -> std::path::PathBuf {
    let rec = SessionRecord {
        session_id: spec.session_id.clone(),
        start_time: "2026-01-01T00:00:00Z".into(),
        start_time_ns: 1_767_225_600_000_000_000,
        software: "imurig-analyze-tests".into(),
        software_version: "0".into(),
        plan: "eleven+spins".into(),
        run_index: spec.run_index,
        source: Source::Sim,
    };
    let mut w = SessionWriter::create(path, &rec).expect("create");
    let site = SiteRecord {
        gravity_mps2: spec.gravity,
        latitude_deg: spec.latitude_deg,
    };
    w.write_metadata(names::SITE, &site.to_map()).expect("site");
    let rig = RigRecord {
        name: "test-rig".into(),
        joints: JOINTS.iter().map(|s| (*s).to_owned()).collect(),
        config_toml: String::new(),
    };
    w.write_metadata(names::RIG, &rig.to_map()).expect("rig");
    for s in &spec.sensors {
        let m = s.mounting;
        let imu = ImuRecord {
            model: "test".into(),
            serial: s.id.clone(),
            accel_range_g: s.accel_range_g,
            gyro_range_dps: s.gyro_range_dps,
            accel_ranges_g: vec![s.accel_range_g],
            gyro_ranges_dps: vec![s.gyro_range_dps],
            adc_bits: 16,
            sample_rate_hz: spec.rate_hz,
            accel_lsb_per_g: 16384.0,
            gyro_lsb_per_dps: 131.0,
            mounting: [
                m[(0, 0)],
                m[(0, 1)],
                m[(0, 2)],
                m[(1, 0)],
                m[(1, 1)],
                m[(1, 2)],
                m[(2, 0)],
                m[(2, 1)],
                m[(2, 2)],
            ],
        };
        w.write_metadata(&names::imu(&s.id), &imu.to_map())
            .expect("imu record");
    }
    let mut g = Gen {
        w,
        spec,
        rng: ChaCha8Rng::seed_from_u64(spec.seed),
        t_ns: 1_000_000_000,
        seq: vec![0; spec.sensors.len()],
        dropping: vec![0; spec.sensors.len()],
        nans: vec![0; spec.sensors.len()],
        step: 0,
    };
    g.event(EventKind::SessionBegin, |_| {});
    let zero = Vector3::zeros();
    let mut here = [0.0; 3];
    for (p, &(name, z, x, y)) in POSES.iter().enumerate() {
        let target = [z.to_radians(), x.to_radians(), y.to_radians()];
        g.step += 1;
        g.mv(here, target, 1.5);
        here = target;
        let wff = world_from_fixture(target[0], target[1], target[2]);
        g.event(EventKind::PoseReached, |e| {
            e.pose_name = name.into();
            e.joint_names = JOINTS.iter().map(|s| (*s).to_owned()).collect();
            e.target_angles_rad = target.to_vec();
            e.encoder_angles_rad = target.to_vec();
            let incl = |a: f64| if a.abs() < 1.2 { a } else { f64::NAN };
            e.inclinometer_angles_rad = vec![incl(target[1]), incl(target[2])];
        });
        g.event(EventKind::StaticBegin, |e| e.pose_name = name.into());
        let half = spec.static_s / 2.0;
        g.hold(&wff, &zero, half);
        if let Some(d) = &spec.drop
            && d.pose == p
            && let Some(k) = spec.sensors.iter().position(|s| s.id == d.sensor)
        {
            g.dropping[k] = d.count;
        }
        if let Some(d) = &spec.nan
            && d.pose == p
            && let Some(k) = spec.sensors.iter().position(|s| s.id == d.sensor)
        {
            g.nans[k] = d.count;
        }
        g.hold(&wff, &zero, spec.static_s - half);
        g.event(EventKind::StaticEnd, |e| e.pose_name = name.into());
        if let Some((at, a, gy)) = spec.range_change
            && at == p
        {
            g.event(EventKind::RangeChange, |e| {
                e.accel_range_g = a;
                e.gyro_range_dps = gy;
            });
        }
        if SPIN_POSES.contains(&p) {
            for &rate in &SPIN_RATES_DPS {
                for dir in [1.0, -1.0] {
                    let r = dir * rate.to_radians();
                    g.step += 1;
                    g.event(EventKind::SpinBegin, |e| {
                        e.pose_name = name.into();
                        e.spin_rate_radps = r;
                    });
                    // 1 s linear ramp, then steady, then stop (the fixture orientation about
                    // world z does not change the gravity reference; Z angle kept at 0 here).
                    let n = spec.rate_hz as usize;
                    for i in 0..n {
                        let w = r * i as f64 / n as f64;
                        g.sample(&wff, &Vector3::new(0.0, 0.0, w));
                    }
                    g.hold(&wff, &Vector3::new(0.0, 0.0, r), spec.spin_s);
                    g.event(EventKind::SpinEnd, |e| {
                        e.pose_name = name.into();
                        e.spin_rate_radps = r;
                    });
                    for i in 0..n {
                        let w = r * (1.0 - i as f64 / n as f64);
                        g.sample(&wff, &Vector3::new(0.0, 0.0, w));
                    }
                    g.hold(&wff, &zero, 0.5);
                }
            }
        }
    }
    g.event(EventKind::SessionEnd, |_| {});
    g.w.finish().expect("finish");
    path.to_owned()
}

/// A process's output as text (lossy UTF-8).
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `dir/<id>.mcap`: a generated session of [`SessionSpec::new`]`(id, seed)`.
pub fn session(dir: &Path, id: &str, seed: u64) -> std::path::PathBuf {
    write_session(&SessionSpec::new(id, seed), &dir.join(format!("{id}.mcap")))
}

/// A path as a command-line argument.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}
