//! The simulated rig: physics on a fixed grid of the virtual clock, the devices on their
//! lines, fault injection, and ground truth. [`SimRig`] is the single-threaded core;
//! [`SimHandle`] shares it between [`SimPort`]s (one per device line).

use std::sync::{Arc, Mutex, MutexGuard};

use nalgebra::{Rotation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::clock::{ClockMode, SimClock, ns_from_s};
use super::device::{Device, TimedBytes};
use super::faulhaber::{FaulhaberLine, SimDrive};
use super::gimbal::{GimbalChain, JointState};
use super::imu_device::{CsvWriter, SimImu};
use super::imu_model::ImuModel;
use super::inclinometer::SimInclinometer;
use super::rig_config::{AxisConfig, SimRigConfig};
use super::truth::{AxisTruth, GroundTruth, RigTruth, SiteTruth};
use crate::{Error, Result};

/// Line index of the X/Y drive line.
pub const LINE_XY: usize = 0;
/// Line index of the Z drive line.
pub const LINE_Z: usize = 1;
/// Line index of the fork inclinometer.
pub const LINE_INCL_FORK: usize = 2;
/// Line index of the base inclinometer.
pub const LINE_INCL_BASE: usize = 3;
/// Index of the first IMU line (IMU i is on line `LINE_IMU0 + i`).
pub const LINE_IMU0: usize = 4;

/// A pose of the rig for the pure-physics helpers.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Pose {
    /// Output angle of X, degrees.
    pub x_deg: f64,
    /// Output angle of Y, degrees.
    pub y_deg: f64,
    /// Output angle of Z, degrees.
    pub z_deg: f64,
    /// Z rate, deg/s (0 = static).
    pub z_rate_dps: f64,
}

/// Noiseless expected reading of one IMU at a pose, with the noise the model predicts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpectedRaw {
    /// True specific force in the sensor frame, m/s^2.
    pub accel_ref_mps2: [f64; 3],
    /// True angular rate in the sensor frame, rad/s.
    pub gyro_ref_radps: [f64; 3],
    /// Expected mean raw accelerometer (`S * ref + b`), m/s^2 by the nominal conversion.
    pub accel_mps2: [f64; 3],
    /// Expected mean raw gyroscope, rad/s.
    pub gyro_radps: [f64; 3],
    /// Per-sample white-noise sigma, accelerometer, m/s^2.
    pub accel_sigma_mps2: f64,
    /// Per-sample white-noise sigma, gyroscope, rad/s.
    pub gyro_sigma_radps: f64,
    /// One accelerometer count, m/s^2.
    pub accel_lsb_mps2: f64,
    /// One gyroscope count, rad/s.
    pub gyro_lsb_radps: f64,
}

