//! [`WindowBinner`]: routes a time-ordered sample stream into a fixed list of windows and
//! accumulates [`WindowStats`] for each. Memory is bounded by the number of windows.

use crate::sample::{ClipLimits, Sample};
use crate::segment::Window;
use crate::stats::WindowStats;

/// Routes a time-ordered sample stream into a fixed list of windows and accumulates
/// [`WindowStats`] for each. Windows may overlap; a sample counts in every window containing it.
///
/// Cost per sample is proportional to the number of windows open at that time.
#[derive(Debug, Clone)]
pub struct WindowBinner {
    windows: Vec<Window>,
    /// Indices into `windows` sorted by start time.
    order: Vec<usize>,
    next: usize,
    open: Vec<usize>,
    stats: Vec<WindowStats>,
    clip: Option<ClipLimits>,
}

impl WindowBinner {
    /// Prepares accumulators for `windows`; `clip` decides which samples count as clipped.
    pub fn new(windows: Vec<Window>, clip: Option<ClipLimits>) -> Self {
        let mut order: Vec<usize> = (0..windows.len()).collect();
        order.sort_by_key(|&i| windows[i].start_ns);
        let stats = vec![WindowStats::default(); windows.len()];
        Self {
            windows,
            order,
            next: 0,
            open: Vec::new(),
            stats,
            clip,
        }
    }

    /// Adds one sample (samples must come in time order).
    pub fn push(&mut self, s: &Sample) {
        while self.next < self.order.len() && self.windows[self.order[self.next]].start_ns <= s.t_ns
        {
            self.open.push(self.order[self.next]);
            self.next += 1;
        }
        let windows = &self.windows;
        self.open.retain(|&i| windows[i].end_ns >= s.t_ns);
        let clipped = self.clip.is_some_and(|c| c.is_clipped(s));
        for &i in &self.open {
            if windows[i].start_ns <= s.t_ns {
                self.stats[i].push(s, clipped);
            }
        }
    }

    /// Records `n` samples missing at time `t_ns` (e.g. from a sequence-number gap).
    pub fn add_dropped(&mut self, t_ns: i64, n: u64) {
        for (w, st) in self.windows.iter().zip(self.stats.iter_mut()) {
            if w.start_ns <= t_ns && t_ns <= w.end_ns {
                st.add_dropped(n);
            }
        }
    }

    /// The windows with their statistics; windows' flags are updated from the counters.
    pub fn finish(self) -> Vec<(Window, WindowStats)> {
        self.windows
            .into_iter()
            .zip(self.stats)
            .map(|(mut w, st)| {
                w.flags.clipped += st.clipped;
                w.flags.dropped += st.dropped;
                (w, st)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::WindowKind;

    #[test]
    fn binner_routes_samples_and_counts_clips() {
        let w = vec![
            Window::new(WindowKind::Static, 10, 20, "a"),
            Window::new(WindowKind::Spin, 15, 30, "b"),
        ];
        let clip = ClipLimits {
            accel: (-100.0, 100.0),
            gyro: (-100.0, 100.0),
        };
        let mut bin = WindowBinner::new(w, Some(clip));
        for t in 0..40 {
            let a = if t == 25 { 100.0 } else { 1.0 };
            bin.push(&Sample::new(t, [a, 0.0, 0.0], [0.0; 3]));
        }
        bin.add_dropped(18, 2);
        let out = bin.finish();
        assert_eq!(out[0].1.count(), 11);
        assert_eq!(out[1].1.count(), 16);
        assert_eq!(out[0].0.flags.clipped, 0);
        assert_eq!(out[1].0.flags.clipped, 1);
        assert_eq!(out[0].0.flags.dropped, 2);
        assert_eq!(out[1].0.flags.dropped, 2);
    }
}
