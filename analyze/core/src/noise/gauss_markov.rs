//! The Allan variance of a first-order Gauss-Markov (exponentially correlated) bias, and how
//! imurig states such a bias in IEEE 952 terms.
//!
//! A stationary Gauss-Markov process of standard deviation `s` and correlation time `T`
//! (autocorrelation `s^2 exp(-|t|/T)`) has the Allan variance (IEEE 952, Annex C, with the
//! driving density `q^2 = 2 s^2 / T`)
//!
//! ```text
//! sigma^2(tau) = (2 s^2 T / tau) (1 - (T / (2 tau)) (3 - 4 exp(-tau/T) + exp(-2 tau/T)))
//! ```
//!
//! It rises as a rate random walk `K = s sqrt(2/T)` for `tau << T` and falls as white noise
//! `N = s sqrt(2 T)` for `tau >> T`; between, it peaks at `tau = 1.8926 T` with
//! `sigma = 0.6174 s`. It has no flat region, so it has no exact bias instability `B`. imurig
//! states its `B` by the read-off rule of IEEE 952 applied to the peak: `B = sigma_peak /
//! 0.664 = 0.9298 s`, the flicker floor that would touch the bump at its top. The constants
//! are computed here from the formula (see the test), not copied.

/// `tau_peak / T` of a Gauss-Markov Allan deviation.
pub const PEAK_TAU_OVER_TAU_C: f64 = 1.892_6;

/// `sigma_peak / s` of a Gauss-Markov Allan deviation.
pub const PEAK_ADEV_OVER_SIGMA: f64 = 0.617_36;

/// `B / s`: the bias instability imurig states for a Gauss-Markov bias of sigma `s`
/// (peak over the flicker read-off factor `sqrt(2 ln 2 / pi) = 0.6643`).
pub fn bias_instability_of_gauss_markov(sigma: f64) -> f64 {
    let flicker_factor = 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI;
    sigma * PEAK_ADEV_OVER_SIGMA / flicker_factor.sqrt()
}

/// Allan variance of a Gauss-Markov process (`sigma` its standard deviation, `tau_c` its
/// correlation time) at cluster time `tau`.
pub fn gauss_markov_avar(sigma: f64, tau_c: f64, tau: f64) -> f64 {
    let x = tau / tau_c;
    if x < 1e-4 {
        // series: 2 s^2 tau / (3 T) (1 - 3 x / 4 + ...)
        return 2.0 * sigma * sigma * x / 3.0 * (1.0 - 0.75 * x);
    }
    2.0 * sigma * sigma / x * (1.0 - (3.0 - 4.0 * (-x).exp() + (-2.0 * x).exp()) / (2.0 * x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_constants_follow_from_the_formula() {
        let (mut best, mut at) = (0.0, 0.0);
        for i in 1..200_000 {
            let x = f64::from(i) * 5e-5;
            let v = gauss_markov_avar(1.0, 1.0, x);
            if v > best {
                (best, at) = (v, x);
            }
        }
        assert!((at - PEAK_TAU_OVER_TAU_C).abs() < 1e-3, "{at}");
        assert!(
            (best.sqrt() - PEAK_ADEV_OVER_SIGMA).abs() < 1e-4,
            "{}",
            best.sqrt()
        );
        assert!((bias_instability_of_gauss_markov(1.0) - 0.9298).abs() < 1e-3);
        // limits: random walk below, white above
        let t = 1e-3;
        assert!((gauss_markov_avar(1.0, 1.0, t) / (2.0 * t / 3.0) - 1.0).abs() < 1e-3);
        let t = 1e4;
        assert!((gauss_markov_avar(1.0, 1.0, t) / (2.0 / t) - 1.0).abs() < 1e-3);
    }
}
