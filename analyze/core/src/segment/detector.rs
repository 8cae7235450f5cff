//! Streaming segmentation from the signals alone (archived data has no markers).
//!
//! **Static windows**: Tedaldi et al. (ICRA 2014) moving-variance detector. For every sample
//! the per-axis accelerometer variances over a centred moving window of `window_samples` are
//! computed, and their Euclidean norm ς ("variance magnitude") is compared with a threshold.
//! A sample is static when ς is at most the threshold and the gyro is not spinning.
//!
//! **Threshold** ([`ThresholdMode`]):
//! - `InitialStatic` (Tedaldi's rule; use it when the protocol guarantees an initial rest):
//!   threshold = `multiple` x the mean ς over the first `duration_s` seconds, during which the
//!   sensor must be at rest.
//! - `Auto` (the default, for data without a known initial rest): threshold = `multiple` x the
//!   `quantile` (default 5 %) of all ς values of non-spinning samples (exactly flat stretches,
//!   ς = 0, such as saturation, are ignored). The low quantile lands in the static noise
//!   distribution whenever at least that fraction of the session is static, which any
//!   calibration session is. On the IMU-TK Xsens session both rules find the same 38 intervals.
//! - `Fixed`: an explicit threshold in (input units)^2.
//!
//! Because the threshold is only known after the initial interval (or, for `Auto`, at the end),
//! the detector keeps the run boundaries for a logarithmic grid of candidate thresholds
//! (20 per decade, 1e-12 to 1e12), and picks the grid level at or just below the chosen
//! threshold in [`SignalSegmenter::finish`]. Memory is bounded by levels x windows; the only
//! sample buffer is the moving window.
//!
//! **Spin windows**: |mean gyro - `gyro_zero`| >= `spin_min_rate` and the gyro's moving
//! standard deviation (sqrt of its variance magnitude) <= `spin_rel_std` x that rate.
//!
//! A time-stamp gap (or [`SignalSegmenter::push_dropped`]) ends every run: a window never
//! spans missing samples, and the pieces on either side are kept if long enough. Clipped
//! samples inside a run are counted in the window's flags.
//!
//! Window bounds are the first and last sample classified static (or spin). Because the moving
//! window is centred, a detected static window ends about half a moving window before the motion
//! starts: the detector is conservative, never reaching into motion.

use std::collections::VecDeque;

use crate::error::{Error, Result};
use crate::sample::{ClipLimits, Sample};
use crate::segment::{Window, WindowFlags, WindowKind};

/// How the static threshold is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThresholdMode {
    /// Tedaldi 2014: `multiple` x mean variance magnitude over the first `duration_s` seconds.
    InitialStatic {
        /// Length of the initial rest (s).
        duration_s: f64,
        /// Threshold multiple of the initial variance magnitude.
        multiple: f64,
    },
    /// `multiple` x the `quantile` of the variance magnitude over the whole stream.
    Auto {
        /// Quantile in (0, 1), e.g. 0.05.
        quantile: f64,
        /// Threshold multiple.
        multiple: f64,
    },
    /// Explicit threshold on the variance magnitude, (input units)^2.
    Fixed(f64),
}

/// Segmenter settings. Rates and limits are in the units of the samples fed.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmenterConfig {
    /// Moving-window length in samples (odd; even values are increased by one).
    pub window_samples: usize,
    /// Static threshold rule.
    pub threshold: ThresholdMode,
    /// Shortest static window kept (s).
    pub min_static_s: f64,
    /// Shortest spin window kept (s).
    pub min_spin_s: f64,
    /// Gyro reading at rest subtracted before rate tests (e.g. mid-scale for unsigned raw counts).
    pub gyro_zero: [f64; 3],
    /// Rate magnitude above which the gyro counts as spinning.
    pub spin_min_rate: f64,
    /// Largest moving standard deviation of the gyro, relative to the rate, for a steady spin.
    pub spin_rel_std: f64,
    /// Limits for clipped samples; `None` disables the check.
    pub clip: Option<ClipLimits>,
    /// Nominal sample period (ns); `None` estimates it as the median of the first 31 intervals.
    pub nominal_period_ns: Option<i64>,
}

