//! Motor model of one Faulhaber drive: trapezoidal positioning profile with AC/DEC/SP,
//! velocity mode, coasting when disabled, settling, positioning error, backlash between
//! motor and output, stalls and position limits. Units inside: counts, counts/s, counts/s^2.
//!
//! A new target loaded and started (`LA`, `M`) while a positioning move runs takes over
//! from the current speed (no stop in between); the move cruises at `SP` and decelerates
//! to rest at the target. This is what makes the recorder's bounded spins work: Z cruises
//! at the spin rate as long as the target keeps moving on, and stops by itself otherwise.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// What the controller is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotorMode {
    /// Holding position (or coasting if disabled).
    Idle,
    /// Running a positioning move to `target` counts.
    Position,
    /// Velocity mode at `target_cps` counts/s.
    Velocity {
        /// Commanded velocity, counts/s.
        target_cps: f64,
    },
}

/// Events of one physics step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepEvents {
    /// The positioning move arrived and settled in this step.
    pub arrived: bool,
    /// A position limit stopped the motor in this step.
    pub limit_hit: bool,
}

/// One motor with its controller state.
// The flags mirror the drive's status bits (GST), one bool each.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone)]
pub struct Motor {
    /// Motor shaft position, counts.
    pub pos: f64,
    /// Motor velocity, counts/s.
    pub vel: f64,
    /// Output-side position in motor counts (lags `pos` by the backlash).
    pub out_pos: f64,
    /// Previous step's output position (for the output rate).
    prev_out_pos: f64,
    /// Output rate, counts/s.
    pub out_vel: f64,
    /// Output acceleration, counts/s^2.
    pub out_acc: f64,
    /// Controller mode.
    pub mode: MotorMode,
    /// Loaded target, counts.
    pub target: f64,
    /// Acceleration, counts/s^2.
    pub acc: f64,
    /// Deceleration, counts/s^2.
    pub dec: f64,
    /// Maximum speed, counts/s.
    pub vmax: f64,
    /// Power stage enabled.
    pub enabled: bool,
    /// Mechanically stalled (fault).
    pub stalled: bool,
    /// Last positioning move arrived and settled.
    pub target_reached: bool,
    /// A limit stopped the motor.
    pub limit_hit: bool,
    /// Position limits (counts) and whether enabled.
    pub limits: (f64, f64, bool),
    settle_left_s: Option<f64>,
    home_shift: f64,
    counts_per_rev: f64,
    backlash_counts: f64,
    pos_error_counts: f64,
    settle_s: f64,
    coast_decel: f64,
}

impl Motor {
    /// A motor at rest at 0, disabled, with the power-on defaults of the drive.
    pub fn new(
        counts_per_rev: f64,
        backlash_counts: f64,
        pos_error_counts: f64,
        settle_s: f64,
        coast_rev_s2: f64,
    ) -> Self {
        Self {
            pos: 0.0,
            vel: 0.0,
            out_pos: 0.0,
            prev_out_pos: 0.0,
            out_vel: 0.0,
            out_acc: 0.0,
            mode: MotorMode::Idle,
            target: 0.0,
            acc: 30.0 * counts_per_rev,
            dec: 30.0 * counts_per_rev,
            vmax: 5000.0 / 60.0 * counts_per_rev,
            enabled: false,
            stalled: false,
            target_reached: true,
            limit_hit: false,
            limits: (f64::from(i32::MIN), f64::from(i32::MAX), false),
            settle_left_s: None,
            home_shift: 0.0,
            counts_per_rev,
            backlash_counts,
            pos_error_counts,
            settle_s,
            coast_decel: coast_rev_s2 * counts_per_rev,
        }
    }

    /// Counts per motor revolution.
    pub fn counts_per_rev(&self) -> f64 {
        self.counts_per_rev
    }

    /// Set AC in motor rev/s^2.
    pub fn set_acc_rev_s2(&mut self, v: f64) {
        self.acc = v * self.counts_per_rev;
    }

