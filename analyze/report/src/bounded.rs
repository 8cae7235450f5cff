//! Statistics and name lists of a stream of values in bounded memory, so that a report over
//! any number of fit results keeps per group a fixed amount of state:
//!
//! - [`Running`]: count, mean and sample standard deviation (Welford's update), minimum and
//!   maximum, and a uniform sample of at most [`SAMPLE`] values for the plots (reservoir
//!   sampling with a fixed seed: the same input order draws the same values, and every
//!   [`Running`] fed the same number of values draws the same positions, so the sessions
//!   drawn are the same in every entry of a matrix). While no more than [`SAMPLE`] values
//!   have come, all of them are kept and [`Running::stats`] is the exact two-pass statistic.
//! - [`WeightedRunning`]: the inverse-variance (weighted) mean of a stream and the weighted
//!   sum of squares about it (West's update), e.g. a chi-square about the mean.
//! - [`FirstNames`]: the [`NAMES`] alphabetically first distinct names of a stream, and
//!   whether there were more.

use std::collections::BTreeSet;

/// Values a [`Running`] keeps for its plot.
pub const SAMPLE: usize = 100;

/// Names a [`FirstNames`] keeps.
pub const NAMES: usize = 10;

/// Mean and sample standard deviation of one quantity over sessions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeanStd {
    /// Sessions.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n - 1); `None` with fewer than two values.
    pub std: Option<f64>,
}

impl MeanStd {
    /// Of a list of values (two passes).
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        let mean = if n == 0 {
            f64::NAN
        } else {
            values.iter().sum::<f64>() / n as f64
        };
        let std = (n >= 2).then(|| {
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        });
        Self { n, mean, std }
    }

    /// The same statistics after `x -> a * x + c`.
    #[must_use]
    pub fn affine(self, a: f64, c: f64) -> Self {
        Self {
            n: self.n,
            mean: a * self.mean + c,
            std: self.std.map(|s| s * a.abs()),
        }
    }
}

/// Running statistics of one quantity (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Running {
    n: usize,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
    sample: Vec<f64>,
    rng: u64,
}

impl Default for Running {
    fn default() -> Self {
        Self {
            n: 0,
            mean: 0.0,
            m2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sample: Vec::new(),
            rng: 0x1A2B_3C4D_5E6F_7081,
        }
    }
}

impl Running {
    /// Adds one value.
    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        if self.sample.len() < SAMPLE {
            self.sample.push(x);
        } else {
            // Algorithm R: the n-th value replaces a kept one with probability SAMPLE / n.
            let j = (self.next_random() % self.n as u64) as usize;
            if j < SAMPLE {
                self.sample[j] = x;
            }
        }
    }

    /// splitmix64.
    fn next_random(&mut self) -> u64 {
        self.rng = self.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Values added.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Mean and sample standard deviation of every value added: two passes over the kept
    /// values while they are all of them, Welford's running sums beyond.
    pub fn stats(&self) -> MeanStd {
        if self.n == self.sample.len() {
            return MeanStd::of(&self.sample);
        }
        MeanStd {
            n: self.n,
            mean: self.mean,
            std: (self.n >= 2).then(|| (self.m2 / (self.n - 1) as f64).sqrt()),
        }
    }

    /// Smallest and largest value added (`None` before the first).
    pub fn range(&self) -> Option<(f64, f64)> {
        (self.n > 0).then_some((self.min, self.max))
    }

    /// The kept values: every value while at most [`SAMPLE`] came, a uniform sample of
    /// [`SAMPLE`] beyond, in no particular order.
    pub fn sample(&self) -> &[f64] {
        &self.sample
    }
}

/// A weighted running mean (see the module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WeightedRunning {
    weight: f64,
    mean: f64,
    sum_sq: f64,
}

impl WeightedRunning {
    /// Adds `x` with weight `w` (> 0; an inverse variance).
    pub fn push(&mut self, x: f64, w: f64) {
        self.weight += w;
        let d = x - self.mean;
        self.mean += d * w / self.weight;
        self.sum_sq += w * d * (x - self.mean);
    }

    /// The weighted mean (0 before the first value).
    pub fn mean(&self) -> f64 {
        self.mean
    }

    /// The sum of the weights.
    pub fn weight(&self) -> f64 {
        self.weight
    }

    /// The standard error of the mean with inverse-variance weights: `weight^-1/2`.
    pub fn std_error(&self) -> f64 {
        self.weight.sqrt().recip()
    }

    /// `sum w (x - mean)^2`: with inverse-variance weights, the chi-square about the mean.
    pub fn sum_sq(&self) -> f64 {
        self.sum_sq
    }
}

/// The alphabetically first [`NAMES`] distinct names of a stream (see the module docs).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FirstNames {
    first: BTreeSet<String>,
    more: bool,
}

