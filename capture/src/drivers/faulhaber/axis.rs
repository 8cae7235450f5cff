//! One gimbal axis: a drive node plus its configuration, in degrees.
//!
//! Conversion: `angle_deg = direction * counts / counts_per_degree + zero_offset_deg`,
//! and motor rpm from an output rate: `rpm = direction * rate_dps * 60 * counts_per_degree
//! / counts_per_rev` (for Z, 250 deg/s * 60 * 14 / 360 = 583.3 rpm, as in the thesis).
//!
//! Bounded spins ([`Axis::start_bounded_spin`], [`Axis::extend_spin`]): instead of velocity
//! mode (`V<rpm>`, which turns until told otherwise), Z spins as a positioning move with
//! maximum speed `SP` = the spin rpm to a target a fixed time ahead at that rate. The
//! recorder moves the target on while it lives; if it dies, the drive reaches the last
//! target and decelerates to rest by itself.

use std::sync::MutexGuard;
use std::time::Duration;

use super::line::{DriveSetup, FaulhaberLine, SharedLine};
use super::reply::DriveStatus;
use crate::error::{Error, Result};

/// Everything an [`Axis`] needs to know about its gimbal.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisParams {
    /// Axis name (`x`, `y`, `z`).
    pub name: String,
    /// Node number on its line.
    pub node: u8,
    /// Encoder counts per output degree.
    pub counts_per_degree: f64,
    /// Encoder counts per motor revolution.
    pub counts_per_rev: f64,
    /// +1 or -1: sign of counts relative to a positive (right-handed) gimbal rotation.
    pub direction: f64,
    /// Gimbal angle when the encoder reads 0, degrees.
    pub zero_offset_deg: f64,
    /// Software limits `(min, max)`, degrees; `None` for a continuous axis (Z).
    pub limits_deg: Option<(f64, f64)>,
    /// Largest allowed |rate|, deg/s (velocity mode).
    pub max_rate_dps: f64,
    /// Drive setup sent by [`Axis::init`] (limits filled in from `limits_deg`).
    pub setup: DriveSetup,
    /// Margin beyond the software limits for the drive's own limits, degrees.
    pub drive_limit_margin_deg: f64,
}

/// A handle on one drive of a (possibly shared) line, in degrees.
#[derive(Clone)]
pub struct Axis {
    line: SharedLine,
    params: AxisParams,
}

impl Axis {
    /// An axis on `line` with `params`.
    pub fn new(line: SharedLine, params: AxisParams) -> Self {
        Self { line, params }
    }

    /// The axis configuration.
    pub fn params(&self) -> &AxisParams {
        &self.params
    }

    /// Use a measured gear ratio from now on (encoder counts per output degree): every angle
    /// and rate converts with it. The encoder zero stays where it is, so the angle reported
    /// for the current position changes by the ratio's correction.
    pub fn set_counts_per_degree(&mut self, counts_per_degree: f64) {
        self.params.counts_per_degree = counts_per_degree;
    }

    /// The axis name.
    pub fn name(&self) -> &str {
        &self.params.name
    }

