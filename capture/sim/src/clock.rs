//! The virtual clock of the simulated rig: nanoseconds since power-on, advanced either as
//! fast as the host can step the physics (fast mode) or paced to the wall clock.

use std::time::{Duration, Instant};

/// How the virtual clock relates to the wall clock.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockMode {
    /// Virtual time advances only when asked to (as fast as possible).
    Fast,
    /// Virtual time follows the wall clock, multiplied by `speed` (1.0 = real time).
    Paced {
        /// Virtual seconds per wall-clock second.
        speed: f64,
    },
}

/// Virtual clock in nanoseconds.
#[derive(Debug, Clone)]
pub struct SimClock {
    now_ns: u64,
    mode: ClockMode,
    wall_origin: Instant,
    virtual_origin_ns: u64,
}

impl SimClock {
    /// A clock at t = 0 in the given mode.
    pub fn new(mode: ClockMode) -> Self {
        Self {
            now_ns: 0,
            mode,
            wall_origin: Instant::now(),
            virtual_origin_ns: 0,
        }
    }

    /// Current virtual time, ns.
    pub fn now_ns(&self) -> u64 {
        self.now_ns
    }

    /// Current virtual time, seconds.
    pub fn now_s(&self) -> f64 {
        self.now_ns as f64 * 1e-9
    }

    /// The clock mode.
    pub fn mode(&self) -> ClockMode {
        self.mode
    }

    /// Switch mode; pacing restarts from the current virtual time.
    pub fn set_mode(&mut self, mode: ClockMode) {
        self.mode = mode;
        self.wall_origin = Instant::now();
        self.virtual_origin_ns = self.now_ns;
    }

    /// Virtual time the wall clock says it should be now (paced mode); in fast mode the
    /// current virtual time.
    pub fn wall_target_ns(&self) -> u64 {
        match self.mode {
            ClockMode::Fast => self.now_ns,
            ClockMode::Paced { speed } => {
                let wall = self.wall_origin.elapsed().as_secs_f64() * speed.max(0.0);
                self.virtual_origin_ns + (wall * 1e9) as u64
            }
        }
    }

    /// Move the clock forward to `t_ns` (never backwards).
    pub(crate) fn set_now(&mut self, t_ns: u64) {
        self.now_ns = self.now_ns.max(t_ns);
    }

    /// Wall-clock duration corresponding to a virtual span (paced mode), zero in fast mode.
    pub fn wall_duration(&self, virtual_ns: u64) -> Duration {
        match self.mode {
            ClockMode::Paced { speed } if speed > 0.0 => {
                Duration::from_secs_f64(virtual_ns as f64 * 1e-9 / speed)
            }
            ClockMode::Fast | ClockMode::Paced { .. } => Duration::ZERO,
        }
    }
}

/// Nanoseconds from seconds (saturating at 0).
pub fn ns_from_s(s: f64) -> u64 {
    if s <= 0.0 {
        0
    } else {
        (s * 1e9).round() as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_clock_only_moves_forward() {
        let mut c = SimClock::new(ClockMode::Fast);
        c.set_now(1_000);
        c.set_now(500);
        assert_eq!(c.now_ns(), 1_000);
        assert_eq!(c.wall_target_ns(), 1_000);
        assert_eq!(ns_from_s(1.5), 1_500_000_000);
        assert_eq!(ns_from_s(-1.0), 0);
    }

    #[test]
    fn paced_clock_follows_wall_time() {
        let c = SimClock::new(ClockMode::Paced { speed: 1000.0 });
        std::thread::sleep(Duration::from_millis(5));
        assert!(c.wall_target_ns() >= 4_000_000_000);
    }
}
