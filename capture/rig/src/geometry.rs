//! `[geometry]`: the rig's stated uncertainty of its reference geometry, written into the
//! session (`imurig.rig` keys `frame_std_deg`, `spin_axis_std_deg`, `pointing_std_deg`) so the
//! analyzer's `rig` fit can add it to the uncertainty it reports (its README, "Uncertainty
//! budget"). Every key is optional; the defaults follow from the instruments:
//!
//! - `inclinometer_accuracy_deg` (default 0.03): zero-offset accuracy of the loop (fork)
//!   inclinometer, 1-sigma per axis. Homing levels the fork with it, so the whole reference
//!   frame is off by that offset.
//! - `frame_std_deg` (default `inclinometer_accuracy_deg`): a rotation of the reference frame
//!   common to every window (the home level).
//! - `spin_axis_std_deg` (default `2 x inclinometer_accuracy_deg`): the Z (spin) axis against
//!   the gravity frame: the base tilt is not measured, and at home the fork is levelled at one
//!   Z heading only, so at other headings the tilt of the Z axis shows twice (once directly,
//!   once through the levelling that compensated it).
//! - `pointing_std_deg` (default `motion.tolerance_deg + inclinometer_accuracy_deg`): each
//!   pose's own, independent error: the tolerance the positioning loop leaves, plus the
//!   heading-dependent part of the base tilt and the axes' non-orthogonality, which differ
//!   from pose to pose.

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
    /// Independent pointing error of each pose, degrees (1-sigma).
    #[serde(default)]
    pub pointing_std_deg: Option<f64>,
}

/// Default zero-offset accuracy of the loop inclinometer, degrees.
pub const DEFAULT_INCLINOMETER_ACCURACY_DEG: f64 = 0.03;

/// The budget with the defaults applied, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeometryBudgetDeg {
    /// Common reference-frame rotation.
    pub frame_std_deg: f64,
    /// Spin axis against the gravity frame.
    pub spin_axis_std_deg: f64,
    /// Independent pointing error of each pose.
    pub pointing_std_deg: f64,
}

impl GeometryConfig {
    /// The values with the defaults of the module docs; `tolerance_deg` is the positioning
    /// loop's tolerance (`motion.tolerance_deg`).
    pub fn budget(&self, tolerance_deg: f64) -> GeometryBudgetDeg {
        let acc = self
            .inclinometer_accuracy_deg
            .unwrap_or(DEFAULT_INCLINOMETER_ACCURACY_DEG);
        GeometryBudgetDeg {
            frame_std_deg: self.frame_std_deg.unwrap_or(acc),
            spin_axis_std_deg: self.spin_axis_std_deg.unwrap_or(2.0 * acc),
            pointing_std_deg: self.pointing_std_deg.unwrap_or(tolerance_deg + acc),
        }
    }

    /// Checks every given value is a finite number >= 0 (message names the key).
    pub fn validate(&self) -> std::result::Result<(), crate::check::Problem> {
        for (k, v) in [
            ("inclinometer_accuracy_deg", self.inclinometer_accuracy_deg),
            ("frame_std_deg", self.frame_std_deg),
            ("spin_axis_std_deg", self.spin_axis_std_deg),
            ("pointing_std_deg", self.pointing_std_deg),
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
    fn defaults_follow_the_inclinometer_and_the_tolerance() {
        let b = GeometryConfig::default().budget(0.02);
        assert!((b.frame_std_deg - 0.03).abs() < 1e-12);
        assert!((b.spin_axis_std_deg - 0.06).abs() < 1e-12);
        assert!((b.pointing_std_deg - 0.05).abs() < 1e-12);
        let g = GeometryConfig {
            inclinometer_accuracy_deg: Some(0.01),
            pointing_std_deg: Some(0.0),
            ..GeometryConfig::default()
        };
        let b = g.budget(0.02);
        assert!((b.frame_std_deg - 0.01).abs() < 1e-12);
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