impl FirstNames {
    /// Adds one name (a repeat changes nothing).
    pub fn add(&mut self, name: &str) {
        if self.first.contains(name) {
            return;
        }
        if self.first.len() < NAMES {
            self.first.insert(name.to_owned());
            return;
        }
        self.more = true;
        if self.first.last().is_some_and(|last| name < last.as_str()) {
            self.first.pop_last();
            self.first.insert(name.to_owned());
        }
    }

    /// The kept names, sorted.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.first.iter().map(String::as_str)
    }

    /// True when more distinct names came than are kept.
    pub fn truncated(&self) -> bool {
        self.more
    }

    /// `a, b, c`, or `a, b, ..., j and others` when truncated.
    pub fn describe(&self) -> String {
        let list = self.names().collect::<Vec<_>>().join(", ");
        if self.more {
            format!("{list} and others")
        } else {
            list
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(n: usize) -> Vec<f64> {
        // A deterministic, irregular stream around 1 with a spread of about 1e-5.
        (0..n)
            .map(|i| 1.0 + 1e-5 * ((i as f64 * 0.618_033_988_7).fract() - 0.5))
            .collect()
    }

    #[test]
    fn mean_std_is_the_sample_estimate() {
        let m = MeanStd::of(&[1.0, 2.0, 3.0]);
        assert!((m.mean - 2.0).abs() < 1e-15);
        assert!((m.std.unwrap() - 1.0).abs() < 1e-15);
        assert_eq!(MeanStd::of(&[5.0]).std, None);
        let a = m.affine(-1e6, 1e6);
        assert!((a.mean + 1e6).abs() < 1e-6 && (a.std.unwrap() - 1e6).abs() < 1e-6);
    }

    #[test]
    fn small_streams_give_the_exact_two_pass_statistics() {
        let v = values(SAMPLE);
        let mut r = Running::default();
        for x in &v {
            r.push(*x);
        }
        assert_eq!(r.stats(), MeanStd::of(&v));
        assert_eq!(r.sample(), &v[..]);
    }

    #[test]
    fn long_streams_keep_a_bounded_sample_and_agree_with_two_passes() {
        let v = values(20 * SAMPLE + 7);
        let mut r = Running::default();
        for x in &v {
            r.push(*x);
        }
        let exact = MeanStd::of(&v);
        let s = r.stats();
        assert_eq!(s.n, v.len());
        assert!((s.mean - exact.mean).abs() < 1e-15, "{s:?} {exact:?}");
        let rel = (s.std.unwrap() - exact.std.unwrap()).abs() / exact.std.unwrap();
        assert!(rel < 1e-9, "std relative difference {rel}");
        assert_eq!(r.sample().len(), SAMPLE);
        let (lo, hi) = r.range().unwrap();
        let min = v.iter().copied().fold(f64::INFINITY, f64::min);
        let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        assert_eq!((lo, hi), (min, max));
        // Every kept value came from the stream, and the sample reaches past its first part.
        assert!(r.sample().iter().all(|x| v.contains(x)));
        let late = r
            .sample()
            .iter()
            .filter(|x| v[SAMPLE..].contains(x))
            .count();
        assert!(
            late > SAMPLE / 2,
            "only {late} sampled values after the first SAMPLE"
        );
    }

    #[test]
    fn the_same_count_draws_the_same_positions() {
        let (mut a, mut b) = (Running::default(), Running::default());
        for i in 0..5 * SAMPLE {
            a.push(i as f64);
            b.push(-(i as f64));
        }
        let neg: Vec<f64> = b.sample().iter().map(|x| -x).collect();
        assert_eq!(a.sample(), &neg[..]);
    }

    #[test]
    fn the_weighted_mean_and_its_chi_square_match_the_two_pass_formulas() {
        let data = [(1.0, 4.0), (1.5, 1.0), (0.7, 2.5), (1.2, 0.5)];
        let mut r = WeightedRunning::default();
        for (x, w) in data {
            r.push(x, w);
        }
        let w: f64 = data.iter().map(|d| d.1).sum();
        let mean = data.iter().map(|(x, w)| x * w).sum::<f64>() / w;
        let chi2: f64 = data.iter().map(|(x, w)| w * (x - mean).powi(2)).sum();
        assert!((r.mean() - mean).abs() < 1e-15 && (r.weight() - w).abs() < 1e-15);
        assert!(
            (r.sum_sq() - chi2).abs() < 1e-14,
            "{} vs {chi2}",
            r.sum_sq()
        );
    }

    #[test]
    fn first_names_keep_the_alphabetically_first_distinct_names() {
        let mut f = FirstNames::default();
        for i in (0..3 * NAMES).rev() {
            f.add(&format!("s{i:03}"));
            f.add(&format!("s{i:03}"));
        }
        let kept: Vec<&str> = f.names().collect();
        let want: Vec<String> = (0..NAMES).map(|i| format!("s{i:03}")).collect();
        assert_eq!(kept, want);
        assert!(f.truncated());
        assert!(f.describe().ends_with("s009 and others"));
        let mut g = FirstNames::default();
        g.add("b");
        g.add("a");
        g.add("b");
        assert!(!g.truncated());
        assert_eq!(g.describe(), "a, b");
    }
}
