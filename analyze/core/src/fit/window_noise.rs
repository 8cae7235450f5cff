//! The error model of the `rig` fit's window means beyond white noise: the slow bias
//! processes between windows, the quantization floor, and the pointing error one pose's
//! windows share. [`window_covariance`] builds the full `3n x 3n` covariance of the stacked
//! window means from them (see `docs/NOISE.md`, "How the fit uses noise").
//!
//! - **Bias drift.** The bias of an instrument wanders by a rate random walk `K`
//!   (u/sqrt(s)) and a bias instability `B` (a Gauss-Markov process of 1-sigma `B` and
//!   correlation time `tau`). The fitted `b` is the bias at the reference time of the
//!   recording (its first sample); the mean of window `i` at time `t_i` after it then errs by
//!   `w(t_i)`, with `Cov(w_i, w_j) = K^2 min(t_i, t_j) + B^2 exp(-|t_i - t_j| / tau)` per axis
//!   within one recording and 0 between recordings (the stationary Gauss-Markov form is
//!   conservative for a process that starts at 0). Without a known `tau` the instability is
//!   taken as constant over a recording (`exp(0) = 1`): a common offset, the conservative
//!   limit for `b`.
//! - **Quantization.** A reading is a whole number of LSB `D`. With white noise of standard
//!   deviation `sigma` well above `D` the rounding errors average out (and their `D^2 / 12`
//!   is in the sample variance); with `sigma` below about `D / 2` the window mean itself is
//!   off by a deterministic amount up to `D / 2`. For a true value at a random place in the
//!   LSB grid that error has variance `sum_m D^2 / (2 pi^2 m^2) exp(-4 pi^2 m^2 sigma^2 / D^2)`
//!   (the Fourier series of the rounding error under Gaussian dither), which is `D^2 / 12`
//!   (uniform within +/-`D`/2) for a window that reads constant counts and vanishes for
//!   `sigma > D / 2`. `sigma^2` is estimated as the sample variance minus `D^2 / 12`
//!   (Sheppard), floored at 0 (conservative). Two windows whose means round to the same
//!   count on an axis err by nearly the same amount: their errors are taken
//!   as correlated with [`SAME_COUNT_CORRELATION`] (0.98); windows at different counts as
//!   independent. A window whose sample
//!   standard deviation is below one LSB on some axis is counted as `below_lsb`.
//! - **Pointing.** A pose's orientation error `delta` (1-sigma `sigma_p` per axis) tilts the
//!   reference `r` of every window of that pose to `r - [r]x delta`, so the window mean errs
//!   by `-S [r]x delta`: `Cov_ij = sigma_p^2 S [r_i]x [r_j]x^T S^T` for windows of the same
//!   pose (in one recording or across pooled recordings: the geometry that makes the error
//!   repeats), 0 between poses.

use nalgebra::{DMatrix, Matrix3};
use serde::{Deserialize, Serialize};

/// Correlation of the rounding errors of two windows that read the same count on an axis:
/// nearly 1 (their true values differ by the drift and the Earth rate between poses, a small
/// part of an LSB); the 2 % independent part keeps the covariance of windows that read
/// constant counts positive definite.
pub const SAME_COUNT_CORRELATION: f64 = 0.98;

/// Where and when a window was recorded: what its errors share with other windows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowContext {
    /// Index of the recording (session); drift is independent between recordings.
    pub recording: u32,
    /// Middle of the window after the recording's reference time (its first sample), s.
    pub time_s: f64,
    /// Pose the window was recorded at; windows of one pose share its pointing error, in one
    /// recording and across recordings (the pipeline identifies a pose by its commanded
    /// angles). `None`: the window's pointing error is its own.
    pub pose: Option<u32>,
    /// One LSB in raw units per axis (0 = unknown: no quantization floor).
    pub lsb: f64,
    /// Per-sample variance of the raw readings per axis (raw units squared).
    pub sample_var: [f64; 3],
    /// Spin windows of the gyroscope: the reference's derivative by a tilt of the spin axis
    /// (two columns, rad/s per rad, sensor frame; [`crate::fit::spin_tilt`]). `None`: the
    /// window does not see the spin axis.
    #[serde(default)]
    pub spin_tilt: Option<[[f64; 3]; 2]>,
}

/// The slow bias processes of one instrument per axis, SI (`docs/NOISE.md`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BiasDrift {
    /// Rate random walk `K` per axis, u/sqrt(s).
    pub random_walk: [f64; 3],
    /// Bias instability `B` per axis, u (1-sigma of the Gauss-Markov process).
    pub instability: [f64; 3],
    /// Correlation time of the instability, s; `None` (or not positive): constant over a
    /// recording.
    pub tau_s: Option<f64>,
}

