//! Running statistics: Welford accumulators of 3-vectors and per-window statistics with flag
//! counters ([`crate::segment::WindowBinner`] routes a sample stream into them).
//!
//! Memory is bounded by the number of windows: nothing here keeps samples.

use nalgebra::{Matrix3, Vector3};

use crate::sample::Sample;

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
}
