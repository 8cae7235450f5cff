//! Running statistics: Welford accumulators of 3-vectors, per-window statistics with flag
//! counters, and a binner that routes a sample stream into a list of windows.
//!
//! Memory is bounded by the number of windows: nothing here keeps samples.

use nalgebra::{Matrix3, Vector3};

use crate::sample::{ClipLimits, Sample};
use crate::segment::Window;

/// Welford accumulator of count, mean and covariance of 3-vectors.
///
/// Numerically stable for long windows of large raw counts; [`Welford3::merge`] combines two
/// accumulators of disjoint sample sets exactly (Chan et al.), so windows can be accumulated in
/// parallel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Welford3 {
    n: u64,
    mean: Vector3<f64>,
    /// Sum of outer products of deviations from the mean.
    m2: Matrix3<f64>,
}

impl Welford3 {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one vector.
    pub fn push(&mut self, x: [f64; 3]) {
        let x = Vector3::from(x);
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        let d2 = x - self.mean;
        self.m2 += d * d2.transpose();
    }

    /// Combines two accumulators of disjoint sample sets.
    pub fn merge(&mut self, other: &Welford3) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let n = self.n + other.n;
        let d = other.mean - self.mean;
        let f = (self.n as f64) * (other.n as f64) / n as f64;
        self.mean += d * (other.n as f64 / n as f64);
        self.m2 += other.m2 + d * d.transpose() * f;
        self.n = n;
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// Mean (zero when empty).
    pub fn mean(&self) -> Vector3<f64> {
        self.mean
    }

    /// Unbiased sample covariance (divides by n - 1); zero with fewer than two samples.
    pub fn covariance(&self) -> Matrix3<f64> {
        if self.n < 2 {
            Matrix3::zeros()
        } else {
            // Symmetrise against rounding.
            let c = self.m2 / (self.n - 1) as f64;
            (c + c.transpose()) * 0.5
        }
    }

    /// Per-axis sample variances (diagonal of [`Welford3::covariance`]).
    pub fn variance(&self) -> Vector3<f64> {
        self.covariance().diagonal()
    }

    /// Covariance of the mean, covariance / n, valid for white noise.
    pub fn covariance_of_mean(&self) -> Matrix3<f64> {
        if self.n == 0 {
            Matrix3::zeros()
        } else {
            self.covariance() / self.n as f64
        }
    }
}

/// Statistics of one window: accelerometer and gyroscope accumulators plus flag counters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindowStats {
    /// Accelerometer samples.
    pub accel: Welford3,
    /// Gyroscope samples.
    pub gyro: Welford3,
    /// Samples with at least one clipped axis.
    pub clipped: u64,
    /// Samples known to be missing (sequence gaps) inside the window.
    pub dropped: u64,
    /// First and last time stamp seen (ns).
    pub span_ns: Option<(i64, i64)>,
}

impl WindowStats {
    /// Adds one sample; `clipped` says whether it touched a limit.
    pub fn push(&mut self, s: &Sample, clipped: bool) {
        self.accel.push(s.accel);
        self.gyro.push(s.gyro);
        if clipped {
            self.clipped += 1;
        }
        self.span_ns = Some(match self.span_ns {
            None => (s.t_ns, s.t_ns),
            Some((a, b)) => (a.min(s.t_ns), b.max(s.t_ns)),
        });
    }

    /// Records `n` missing samples.
    pub fn add_dropped(&mut self, n: u64) {
        self.dropped += n;
    }

    /// Combines statistics of disjoint sample sets.
    pub fn merge(&mut self, other: &WindowStats) {
        self.accel.merge(&other.accel);
        self.gyro.merge(&other.gyro);
        self.clipped += other.clipped;
        self.dropped += other.dropped;
        self.span_ns = match (self.span_ns, other.span_ns) {
            (None, x) | (x, None) => x,
            (Some((a, b)), Some((c, d))) => Some((a.min(c), b.max(d))),
        };
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.accel.count()
    }

    /// Variance magnitude of the accelerometer, `|(var_x, var_y, var_z)|` (Tedaldi's measure).
    pub fn accel_variance_magnitude(&self) -> f64 {
        self.accel.variance().norm()
    }
}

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

    #[test]
    fn welford_matches_two_pass_and_merges() {
        let xs: Vec<[f64; 3]> = (0..100)
            .map(|i| {
                let t = i as f64;
                [
                    33000.0 + (t * 0.37).sin(),
                    -5.0 + (t * 1.3).cos() * 2.0,
                    t * 0.01,
                ]
            })
            .collect();
        let mut all = Welford3::new();
        for &x in &xs {
            all.push(x);
        }
        let mut a = Welford3::new();
        let mut b = Welford3::new();
        for &x in &xs[..37] {
            a.push(x);
        }
        for &x in &xs[37..] {
            b.push(x);
        }
        a.merge(&b);
        let n = xs.len() as f64;
        let mean: Vector3<f64> = xs.iter().map(|&x| Vector3::from(x)).sum::<Vector3<f64>>() / n;
        let cov: Matrix3<f64> = xs
            .iter()
            .map(|&x| (Vector3::from(x) - mean) * (Vector3::from(x) - mean).transpose())
            .sum::<Matrix3<f64>>()
            / (n - 1.0);
        assert_eq!(all.count(), 100);
        assert!((all.mean() - mean).norm() < 1e-9);
        assert!((all.covariance() - cov).norm() < 1e-9);
        assert!((a.mean() - mean).norm() < 1e-9);
        assert!((a.covariance() - cov).norm() < 1e-9);
        assert!((all.covariance_of_mean() - cov / n).norm() < 1e-11);
    }

    #[test]
    fn binner_routes_samples_and_counts_clips() {
        use crate::segment::{Window, WindowKind};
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