impl BiasDrift {
    /// True when it adds nothing.
    pub fn is_zero(&self) -> bool {
        self.random_walk
            .iter()
            .chain(&self.instability)
            .all(|v| *v == 0.0)
    }

    /// Covariance per axis between the drift errors of two windows of one recording.
    fn cov(&self, axis: usize, t_i: f64, t_j: f64) -> f64 {
        let k = self.random_walk[axis];
        let b = self.instability[axis];
        let rw = k * k * t_i.min(t_j).max(0.0);
        let corr = match self.tau_s {
            Some(tau) if tau > 0.0 && tau.is_finite() => (-(t_i - t_j).abs() / tau).exp(),
            _ => 1.0,
        };
        rw + b * b * corr
    }
}

/// Variance of the rounding error of a window mean with one LSB `d` and white noise of
/// per-sample variance `sample_var` (see the module docs).
pub fn quantization_variance(d: f64, sample_var: f64) -> f64 {
    if d <= 0.0 || !d.is_finite() {
        return 0.0;
    }
    let sigma2 = (sample_var - d * d / 12.0).max(0.0);
    if sigma2 == 0.0 {
        return d * d / 12.0;
    }
    let pi2 = std::f64::consts::PI.powi(2);
    let damp = |m: f64| (-4.0 * pi2 * m * m * sigma2 / (d * d)).exp();
    let terms = 64u32;
    let mut sum = 0.0;
    for m in 1..=terms {
        let m = f64::from(m);
        sum += d * d / (2.0 * pi2 * m * m) * damp(m);
    }
    // the tail beyond `terms`: sum_{m > M} 1/m^2 < 1/M, damped at least by damp(M + 1)
    let m = f64::from(terms);
    sum += d * d / (2.0 * pi2 * m) * damp(m + 1.0);
    sum.min(d * d / 12.0)
}

/// True when the window's sample standard deviation is below one LSB on some axis.
pub fn below_lsb(ctx: &WindowContext) -> bool {
    ctx.lsb > 0.0 && ctx.sample_var.iter().any(|v| v.sqrt() < ctx.lsb)
}

/// What [`window_covariance`] adds to the white noise of each window.
#[derive(Debug, Clone, Copy)]
pub struct ErrorModel<'a> {
    /// Slow bias processes.
    pub drift: &'a BiasDrift,
    /// Add the quantization floor.
    pub quantization: bool,
    /// Pointing error of a pose, rad per axis (0 = none).
    pub pointing_std_rad: f64,
    /// Current estimate of `S` (for the pointing term; `None` skips it).
    pub s: Option<&'a Matrix3<f64>>,
}

/// One window's inputs to [`window_covariance`].
#[derive(Debug, Clone, Copy)]
pub struct WindowInput<'a> {
    /// Mean raw reading.
    pub mean: &'a nalgebra::Vector3<f64>,
    /// White-noise covariance of the mean plus any per-window floors.
    pub own: &'a Matrix3<f64>,
    /// Reference.
    pub reference: &'a nalgebra::Vector3<f64>,
    /// Context.
    pub ctx: &'a WindowContext,
}

