//! Segmentation: the [`Window`] type, the streaming signal segmenter ([`detector`]), the
//! [`binner`] that accumulates statistics per window, and the
//! tools for marker-based windows ([`markers`]: margin trimming, motion flags, and the comparison
//! of marker windows with signal windows).
//!
//! A window with clipped samples, dropped samples, detected motion or too little remaining
//! duration is *flagged*: the fits leave it out and list it.

pub mod binner;
pub mod detector;
pub mod markers;

use serde::{Deserialize, Serialize};

pub use binner::WindowBinner;
pub use detector::{
    Segmentation, SegmenterConfig, SignalSegmenter, ThresholdMode, ThresholdSource,
};
pub use markers::{
    Disagreement, Margins, MotionLimits, compare_windows, flag_motion, trim_marker_windows,
};

/// What the rig (or the hand) was doing during a window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WindowKind {
    /// Sensor at rest: the accelerometer sees gravity only, the gyro sees bias and earth rate.
    Static,
    /// Steady rotation at a constant rate.
    Spin,
}

/// Reasons a window is not fit for calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct WindowFlags {
    /// Samples with a clipped (saturated) axis.
    pub clipped: u64,
    /// Samples missing (sequence or time-stamp gaps).
    pub dropped: u64,
    /// Motion detected inside a window that should be static or steady.
    pub motion: bool,
    /// Too short after trimming margins.
    pub short: bool,
}

impl WindowFlags {
    /// True when nothing is wrong with the window.
    pub fn is_clean(&self) -> bool {
        self.clipped == 0 && self.dropped == 0 && !self.motion && !self.short
    }

    /// Human-readable list of the problems, empty when clean.
    pub fn reasons(&self) -> Vec<String> {
        let mut r = Vec::new();
        if self.clipped > 0 {
            r.push(format!("{} clipped samples", self.clipped));
        }
        if self.dropped > 0 {
            r.push(format!("{} dropped samples", self.dropped));
        }
        if self.motion {
            r.push("motion".to_owned());
        }
        if self.short {
            r.push("too short".to_owned());
        }
        r
    }
}

/// A time interval of one kind, with a label and flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// Static or spin.
    pub kind: WindowKind,
    /// First time stamp inside the window (ns, inclusive).
    pub start_ns: i64,
    /// Last time stamp inside the window (ns, inclusive).
    pub end_ns: i64,
    /// Label: the plan step or pose name from markers, or `static_<i>` / `spin_<i>` from signals.
    pub label: String,
    /// Problems found in the window.
    pub flags: WindowFlags,
}

impl Window {
    /// A clean window.
    pub fn new(kind: WindowKind, start_ns: i64, end_ns: i64, label: impl Into<String>) -> Self {
        Self {
            kind,
            start_ns,
            end_ns,
            label: label.into(),
            flags: WindowFlags::default(),
        }
    }

    /// Duration in nanoseconds (end minus start).
    pub fn duration_ns(&self) -> i64 {
        self.end_ns - self.start_ns
    }

    /// Overlap with another window in nanoseconds (0 when disjoint).
    pub fn overlap_ns(&self, other: &Window) -> i64 {
        (self.end_ns.min(other.end_ns) - self.start_ns.max(other.start_ns)).max(0)
    }

    /// True when the window is fit for calibration.
    pub fn is_usable(&self) -> bool {
        self.flags.is_clean()
    }
}
