//! The session clock: log times of every message, and how the recorder lets time pass.
//!
//! - On real hardware (and on `sim-devices` pseudo-terminals) it is the host's monotonic
//!   clock, nanoseconds since the session started; ticks sleep.
//! - On the in-process simulator it is the simulator's virtual clock: in fast mode a tick
//!   advances it (as fast as the host computes the physics), in real-time mode a tick sleeps
//!   and then catches the simulator up with the wall clock.

use std::time::{Duration, Instant};

use crate::error::Result;
use crate::sim::SimHandle;

/// Where log times come from and how ticks pass.
#[derive(Clone)]
pub enum SessionClock {
    /// The simulator's virtual clock.
    Virtual {
        /// The simulated rig.
        sim: SimHandle,
        /// Paced to the wall clock (`--realtime`) instead of fast.
        paced: bool,
    },
    /// Host time since `origin`.
    Wall {
        /// Session start.
        origin: Instant,
    },
}

impl SessionClock {
    /// A host clock starting now.
    pub fn wall() -> Self {
        Self::Wall {
            origin: Instant::now(),
        }
    }

    /// Now, ns on the session clock.
    pub fn now_ns(&self) -> Result<u64> {
        match self {
            Self::Virtual { sim, .. } => Ok(sim.now_ns()?),
            Self::Wall { origin } => Ok(u64::try_from(origin.elapsed().as_nanos()).unwrap_or(0)),
        }
    }

    /// True when time only passes when the recorder advances it.
    pub fn is_fast(&self) -> bool {
        matches!(self, Self::Virtual { paced: false, .. })
    }

    /// Let `dt` pass.
    pub fn tick(&self, dt: Duration) -> Result<()> {
        match self {
            Self::Virtual { sim, paced: false } => {
                let now = sim.now_ns()?;
                Ok(sim.advance_to(now + u64::try_from(dt.as_nanos()).unwrap_or(0))?)
            }
            Self::Virtual { sim, paced: true } => {
                std::thread::sleep(dt);
                let mut rig = sim.lock()?;
                let target = rig.wall_target_ns();
                rig.advance_to(target);
                Ok(())
            }
            Self::Wall { .. } => {
                std::thread::sleep(dt);
                Ok(())
            }
        }
    }
}