/// The full covariance of the stacked window means (window-major, 3 rows each).
pub fn window_covariance(windows: &[WindowInput<'_>], model: &ErrorModel<'_>) -> DMatrix<f64> {
    let n = windows.len();
    let mut v = DMatrix::<f64>::zeros(3 * n, 3 * n);
    let quant: Vec<[f64; 3]> = windows
        .iter()
        .map(|w| {
            std::array::from_fn(|a| {
                if model.quantization {
                    quantization_variance(w.ctx.lsb, w.ctx.sample_var[a])
                } else {
                    0.0
                }
            })
        })
        .collect();
    let sp2 = model.pointing_std_rad.powi(2);
    for i in 0..n {
        let wi = &windows[i];
        for j in i..n {
            let wj = &windows[j];
            let mut block = if i == j { *wi.own } else { Matrix3::zeros() };
            let same_rec = wi.ctx.recording == wj.ctx.recording;
            // One pose, one geometry error: shared across its windows and across runs.
            let same_pose = i == j || (wi.ctx.pose.is_some() && wi.ctx.pose == wj.ctx.pose);
            if same_pose
                && sp2 > 0.0
                && let Some(s) = model.s
            {
                let ci = wi.reference.cross_matrix();
                let cj = wj.reference.cross_matrix();
                block += s * ci * cj.transpose() * s.transpose() * sp2;
            }
            for a in 0..3 {
                if same_rec && !model.drift.is_zero() {
                    block[(a, a)] += model.drift.cov(a, wi.ctx.time_s, wj.ctx.time_s);
                }
                let (qi, qj) = (quant[i][a], quant[j][a]);
                let d = wi.ctx.lsb;
                // the same rounded count (an equivalence: the matrix stays positive definite)
                let same_count = i == j
                    || (d > 0.0
                        && (wj.ctx.lsb - d).abs() <= 1e-9 * d
                        && (wi.mean[a] / d).round() as i64 == (wj.mean[a] / d).round() as i64);
                if qi > 0.0 && qj > 0.0 && same_count {
                    let rho = if i == j { 1.0 } else { SAME_COUNT_CORRELATION };
                    block[(a, a)] += rho * (qi * qj).sqrt();
                }
            }
            v.view_mut((3 * i, 3 * j), (3, 3)).copy_from(&block);
            if i != j {
                v.view_mut((3 * j, 3 * i), (3, 3))
                    .copy_from(&block.transpose());
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn quantization_variance_limits() {
        let d = 0.1;
        assert!((quantization_variance(d, 0.0) - d * d / 12.0).abs() < 1e-4 * d * d / 12.0);
        // sigma = D / 2 is well dithered
        let sv = 0.25 * d * d + d * d / 12.0;
        assert!(quantization_variance(d, sv) < 1e-5 * d * d);
        assert!(quantization_variance(0.0, 1.0).abs() < 1e-300);
    }

    #[test]
    fn quantization_variance_matches_a_monte_carlo_of_rounding() {
        // true values spread over the LSB grid, sigma = 0.2 D, 2000 samples per "window"
        use rand::{RngExt, SeedableRng};
        use rand_distr::{Distribution, Normal};
        let d = 1.0;
        let sigma = 0.2;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let normal = Normal::new(0.0, sigma).unwrap();
        let (mut sq, mut var_sum) = (0.0, 0.0);
        let trials = 400;
        for _ in 0..trials {
            let x: f64 = rng.random_range(0.0..1.0);
            let reads: Vec<f64> = (0..2000)
                .map(|_| (x + normal.sample(&mut rng)).round())
                .collect();
            let mean = reads.iter().sum::<f64>() / reads.len() as f64;
            let var =
                reads.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (reads.len() - 1) as f64;
            sq += (mean - x).powi(2) - var / reads.len() as f64;
            var_sum += var;
        }
        let measured = sq / f64::from(trials);
        let model = quantization_variance(d, var_sum / f64::from(trials));
        assert!(measured > 0.0);
        // conservative (the Sheppard estimate of sigma is low at 0.2 D), within a factor 3
        assert!(
            model >= 0.8 * measured && model < 3.0 * measured,
            "{model} {measured}"
        );
    }

    #[test]
    fn drift_covariance_is_random_walk_plus_instability() {
        let drift = BiasDrift {
            random_walk: [1e-3; 3],
            instability: [2e-3; 3],
            tau_s: Some(100.0),
        };
        assert!((drift.cov(0, 50.0, 200.0) - (1e-6 * 50.0 + 4e-6 * (-1.5f64).exp())).abs() < 1e-15);
        let no_tau = BiasDrift {
            tau_s: None,
            ..drift
        };
        assert!((no_tau.cov(1, 10.0, 500.0) - (1e-5 + 4e-6)).abs() < 1e-15);
    }

    #[test]
    fn windows_of_one_pose_share_the_pointing_error() {
        let s = Matrix3::identity();
        let (m, own) = (Vector3::zeros(), Matrix3::identity() * 1e-12);
        let (r1, r2) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 0.0, -2.0));
        let ctx = WindowContext {
            pose: Some(4),
            ..WindowContext::default()
        };
        let other = WindowContext {
            pose: Some(5),
            ..WindowContext::default()
        };
        let drift = BiasDrift::default();
        let model = ErrorModel {
            drift: &drift,
            quantization: false,
            pointing_std_rad: 1e-3,
            s: Some(&s),
        };
        let w = |r, c| WindowInput {
            mean: &m,
            own: &own,
            reference: r,
            ctx: c,
        };
        let v = window_covariance(&[w(&r1, &ctx), w(&r2, &ctx), w(&r1, &other)], &model);
        // x axis: var 1e-6 |r|^2, cross -2e-6 (opposite rates), other pose independent
        assert!((v[(0, 0)] - 1e-6 - 1e-12).abs() < 1e-18);
        assert!((v[(0, 3)] + 2e-6).abs() < 1e-18);
        assert!(v[(0, 6)].abs() < 1e-30);
        assert!(nalgebra::Cholesky::new(v + DMatrix::identity(9, 9) * 1e-15).is_some());
        // The same pose in another recording shares the error too.
        let later = WindowContext {
            recording: 1,
            ..ctx
        };
        let v = window_covariance(&[w(&r1, &ctx), w(&r1, &later)], &model);
        assert!((v[(0, 3)] - 1e-6).abs() < 1e-18);
    }
}
