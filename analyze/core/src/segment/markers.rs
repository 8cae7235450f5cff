//! Marker-based windows: trimming settle and ramp margins, flagging motion from window
//! statistics, and comparing marker windows with signal windows.
//!
//! The recorder marks "static window begin/end" and "spin begin/end". Right after a pose is
//! reached the fixture still rings, and right after a spin command the table is still
//! accelerating, so a margin is cut from each end before the window is used.

use serde::{Deserialize, Serialize};

use crate::segment::{Window, WindowKind};
use crate::stats::WindowStats;

/// Margins cut from marker windows (ns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Margins {
    /// Cut from the start of a static window (settling after the move).
    pub static_settle_ns: i64,
    /// Cut from the end of a static window.
    pub static_tail_ns: i64,
    /// Cut from the start of a spin window (ramp up to the commanded rate).
    pub spin_ramp_ns: i64,
    /// Cut from the end of a spin window.
    pub spin_tail_ns: i64,
    /// Shortest window left after trimming; shorter ones are flagged `short`.
    pub min_duration_ns: i64,
}

impl Default for Margins {
    /// 1 s settle, 0.2 s tail, 2 s ramp, 0.2 s tail, 1 s minimum.
    fn default() -> Self {
        Self {
            static_settle_ns: 1_000_000_000,
            static_tail_ns: 200_000_000,
            spin_ramp_ns: 2_000_000_000,
            spin_tail_ns: 200_000_000,
            min_duration_ns: 1_000_000_000,
        }
    }
}

/// Trims the margins from every window. Windows too short afterwards are kept, flagged `short`
/// (and, if nothing is left, collapsed to their midpoint), so they are listed but not fitted.
pub fn trim_marker_windows(windows: &[Window], m: &Margins) -> Vec<Window> {
    windows
        .iter()
        .map(|w| {
            let (head, tail) = match w.kind {
                WindowKind::Static => (m.static_settle_ns, m.static_tail_ns),
                WindowKind::Spin => (m.spin_ramp_ns, m.spin_tail_ns),
            };
            let mut t = w.clone();
            t.start_ns = w.start_ns.saturating_add(head);
            t.end_ns = w.end_ns.saturating_sub(tail);
            if t.end_ns < t.start_ns {
                let mid = w.start_ns + w.duration_ns() / 2;
                t.start_ns = mid;
                t.end_ns = mid;
            }
            if t.duration_ns() < m.min_duration_ns {
                t.flags.short = true;
            }
            t
        })
        .collect()
}

/// Limits for [`flag_motion`], in the units of the samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionLimits {
    /// Largest accelerometer variance magnitude `|(var_x, var_y, var_z)|` of a static window,
    /// e.g. the segmenter's threshold.
    pub static_accel_variance: f64,
    /// Largest gyro standard deviation of a spin window relative to its mean rate magnitude.
    pub spin_rel_std: f64,
    /// Gyro reading at rest, subtracted from the spin mean.
    pub gyro_zero: [f64; 3],
}

/// Sets `flags.motion` when the window's statistics show motion: a static window whose
/// accelerometer variance magnitude exceeds the limit, or a spin window whose rate is not steady.
pub fn flag_motion(window: &mut Window, stats: &WindowStats, limits: &MotionLimits) {
    let moving = match window.kind {
        WindowKind::Static => stats.accel_variance_magnitude() > limits.static_accel_variance,
        WindowKind::Spin => {
            let rate = (stats.gyro.mean() - nalgebra::Vector3::from(limits.gyro_zero)).norm();
            stats.gyro.variance().norm().sqrt() > limits.spin_rel_std * rate
        }
    };
    if moving {
        window.flags.motion = true;
    }
}

/// One way in which marker windows and signal windows disagree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Disagreement {
    /// A marker window overlaps no signal window of its kind (motion, clipping, or a missed step).
    NoSignalWindow {
        /// The marker window.
        marker: Window,
    },
    /// A signal window overlaps no marker window of its kind (an unplanned rest or spin).
    NoMarkerWindow {
        /// The signal window.
        signal: Window,
    },
    /// The best-overlapping windows differ at the start or end by more than the tolerance.
    Boundary {
        /// The marker window.
        marker: Window,
        /// The signal window overlapping it most.
        signal: Window,
        /// signal.start - marker.start (ns).
        start_shift_ns: i64,
        /// signal.end - marker.end (ns).
        end_shift_ns: i64,
    },
    /// More than one signal window falls inside one marker window (motion inside it).
    Split {
        /// The marker window.
        marker: Window,
        /// Number of signal windows overlapping it.
        pieces: usize,
    },
}

