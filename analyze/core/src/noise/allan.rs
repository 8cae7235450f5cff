//! Streaming overlapping Allan variance at octave-spaced cluster sizes, in memory independent
//! of the recording length.
//!
//! # Method
//!
//! The rate samples `y_i` (one axis, sample period `tau0`) are summed into the phase
//! `x_k = sum_{i<k} (y_i - y_0)` (starting with `x_0 = 0`; subtracting the first sample keeps
//! the sum small and does not change any Allan variance). For a cluster of `m` samples
//! (`tau = m tau0`) the overlapping Allan variance is
//!
//! ```text
//! sigma^2(tau) = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 m^2 (n + 1 - 2m))
//! ```
//!
//! over all `n + 1 - 2m` starting points `k` of the `n + 1` phase points, exactly as
//! IEEE 1139 and `allantools.oadev` (with `data_type="freq"`) define it.
//!
//! Level 0 keeps a ring of the last `2 m_exact + 1` phase points and serves every octave
//! `m = 1, 2, 4, ..., m_exact` exactly. Beyond that, level `L >= 1` sees the stream of
//! averages of `2^L` consecutive samples (each level averages pairs of the level below) and
//! serves the one cluster size `m = 2^L m_exact` as `m_exact` of its blocks: the same
//! estimator, but its starting points step by `2^L` samples instead of one. With
//! `m_exact = 4096` that is 4096 starting points per cluster length, so the estimate differs
//! from the fully overlapping one by a small fraction of its own confidence interval;
//! `m <= m_exact` is exact to rounding.
//!
//! # Cost
//!
//! Per sample and axis: `log2(m_exact) + 1` second differences at level 0 and, summed over all
//! higher levels, about one more (level `L` sees `n / 2^L` values); about 65 ns per sample
//! and axis in a release build (`cargo bench -p imurig-core --bench allan`), so half a minute
//! for the six axes of 24 h at 1 kHz. Memory per axis: a ring of at most `2 m_exact + 1`
//! doubles per level (grown on demand, so a level that sees few values holds few), about
//! `log2(n / m_exact) + 2` full rings: for 24 h at 1 kHz (8.6e7 samples) and `m_exact = 4096`,
//! about 1 MB per axis.

use crate::error::{Error, Result};

/// Default largest cluster size computed exactly (fully overlapping).
pub const DEFAULT_EXACT_MAX_M: usize = 4096;

/// One level: the phase of (block-averaged) samples and the second-difference sums of the
/// cluster sizes it serves.
#[derive(Debug, Clone)]
struct Level {
    /// Samples per value at this level (`2^L`).
    block: u64,
    /// Cluster sizes in values of this level.
    ms: Vec<usize>,
    /// Ring of the last `cap` phase points (grown on demand up to `cap`).
    ring: Vec<f64>,
    /// Ring capacity, `2 max_m + 1`.
    cap: usize,
    /// Phase points pushed so far (including the initial zero).
    pushed: u64,
    /// Running phase.
    x: f64,
    /// Sum of squared second differences per entry of `ms`.
    sums: Vec<f64>,
    /// Number of second differences per entry of `ms`.
    counts: Vec<u64>,
    /// Half-built pair for the next level.
    pending: Option<f64>,
}

impl Level {
    fn new(block: u64, ms: Vec<usize>, max_m: usize) -> Self {
        let k = ms.len();
        Self {
            block,
            ms,
            ring: vec![0.0],
            cap: 2 * max_m + 1,
            pushed: 1,
            x: 0.0,
            sums: vec![0.0; k],
            counts: vec![0; k],
            pending: None,
        }
    }

    fn at_back(&self, back: usize) -> f64 {
        self.ring[((self.pushed - 1 - back as u64) % self.cap as u64) as usize]
    }

    /// Adds one value; returns the pair average for the next level when one completes.
    fn push(&mut self, v: f64) -> Option<f64> {
        self.x += v;
        let i = (self.pushed % self.cap as u64) as usize;
        if i == self.ring.len() {
            self.ring.push(self.x);
        } else {
            self.ring[i] = self.x;
        }
        self.pushed += 1;
        for (j, &m) in self.ms.iter().enumerate() {
            if self.pushed > 2 * m as u64 {
                let d = self.x - 2.0 * self.at_back(m) + self.at_back(2 * m);
                self.sums[j] += d * d;
                self.counts[j] += 1;
            }
        }
        match self.pending.take() {
            None => {
                self.pending = Some(v);
                None
            }
            Some(first) => Some(0.5 * (first + v)),
        }
    }
}

/// One point of an Allan deviation curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllanPoint {
    /// Cluster size, samples.
    pub m: u64,
    /// Cluster time `m / rate`, s.
    pub tau_s: f64,
    /// Overlapping Allan deviation, in the unit of the samples.
    pub adev: f64,
    /// Number of second differences averaged.
    pub terms: u64,
    /// Samples the curve was computed from.
    pub n_samples: u64,
    /// True when the starting points stepped by one sample (fully overlapping); false for
    /// the pre-averaged levels.
    pub exact: bool,
}