    fn lock(&self) -> Result<MutexGuard<'_, FaulhaberLine>> {
        self.line.lock().map_err(|_| Error::LockPoisoned {
            what: format!("axis {}: line", self.params.name),
        })
    }

    /// Counts for a gimbal angle, without limit checks.
    pub fn counts_for(&self, angle_deg: f64) -> i64 {
        let p = &self.params;
        ((angle_deg - p.zero_offset_deg) * p.counts_per_degree * p.direction).round() as i64
    }

    /// Gimbal angle for encoder counts.
    pub fn angle_for(&self, counts: i64) -> f64 {
        let p = &self.params;
        p.direction * counts as f64 / p.counts_per_degree + p.zero_offset_deg
    }

    /// Motor rpm for an output rate (deg/s), rounded to the drive's integer rpm.
    pub fn rpm_for(&self, rate_dps: f64) -> i64 {
        let p = &self.params;
        (p.direction * rate_dps * 60.0 * p.counts_per_degree / p.counts_per_rev).round() as i64
    }

    /// Output rate (deg/s) for motor rpm.
    pub fn rate_for(&self, rpm: i64) -> f64 {
        let p = &self.params;
        p.direction * rpm as f64 * p.counts_per_rev / (60.0 * p.counts_per_degree)
    }

    /// Check `target_deg` against the software limits (nothing is sent).
    pub fn check_limits(&self, target_deg: f64) -> Result<()> {
        if let Some((min_deg, max_deg)) = self.params.limits_deg {
            let eps = 1e-9;
            if !target_deg.is_finite() || target_deg < min_deg - eps || target_deg > max_deg + eps {
                return Err(Error::Limit {
                    axis: self.params.name.clone(),
                    target_deg,
                    min_deg,
                    max_deg,
                });
            }
        }
        Ok(())
    }

    /// Initialise the drive (answer mode, velocity source, profile, drive limits, enable).
    pub fn init(&self) -> Result<()> {
        let mut setup = self.params.setup.clone();
        setup.limits_counts = self.params.limits_deg.and_then(|(lo, hi)| {
            let m = self.params.drive_limit_margin_deg;
            let a = self.counts_for(lo - m);
            let b = self.counts_for(hi + m);
            let (lo_c, hi_c) = (a.min(b), a.max(b));
            (lo_c < 0 && hi_c > 0).then_some((lo_c, hi_c))
        });
        let node = self.params.node;
        self.lock()?.init_drive(node, &setup)
    }

    /// Start a move to `target_deg` (limits checked first). Does not wait.
    pub fn start_move_to(&self, target_deg: f64) -> Result<()> {
        self.check_limits(target_deg)?;
        let counts = self.counts_for(target_deg);
        let node = self.params.node;
        self.lock()?.start_absolute(node, counts)
    }

    /// Start a move by `delta_deg` from the last commanded target (limits checked first).
    pub fn start_move_by(&self, delta_deg: f64) -> Result<()> {
        let node = self.params.node;
        let last = self.lock()?.last_target(node)?;
        let target_deg = self.angle_for(last) + delta_deg;
        self.start_move_to(target_deg)
    }

    /// Wait for the started move to arrive; returns the encoder angle, degrees.
    pub fn wait_arrival(&self, timeout: Duration) -> Result<f64> {
        let node = self.params.node;
        let counts = self.lock()?.wait_arrival(node, timeout)?;
        Ok(self.angle_for(counts))
    }

    /// Move to `target_deg` and wait; returns the encoder angle, degrees.
    pub fn move_to(&self, target_deg: f64, timeout: Duration) -> Result<f64> {
        self.start_move_to(target_deg)?;
        self.wait_arrival(timeout)
    }

    /// Actual encoder angle, degrees.
    pub fn position_deg(&self) -> Result<f64> {
        let node = self.params.node;
        let c = self.lock()?.position(node)?;
        Ok(self.angle_for(c))
    }

    /// Actual output rate, deg/s.
    pub fn rate_dps(&self) -> Result<f64> {
        let node = self.params.node;
        let rpm = self.lock()?.velocity_rpm(node)?;
        Ok(self.rate_for(rpm))
    }

    /// Drive status.
    pub fn status(&self) -> Result<DriveStatus> {
        let node = self.params.node;
        self.lock()?.status(node)
    }

    /// Start spinning at `rate_dps` (velocity mode) and arm the `v` notification.
    /// Returns the rate actually commanded (the drive takes integer rpm).
    pub fn start_spin(&self, rate_dps: f64) -> Result<f64> {
        self.check_rate(rate_dps)?;
        let rpm = self.rpm_for(rate_dps);
        let node = self.params.node;
        let mut line = self.lock()?;
        line.notify_velocity(node, rpm)?;
        line.set_velocity(node, rpm)?;
        Ok(self.rate_for(rpm))
    }

    fn check_rate(&self, rate_dps: f64) -> Result<()> {
        let max = self.params.max_rate_dps;
        if !rate_dps.is_finite() || rate_dps.abs() > max {
            return Err(Error::Limit {
                axis: format!("{} (rate, deg/s)", self.params.name),
                target_deg: rate_dps,
                min_deg: -max,
                max_deg: max,
            });
        }
        Ok(())
    }

    /// Start a bounded spin at `rate_dps` from the axis angle `from_deg`: arm the `v`
    /// notification, `SP` = |rpm|, then a positioning move to the angle reached after
    /// `horizon_s` at the commanded rate. Returns the rate actually commanded (integer
    /// rpm, the same as [`start_spin`](Self::start_spin) would command). A zero rate is
    /// `V0` (decelerate to rest).
    pub fn start_bounded_spin(&self, rate_dps: f64, from_deg: f64, horizon_s: f64) -> Result<f64> {
        self.check_rate(rate_dps)?;
        let rpm = self.rpm_for(rate_dps);
        if rpm == 0 {
            return self.start_spin(0.0);
        }
        let cmd = self.rate_for(rpm);
        let target = self.counts_for(from_deg + cmd * horizon_s);
        let node = self.params.node;
        let mut line = self.lock()?;
        line.notify_velocity(node, rpm)?;
        line.set_max_speed(node, rpm)?;
        line.retarget(node, target)?;
        Ok(cmd)
    }

    /// Move the target of a bounded spin at `cmd_dps` (as returned by
    /// [`start_bounded_spin`](Self::start_bounded_spin)) to `horizon_s` ahead of
    /// `from_deg`. The drive keeps its speed.
    pub fn extend_spin(&self, cmd_dps: f64, from_deg: f64, horizon_s: f64) -> Result<()> {
        let target = self.counts_for(from_deg + cmd_dps * horizon_s);
        let node = self.params.node;
        self.lock()?.retarget(node, target)
    }

    /// Wait until the spin started by [`start_spin`](Self::start_spin) reaches its rate;
    /// returns the actual rate, deg/s.
    pub fn wait_rate(&self, timeout: Duration) -> Result<f64> {
        let node = self.params.node;
        let rpm = self.lock()?.wait_velocity(node, timeout)?;
        Ok(self.rate_for(rpm))
    }

    /// Decelerate to a stop (`V0`) and wait for it.
    pub fn stop_spin(&self, timeout: Duration) -> Result<f64> {
        self.start_spin(0.0)?;
        self.wait_rate(timeout)
    }

    /// Set the current position as `angle_deg` (`HO<n>`).
    pub fn set_home(&self, angle_deg: f64) -> Result<()> {
        let counts = self.counts_for(angle_deg);
        let node = self.params.node;
        self.lock()?.home(node, Some(counts))
    }

    /// Enable the power stage.
    pub fn enable(&self) -> Result<()> {
        let node = self.params.node;
        self.lock()?.enable(node)
    }

    /// Disable the power stage.
    pub fn disable(&self) -> Result<()> {
        let node = self.params.node;
        self.lock()?.disable(node)
    }

    /// Actual velocity, motor rpm, as the drive reports it (`GV`).
    pub fn velocity_rpm(&self) -> Result<i64> {
        let node = self.params.node;
        self.lock()?.velocity_rpm(node)
    }

    /// The line's device name and the node, for messages (`drive_z node 3`).
    pub fn describe_drive(&self) -> String {
        let line = self
            .line
            .lock()
            .map_or_else(|_| "?".to_string(), |l| l.device().to_string());
        format!("{line} node {}", self.params.node)
    }

    /// Time a trapezoidal move of `delta_deg` takes with this axis's profile, seconds.
    pub fn move_time_s(&self, delta_deg: f64) -> f64 {
        let p = &self.params;
        crate::motion::trapezoid_time_s(
            delta_deg.abs() * p.counts_per_degree / p.counts_per_rev,
            f64::from(p.setup.sp) / 60.0,
            f64::from(p.setup.ac),
            f64::from(p.setup.dec),
        )
    }
}