/// Reports where marker windows and signal windows disagree; `tolerance_ns` is the boundary
/// shift accepted silently (the signal detector is conservative by half a moving window).
pub fn compare_windows(
    markers: &[Window],
    signals: &[Window],
    tolerance_ns: i64,
) -> Vec<Disagreement> {
    let mut out = Vec::new();
    let mut matched = vec![false; signals.len()];
    for m in markers {
        let overlapping: Vec<usize> = signals
            .iter()
            .enumerate()
            .filter(|(_, s)| s.kind == m.kind && s.overlap_ns(m) > 0)
            .map(|(i, _)| i)
            .collect();
        for &i in &overlapping {
            matched[i] = true;
        }
        let Some(&best) = overlapping
            .iter()
            .max_by_key(|&&i| signals[i].overlap_ns(m))
        else {
            out.push(Disagreement::NoSignalWindow { marker: m.clone() });
            continue;
        };
        if overlapping.len() > 1 {
            out.push(Disagreement::Split {
                marker: m.clone(),
                pieces: overlapping.len(),
            });
        }
        let s = &signals[best];
        let ds = s.start_ns - m.start_ns;
        let de = s.end_ns - m.end_ns;
        if ds.abs() > tolerance_ns || de.abs() > tolerance_ns {
            out.push(Disagreement::Boundary {
                marker: m.clone(),
                signal: s.clone(),
                start_shift_ns: ds,
                end_shift_ns: de,
            });
        }
    }
    for (s, used) in signals.iter().zip(matched) {
        if !used {
            out.push(Disagreement::NoMarkerWindow { signal: s.clone() });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trims_and_flags_short() {
        let w = vec![
            Window::new(WindowKind::Static, 0, 5_000_000_000, "z+"),
            Window::new(WindowKind::Spin, 0, 2_500_000_000, "spin"),
        ];
        let t = trim_marker_windows(&w, &Margins::default());
        assert_eq!((t[0].start_ns, t[0].end_ns), (1_000_000_000, 4_800_000_000));
        assert!(t[0].is_usable());
        assert!(t[1].flags.short);
        assert!(!t[1].is_usable());
    }

    #[test]
    fn motion_flag_from_window_statistics() {
        use crate::sample::Sample;
        let limits = MotionLimits {
            static_accel_variance: 1e-3,
            spin_rel_std: 0.02,
            gyro_zero: [0.0; 3],
        };
        let mut quiet = WindowStats::default();
        let mut moving = WindowStats::default();
        let mut wobbly_spin = WindowStats::default();
        for i in 0..100 {
            let e = if i % 2 == 0 { 0.01 } else { -0.01 };
            quiet.push(&Sample::new(i, [e, 0.0, 9.8], [0.0; 3]), false);
            moving.push(
                &Sample::new(i, [i as f64 * 0.05, 0.0, 9.8], [0.0; 3]),
                false,
            );
            wobbly_spin.push(
                &Sample::new(i, [0.0, 0.0, 9.8], [0.0, 0.0, 1.0 + 10.0 * e]),
                false,
            );
        }
        let mut w = Window::new(WindowKind::Static, 0, 99, "s");
        flag_motion(&mut w, &quiet, &limits);
        assert!(w.is_usable());
        flag_motion(&mut w, &moving, &limits);
        assert!(w.flags.motion);
        let mut sp = Window::new(WindowKind::Spin, 0, 99, "spin");
        flag_motion(&mut sp, &wobbly_spin, &limits);
        assert!(sp.flags.motion, "10 % rate ripple is not a steady spin");
    }

    #[test]
    fn comparison_reports_each_kind_of_disagreement() {
        let s = 1_000_000_000;
        let markers = vec![
            Window::new(WindowKind::Static, 0, 10 * s, "a"),
            Window::new(WindowKind::Static, 20 * s, 30 * s, "b"),
            Window::new(WindowKind::Spin, 40 * s, 50 * s, "c"),
        ];
        let signals = vec![
            Window::new(WindowKind::Static, s / 2, 10 * s, "static_0"),
            Window::new(WindowKind::Static, 20 * s, 24 * s, "static_1"),
            Window::new(WindowKind::Static, 26 * s, 30 * s, "static_2"),
            Window::new(WindowKind::Static, 60 * s, 70 * s, "static_3"),
        ];
        let d = compare_windows(&markers, &signals, s);
        assert!(
            d.iter()
                .any(|x| matches!(x, Disagreement::Split { pieces: 2, .. }))
        );
        assert!(
            d.iter().any(
                |x| matches!(x, Disagreement::NoSignalWindow { marker } if marker.label == "c")
            )
        );
        assert!(d.iter().any(
            |x| matches!(x, Disagreement::NoMarkerWindow { signal } if signal.label == "static_3")
        ));
        assert!(
            d.iter()
                .any(|x| matches!(x, Disagreement::Boundary { marker, .. } if marker.label == "b"))
        );
        assert!(
            !d.iter()
                .any(|x| matches!(x, Disagreement::Boundary { marker, .. } if marker.label == "a"))
        );
    }
}