/// Streaming overlapping Allan variance of one scalar signal.
#[derive(Debug, Clone)]
pub struct AllanAccumulator {
    exact_max_m: usize,
    levels: Vec<Level>,
    offset: Option<f64>,
    n: u64,
}

impl AllanAccumulator {
    /// Octave cluster sizes `1 .. exact_max_m` fully overlapping, larger ones pre-averaged.
    /// `exact_max_m` is rounded up to a power of two (at least 1).
    pub fn new(exact_max_m: usize) -> Self {
        let p = exact_max_m.max(1).next_power_of_two();
        let ms: Vec<usize> = (0..=p.trailing_zeros()).map(|k| 1usize << k).collect();
        Self {
            exact_max_m: p,
            levels: vec![Level::new(1, ms, p)],
            offset: None,
            n: 0,
        }
    }

    /// Samples pushed so far.
    pub fn len(&self) -> u64 {
        self.n
    }

    /// True before the first sample.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Adds one sample; a non-finite one is an error and is not added.
    pub fn push(&mut self, y: f64) -> Result<()> {
        if !y.is_finite() {
            return Err(Error::invalid(
                "Allan sample",
                "a finite number",
                format!("{y} at sample {}", self.n),
            ));
        }
        let y0 = *self.offset.get_or_insert(y);
        self.n += 1;
        let mut v = Some(y - y0);
        let mut l = 0;
        while let Some(value) = v {
            if l == self.levels.len() {
                let block = self.levels[l - 1].block * 2;
                self.levels
                    .push(Level::new(block, vec![self.exact_max_m], self.exact_max_m));
            }
            v = self.levels[l].push(value);
            // level 0 feeds level 1 only once the level-0 octaves are exhausted: level 1
            // serves m = 2 m_exact in samples, which needs that many samples anyway
            l += 1;
        }
        Ok(())
    }

    /// The curve at every octave cluster size with at least one term, `tau0_s` being the
    /// sample period.
    pub fn curve(&self, tau0_s: f64) -> Vec<AllanPoint> {
        let mut out = Vec::new();
        for (li, level) in self.levels.iter().enumerate() {
            for (j, &m) in level.ms.iter().enumerate() {
                let count = level.counts[j];
                if count == 0 {
                    continue;
                }
                let m_samples = level.block * m as u64;
                let var = level.sums[j] / (2.0 * (m * m) as f64 * count as f64);
                out.push(AllanPoint {
                    m: m_samples,
                    tau_s: m_samples as f64 * tau0_s,
                    adev: var.sqrt(),
                    terms: count,
                    n_samples: self.n,
                    exact: li == 0,
                });
            }
        }
        out
    }
}

impl Default for AllanAccumulator {
    fn default() -> Self {
        Self::new(DEFAULT_EXACT_MAX_M)
    }
}

/// Overlapping Allan deviation of a whole slice (convenience over [`AllanAccumulator`]).
pub fn oadev(samples: &[f64], rate_hz: f64, exact_max_m: usize) -> Result<Vec<AllanPoint>> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        return Err(Error::invalid("rate_hz", "a positive rate", rate_hz));
    }
    let mut acc = AllanAccumulator::new(exact_max_m);
    for &y in samples {
        acc.push(y)?;
    }
    Ok(acc.curve(1.0 / rate_hz))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Direct (non-streaming) overlapping Allan variance for comparison.
    fn direct(y: &[f64], m: usize) -> f64 {
        let mut x = vec![0.0];
        for v in y {
            x.push(x[x.len() - 1] + v);
        }
        let n = x.len();
        let mut s = 0.0;
        for k in 0..n - 2 * m {
            let d = x[k + 2 * m] - 2.0 * x[k + m] + x[k];
            s += d * d;
        }
        (s / (2.0 * (m * m) as f64 * (n - 2 * m) as f64)).sqrt()
    }

    #[test]
    fn exact_levels_match_the_direct_formula() {
        let y: Vec<f64> = (0..5000)
            .map(|i| ((i * 7919 % 1013) as f64 / 1013.0 - 0.5) + 3.0 + 1e-4 * i as f64)
            .collect();
        let c = oadev(&y, 100.0, 1024).unwrap_or_default();
        assert!(!c.is_empty());
        for p in c.iter().filter(|p| p.exact) {
            let d = direct(&y, p.m as usize);
            assert!(
                (p.adev - d).abs() <= 1e-9 * d,
                "m {}: {} vs {d}",
                p.m,
                p.adev
            );
            assert!((p.tau_s - p.m as f64 / 100.0).abs() < 1e-12);
        }
        // pre-averaged levels serve m = 2048 (5000 samples: 5001 - 4096 terms / 2048)
        assert!(c.iter().any(|p| !p.exact && p.m == 2048));
    }

    #[test]
    fn non_finite_samples_are_refused() {
        let mut a = AllanAccumulator::default();
        assert!(a.push(1.0).is_ok());
        assert!(a.push(f64::NAN).is_err());
        assert_eq!(a.len(), 1);
    }
}
