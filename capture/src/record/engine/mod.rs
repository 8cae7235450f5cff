//! The execution engine: runs the expanded plan step by step on an opened rig, keeps every
//! stream logged while it waits, and marks each step with session events.
//!
//! All waiting goes through [`Engine::wait_until`]: let a tick pass on the session clock
//! (the [`ClockHandle`] the engine is given: the host clock on hardware, the simulator's
//! virtual clock with `record --sim`, which a tick moves on in fast mode), read every
//! stream ([`Streams::pump`]), poll the encoders for `/rig/joints` at the joint rate, check
//! for a stop request (a signal, [`StopRequest`]), extend a bounded spin, and test the
//! condition. So nothing blocks for long while data flows, on the fast
//! simulator (where ticks advance virtual time) and on hardware alike. Driver calls that wait
//! for a notification (`p`, `v`) are made only once the joints show the motion is over.
//!
//! A plan's `[z_rate]` step (module `z_rate`) measures the Z gear ratio on the engine and
//! commands the later spins with it.
//!
//! Spins are bounded ([`Engine::spin_up`]): Z runs a positioning move at the spin rate to a
//! target `motion.spin_horizon_s` ahead, and every encoder poll that is due for it moves the
//! target on ([`SpinLease`]). Should the recorder die, Z reaches its last target and comes
//! to rest by itself within the horizon. The steady rate is the same as in velocity mode
//! (the drive cruises at `SP`, the same integer rpm), and the stall check still compares
//! the encoder rate with it.

pub mod chamber;
mod pose;
pub mod safe_stop;
mod z_rate;

pub use safe_stop::{ShutDown, shut_down, spin_down_time};

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Duration;

use imurig_schemas::{EventKind, Header, JointState, PlanStep, SessionEvent, SessionWriter};

use imurig_protocol::clock::ClockHandle;

use super::positioning::PoseResult;
use super::progress::Progress;
use super::safety::StopRequest;
use super::streams::Streams;
use crate::config::RigConfig;
use crate::drivers::faulhaber::Axis;
use crate::error::{Error, Result};
use crate::plan::Step;

/// The last encoder poll.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointSample {
    /// Session time of the poll, ns.
    pub t_ns: u64,
    /// X, Y, Z encoder angles, degrees.
    pub angle_deg: [f64; 3],
    /// X, Y, Z rates from consecutive polls, deg/s.
    pub rate_dps: [f64; 3],
    /// Session time of each axis's answer (X, Y, Z), ns: the rates use these.
    pub t_axis_ns: [u64; 3],
}

/// The three axes.
pub struct Axes {
    /// X (position).
    pub x: Axis,
    /// Y (position).
    pub y: Axis,
    /// Z (velocity).
    pub z: Axis,
}

/// A bounded spin in progress: the commanded rate and when its target moves on next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinLease {
    /// Commanded output rate, deg/s.
    pub cmd_dps: f64,
    /// Session time of the next extension, ns.
    pub next_ns: u64,
}

/// Runs steps on an opened rig and writes the session.
pub struct Engine<'a> {
    /// Rig configuration.
    pub rig: &'a RigConfig,
    /// Axis drivers.
    pub axes: Axes,
    /// Streams being logged.
    pub streams: Streams,
    /// The session file.
    pub writer: SessionWriter,
    /// The session clock: log times, and how the loop lets time pass.
    pub clock: ClockHandle,
    /// Stop requests (signals).
    pub stop: Arc<StopRequest>,
    /// Loop tick.
    pub tick: Duration,
    /// Encoder poll period, ns.
    pub joint_period_ns: u64,
    next_joint_ns: u64,
    /// Last encoder poll.
    pub joints: JointSample,
    /// Index of the running step.
    pub step_index: u32,
    step_start_ns: u64,
    /// Results of every pose reached, in order.
    pub poses: Vec<PoseResult>,
    /// Notes for the summary (range changes skipped, loop not converged, ...).
    pub notes: Vec<String>,
    /// Warnings for the summary that the engine finds itself (a rig file's Z ratio that
    /// disagrees with the one the session measured).
    pub warnings: Vec<String>,
    /// Progress bar.
    pub progress: Option<Progress>,
    /// Number of steps.
    pub step_count: u32,
    /// While Z should turn steadily: the commanded rate, deg/s (checked at every poll).
    pub spin_expect_dps: Option<f64>,
    spin_off_since_ns: Option<u64>,
    /// Z encoder polls of the last second of a steady spin: (t ns, deg).
    spin_window: VecDeque<(u64, f64)>,
    /// The bounded spin whose target the loop keeps moving on, if Z spins.
    pub spin_lease: Option<SpinLease>,
    /// Who sets the temperature chamber (plans with temperature steps).
    pub chamber: Option<chamber::ChamberControl>,
}

