//! Fits of `raw = S * ref + b` per sensor, instrument and range.
//!
//! - [`rig`]: known references from the rig, weighted linear least squares with covariance.
//! - [`gravity_norm`]: rig-free accelerometer fit to |calibrated| = g (Tedaldi 2014) and gyro
//!   fit by integrating rotations between static poses.
//! - [`ferraris`]: six faces plus one full turn about each axis (Ferraris 1995, as in imucal).
//!
//! Every fit returns a [`Calibration`] or an [`crate::Error`] saying why the data cannot
//! determine the parameters. Inputs are per-window statistics ([`WindowMean`]); flagged windows
//! are left out and listed in the fit's `skipped`.

pub mod calibration;
pub mod chi2;
pub mod ferraris;
pub mod geometry_fusion;
pub mod gravity_norm;
pub(crate) mod lm;
pub mod rig;
pub mod rig_geometry;
pub mod rounding;
pub mod shared_errors;
pub mod spin_tilt;
pub mod window_noise;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

pub use calibration::{CONVENTION, Calibration, CalibrationMeta, Instrument, Method, SessionZRate};

use crate::segment::{Window, WindowFlags, WindowKind};
use crate::stats::{Welford3, WindowStats};

/// A window reduced to what the fits need: its statistics, kind, label and flags.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowMean {
    /// Window label.
    pub label: String,
    /// Static or spin.
    pub kind: WindowKind,
    /// Start and end (ns).
    pub span_ns: (i64, i64),
    /// Accelerometer statistics.
    pub accel: Welford3,
    /// Gyroscope statistics.
    pub gyro: Welford3,
    /// Window flags (clipped, dropped and stats counters merged).
    pub flags: WindowFlags,
}

impl WindowMean {
    /// Combines a window with its accumulated statistics.
    pub fn new(window: &Window, stats: &WindowStats) -> Self {
        let mut flags = window.flags;
        flags.clipped = flags.clipped.max(stats.clipped);
        flags.dropped = flags.dropped.max(stats.dropped);
        Self {
            label: window.label.clone(),
            kind: window.kind,
            span_ns: (window.start_ns, window.end_ns),
            accel: stats.accel,
            gyro: stats.gyro,
            flags,
        }
    }

    /// True when the window is clean and has samples.
    pub fn is_usable(&self) -> bool {
        self.flags.is_clean() && self.accel.count() > 0
    }
}

/// A window left out of a fit and why.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Skipped {
    /// Window label.
    pub label: String,
    /// Reasons (from [`WindowFlags::reasons`]).
    pub reasons: Vec<String>,
}

pub(crate) fn skipped_of(label: &str, flags: &WindowFlags, empty: bool) -> Skipped {
    let mut reasons = flags.reasons();
    if empty {
        reasons.push("no samples".to_owned());
    }
    Skipped {
        label: label.to_owned(),
        reasons,
    }
}

/// Result of the rank check on a (weighted) design or Jacobian matrix.
pub(crate) struct RankCheck {
    pub condition: f64,
    /// Indices of parameters in weakly determined directions.
    pub undetermined: Vec<usize>,
}

/// Condition number of the column-equilibrated matrix and the parameters in its weak directions.
pub(crate) fn rank_check(a: &DMatrix<f64>, max_condition: f64) -> RankCheck {
    let n = a.ncols();
    let mut scaled = a.clone();
    for j in 0..n {
        let norm = scaled.column(j).norm();
        if norm > 0.0 {
            scaled.column_mut(j).scale_mut(1.0 / norm);
        }
    }
    let svd = nalgebra::SVD::new(scaled, false, true);
    let sv = &svd.singular_values;
    let smax = sv.iter().copied().fold(0.0, f64::max);
    let mut undetermined = Vec::new();
    let mut smin = f64::INFINITY;
    for (k, &s) in sv.iter().enumerate() {
        smin = smin.min(s);
        let weak = s * max_condition <= smax || s.is_nan();
        if weak && let Some(vt) = &svd.v_t {
            for j in 0..n {
                if vt[(k, j)].abs() > 0.1 && !undetermined.contains(&j) {
                    undetermined.push(j);
                }
            }
        }
    }
    // Columns that are entirely zero never show up in a thin SVD with fewer rows.
    for j in 0..n {
        if a.column(j).norm() == 0.0 && !undetermined.contains(&j) {
            undetermined.push(j);
        }
    }
    if a.nrows() < n {
        smin = 0.0;
    }
    undetermined.sort_unstable();
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    RankCheck {
        condition,
        undetermined,
    }
}