impl Default for SegmenterConfig {
    /// Defaults for SI input (m/s^2, rad/s) at about 100 Hz.
    fn default() -> Self {
        Self {
            window_samples: 101,
            threshold: ThresholdMode::Auto {
                quantile: 0.05,
                multiple: 6.0,
            },
            min_static_s: 1.0,
            min_spin_s: 1.0,
            gyro_zero: [0.0; 3],
            spin_min_rate: 0.2,
            spin_rel_std: 0.02,
            clip: None,
            nominal_period_ns: None,
        }
    }
}

/// Where the threshold came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThresholdSource {
    /// Mean variance magnitude of the initial static interval.
    InitialStatic,
    /// Quantile of the whole stream.
    Auto,
    /// Given by the caller.
    Fixed,
}

/// Result of [`SignalSegmenter::finish`].
#[derive(Debug, Clone, PartialEq)]
pub struct Segmentation {
    /// Static and spin windows in time order (flagged ones included).
    pub windows: Vec<Window>,
    /// Static threshold used (grid level at or below the requested value), (units)^2.
    pub threshold: f64,
    /// The noise level the threshold was derived from ((units)^2; the fixed value for `Fixed`).
    pub noise_floor: f64,
    /// Rule that produced the threshold.
    pub source: ThresholdSource,
    /// Samples fed.
    pub samples: u64,
    /// Samples missing according to time-stamp gaps and [`SignalSegmenter::push_dropped`].
    pub dropped: u64,
}

#[derive(Debug, Clone, Copy)]
struct Buffered {
    s: Sample,
    clipped: bool,
    missing_before: u64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Counters {
    clipped: u64,
    dropped: u64,
}

#[derive(Debug, Clone, Copy)]
struct Run {
    start_ns: i64,
    end_ns: i64,
    at_start: Counters,
    at_end: Counters,
}

/// Runs at one threshold level. An open run only stores its start; it is closed with the time
/// and counters of the last sample that was still inside it.
#[derive(Debug, Clone, Default)]
struct RunTracker {
    open: Option<(i64, Counters)>,
    done: Vec<Run>,
}

impl RunTracker {
    fn open(&mut self, t_ns: i64, before: Counters) {
        if self.open.is_none() {
            self.open = Some((t_ns, before));
        }
    }

