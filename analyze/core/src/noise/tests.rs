//! Synthetic noise with a known Allan deviation.
#![allow(clippy::unwrap_used)]

use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::allan::{AllanAccumulator, oadev};
use super::fit::fit_noise;
use super::gauss_markov::{bias_instability_of_gauss_markov, gauss_markov_avar};

fn white(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| sigma * rng.sample::<f64, _>(StandardNormal))
        .collect()
}

#[test]
fn white_noise_reads_sigma_over_sqrt_m_and_fits_n() {
    let (rate, sigma) = (100.0, 0.02);
    let y = white(400_000, sigma, 1);
    let curve = oadev(&y, rate, 4096).unwrap();
    let fit = fit_noise(&curve).unwrap();
    for p in &fit.points {
        let truth = sigma / (p.point.m as f64).sqrt();
        // within 4 one-sigma half-widths of the interval
        let half = 0.5 * (p.hi - p.lo);
        assert!(
            (p.point.adev - truth).abs() < 4.0 * half,
            "tau {}: {} vs {truth} (+-{half})",
            p.point.tau_s,
            p.point.adev
        );
    }
    let n = fit.n.unwrap();
    let truth = sigma / rate.sqrt();
    assert!((n.value / truth - 1.0).abs() < 0.01, "{n:?} vs {truth}");
    assert!((n.value - truth).abs() < 4.0 * n.std, "{n:?}");
    assert!(
        fit.b.is_none() && fit.k.is_none() && fit.r.is_none(),
        "{fit:?}"
    );
    assert!(fit.tau_c_s.is_none());
}

#[test]
fn rate_random_walk_reads_k_sqrt_tau_over_3() {
    // y is a random walk: y_i = y_{i-1} + K sqrt(dt) w_i, plus white noise
    let (rate, k, sigma): (f64, f64, f64) = (10.0, 1e-3, 1e-3);
    let dt = 1.0 / rate;
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut acc = AllanAccumulator::new(256);
    let mut b = 0.0;
    for _ in 0..400_000 {
        b += k * dt.sqrt() * rng.sample::<f64, _>(StandardNormal);
        acc.push(b + sigma * rng.sample::<f64, _>(StandardNormal))
            .unwrap();
    }
    let curve = acc.curve(dt);
    let fit = fit_noise(&curve).unwrap();
    let kk = fit.k.unwrap();
    assert!((kk.value / k - 1.0).abs() < 0.2, "{kk:?}");
    let n = fit.n.unwrap();
    assert!(
        (n.value / (sigma / rate.sqrt()) - 1.0).abs() < 0.05,
        "{n:?}"
    );
    // analytic curve at the large taus (pre-averaged levels included), within the intervals
    for p in fit.points.iter().filter(|p| p.point.tau_s > 100.0) {
        let t = p.point.tau_s;
        let truth = (k * k * t / 3.0 + sigma * sigma / (rate * t)).sqrt();
        assert!(
            p.point.adev > truth / 3.0 && p.point.adev < truth * 3.0,
            "tau {t}: {} vs {truth}",
            p.point.adev
        );
    }
}

#[test]
fn gauss_markov_bump_gives_tau_c_and_its_b() {
    // discrete first-order Gauss-Markov with unit sigma, tau_c = 20 s, at 10 Hz, 2e6 samples
    let (rate, tau_c, s): (f64, f64, f64) = (10.0, 20.0, 1.0);
    let phi = (-1.0 / (rate * tau_c)).exp();
    let q = (1.0 - phi * phi).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut acc = AllanAccumulator::new(1024);
    let mut x = 0.0;
    for _ in 0..2_000_000 {
        x = phi * x + s * q * rng.sample::<f64, _>(StandardNormal);
        acc.push(x).unwrap();
    }
    let curve = acc.curve(1.0 / rate);
    for p in curve.iter().filter(|p| p.tau_s >= 1.0 && p.tau_s <= 2000.0) {
        let truth = gauss_markov_avar(s, tau_c, p.tau_s).sqrt();
        assert!(
            (p.adev / truth - 1.0).abs() < 0.15,
            "tau {}: {} vs {truth}",
            p.tau_s,
            p.adev
        );
    }
    let fit = fit_noise(&curve).unwrap();
    let tc = fit.tau_c_s.unwrap();
    assert!(tc > tau_c / 1.5 && tc < tau_c * 1.5, "{tc}");
    let b = fit.b.unwrap().value;
    let truth = bias_instability_of_gauss_markov(s);
    eprintln!("GM: B fit {b} vs stated {truth}, tau_c {tc}");
    assert!(fit.bump);
    assert!((b / truth - 1.0).abs() < 0.25, "B {b} vs {truth}");
}

#[test]
fn an_unresolved_random_walk_gets_an_upper_bound_that_holds() {
    // a random walk far below the white noise over a short record: K is not resolved, and
    // the bound from the curve must lie above the true K over many seeds (a 95 % bound per
    // tau, the minimum over taus: allow a few misses out of 40)
    let (rate, k, sigma): (f64, f64, f64) = (100.0, 2e-5, 1e-2);
    let dt = 1.0 / rate;
    let mut misses = 0;
    let mut ratios = Vec::new();
    for seed in 0..40 {
        let mut rng = ChaCha8Rng::seed_from_u64(100 + seed);
        let mut acc = AllanAccumulator::new(64);
        let mut b = 0.0;
        for _ in 0..60_000 {
            b += k * dt.sqrt() * rng.sample::<f64, _>(StandardNormal);
            acc.push(b + sigma * rng.sample::<f64, _>(StandardNormal))
                .unwrap();
        }
        let fit = fit_noise(&acc.curve(dt)).unwrap();
        assert!(fit.k.is_none(), "seed {seed}: K resolved {:?}", fit.k);
        let upper = fit.k_upper.unwrap();
        ratios.push(upper / k);
        if upper < k {
            misses += 1;
        }
    }
    assert!(
        misses <= 4,
        "{misses} of 40 bounds below the true K: {ratios:?}"
    );
    // and the bound is informative (seen: 0.92 to 4.1 times the truth, 2 misses of 40)
    assert!(ratios.iter().all(|r| *r < 10.0), "{ratios:?}");
}
