//! `[geometry]`: the rig's stated uncertainty of its reference geometry, written into the
//! session (`imurig.rig` keys `inclinometer_accuracy_deg`, `spin_axis_std_deg`,
//! `non_orthogonality_std_deg`, `frame_std_deg`, `pointing_std_deg`) so the analyzer's `rig`
//! fit can carry it into the uncertainty it reports (docs/NOISE.md, "Rig geometry"). Every
//! key is optional; the defaults follow from the instruments:
//!
//! - `inclinometer_accuracy_deg` (default 0.03): zero-offset accuracy of the loop (fork)
//!   inclinometer, 1-sigma per axis. Homing levels the fork with it, so every pose is tilted
//!   by that offset.
//! - `spin_axis_std_deg` (default `2 x inclinometer_accuracy_deg`): the Z (spin) axis against
//!   gravity, per axis (the base tilt is not measured).
//! - `non_orthogonality_std_deg` (default 0.03): each of the Z-X and X-Y non-orthogonalities.
//! - `frame_std_deg` (default 0): any further rotation of the reference frame common to every
//!   window. The three above are the rig's geometry; the analyzer maps them through each
//!   window's joint angles, so the common rotation they make is already in them.
//! - `pointing_std_deg` (default 0.01): each pose's own error of the encoder angles against
//!   the output (backlash, positioning), degrees, as far as it repeats in every run (the
//!   analyzer shares it between the pose's windows in all pooled runs).
//! - `run_pointing_std_deg` (default 0): the part of each pose's pointing error a run has on
//!   its own (how its positioning loop and homing came out: the level read at home, the side
//!   a correction leaves the backlash on), degrees; shared within a run, independent between
//!   runs.
//! - `wobble_std_deg` (default 0: none stated): each component of the base's rocking at
//!   250 deg/s of Z, about an axis turning with the table (it grows as the rate squared);
//!   the rocking adds a rate across the spin axis that the gyro references do not carry.

use serde::{Deserialize, Serialize};

/// `[geometry]` as written (all optional).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryConfig {
    /// Zero-offset accuracy of the loop inclinometer, degrees (1-sigma per axis).
    #[serde(default)]
    pub inclinometer_accuracy_deg: Option<f64>,
    /// Common reference-frame rotation, degrees (1-sigma per axis).
    #[serde(default)]
    pub frame_std_deg: Option<f64>,
    /// Spin axis against the gravity frame, degrees (1-sigma per axis).
    #[serde(default)]
    pub spin_axis_std_deg: Option<f64>,
    /// Pointing error of each pose that repeats in every run, degrees (1-sigma).
    #[serde(default)]
    pub pointing_std_deg: Option<f64>,
    /// The part of each pose's pointing error a run has on its own, degrees (1-sigma).
    #[serde(default)]
    pub run_pointing_std_deg: Option<f64>,
    /// Each of the Z-X and X-Y non-orthogonalities, degrees (1-sigma).
    #[serde(default)]
    pub non_orthogonality_std_deg: Option<f64>,
    /// Each table-frame component of the base wobble at 250 deg/s of Z, degrees (1-sigma).
    #[serde(default)]
    pub wobble_std_deg: Option<f64>,
}

/// Default zero-offset accuracy of the loop inclinometer, degrees.
pub const DEFAULT_INCLINOMETER_ACCURACY_DEG: f64 = 0.03;

/// Default 1-sigma of each non-orthogonality of the axes, degrees.
pub const DEFAULT_NON_ORTHOGONALITY_STD_DEG: f64 = 0.03;

/// Default 1-sigma of a pose's own pointing error (encoders against the output), degrees.
pub const DEFAULT_POINTING_STD_DEG: f64 = 0.01;

/// The budget with the defaults applied, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryBudgetDeg {
    /// Common reference-frame rotation.
    pub frame_std_deg: f64,
    /// Spin axis against the gravity frame.
    pub spin_axis_std_deg: f64,
    /// Pointing error of each pose that repeats in every run.
    pub pointing_std_deg: f64,
    /// The part of each pose's pointing error a run has on its own.
    pub run_pointing_std_deg: f64,
    /// Zero-offset accuracy of the loop inclinometer, per axis.
    pub inclinometer_accuracy_deg: f64,
    /// Each non-orthogonality of the axes.
    pub non_orthogonality_std_deg: f64,
    /// Each component of the base wobble at 250 deg/s.
    pub wobble_std_deg: f64,
}

impl GeometryConfig {
    /// The values with the defaults of the module docs.
    pub fn budget(&self) -> GeometryBudgetDeg {
        let acc = self
            .inclinometer_accuracy_deg
            .unwrap_or(DEFAULT_INCLINOMETER_ACCURACY_DEG);
        GeometryBudgetDeg {
            frame_std_deg: self.frame_std_deg.unwrap_or(0.0),
            spin_axis_std_deg: self.spin_axis_std_deg.unwrap_or(2.0 * acc),
            pointing_std_deg: self.pointing_std_deg.unwrap_or(DEFAULT_POINTING_STD_DEG),
            run_pointing_std_deg: self.run_pointing_std_deg.unwrap_or(0.0),
            inclinometer_accuracy_deg: acc,
            non_orthogonality_std_deg: self
                .non_orthogonality_std_deg
                .unwrap_or(DEFAULT_NON_ORTHOGONALITY_STD_DEG),
            wobble_std_deg: self.wobble_std_deg.unwrap_or(0.0),
        }
    }

    /// Checks every given value is a finite number >= 0 (message names the key).
    pub fn validate(&self) -> std::result::Result<(), crate::check::Problem> {
        for (k, v) in [
            ("inclinometer_accuracy_deg", self.inclinometer_accuracy_deg),
            ("frame_std_deg", self.frame_std_deg),
            ("spin_axis_std_deg", self.spin_axis_std_deg),
            ("pointing_std_deg", self.pointing_std_deg),
            ("run_pointing_std_deg", self.run_pointing_std_deg),
            ("non_orthogonality_std_deg", self.non_orthogonality_std_deg),
            ("wobble_std_deg", self.wobble_std_deg),
        ] {
            if let Some(v) = v
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(crate::check::Problem::Geometry { field: k, got: v });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_follow_the_inclinometer() {
        let b = GeometryConfig::default().budget();
        assert!(b.frame_std_deg.abs() < 1e-12);
        assert!((b.inclinometer_accuracy_deg - 0.03).abs() < 1e-12);
        assert!((b.spin_axis_std_deg - 0.06).abs() < 1e-12);
        assert!((b.non_orthogonality_std_deg - 0.03).abs() < 1e-12);
        assert!((b.pointing_std_deg - 0.01).abs() < 1e-12);
        let g = GeometryConfig {
            inclinometer_accuracy_deg: Some(0.01),
            pointing_std_deg: Some(0.0),
            ..GeometryConfig::default()
        };
        let b = g.budget();
        assert!((b.inclinometer_accuracy_deg - 0.01).abs() < 1e-12);
        assert!((b.spin_axis_std_deg - 0.02).abs() < 1e-12);
        assert!(b.pointing_std_deg.abs() < 1e-12);
        let bad = GeometryConfig {
            frame_std_deg: Some(-1.0),
            ..GeometryConfig::default()
        };
        let problem = bad.validate().unwrap_err();
        assert_eq!(
            problem,
            crate::check::Problem::Geometry {
                field: "frame_std_deg",
                got: -1.0
            }
        );
        assert!(problem.to_string().starts_with("geometry.frame_std_deg: "));
    }
}