    fn close(&mut self, end: Option<(i64, Counters)>, min_ns: i64) {
        if let (Some((start_ns, at_start)), Some((end_ns, at_end))) = (self.open.take(), end)
            && end_ns - start_ns >= min_ns
        {
            {
                self.done.push(Run {
                    start_ns,
                    end_ns,
                    at_start,
                    at_end,
                });
            }
        }
    }
}

const LEVELS_PER_DECADE: i32 = 20;
const LOWEST_DECADE: i32 = -12;
const HIGHEST_DECADE: i32 = 12;

/// Streaming static/spin segmenter; feed samples in time order with [`SignalSegmenter::push`].
#[derive(Debug, Clone)]
pub struct SignalSegmenter {
    cfg: SegmenterConfig,
    half: usize,
    win: usize,
    ring: VecDeque<Buffered>,
    origin: Option<Sample>,
    sum_a: [f64; 3],
    sum2_a: [f64; 3],
    sum_g: [f64; 3],
    sum2_g: [f64; 3],
    since_recompute: usize,
    levels: Vec<f64>,
    static_runs: Vec<RunTracker>,
    /// Number of grid levels below the previous centre sample's variance magnitude.
    prev_idx: usize,
    histogram: Vec<u64>,
    spin: RunTracker,
    counters: Counters,
    init_sum: f64,
    init_n: u64,
    samples: u64,
    dropped: u64,
    last_t: Option<i64>,
    first_t: Option<i64>,
    dts: Vec<i64>,
    period_ns: Option<i64>,
    /// Time and counters after the previous centre sample.
    prev_center: Option<(i64, Counters)>,
}

impl SignalSegmenter {
    /// A segmenter with the given settings.
    pub fn new(cfg: SegmenterConfig) -> Result<Self> {
        if cfg.window_samples < 3 {
            return Err(Error::invalid("window_samples", ">= 3", cfg.window_samples));
        }
        match cfg.threshold {
            ThresholdMode::InitialStatic {
                duration_s,
                multiple,
            } if !(duration_s > 0.0 && multiple > 0.0) => {
                return Err(Error::invalid(
                    "threshold",
                    "duration_s > 0 and multiple > 0",
                    format!("{duration_s}, {multiple}"),
                ));
            }
            ThresholdMode::Auto { quantile, multiple }
                if !(quantile > 0.0 && quantile < 1.0 && multiple > 0.0) =>
            {
                return Err(Error::invalid(
                    "threshold",
                    "0 < quantile < 1 and multiple > 0",
                    format!("{quantile}, {multiple}"),
                ));
            }
            ThresholdMode::Fixed(v) if !(v > 0.0 && v.is_finite()) => {
                return Err(Error::invalid("threshold", "a finite value > 0", v));
            }
            _ => {}
        }
        let half = cfg.window_samples / 2;
        let win = 2 * half + 1;
        let mut levels: Vec<f64> = (LOWEST_DECADE * LEVELS_PER_DECADE
            ..=HIGHEST_DECADE * LEVELS_PER_DECADE)
            .map(|j| 10f64.powf(f64::from(j) / f64::from(LEVELS_PER_DECADE)))
            .collect();
        if let ThresholdMode::Fixed(v) = cfg.threshold {
            levels.push(v);
            levels.sort_by(f64::total_cmp);
        }
        let n = levels.len();
        let period_ns = cfg.nominal_period_ns;
        Ok(Self {
            cfg,
            half,
            win,
            ring: VecDeque::with_capacity(win + 1),
            origin: None,
            sum_a: [0.0; 3],
            sum2_a: [0.0; 3],
            sum_g: [0.0; 3],
            sum2_g: [0.0; 3],
            since_recompute: 0,
            static_runs: vec![RunTracker::default(); n],
            prev_idx: n,
            histogram: vec![0; n + 1],
            levels,
            spin: RunTracker::default(),
            counters: Counters::default(),
            init_sum: 0.0,
            init_n: 0,
            samples: 0,
            dropped: 0,
            last_t: None,
            first_t: None,
            dts: Vec::new(),
            period_ns,
            prev_center: None,
        })
    }

    /// Records `n` samples known to be missing just before the next sample (sequence gap).
    pub fn push_dropped(&mut self, n: u64) {
        self.dropped += n;
        if let Some(b) = self.ring.back_mut() {
            b.missing_before += n;
        }
    }