#[derive(Debug)]
struct Line {
    name: String,
    host_rx: TimedBytes,
    rng: ChaCha8Rng,
    byte_faults: bool,
    disconnect: Option<(u64, bool)>,
    silent: bool,
    eof: bool,
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// An independent RNG stream for component `tag` of the rig built from `seed`.
fn sub_rng(seed: u64, tag: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(splitmix(seed ^ splitmix(tag)))
}

/// The simulated rig.
#[derive(Debug)]
pub struct SimRig {
    cfg: SimRigConfig,
    seed: u64,
    clock: SimClock,
    chain: GimbalChain,
    step_ns: u64,
    phys_ns: u64,
    joints: JointState,
    xy: FaulhaberLine,
    z: FaulhaberLine,
    incl: [SimInclinometer; 2],
    imus: Vec<SimImu>,
    lines: Vec<Line>,
    truth: GroundTruth,
    stall_ns: [Option<u64>; 3],
    imu_fault_ns: Vec<(Option<u64>, Option<u64>)>,
    scratch: Vec<u8>,
}

/// The magnetometer (truth stream tag 400 + i, noise 500 + i) and thermal coefficients
/// (truth stream 600 + i) of IMU `i`, from streams of their own so that the accelerometer
/// and gyroscope of a seed are the same with or without them.
fn with_environment(
    model: ImuModel,
    cfg: &SimRigConfig,
    imu: &super::rig_config::SimImuConfig,
    truth_seed: u64,
    seed: u64,
    i: u64,
) -> ImuModel {
    let mag = super::magnetometer::MagModel::new(
        &imu.mag,
        &mut sub_rng(truth_seed, 400 + i),
        sub_rng(seed, 500 + i),
    );
    let thermal = super::thermal::draw_thermal(
        &imu.thermal,
        model.power_on_c(),
        &mut sub_rng(truth_seed, 600 + i),
    );
    model.with_environment(mag, thermal, cfg.temperature.clone())
}

fn axis_truth(a: &AxisConfig, dir: [f64; 3]) -> AxisTruth {
    AxisTruth {
        node: a.node,
        true_counts_per_deg: a.counts_per_deg(),
        gear_counts_per_deg: a.counts_per_motor_rev * a.gear / 360.0,
        zero_offset_deg: a.zero_offset_deg,
        non_orthogonality_deg: a.non_orthogonality_deg,
        axis_in_parent: dir,
        backlash_deg: a.backlash_deg,
    }
}

impl SimRig {
    /// Build the rig from its configuration and a seed (same seed, same everything).
    // Long: construction reads top to bottom: devices, lines, faults, truth.
    #[allow(clippy::too_many_lines)]
    pub fn new(mut cfg: SimRigConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        // The rig's geometry, like its sensors, comes from the truth seed.
        let draw = cfg.geometry_draw;
        let mut geometry_rng = sub_rng(cfg.truth_seed.unwrap_or(seed), 700);
        draw.apply(&mut cfg, &mut geometry_rng);
        cfg.validate()?;
        let chain = GimbalChain::new(&cfg);
        let latency = cfg.reply_latency_us * 1000 + ns_from_s(cfg.faults.reply_delay_ms * 1e-3);
        let xy = FaulhaberLine::new(
            vec![SimDrive::new("y", &cfg.y), SimDrive::new("x", &cfg.x)],
            latency,
            sub_rng(seed, 1),
        );
        let z = FaulhaberLine::new(vec![SimDrive::new("z", &cfg.z)], latency, sub_rng(seed, 2));
        let incl_latency = ns_from_s(cfg.faults.reply_delay_ms * 1e-3);
        // The sensors' truth comes from the truth seed (the run seed unless one is set),
        // their noise from the run seed.
        let truth_seed = cfg.truth_seed.unwrap_or(seed);
        let incl = [3, 4].map(|tag| {
            let dev = SimInclinometer::new(&cfg.inclinometer, incl_latency, sub_rng(seed, tag));
            if cfg.truth_seed.is_some() {
                let offset = SimInclinometer::draw_offset_deg(
                    &cfg.inclinometer,
                    &mut sub_rng(truth_seed, tag),
                );
                dev.with_offset_deg(offset)
            } else {
                dev
            }
        });
        let imus: Vec<SimImu> = cfg
            .imus
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let mut truth_rng = sub_rng(truth_seed, 100 + i as u64);
                let model = ImuModel::new(c, &mut truth_rng, sub_rng(seed, 200 + i as u64));
                let model = with_environment(model, &cfg, c, truth_seed, seed, i as u64);
                // the format was checked by `validate`
                let csv = c.csv.as_ref().and_then(|f| CsvWriter::new(f).ok());
                let mut imu = SimImu::new(model, c.streaming_at_start).with_csv(csv);
                imu.cal.corrupt_next_write = cfg.faults.cal_write_corruptions.contains(&c.id);
                imu
            })
            .collect();
        let mut names: Vec<String> = ["xy", "z", "incl_fork", "incl_base"]
            .map(String::from)
            .to_vec();
        names.extend(cfg.imus.iter().map(|i| i.id.clone()));
        let f = &cfg.faults;
        let lines = names
            .into_iter()
            .enumerate()
            .map(|(i, name)| Line {
                byte_faults: f.byte_faults_on(&name),
                disconnect: f.disconnect(&name).map(|d| (ns_from_s(d.at_s), d.eof)),
                rng: sub_rng(seed, 300 + i as u64),
                name,
                host_rx: TimedBytes::default(),
                silent: false,
                eof: false,
            })
            .collect();
        let stall_ns = ["x", "y", "z"].map(|a| f.stall_time(a).map(ns_from_s));
        let imu_fault_ns = cfg
            .imus
            .iter()
            .map(|i| {
                (
                    f.stream_stop_time(&i.id).map(ns_from_s),
                    f.saturation_time(&i.id).map(ns_from_s),
                )
            })
            .collect();
        let [ax, ay, az] = chain.axes();
        let truth = GroundTruth {
            seed,
            site: SiteTruth {
                gravity_mps2: cfg.gravity_mps2,
                latitude_deg: cfg.latitude_deg,
                earth_rate_world_radps: chain.earth_rate_world().into(),
                magnetic_field_world_t: cfg.magnetic_field.world_t().into(),
                magnetic_field: Some(cfg.magnetic_field),
                temperature: Some(cfg.temperature.clone()),
            },
            rig: RigTruth {
                base_tilt_deg: cfg.base_tilt_deg,
                wobble_deg_at_250dps: cfg.wobble_deg_at_250dps,
                wobble_axis_deg: cfg.wobble_axis_deg,
                axes: [
                    ("x", axis_truth(&cfg.x, ax)),
                    ("y", axis_truth(&cfg.y, ay)),
                    ("z", axis_truth(&cfg.z, az)),
                ]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
                inclinometer_offsets_deg: [
                    ("fork", incl[0].offset_deg()),
                    ("base", incl[1].offset_deg()),
                ]
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
            },
            imus: imus.iter().map(|d| d.model.truth()).collect(),
        };
        let mut rig = Self {
            step_ns: cfg.physics_step_us * 1000,
            cfg,
            seed,
            clock: SimClock::new(ClockMode::Fast),
            chain,
            phys_ns: 0,
            joints: JointState::default(),
            xy,
            z,
            incl,
            imus,
            lines,
            truth,
            stall_ns,
            imu_fault_ns,
            scratch: Vec::with_capacity(4096),
        };
        rig.joints = rig.joint_state_now();
        rig.update_inclinometers();
        Ok(rig)
    }

    /// Share the rig between ports and threads.
    pub fn into_shared(self) -> SimHandle {
        SimHandle(Arc::new(Mutex::new(self)))
    }

    /// The configuration.
    pub fn config(&self) -> &SimRigConfig {
        &self.cfg
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Ground truth.
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// Current virtual time, ns.
    pub fn now_ns(&self) -> u64 {
        self.clock.now_ns()
    }

    /// Command the temperature chamber the rig stands in to `set_c` now (a plan's chamber
    /// step): every IMU's temperature follows from now on ([`crate::thermal`]).
    pub fn set_chamber(&mut self, set_c: f64) {
        let t_s = self.clock.now_ns() as f64 * 1e-9;
        for imu in &mut self.imus {
            imu.model.command_chamber(t_s, set_c);
        }
    }

    /// Clock mode.
    pub fn clock_mode(&self) -> ClockMode {
        self.clock.mode()
    }

    /// Switch between fast and paced mode.
    pub fn set_clock_mode(&mut self, mode: ClockMode) {
        self.clock.set_mode(mode);
    }

    /// In paced mode the virtual time the wall clock asks for.
    pub fn wall_target_ns(&self) -> u64 {
        self.clock.wall_target_ns()
    }

    /// Line names in index order: `xy`, `z`, `incl_fork`, `incl_base`, then IMU ids.
    pub fn line_names(&self) -> Vec<String> {
        self.lines.iter().map(|l| l.name.clone()).collect()
    }

    /// Index of the line called `name`.
    pub fn line_index(&self, name: &str) -> Option<usize> {
        self.lines.iter().position(|l| l.name == name)
    }

    /// Number of IMUs.
    pub fn imu_count(&self) -> usize {
        self.imus.len()
    }

    /// IMU device `i` (model, streaming state).
    pub fn imu(&self, i: usize) -> Option<&SimImu> {
        self.imus.get(i)
    }

    /// Drive of `axis` (`x`, `y`, `z`).
    pub fn drive(&self, axis: &str) -> Option<&SimDrive> {
        if axis == "z" {
            self.z.drive("z")
        } else {
            self.xy.drive(axis)
        }
    }

    /// True output angles of X, Y, Z now, degrees.
    pub fn joint_angles_deg(&self) -> [f64; 3] {
        self.joints.angle_rad.map(f64::to_degrees)
    }

    /// True output rates of X, Y, Z now, deg/s.
    pub fn joint_rates_dps(&self) -> [f64; 3] {
        self.joints.rate_radps.map(f64::to_degrees)
    }

    /// `sensor_from_world` of IMU `imu` at the current physics state.
    pub fn sensor_from_world(&self, imu: usize) -> Option<Rotation3<f64>> {
        let m = &self.imus.get(imu)?.model;
        Some(m.sensor_from_fork * self.chain.world_from_fork(&self.joints).inverse())
    }

    /// `sensor_from_world` of IMU `imu` at a given pose.
    pub fn sensor_from_world_at(&self, imu: usize, pose: &Pose) -> Option<Rotation3<f64>> {
        let m = &self.imus.get(imu)?.model;
        Some(m.sensor_from_fork * self.chain.world_from_fork(&pose_joints(pose)).inverse())
    }

    /// Pure physics: the expected mean raw reading of IMU `imu` at `pose` with its current
    /// ranges (no noise, no bias drift, no quantisation), and the noise the model predicts.
    pub fn expected_raw(&self, imu: usize, pose: &Pose) -> Option<ExpectedRaw> {
        let m = &self.imus.get(imu)?.model;
        let j = pose_joints(pose);
        let (f, w) = self.true_sensor_inputs(m, &j);
        let (a, g) = m.expected_raw_si(&f, &w);
        let [sa, sg] = m.sample_sigma();
        Some(ExpectedRaw {
            accel_ref_mps2: f.into(),
            gyro_ref_radps: w.into(),
            accel_mps2: a.into(),
            gyro_radps: g.into(),
            accel_sigma_mps2: sa,
            gyro_sigma_radps: sg,
            accel_lsb_mps2: 1.0 / m.accel_params().counts_per_si,
            gyro_lsb_radps: 1.0 / m.gyro_params().counts_per_si,
        })
    }

    fn true_sensor_inputs(&self, m: &ImuModel, j: &JointState) -> (Vector3<f64>, Vector3<f64>) {
        let wff = self.chain.world_from_fork(j);
        let omega = self.chain.fork_rate_world(j);
        let f_world = self
            .chain
            .specific_force_world(j, &wff, &omega, &m.lever_fork_m);
        let sensor_from_world = m.sensor_from_fork * wff.inverse();
        // The fork's rate as the samples see it: the derivative of its orientation (the base
        // wobble's rocking is in it, the joint rates alone miss it).
        let h = 1e-4;
        let at = |dt: f64| {
            let mut k = *j;
            for (a, r) in k.angle_rad.iter_mut().zip(j.rate_radps) {
                *a += r * dt;
            }
            self.chain.world_from_fork(&k)
        };
        let body = (at(-h).inverse() * at(h)).scaled_axis() / (2.0 * h);
        (
            sensor_from_world * f_world,
            m.sensor_from_fork * body + sensor_from_world * self.chain.earth_rate_world(),
        )
    }

    fn joint_state_now(&self) -> JointState {
        let mut j = JointState::default();
        let axes = [
            (&self.cfg.x, self.xy.drive("x")),
            (&self.cfg.y, self.xy.drive("y")),
            (&self.cfg.z, self.z.drive("z")),
        ];
        for (i, (cfg, d)) in axes.into_iter().enumerate() {
            if let Some(d) = d {
                let cpd = cfg.counts_per_deg();
                j.angle_rad[i] =
                    (d.motor.physical_out_counts() / cpd + cfg.zero_offset_deg).to_radians();
                j.rate_radps[i] = (d.motor.out_vel / cpd).to_radians();
                if i == 2 {
                    j.z_accel_radps2 = (d.motor.out_acc / cpd).to_radians();
                }
            }
        }
        j
    }

    fn update_inclinometers(&mut self) {
        let wff = self.chain.world_from_fork(&self.joints);
        let wfb = self.chain.world_from_base(&self.joints);
        self.incl[0].set_up(wff.inverse() * Vector3::z());
        self.incl[1].set_up(wfb.inverse() * Vector3::z());
    }

    fn apply_time_faults(&mut self, t: u64) {
        for (i, s) in self.stall_ns.iter().enumerate() {
            if s.is_some_and(|s| t >= s) {
                let axis = ["x", "y", "z"][i];
                let line = if i == 2 { &mut self.z } else { &mut self.xy };
                for d in line.drives_mut().iter_mut().filter(|d| d.axis == axis) {
                    d.motor.stalled = true;
                }
            }
        }
        for (imu, (stop, sat)) in self.imus.iter_mut().zip(&self.imu_fault_ns) {
            imu.stream_fault = stop.is_some_and(|s| t >= s);
            imu.model.force_saturation = sat.is_some_and(|s| t >= s);
        }
        for l in &mut self.lines {
            if let Some((at, eof)) = l.disconnect
                && t >= at
            {
                l.silent = true;
                l.eof = eof;
            }
        }
    }

    fn physics_step(&mut self, t_end: u64) {
        let t0 = self.phys_ns;
        let dt = (t_end - t0) as f64 * 1e-9;
        self.apply_time_faults(t_end);
        self.xy.step(t_end, dt);
        self.z.step(t_end, dt);
        let j1 = self.joint_state_now();
        self.joints = j1;
        let k = self.chain.kinematics(&j1);
        self.incl[0].set_up(k.world_from_fork.inverse() * Vector3::z());
        self.incl[1].set_up(k.world_from_base.inverse() * Vector3::z());
        for d in &mut self.incl {
            d.step(t_end);
        }
        let moving = k.omega_world != Vector3::zeros();
        let mag_world = self.cfg.magnetic_field.world_t();
        let earth = self.chain.earth_rate_world();
        let omega = k.omega_world;
        for i in 0..self.imus.len() {
            while self.imus[i].model.next_sample_ns() <= t_end {
                let ts = self.imus[i].model.next_sample_ns();
                // within a step the fork turns at the step's rate: rotate back from t_end
                let wff = if moving {
                    let back_s = t_end.saturating_sub(ts) as f64 * 1e-9;
                    Rotation3::new(-omega * back_s) * k.world_from_fork
                } else {
                    k.world_from_fork
                };
                let imu = &mut self.imus[i];
                let last = imu.last_fork.replace((ts, wff));
                if !imu.emitting() {
                    imu.model.skip_sample();
                    continue;
                }
                let m = &imu.model;
                let f_world =
                    self.chain
                        .specific_force_at(&wff, &omega, &k.alpha_world, &m.lever_fork_m);
                let sfw = m.sensor_from_fork * wff.inverse();
                let f = sfw * f_world;
                let w =
                    m.sensor_from_fork * average_fork_rate(last, (ts, &wff), &omega) + sfw * earth;
                let b = sfw * mag_world;
                if let Some(frame) = imu.model.sample(&f, &w, &b) {
                    imu.emit_frame(t_end, &frame);
                }
            }
        }
        self.phys_ns = t_end;
        self.collect_outputs(t_end);
    }

    fn collect_outputs(&mut self, now: u64) {
        for li in 0..self.lines.len() {
            let mut buf = std::mem::take(&mut self.scratch);
            buf.clear();
            match li {
                LINE_XY => self.xy.poll_output(now, &mut buf),
                LINE_Z => self.z.poll_output(now, &mut buf),
                LINE_INCL_FORK | LINE_INCL_BASE => {
                    self.incl[li - LINE_INCL_FORK].poll_output(now, &mut buf);
                }
                _ => self.imus[li - LINE_IMU0].poll_output(now, &mut buf),
            }
            let line = &mut self.lines[li];
            if !buf.is_empty() && !line.silent {
                if line.byte_faults {
                    let (drop, garble) = (
                        self.cfg.faults.drop_byte_rate,
                        self.cfg.faults.garble_byte_rate,
                    );
                    buf.retain_mut(|b| {
                        let u: f64 = line.rng.random();
                        if u < drop {
                            return false;
                        }
                        if u < drop + garble {
                            *b = line.rng.random();
                        }
                        true
                    });
                }
                line.host_rx.push(now, &buf);
            }
            self.scratch = buf;
        }
    }

    /// Step the physics and the devices up to `t_ns` (virtual; never backwards). Physics
    /// runs on a fixed grid of `physics_step_us`, so results do not depend on how the
    /// advance is chunked.
    pub fn advance_to(&mut self, t_ns: u64) {
        while self.phys_ns + self.step_ns <= t_ns {
            let t = self.phys_ns + self.step_ns;
            self.clock.set_now(t);
            self.physics_step(t);
        }
        self.clock.set_now(t_ns);
        let now = self.clock.now_ns();
        self.collect_outputs(now);
    }

    /// Advance by `dt_ns`.
    pub fn advance_by(&mut self, dt_ns: u64) {
        self.advance_to(self.now_ns().saturating_add(dt_ns));
    }

    /// Host writes `bytes` to device line `line` at the current virtual time.
    pub fn host_write(&mut self, line: usize, bytes: &[u8]) {
        let now = self.now_ns();
        if self.lines.get(line).is_none_or(|l| l.silent) {
            return;
        }
        match line {
            LINE_XY => self.xy.on_bytes(now, bytes),
            LINE_Z => self.z.on_bytes(now, bytes),
            LINE_INCL_FORK | LINE_INCL_BASE => {
                self.incl[line - LINE_INCL_FORK].on_bytes(now, bytes);
            }
            _ => self.imus[line - LINE_IMU0].on_bytes(now, bytes),
        }
        self.collect_outputs(now);
    }

    /// Take up to `max` device-to-host bytes available now; returns the virtual time at
    /// which the first of them became available, or None if there are none.
    pub fn take_host_bytes(&mut self, line: usize, max: usize, out: &mut Vec<u8>) -> Option<u64> {
        let now = self.now_ns();
        self.lines.get_mut(line)?.host_rx.take_ready(now, max, out)
    }

    /// Take everything available on `line` now.
    pub fn drain_host_bytes(&mut self, line: usize) -> Vec<u8> {
        let mut out = Vec::new();
        self.take_host_bytes(line, usize::MAX, &mut out);
        out
    }

    /// The line closed with end-of-file (disconnect fault) and nothing is left to read.
    pub fn line_at_eof(&self, line: usize) -> bool {
        self.lines
            .get(line)
            .is_some_and(|l| l.eof && l.host_rx.is_empty())
    }

    /// Earliest time at which the device on `line` has output queued.
    pub fn next_output_time(&self, line: usize) -> Option<u64> {
        match line {
            LINE_XY => self.xy.next_output_time(),
            LINE_Z => self.z.next_output_time(),
            LINE_INCL_FORK | LINE_INCL_BASE => self.incl[line - LINE_INCL_FORK].next_output_time(),
            _ => self.imus.get(line - LINE_IMU0)?.next_output_time(),
        }
    }
}