    /// Set DEC in motor rev/s^2.
    pub fn set_dec_rev_s2(&mut self, v: f64) {
        self.dec = v * self.counts_per_rev;
    }

    /// Set SP in motor rpm.
    pub fn set_speed_rpm(&mut self, v: f64) {
        self.vmax = v / 60.0 * self.counts_per_rev;
    }

    /// Velocity in motor rpm.
    pub fn rpm(&self) -> f64 {
        self.vel * 60.0 / self.counts_per_rev
    }

    /// Start a positioning move to the loaded target.
    pub fn start_move(&mut self) {
        self.mode = MotorMode::Position;
        self.target_reached = false;
        self.limit_hit = false;
        self.settle_left_s = None;
    }

    /// Velocity mode at `rpm`.
    pub fn start_velocity(&mut self, rpm: f64) {
        self.mode = MotorMode::Velocity {
            target_cps: rpm / 60.0 * self.counts_per_rev,
        };
        self.target_reached = false;
        self.limit_hit = false;
    }

    /// Whether the motor is moving or has a move pending.
    pub fn moving(&self) -> bool {
        self.vel != 0.0 || (self.mode == MotorMode::Position && !self.target_reached)
    }

    /// Set the actual position (HO): the encoder reading shifts, nothing moves.
    pub fn set_home(&mut self, counts: f64) {
        let shift = counts - self.pos;
        self.pos += shift;
        self.out_pos += shift;
        self.prev_out_pos += shift;
        self.target += shift;
        self.home_shift += shift;
    }

    /// Output position in counts since power-on (independent of `HO`): what the physics uses.
    pub fn physical_out_counts(&self) -> f64 {
        self.out_pos - self.home_shift
    }

    fn ramp(&mut self, v_des: f64, dt: f64) {
        if v_des > self.vel {
            let a = if self.vel >= 0.0 { self.acc } else { self.dec };
            self.vel = (self.vel + a * dt).min(v_des);
        } else if v_des < self.vel {
            let a = if self.vel <= 0.0 { self.acc } else { self.dec };
            self.vel = (self.vel - a * dt).max(v_des);
        }
    }

    /// Advance by `dt` seconds.
    pub fn step(&mut self, dt: f64, rng: &mut ChaCha8Rng) -> StepEvents {
        let mut ev = StepEvents::default();
        if self.stalled {
            self.vel = 0.0;
        } else if !self.enabled {
            let dv = self.coast_decel * dt;
            self.vel = if self.vel.abs() <= dv {
                0.0
            } else {
                self.vel - dv * self.vel.signum()
            };
            self.pos += self.vel * dt;
        } else {
            match self.mode {
                MotorMode::Idle => {
                    self.ramp(0.0, dt);
                    self.pos += self.vel * dt;
                }
                MotorMode::Velocity { target_cps } => {
                    self.ramp(target_cps, dt);
                    self.pos += self.vel * dt;
                }
                MotorMode::Position => {
                    if let Some(left) = self.settle_left_s.as_mut() {
                        *left -= dt;
                        if *left <= 0.0 {
                            self.settle_left_s = None;
                            self.target_reached = true;
                            ev.arrived = true;
                            self.mode = MotorMode::Idle;
                        }
                    } else {
                        let d = self.target - self.pos;
                        let v_des = d.signum() * self.vmax.min((2.0 * self.dec * d.abs()).sqrt());
                        self.ramp(v_des, dt);
                        let new_pos = self.pos + self.vel * dt;
                        let d_new = self.target - new_pos;
                        if d_new.abs() < 0.5 || d_new.signum() != d.signum() {
                            let err: f64 = rng.sample(StandardNormal);
                            self.pos = self.target + (err * self.pos_error_counts).round();
                            self.vel = 0.0;
                            self.settle_left_s = Some(self.settle_s);
                        } else {
                            self.pos = new_pos;
                        }
                    }
                }
            }
        }
        let (lo, hi, on) = self.limits;
        if on && !self.stalled && (self.pos > hi || self.pos < lo) && self.vel != 0.0 {
            self.pos = self.pos.clamp(lo, hi);
            self.vel = 0.0;
            self.mode = MotorMode::Idle;
            self.limit_hit = true;
            ev.limit_hit = true;
        }
        let half = self.backlash_counts / 2.0;
        if self.pos - self.out_pos > half {
            self.out_pos = self.pos - half;
        } else if self.pos - self.out_pos < -half {
            self.out_pos = self.pos + half;
        }
        let out_vel = (self.out_pos - self.prev_out_pos) / dt;
        self.out_acc = (out_vel - self.out_vel) / dt;
        self.out_vel = out_vel;
        self.prev_out_pos = self.out_pos;
        ev
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn trapezoidal_move_respects_limits_and_arrives() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut m = Motor::new(3000.0, 0.0, 0.0, 0.02, 100.0);
        m.enabled = true;
        m.set_acc_rev_s2(10.0);
        m.set_dec_rev_s2(10.0);
        m.set_speed_rpm(1200.0); // 20 rev/s = 60000 counts/s
        m.target = 300_000.0;
        m.start_move();
        let dt = 0.0005;
        let mut t = 0.0;
        let mut vmax_seen: f64 = 0.0;
        let mut arrived_at = None;
        while t < 10.0 {
            let ev = m.step(dt, &mut rng);
            t += dt;
            vmax_seen = vmax_seen.max(m.vel);
            if ev.arrived {
                arrived_at = Some(t);
                break;
            }
        }
        // accelerate 2 s (to 20 rev/s), cruise, decelerate 2 s: 100 rev = 2*20 + cruise 60 rev / 20 = 3 s
        let t_arr = arrived_at.unwrap();
        assert!((t_arr - 7.02).abs() < 0.05, "arrived at {t_arr}");
        assert!(vmax_seen <= 60_000.0 + 1e-6);
        assert!((m.pos - 300_000.0).abs() < 1e-9);
        assert!(m.target_reached && !m.moving());
    }