    /// Adds one sample. Samples must come in non-decreasing time order.
    pub fn push(&mut self, s: &Sample) -> Result<()> {
        if let Some(last) = self.last_t
            && s.t_ns < last
        {
            return Err(Error::invalid(
                "sample time",
                "non-decreasing time stamps",
                format!("{} after {last}", s.t_ns),
            ));
        }
        let mut missing = 0;
        if let Some(last) = self.last_t {
            let dt = s.t_ns - last;
            match self.period_ns {
                Some(p) if p > 0 => {
                    if dt * 2 > 3 * p {
                        missing = ((dt as f64 / p as f64).round() as u64).saturating_sub(1);
                    }
                }
                _ => {
                    if dt > 0 {
                        self.dts.push(dt);
                    }
                    if self.dts.len() == 31 {
                        let mut d = self.dts.clone();
                        d.sort_unstable();
                        self.period_ns = Some(d[15]);
                    }
                }
            }
        }
        self.dropped += missing;
        self.last_t = Some(s.t_ns);
        self.first_t.get_or_insert(s.t_ns);
        self.samples += 1;
        let origin = *self.origin.get_or_insert(*s);
        let clipped = self.cfg.clip.is_some_and(|c| c.is_clipped(s));
        self.ring.push_back(Buffered {
            s: *s,
            clipped,
            missing_before: missing,
        });
        for k in 0..3 {
            let a = s.accel[k] - origin.accel[k];
            let g = s.gyro[k] - origin.gyro[k];
            self.sum_a[k] += a;
            self.sum2_a[k] += a * a;
            self.sum_g[k] += g;
            self.sum2_g[k] += g * g;
        }
        if self.ring.len() > self.win {
            if let Some(old) = self.ring.pop_front() {
                for k in 0..3 {
                    let a = old.s.accel[k] - origin.accel[k];
                    let g = old.s.gyro[k] - origin.gyro[k];
                    self.sum_a[k] -= a;
                    self.sum2_a[k] -= a * a;
                    self.sum_g[k] -= g;
                    self.sum2_g[k] -= g * g;
                }
            }
            self.since_recompute += 1;
            if self.since_recompute >= self.win {
                self.recompute_sums(&origin);
            }
        }
        if self.ring.len() == self.win {
            self.classify_center(&origin);
        }
        Ok(())
    }

    fn recompute_sums(&mut self, origin: &Sample) {
        self.since_recompute = 0;
        self.sum_a = [0.0; 3];
        self.sum2_a = [0.0; 3];
        self.sum_g = [0.0; 3];
        self.sum2_g = [0.0; 3];
        for b in &self.ring {
            for k in 0..3 {
                let a = b.s.accel[k] - origin.accel[k];
                let g = b.s.gyro[k] - origin.gyro[k];
                self.sum_a[k] += a;
                self.sum2_a[k] += a * a;
                self.sum_g[k] += g;
                self.sum2_g[k] += g * g;
            }
        }
    }

    fn classify_center(&mut self, origin: &Sample) {
        let n = self.win as f64;
        let mut var_a = [0.0; 3];
        let mut var_g = [0.0; 3];
        let mut rate = [0.0; 3];
        for k in 0..3 {
            var_a[k] = ((self.sum2_a[k] - self.sum_a[k] * self.sum_a[k] / n) / (n - 1.0)).max(0.0);
            var_g[k] = ((self.sum2_g[k] - self.sum_g[k] * self.sum_g[k] / n) / (n - 1.0)).max(0.0);
            rate[k] = self.sum_g[k] / n + origin.gyro[k] - self.cfg.gyro_zero[k];
        }
        let sigma_a = norm(var_a);
        let sigma_g = norm(var_g);
        let rate_mag = norm(rate);
        let Some(center) = self.ring.get(self.half).copied() else {
            return;
        };
        let t = center.s.t_ns;
        // Samples missing before this one count before it: a run starting here is clean.
        self.counters.dropped += center.missing_before;
        let before = self.counters;
        if center.clipped {
            self.counters.clipped += 1;
        }
        let after = self.counters;
        let first_t = self.first_t.unwrap_or(t);
        // A gap right before the centre sample breaks every run, so the run after it starts clean.
        if center.missing_before > 0 {
            let end = self.prev_center;
            let (ms, mp) = (self.min_static_ns(), self.min_spin_ns());
            for r in &mut self.static_runs {
                r.close(end, ms);
            }
            self.spin.close(end, mp);
            self.prev_idx = self.levels.len();
        }
        let spinning = rate_mag >= self.cfg.spin_min_rate;
        // Static-eligible samples: not spinning. Levels >= idx count this sample as static.
        let idx = if spinning {
            self.levels.len()
        } else {
            self.levels.partition_point(|&l| l < sigma_a)
        };
        if !spinning && sigma_a > 0.0 {
            self.histogram[idx] += 1;
        }
        if let ThresholdMode::InitialStatic { duration_s, .. } = self.cfg.threshold
            && ((t - first_t) as f64) * 1e-9 <= duration_s
        {
            self.init_sum += sigma_a;
            self.init_n += 1;
        }
        let min_static = self.min_static_ns();
        if idx > self.prev_idx {
            for r in &mut self.static_runs[self.prev_idx..idx] {
                r.close(self.prev_center, min_static);
            }
        } else {
            for r in &mut self.static_runs[idx..self.prev_idx] {
                r.open(t, before);
            }
        }
        self.prev_idx = idx;
        let steady = sigma_g.sqrt() <= self.cfg.spin_rel_std * rate_mag;
        if spinning && steady {
            self.spin.open(t, before);
        } else {
            let mp = self.min_spin_ns();
            self.spin.close(self.prev_center, mp);
        }
        self.prev_center = Some((t, after));
    }