fn pose_joints(p: &Pose) -> JointState {
    JointState {
        angle_rad: [
            p.x_deg.to_radians(),
            p.y_deg.to_radians(),
            p.z_deg.to_radians(),
        ],
        rate_radps: [0.0, 0.0, p.z_rate_dps.to_radians()],
        z_accel_radps2: 0.0,
    }
}

/// A rig shared between ports (and threads).
#[derive(Debug, Clone)]
pub struct SimHandle(pub(super) Arc<Mutex<SimRig>>);

impl SimHandle {
    /// Build and share a rig.
    pub fn new(cfg: SimRigConfig, seed: u64) -> Result<Self> {
        Ok(SimRig::new(cfg, seed)?.into_shared())
    }

    /// Lock the rig for direct access.
    pub fn lock(&self) -> Result<MutexGuard<'_, SimRig>> {
        self.0.lock().map_err(|_| Error::LockPoisoned)
    }

    /// Advance the virtual clock.
    pub fn advance_to(&self, t_ns: u64) -> Result<()> {
        self.lock()?.advance_to(t_ns);
        Ok(())
    }

    /// Current virtual time, ns.
    pub fn now_ns(&self) -> Result<u64> {
        Ok(self.lock()?.now_ns())
    }

    /// Ground truth (a copy).
    pub fn truth(&self) -> Result<GroundTruth> {
        Ok(self.lock()?.truth().clone())
    }
}