/// The window of Z encoder polls the stall check looks at, ns.
const SPIN_WINDOW_NS: u64 = 1_000_000_000;

pub(super) fn ns(s: f64) -> u64 {
    if s <= 0.0 {
        0
    } else {
        (s * 1e9).round() as u64
    }
}

impl<'a> Engine<'a> {
    /// An engine over opened parts.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        rig: &'a RigConfig,
        axes: Axes,
        streams: Streams,
        writer: SessionWriter,
        clock: ClockHandle,
        stop: Arc<StopRequest>,
        joint_rate_hz: f64,
    ) -> Self {
        Self {
            rig,
            axes,
            streams,
            writer,
            clock,
            stop,
            tick: Duration::from_millis(10),
            joint_period_ns: ns(1.0 / joint_rate_hz.max(1.0)),
            next_joint_ns: 0,
            joints: JointSample::default(),
            step_index: 0,
            step_start_ns: 0,
            poses: Vec::new(),
            notes: Vec::new(),
            warnings: Vec::new(),
            progress: None,
            step_count: 0,
            spin_expect_dps: None,
            spin_off_since_ns: None,
            spin_window: VecDeque::new(),
            spin_lease: None,
            chamber: None,
        }
    }

    /// Now on the session clock, ns.
    pub fn now(&self) -> u64 {
        self.clock.now().as_ns()
    }

    fn check_stop(&self) -> Result<()> {
        if self.stop.requested() {
            return Err(Error::Interrupted(self.stop.reason().into()));
        }
        Ok(())
    }

    /// Poll the encoders and write `/rig/joints`.
    pub fn poll_joints(&mut self) -> Result<()> {
        // Z first (its rate is the gyro reference and the stall check), each axis stamped
        // as soon as it answered.
        let mut a = [0.0; 3];
        let mut ts = [0u64; 3];
        for i in [2, 0, 1] {
            let axis = match i {
                0 => &self.axes.x,
                1 => &self.axes.y,
                _ => &self.axes.z,
            };
            a[i] = axis.position_deg()?;
            ts[i] = self.now();
        }
        let t = ts[1];
        let prev = self.joints;
        let rate = [0, 1, 2].map(|i| {
            let dt = ts[i].saturating_sub(prev.t_axis_ns[i]) as f64 * 1e-9;
            if prev.t_axis_ns[i] > 0 && dt > 0.0 {
                (a[i] - prev.angle_deg[i]) / dt
            } else {
                0.0
            }
        });
        self.joints = JointSample {
            t_ns: t,
            angle_deg: a,
            rate_dps: rate,
            t_axis_ns: ts,
        };
        let mut msg = JointState {
            header: Header::new(t as i64, "rig"),
            name: self.rig.chain.order.clone(),
            position: Vec::with_capacity(3),
            velocity: Vec::with_capacity(3),
            effort: Vec::new(),
        };
        for n in &self.rig.chain.order {
            let i = axis_index(n);
            msg.position.push(a[i].to_radians());
            msg.velocity.push(rate[i].to_radians());
        }
        self.writer.write_joints(t, &msg)?;
        Ok(())
    }

    /// Read the streams, poll the joints when due, update the progress bar.
    pub fn service(&mut self) -> Result<()> {
        let now = self.now();
        self.streams.pump(now, &mut self.writer)?;
        self.streams.sync_line_notes(&mut self.notes);
        if now >= self.next_joint_ns {
            self.poll_joints()?;
            self.next_joint_ns = (self.next_joint_ns + self.joint_period_ns).max(now);
            self.extend_spin()?;
            self.check_spin()?;
        }
        if let Some(p) = &self.progress {
            p.within(
                self.step_index as usize,
                now.saturating_sub(self.step_start_ns) as f64 * 1e-9,
            );
        }
        Ok(())
    }

    /// The horizon of bounded spins, s (`motion.spin_horizon_s`).
    pub fn spin_horizon_s(&self) -> f64 {
        self.rig.motion.spin_horizon_s
    }

    /// How often a bounded spin's target moves on: every second, or four times per
    /// horizon when that is shorter.
    fn spin_extend_period_ns(&self) -> u64 {
        ns((self.spin_horizon_s() / 4.0).min(1.0))
    }

    /// Move the bounded spin's target on when due (from the encoder angle just polled).
    fn extend_spin(&mut self) -> Result<()> {
        let Some(lease) = self.spin_lease else {
            return Ok(());
        };
        let t = self.joints.t_ns;
        if t < lease.next_ns {
            return Ok(());
        }
        let h = self.spin_horizon_s();
        self.axes
            .z
            .extend_spin(lease.cmd_dps, self.joints.angle_deg[2], h)?;
        let next_ns = t + self.spin_extend_period_ns();
        self.spin_lease = Some(SpinLease { next_ns, ..lease });
        Ok(())
    }

    /// A steady spin whose encoder rate stays off the commanded rate (by more than 3 % or
    /// 1 deg/s) for half a second is a fault: a stalled or slipping Z. The rate is the
    /// median of the slopes between the Z polls of the last second that are at least 0.4 s
    /// apart (Theil-Sen): the jitter of host time stamps on a busy host (a poll answered
    /// late, a loop that polls less often) moves it little, a stall or a slip moves it all.
    fn check_spin(&mut self) -> Result<()> {
        let Some(cmd) = self.spin_expect_dps else {
            self.spin_off_since_ns = None;
            self.spin_window.clear();
            return Ok(());
        };
        let t = self.joints.t_axis_ns[2];
        self.spin_window.push_back((t, self.joints.angle_deg[2]));
        while self
            .spin_window
            .front()
            .is_some_and(|&(t0, _)| t.saturating_sub(t0) > SPIN_WINDOW_NS)
        {
            self.spin_window.pop_front();
        }
        let Some(rate) = robust_rate(&self.spin_window) else {
            return Ok(());
        };
        if (rate - cmd).abs() <= (0.03 * cmd.abs()).max(1.0) {
            self.spin_off_since_ns = None;
            return Ok(());
        }
        let since = *self.spin_off_since_ns.get_or_insert(t);
        if t.saturating_sub(since) >= 500_000_000 {
            return Err(Error::Protocol {
                device: format!("axis z (line {})", self.rig.axes.z.line),
                message: format!(
                    "expected a steady {cmd:.2} deg/s, the encoder shows {rate:.2} deg/s for {:.1} s (stalled?)",
                    t.saturating_sub(since) as f64 * 1e-9
                ),
            });
        }
        Ok(())
    }

    /// Keep logging until `done` holds; `what` names the wait in the timeout error.
    pub fn wait_until(
        &mut self,
        what: &str,
        timeout_s: f64,
        mut done: impl FnMut(&Self) -> bool,
    ) -> Result<()> {
        let start = self.now();
        let deadline = start + ns(timeout_s);
        loop {
            self.check_stop()?;
            if done(self) {
                return Ok(());
            }
            if self.now() >= deadline {
                return Err(Error::Timeout {
                    device: "rig".into(),
                    what: what.to_string(),
                    timeout_ms: (timeout_s * 1e3) as u64,
                });
            }
            // Land the tick on the next encoder poll, so the joints keep their rate.
            let until_poll = self.next_joint_ns.saturating_sub(self.now());
            let dt = if until_poll > 0 {
                self.tick.min(Duration::from_nanos(until_poll))
            } else {
                self.tick
            };
            self.clock.sleep(dt).map_err(|source| Error::Io {
                context: "letting time pass on the session clock".into(),
                source,
            })?;
            self.service()?;
        }
    }

    /// Keep logging for `seconds`.
    pub fn dwell(&mut self, seconds: f64) -> Result<()> {
        let end = self.now() + ns(seconds);
        self.wait_until("dwell", seconds + 60.0, |s| s.now() >= end)
    }

    /// A session event at now with the joint names filled in.
    pub fn event(&mut self, kind: EventKind, fill: impl FnOnce(&mut SessionEvent)) -> Result<()> {
        let now = self.now();
        let mut ev = SessionEvent::new(now as i64, kind, self.step_index);
        ev.joint_names.clone_from(&self.rig.chain.order);
        fill(&mut ev);
        self.writer.write_event(now, &ev)?;
        Ok(())
    }

    /// Encoder angles in chain order, rad.
    pub fn encoder_chain_rad(&self) -> Vec<f64> {
        self.rig
            .chain
            .order
            .iter()
            .map(|n| self.joints.angle_deg[axis_index(n)].to_radians())
            .collect()
    }

    /// Move X and Y to `(x_deg, y_deg)` (limits checked by the drivers before sending) and
    /// wait for arrival while logging.
    pub fn move_xy(&mut self, x_deg: f64, y_deg: f64) -> Result<()> {
        self.axes.x.check_limits(x_deg)?;
        self.axes.y.check_limits(y_deg)?;
        let from = self.joints.angle_deg;
        self.axes.x.start_move_to(x_deg)?;
        self.axes.y.start_move_to(y_deg)?;
        let t = self
            .axes
            .x
            .move_time_s(x_deg - from[0])
            .max(self.axes.y.move_time_s(y_deg - from[1]));
        let margin = self.rig.motion.move_timeout_margin_s;
        let tol_x = 12.0 / self.axes.x.params().counts_per_degree;
        let tol_y = 12.0 / self.axes.y.params().counts_per_degree;
        let what = format!("move to x {x_deg:.3} deg, y {y_deg:.3} deg");
        self.next_joint_ns = 0;
        let waited = self.wait_until(&what, t + margin, |s| {
            let j = s.joints;
            (j.angle_deg[0] - x_deg).abs() <= tol_x
                && (j.angle_deg[1] - y_deg).abs() <= tol_y
                && j.rate_dps[0].abs() < 0.05
                && j.rate_dps[1].abs() < 0.05
        });
        if let Err(Error::Timeout { .. }) = waited {
            // Say where the axes are and what the drives report.
            let j = self.joints.angle_deg;
            let sx = self
                .axes
                .x
                .status()
                .map_or_else(|e| e.to_string(), |s| s.to_string());
            let sy = self
                .axes
                .y
                .status()
                .map_or_else(|e| e.to_string(), |s| s.to_string());
            return Err(Error::Protocol {
                device: format!("axes x, y (line {})", self.rig.axes.x.line),
                message: format!(
                    "{what}: expected arrival within {:.1} s, encoders at x {:.3} deg, y {:.3} deg; drive status x {sx}, y {sy}",
                    t + margin,
                    j[0],
                    j[1]
                ),
            });
        }
        waited?;
        let wait = Duration::from_secs_f64(margin.max(1.0));
        self.axes.x.wait_arrival(wait)?;
        self.axes.y.wait_arrival(wait)?;
        self.next_joint_ns = 0;
        self.service()
    }

    /// Time Z takes to change its rate by `delta_dps` at the slower of its `AC` and `DEC`, s.
    fn z_ramp_s(&self, delta_dps: f64) -> f64 {
        let z = &self.rig.axes.z;
        (delta_dps.abs() / z.deg_per_motor_rev()) / f64::from(z.ac.min(z.dec).max(1))
    }

    /// Spin Z at `rate_dps` and wait until it runs at the commanded rate; returns the rate
    /// actually commanded (the drive takes integer rpm). A non-zero rate is a bounded spin
    /// (a move to `spin_horizon_s` ahead, extended by the loop); zero is `V0`.
    pub fn spin_up(&mut self, rate_dps: f64) -> Result<f64> {
        self.spin_lease = None;
        let cmd = if rate_dps == 0.0 {
            self.axes.z.start_spin(0.0)?
        } else {
            let from = self.axes.z.position_deg()?;
            let h = self.spin_horizon_s();
            let cmd = self.axes.z.start_bounded_spin(rate_dps, from, h)?;
            let next_ns = self.now() + self.spin_extend_period_ns();
            self.spin_lease = (cmd != 0.0).then_some(SpinLease {
                cmd_dps: cmd,
                next_ns,
            });
            cmd
        };
        self.streams.spinning = cmd != 0.0;
        let ramp = self.z_ramp_s(cmd - self.joints.rate_dps[2]);
        let tol = (0.01 * cmd.abs()).max(1.0);
        let what = format!("z reaching {cmd:.2} deg/s");
        self.wait_until(&what, ramp + self.rig.motion.move_timeout_margin_s, |s| {
            (s.joints.rate_dps[2] - cmd).abs() <= tol
        })?;
        self.axes.z.wait_rate(Duration::from_secs_f64(
            self.rig.motion.move_timeout_margin_s,
        ))?;
        if cmd == 0.0 {
            self.streams.spinning = false;
        }
        Ok(cmd)
    }

    /// Run one expanded step.
    pub fn run_step(&mut self, step: &Step, first_home: bool) -> Result<()> {
        match step {
            Step::Home => {
                let n = if first_home { 20 } else { 10 };
                let r = pose::go_to_pose(self, "home", 0.0, 0.0, n)?;
                if first_home {
                    // Where the fork inclinometer reads level becomes encoder zero: the
                    // current position is `-residual` from it (the residual left within the
                    // tolerance is measured, so it is not left in the zero).
                    let (dx, dy) = r.residual_deg.unwrap_or((0.0, 0.0));
                    self.axes.x.set_home(-dx)?;
                    self.axes.y.set_home(-dy)?;
                    self.notes.push(format!(
                        "home: fork inclinometer level at encoder x {:+.4} deg, y {:+.4} deg; set as zero",
                        r.encoder_deg[0] + dx,
                        r.encoder_deg[1] + dy
                    ));
                    self.next_joint_ns = 0;
                    self.service()?;
                }
                self.pose_reached(r)
            }
            Step::Move { pose, x_deg, y_deg } => {
                let r = pose::go_to_pose(self, pose, *x_deg, *y_deg, 10)?;
                self.pose_reached(r)
            }
            Step::Static {
                pose,
                dwell_s,
                accel_range_g,
            } => {
                let enc = self.encoder_chain_rad();
                self.event(EventKind::StaticBegin, |e| {
                    e.pose_name.clone_from(pose);
                    e.encoder_angles_rad = enc;
                    e.accel_range_g = accel_range_g.unwrap_or(0);
                })?;
                self.dwell(*dwell_s)?;
                let enc = self.encoder_chain_rad();
                self.event(EventKind::StaticEnd, |e| {
                    e.pose_name.clone_from(pose);
                    e.encoder_angles_rad = enc;
                })
            }
            Step::Spin {
                pose,
                rate_dps,
                dwell_s,
                gyro_range_dps,
            } => {
                let cmd = self.spin_up(*rate_dps)?;
                self.spin_expect_dps = Some(cmd);
                self.dwell(self.rig.motion.spin_settle_s)?;
                let enc = self.encoder_chain_rad();
                self.event(EventKind::SpinBegin, |e| {
                    e.pose_name.clone_from(pose);
                    e.encoder_angles_rad = enc;
                    e.spin_rate_radps = cmd.to_radians();
                    e.gyro_range_dps = gyro_range_dps.unwrap_or(0);
                })?;
                self.dwell(*dwell_s)?;
                let enc = self.encoder_chain_rad();
                let measured = self.joints.rate_dps[2];
                self.event(EventKind::SpinEnd, |e| {
                    e.pose_name.clone_from(pose);
                    e.encoder_angles_rad = enc;
                    e.spin_rate_radps = cmd.to_radians();
                    e.message = format!("encoder rate {measured:.3} deg/s");
                })?;
                self.spin_expect_dps = None;
                self.spin_up(0.0)?;
                Ok(())
            }
            Step::Range {
                accel_range_g,
                gyro_range_dps,
            } => self.change_ranges(*accel_range_g, *gyro_range_dps),
            Step::Chamber {
                set_c,
                band_c,
                stable_s,
                near_c,
                timeout_s,
            } => chamber::run(self, (*set_c, *band_c, *stable_s, *near_c), *timeout_s),
            Step::ZRate(plan) => z_rate::run(self, plan),
        }
    }

    fn pose_reached(&mut self, r: PoseResult) -> Result<()> {
        let target: Vec<f64> = self
            .rig
            .chain
            .order
            .iter()
            .map(|n| match n.as_str() {
                "x" => r.target_deg[0].to_radians(),
                "y" => r.target_deg[1].to_radians(),
                _ => self.joints.angle_deg[2].to_radians(),
            })
            .collect();
        let enc = self.encoder_chain_rad();
        let incl: Vec<f64> = r
            .inclinometer_deg
            .iter()
            .map(|v| v.map_or(f64::NAN, f64::to_radians))
            .collect();
        let msg = r.describe();
        let name = r.name.clone();
        self.event(EventKind::PoseReached, |e| {
            e.pose_name = name;
            e.target_angles_rad = target;
            e.encoder_angles_rad = enc;
            e.inclinometer_angles_rad = incl;
            e.message = msg;
        })?;
        let mut r = r;
        r.encoder_deg = [self.joints.angle_deg[0], self.joints.angle_deg[1]];
        self.poses.push(r);
        Ok(())
    }

    fn change_ranges(&mut self, accel: Option<u16>, gyro: Option<u16>) -> Result<()> {
        let specs = self.rig.imu_specs.clone();
        for spec in &specs {
            let a = accel.filter(|r| spec.accel_ranges_g.contains(r));
            let g = gyro.filter(|r| spec.gyro_ranges_dps.contains(r));
            let mut skipped = Vec::new();
            if accel.is_some() && a.is_none() {
                skipped.push(format!(
                    "accel {accel:?} g not in {:?}",
                    spec.accel_ranges_g
                ));
            }
            if gyro.is_some() && g.is_none() {
                skipped.push(format!(
                    "gyro {gyro:?} dps not in {:?}",
                    spec.gyro_ranges_dps
                ));
            }
            let Some(stream) = self.streams.imus.iter_mut().find(|s| s.id == spec.id) else {
                continue;
            };
            let result = if a.is_some() || g.is_some() {
                stream.source.with_source(|src| src.set_ranges(a, g))
            } else {
                Ok(())
            };
            match result {
                Ok(()) if a.is_some() || g.is_some() => {
                    let id = spec.id.clone();
                    self.event(EventKind::RangeChange, |e| {
                        e.sensor_id = id;
                        e.accel_range_g = a.unwrap_or(0);
                        e.gyro_range_dps = g.unwrap_or(0);
                    })?;
                }
                Ok(()) => {}
                Err(e @ Error::FixedRanges { .. }) => skipped.push(e.to_string()),
                Err(e) => return Err(e),
            }
            if !skipped.is_empty() {
                let note = format!("{}: range change skipped ({})", spec.id, skipped.join("; "));
                let msg = note.clone();
                let id = spec.id.clone();
                self.event(EventKind::Note, |e| {
                    e.sensor_id = id;
                    e.message = msg;
                })?;
                self.notes.push(note);
            }
        }
        self.service()
    }

    /// Publish the `PlanStep` of step `index` and update the progress bar.
    pub fn begin_step(&mut self, index: usize, step: &Step) -> Result<()> {
        self.step_index = index as u32;
        self.step_start_ns = self.now();
        let (targets, rate, dwell, ar, gr) = match step {
            Step::Home => (Some((0.0, 0.0)), 0.0, 0.0, 0, 0),
            Step::Move { x_deg, y_deg, .. } => (Some((*x_deg, *y_deg)), 0.0, 0.0, 0, 0),
            Step::Static {
                dwell_s,
                accel_range_g,
                ..
            } => (None, 0.0, *dwell_s, accel_range_g.unwrap_or(0), 0),
            Step::Spin {
                rate_dps,
                dwell_s,
                gyro_range_dps,
                ..
            } => (
                None,
                rate_dps.to_radians(),
                *dwell_s,
                0,
                gyro_range_dps.unwrap_or(0),
            ),
            Step::Chamber { stable_s, .. } => (None, 0.0, *stable_s, 0, 0),
            Step::ZRate(z) => (None, z.z_rate_dps.to_radians(), 0.0, 0, 0),
            Step::Range {
                accel_range_g,
                gyro_range_dps,
            } => (
                None,
                0.0,
                0.0,
                accel_range_g.unwrap_or(0),
                gyro_range_dps.unwrap_or(0),
            ),
        };
        let target_angles_rad = targets.map_or_else(Vec::new, |(x, y)| {
            self.rig
                .chain
                .order
                .iter()
                .map(|n| match n.as_str() {
                    "x" => x.to_radians(),
                    "y" => y.to_radians(),
                    _ => f64::NAN,
                })
                .collect()
        });
        let msg = PlanStep {
            index: index as u32,
            count: self.step_count,
            kind: step.kind().to_string(),
            name: step.name(),
            joint_names: self.rig.chain.order.clone(),
            target_angles_rad,
            spin_rate_radps: rate,
            dwell_s: dwell,
            accel_range_g: ar,
            gyro_range_dps: gr,
        };
        let now = self.step_start_ns;
        self.writer.write_plan_step(now, &msg)?;
        if let Some(p) = &self.progress {
            p.step(index, self.step_count as usize, &step.to_string());
        }
        Ok(())
    }
}