    #[test]
    fn retargeting_a_running_move_keeps_the_speed_and_the_end_decelerates_to_rest() {
        // A bounded spin: cruise at SP towards a target, moved on while running.
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut m = Motor::new(4096.0, 0.0, 0.0, 0.0, 100.0);
        m.enabled = true;
        m.set_acc_rev_s2(100.0);
        m.set_dec_rev_s2(100.0);
        m.set_speed_rpm(467.0);
        let vmax = 467.0 / 60.0 * 4096.0;
        m.target = 3.0 * vmax; // 3 s ahead
        m.start_move();
        let dt = 0.001;
        for _ in 0..1000 {
            m.step(dt, &mut rng);
        }
        assert!((m.vel - vmax).abs() < 1e-6, "cruising: {}", m.vel);
        for _ in 0..5 {
            m.target = m.pos + 3.0 * vmax;
            m.start_move();
            for _ in 0..1000 {
                m.step(dt, &mut rng);
                assert!((m.vel - vmax).abs() < 1e-6, "speed kept: {}", m.vel);
            }
        }
        // Nobody moves the target on: rest after 3 s plus half the deceleration time.
        m.target = m.pos + 3.0 * vmax;
        m.start_move();
        let mut t = 0.0;
        while m.vel != 0.0 && t < 10.0 {
            m.step(dt, &mut rng);
            t += dt;
        }
        let expect = 3.0 + vmax / m.dec / 2.0;
        assert!(
            (t - expect).abs() < 0.01,
            "at rest after {t} s, expected {expect}"
        );
        for _ in 0..1000 {
            m.step(dt, &mut rng);
        }
        assert!(m.vel == 0.0 && m.target_reached, "{}", m.vel);
    }

    #[test]
    fn backlash_lags_the_output() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut m = Motor::new(3000.0, 20.0, 0.0, 0.0, 100.0);
        m.enabled = true;
        m.target = 1000.0;
        m.start_move();
        for _ in 0..20_000 {
            m.step(0.0005, &mut rng);
        }
        assert!((m.pos - 1000.0).abs() < 1e-9);
        assert!((m.out_pos - 990.0).abs() < 1e-9);
    }
}
