//! The rounding error of a quantized reading's window mean: its variance under Gaussian
//! dither ([`quantization_variance`]), which dither a window's samples tell
//! ([`dither_variance`]), and the covariance of two windows' rounding errors at a lag
//! ([`rounding_covariance`]). [`crate::fit::window_noise`] builds the fit's quantization floor
//! and shared rounding from them (see its module docs, "Quantization").

/// Variance of the rounding error of a window mean with one LSB `d`, per-sample variance
/// `sample_var` over `samples` samples (0 = unknown) and the noise model's white per-sample
/// variance `white_var` (0 = unknown; see [`crate::fit::window_noise`], "Quantization").
pub fn quantization_variance(d: f64, sample_var: f64, white_var: f64, samples: u64) -> f64 {
    if d <= 0.0 || !d.is_finite() {
        return 0.0;
    }
    let sigma2 = dither_variance(d, sample_var, white_var, samples);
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

/// The variance of the Gaussian dither the rounding error of a window mean sees: the noise
/// model's white variance, or, where the samples spread over more than two counts (sample
/// variance above `d^2 / 4 * n / (n - 1)`, the largest two adjacent counts give over `n`
/// samples), the larger Sheppard estimate `sample_var - d^2 / 12`. Samples within two
/// adjacent counts do not tell the dither: a true value near a count boundary flips the
/// reading under any noise, however small, and Sheppard's estimate would then take the flips
/// for wide noise and drop the floor. `samples` 0 (unknown) takes `n / (n - 1)` as 1.1.
pub fn dither_variance(d: f64, sample_var: f64, white_var: f64, samples: u64) -> f64 {
    let white = if white_var.is_finite() {
        white_var.max(0.0)
    } else {
        0.0
    };
    let bessel = if samples >= 2 {
        samples as f64 / (samples - 1) as f64
    } else {
        1.1
    };
    if sample_var > d * d / 4.0 * bessel * (1.0 + 1e-9) {
        white.max(sample_var - d * d / 12.0)
    } else {
        white
    }
}

/// Fourier terms of the cross-window rounding covariance (the truncation is below
/// `D^2 / (2 pi^2 M)`, 0.5 % of `D^2 / 12`).
const CROSS_TERMS: u32 = 128;

/// Covariance of the rounding errors of two window means on one axis with one LSB `d`, dither
/// variances `dither_i`, `dither_j` ([`dither_variance`]) and true readings that differ by
/// `delta` (known to variance `delta_var`): for a true value at a uniform place in the LSB grid
/// the rounding error is a sawtooth of period `d`, whose autocorrelation at lag `delta` is
/// `sum_m d^2 / (2 pi^2 m^2) cos(2 pi m delta / d)`; Gaussian dither damps term `m` by
/// `exp(-2 pi^2 m^2 (dither_i + dither_j) / d^2)`, an uncertain lag by
/// `exp(-2 pi^2 m^2 delta_var / d^2)`. At `delta = 0` with equal dither it is
/// [`quantization_variance`]; without dither `d^2 / 12 (1 - 6 u (1 - u))` with `u` the
/// fractional part of `delta / d` (half an LSB apart: correlation -1/2).
pub fn rounding_covariance(
    d: f64,
    dither_i: f64,
    dither_j: f64,
    delta: f64,
    delta_var: f64,
) -> f64 {
    if d <= 0.0 || !d.is_finite() || !delta.is_finite() {
        return 0.0;
    }
    let pi2 = std::f64::consts::PI.powi(2);
    let spread = (dither_i.max(0.0) + dither_j.max(0.0) + delta_var.max(0.0)) / (d * d);
    let mut sum = 0.0;
    for m in 1..=CROSS_TERMS {
        let m = f64::from(m);
        let damp = (-2.0 * pi2 * m * m * spread).exp();
        if damp < 1e-12 {
            break;
        }
        let phase = 2.0 * std::f64::consts::PI * m * delta / d;
        sum += d * d / (2.0 * pi2 * m * m) * damp * phase.cos();
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantization_variance_limits() {
        let d = 0.1;
        assert!((quantization_variance(d, 0.0, 0.0, 0) - d * d / 12.0).abs() < 1e-4 * d * d / 12.0);
        // sigma = D / 2 is well dithered
        let sv = 0.25 * d * d + d * d / 12.0;
        assert!(quantization_variance(d, sv, 0.0, 0) < 1e-5 * d * d);
        assert!(quantization_variance(0.0, 1.0, 0.0, 0).abs() < 1e-300);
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
        assert!(measured > 0.0);
        // The samples (sigma = 0.2 D) span about two counts: they cannot tell the dither, so
        // without a noise model the floor is the full D^2 / 12 (conservative) ...
        let unknown = quantization_variance(d, var_sum / f64::from(trials), 0.0, 2000);
        assert!((unknown - d * d / 12.0).abs() < 1e-3 * d * d, "{unknown}");
        // ... and with the model's white noise it is the rounding error's variance.
        let model = quantization_variance(d, var_sum / f64::from(trials), sigma * sigma, 2000);
        assert!(
            model >= 0.75 * measured && model < 1.33 * measured,
            "{model} {measured}"
        );
    }

    #[test]
    fn rounding_covariance_is_the_sawtooth_autocorrelation() {
        // Monte Carlo: two true values delta apart at a uniform place in the LSB grid,
        // rounded without dither, against the closed form d^2/12 (1 - 6 u (1 - u)).
        use rand::{RngExt, SeedableRng};
        let d = 1.0;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for delta in [0.0, 0.1, 0.25, 0.5, 1.3] {
            let trials = 20_000;
            let mut sum = 0.0;
            for _ in 0..trials {
                let x: f64 = rng.random_range(0.0..1.0);
                sum += (x.round() - x) * ((x + delta).round() - (x + delta));
            }
            let measured = sum / f64::from(trials);
            let u = delta - f64::floor(delta);
            let closed = d * d / 12.0 * (1.0 - 6.0 * u * (1.0 - u));
            let series = rounding_covariance(d, 0.0, 0.0, delta, 0.0);
            assert!(
                (series - closed).abs() < 0.006 * d * d / 12.0,
                "{delta}: {series} {closed}"
            );
            assert!(
                (measured - closed).abs() < 0.003,
                "{delta}: {measured} {closed}"
            );
        }
        // an uncertain lag of many LSB decorrelates; dither damps like the variance
        assert!(rounding_covariance(d, 0.0, 0.0, 0.0, 4.0).abs() < 1e-12);
        let q = quantization_variance(d, 0.0, 0.04, 100);
        let c = rounding_covariance(d, 0.04, 0.04, 0.0, 0.0);
        assert!((q - c).abs() < 0.01 * q, "{q} {c}");
    }
}