    fn min_static_ns(&self) -> i64 {
        (self.cfg.min_static_s * 1e9) as i64
    }

    fn min_spin_ns(&self) -> i64 {
        (self.cfg.min_spin_s * 1e9) as i64
    }

    /// Ends the stream: picks the threshold, and returns the windows.
    pub fn finish(mut self) -> Result<Segmentation> {
        let (ms, mp) = (self.min_static_ns(), self.min_spin_ns());
        let end = self.prev_center;
        for r in &mut self.static_runs {
            r.close(end, ms);
        }
        self.spin.close(end, mp);
        let (floor, wanted, source) = match self.cfg.threshold {
            ThresholdMode::Fixed(v) => (v, v, ThresholdSource::Fixed),
            ThresholdMode::InitialStatic {
                duration_s,
                multiple,
            } => {
                if self.init_n == 0 {
                    return Err(Error::TooFewObservations {
                        what: format!("initial static interval of {duration_s} s"),
                        expected: 1,
                        got: 0,
                    });
                }
                let f = self.init_sum / self.init_n as f64;
                (f, multiple * f, ThresholdSource::InitialStatic)
            }
            ThresholdMode::Auto { quantile, multiple } => {
                let total: u64 = self.histogram.iter().sum();
                if total == 0 {
                    return Err(Error::TooFewObservations {
                        what:
                            "automatic threshold (non-spinning samples with a full moving window)"
                                .to_owned(),
                        expected: 1,
                        got: 0,
                    });
                }
                let target = (quantile * total as f64).ceil() as u64;
                let mut acc = 0;
                let mut f = f64::NAN;
                for (j, &c) in self.histogram.iter().enumerate() {
                    acc += c;
                    if acc >= target.max(1) {
                        f = self.levels.get(j).copied().unwrap_or(f64::INFINITY);
                        break;
                    }
                }
                (f, multiple * f, ThresholdSource::Auto)
            }
        };
        if !wanted.is_finite() || wanted <= 0.0 {
            return Err(Error::invalid(
                "static threshold",
                "a finite value > 0",
                wanted,
            ));
        }
        let level = self
            .levels
            .partition_point(|&l| l <= wanted)
            .saturating_sub(1);
        let threshold = self.levels[level];
        let mut windows = Vec::new();
        for (i, r) in self.static_runs[level].done.iter().enumerate() {
            windows.push(run_window(WindowKind::Static, r, format!("static_{i}")));
        }
        for (i, r) in self.spin.done.iter().enumerate() {
            windows.push(run_window(WindowKind::Spin, r, format!("spin_{i}")));
        }
        windows.sort_by_key(|w| (w.start_ns, w.end_ns));
        Ok(Segmentation {
            windows,
            threshold,
            noise_floor: floor,
            source,
            samples: self.samples,
            dropped: self.dropped,
        })
    }
}

fn run_window(kind: WindowKind, r: &Run, label: String) -> Window {
    Window {
        kind,
        start_ns: r.start_ns,
        end_ns: r.end_ns,
        label,
        flags: WindowFlags {
            clipped: r.at_end.clipped - r.at_start.clipped,
            dropped: r.at_end.dropped - r.at_start.dropped,
            motion: false,
            short: false,
        },
    }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