/// The fork's rate in its own frame, rad/s, averaged since the previous sample `last` (the
/// rotation between the two orientations over the interval: positioning corrections and
/// backlash take-up that the drives' velocities do not show are in it); the instantaneous
/// `omega_world` when there is no previous sample or it is older than 50 ms.
fn average_fork_rate(
    last: Option<(u64, Rotation3<f64>)>,
    (ts, wff): (u64, &Rotation3<f64>),
    omega_world: &Vector3<f64>,
) -> Vector3<f64> {
    match last {
        Some((t0, r0)) if ts > t0 && ts - t0 <= 50_000_000 => {
            (r0.inverse() * wff).scaled_axis() / ((ts - t0) as f64 * 1e-9)
        }
        _ => wff.inverse() * omega_world,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two seconds of bytes from every IMU line of a rig built for (`truth_seed`, `seed`).
    fn run(truth_seed: Option<u64>, seed: u64) -> (GroundTruth, Vec<Vec<u8>>) {
        let mut cfg = SimRigConfig {
            truth_seed,
            ..SimRigConfig::default()
        };
        for imu in &mut cfg.imus {
            imu.streaming_at_start = true;
        }
        let mut rig = SimRig::new(cfg, seed).unwrap();
        rig.advance_to(2_000_000_000);
        let bytes = (0..rig.imu_count())
            .map(|i| rig.drain_host_bytes(LINE_IMU0 + i))
            .collect();
        (rig.truth().clone(), bytes)
    }

    #[test]
    fn a_truth_seed_keeps_the_sensors_and_changes_the_noise() {
        let (t1, b1) = run(Some(42), 1);
        let (t2, b2) = run(Some(42), 2);
        // Same hardware: every IMU's S, b, mounting, drift, and the inclinometer offsets.
        assert_eq!(t1.imus, t2.imus);
        assert_eq!(t1.rig, t2.rig);
        assert_eq!((t1.seed, t2.seed), (1, 2));
        // Different noise: the sample streams differ (same length, different bytes).
        for (a, b) in b1.iter().zip(&b2) {
            assert!(a.len() > 100, "{}", a.len());
            assert_ne!(a, b);
        }
        // Without a truth seed the run seed draws the sensors too.
        let (t3, _) = run(None, 1);
        let (t4, _) = run(None, 2);
        assert_ne!(t3.imus, t4.imus);
        assert_ne!(
            t3.rig.inclinometer_offsets_deg,
            t4.rig.inclinometer_offsets_deg
        );
        // A truth seed equal to the run seed is the default rig.
        let (t5, b5) = run(Some(1), 1);
        let (_, b3) = run(None, 1);
        assert_eq!(t5.imus, t3.imus);
        assert_eq!(b5, b3);
    }
}