/// Shortest separation of two polls whose slope counts in [`robust_rate`], ns.
const SPIN_PAIR_NS: u64 = 400_000_000;

/// The median of the slopes between `(t ns, deg)` polls at least [`SPIN_PAIR_NS`] apart,
/// deg/s; `None` while the polls span less than that.
fn robust_rate(polls: &VecDeque<(u64, f64)>) -> Option<f64> {
    let mut rates = Vec::new();
    for (i, a) in polls.iter().enumerate() {
        for b in polls.iter().skip(i + 1) {
            if b.0.saturating_sub(a.0) >= SPIN_PAIR_NS {
                rates.push((b.1 - a.1) / ((b.0 - a.0) as f64 * 1e-9));
            }
        }
    }
    if rates.is_empty() {
        return None;
    }
    rates.sort_by(f64::total_cmp);
    Some(rates[rates.len() / 2])
}

/// Index of an axis name in `[x, y, z]`.
pub fn axis_index(name: &str) -> usize {
    match name {
        "x" => 0,
        "y" => 1,
        _ => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn polls(rate: impl Fn(f64) -> f64, late: impl Fn(usize) -> f64) -> VecDeque<(u64, f64)> {
        // 50 Hz polls over 1 s; the angle integrates `rate`, the stamp comes `late(i)` s late.
        let mut a = 0.0;
        (0..=50)
            .map(|i| {
                let t = i as f64 * 0.02;
                if i > 0 {
                    a += rate(t) * 0.02;
                }
                (ns(t + late(i)), a)
            })
            .collect()
    }

    #[test]
    fn the_stall_check_rate_ignores_late_stamps_but_not_a_stall() {
        let steady = polls(|_| 200.0, |_| 0.0);
        assert!((robust_rate(&steady).unwrap() - 200.0).abs() < 1e-9);
        // Every fourth answer stamped 60 ms late (a busy host): consecutive polls would
        // show rates off by up to 300 %.
        let late = polls(|_| 200.0, |i| if i % 4 == 0 { 0.06 } else { 0.0 });
        let r = robust_rate(&late).unwrap();
        assert!((r - 200.0).abs() < 0.03 * 200.0, "{r}");
        // Stalled for the last 0.6 s of the window: far off.
        let stalled = polls(|t| if t < 0.4 { 200.0 } else { 0.0 }, |_| 0.0);
        let r = robust_rate(&stalled).unwrap();
        assert!(r < 0.5 * 200.0, "{r}");
        // Too short a span: no verdict yet.
        let short: VecDeque<(u64, f64)> = steady.iter().take(10).copied().collect();
        assert!(robust_rate(&short).is_none());
    }
}
