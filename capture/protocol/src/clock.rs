//! The clock drivers measure their deadlines on, handed to them with their line (the way a
//! robot framework passes its robot clock): the host's monotonic clock on hardware, the
//! simulator's virtual clock on the simulator. It lives here, below both, so that the drivers
//! and the simulator share it without knowing each other.
//!
//! [`Clock`] is the trait, [`ClockHandle`] the shared handle a line carries
//! ([`crate::transport::Transport::clock`]) and the recorder's engine runs on (its log
//! times and its ticks), [`WallClock`] the host clock and [`ClockTime`] a point on a clock
//! (ns since its origin; only comparable with times of the same clock).

use std::io;
use std::ops::{Add, Sub};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A monotonic clock.
pub trait Clock: Send + Sync {
    /// Now, on this clock.
    fn now(&self) -> ClockTime;

    /// Let `dt` go by on this clock, and return once it has: the host clock sleeps; a
    /// virtual clock that moves only when asked (the fast simulator) is moved on by `dt`.
    /// An error means the clock can no longer be moved (a simulator whose state was
    /// poisoned by a panic).
    fn sleep(&self, dt: Duration) -> io::Result<()> {
        std::thread::sleep(dt);
        Ok(())
    }
}

/// A shared clock, as a line and its driver carry it.
pub type ClockHandle = Arc<dyn Clock>;

/// A point in time on one clock: nanoseconds since the clock's origin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct ClockTime(pub u64);

impl ClockTime {
    /// Nanoseconds since the clock's origin.
    pub fn as_ns(self) -> u64 {
        self.0
    }
}

impl Add<Duration> for ClockTime {
    type Output = Self;
    /// Saturating: a deadline beyond the clock's range is "never".
    fn add(self, d: Duration) -> Self {
        Self(
            self.0
                .saturating_add(u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)),
        )
    }
}

impl Sub for ClockTime {
    type Output = Duration;
    /// The time from `rhs` to `self`, zero when `rhs` is later.
    fn sub(self, rhs: Self) -> Duration {
        Duration::from_nanos(self.0.saturating_sub(rhs.0))
    }
}

/// The host's monotonic clock, nanoseconds since it was made.
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    origin: Instant,
}

impl WallClock {
    /// A host clock starting now.
    pub fn new() -> Self {
        Self {
            origin: Instant::now(),
        }
    }

    /// A shared host clock starting now.
    pub fn handle() -> ClockHandle {
        Arc::new(Self::new())
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> ClockTime {
        ClockTime(u64::try_from(self.origin.elapsed().as_nanos()).unwrap_or(u64::MAX))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deadlines_add_and_subtract_without_overflow() {
        let t = ClockTime(5);
        assert_eq!(t + Duration::from_nanos(10), ClockTime(15));
        assert_eq!(ClockTime(u64::MAX - 1) + Duration::MAX, ClockTime(u64::MAX));
        assert_eq!(ClockTime(15) - t, Duration::from_nanos(10));
        assert_eq!(t - ClockTime(15), Duration::ZERO);
        let wall = WallClock::new();
        let a = wall.now();
        assert!(wall.now() >= a);
    }

    #[test]
    fn the_host_clock_sleeps_at_least_the_time_asked() {
        let wall = WallClock::new();
        let a = wall.now();
        wall.sleep(Duration::from_millis(5)).unwrap();
        assert!(wall.now() - a >= Duration::from_millis(5));
    }
}
