//! The synthetic ground truth of the `rig` fit honesty checks, shared by
//! `tests/synthetic_rig.rs` and `benches/honesty.rs` (which prints the figures): known `S`, `b`,
//! correlated noise, the six- and eleven-position references, and the spread of the normalized
//! errors over many seeds.

// Helpers of tests and benches: bad fixtures panic, which is what they want.
#![allow(clippy::unwrap_used, dead_code)]

use imurig_core::Welford3;
use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{CalibrationMeta, Instrument};
use imurig_core::segment::WindowFlags;
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub const G: f64 = 9.80665;

pub fn true_s() -> Matrix3<f64> {
    Matrix3::new(
        1.03, 0.012, -0.021, -0.008, 0.975, 0.015, 0.018, -0.011, 1.012,
    )
}

pub fn true_b() -> Vector3<f64> {
    Vector3::new(0.21, -0.34, 0.12)
}

/// Correlated per-sample noise: covariance L L^T, in m/s^2.
pub fn noise_l() -> Matrix3<f64> {
    Matrix3::new(0.020, 0.0, 0.0, 0.006, 0.028, 0.0, -0.004, 0.005, 0.024)
}

pub fn six() -> Vec<Vector3<f64>> {
    let mut v = Vec::new();
    for i in 0..3 {
        v.push(Vector3::ith(i, G));
        v.push(Vector3::ith(i, -G));
    }
    v
}

pub fn eleven() -> Vec<Vector3<f64>> {
    let mut v = six();
    for d in [
        [1.0, 0.0, 1.0],
        [-1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [0.0, -1.0, 1.0],
        [1.0, 1.0, 0.0],
    ] {
        v.push(Vector3::from(d).normalize() * G);
    }
    v
}

pub fn observe(refs: &[Vector3<f64>], n: usize, rng: &mut ChaCha8Rng) -> Vec<RigObservation> {
    let (s, b, l) = (true_s(), true_b(), noise_l());
    refs.iter()
        .enumerate()
        .map(|(k, r)| {
            let mut acc = Welford3::new();
            let clean = s * r + b;
            for _ in 0..n {
                let z = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                let x = clean + l * z;
                acc.push([x[0], x[1], x[2]]);
            }
            RigObservation {
                label: format!("pose{k}"),
                mean: acc.mean(),
                cov_of_mean: acc.covariance_of_mean(),
                reference: *r,
                flags: WindowFlags::default(),
                context: imurig_core::fit::window_noise::WindowContext::default(),
            }
        })
        .collect()
}

pub fn meta() -> CalibrationMeta {
    CalibrationMeta::new("synthetic", Instrument::Accelerometer, "2g")
}

pub fn truth_vec() -> [f64; 12] {
    let (s, b) = (true_s(), true_b());
    let mut t = [0.0; 12];
    for i in 0..3 {
        for j in 0..3 {
            t[3 * i + j] = s[(i, j)];
        }
        t[9 + i] = b[i];
    }
    t
}

pub fn normalized_errors(cal: &imurig_core::Calibration) -> [f64; 12] {
    let t = truth_vec();
    let mut e = [0.0; 12];
    for k in 0..12 {
        let (est, std) = if k < 9 {
            (cal.s[k / 3][k % 3], cal.s_std[k / 3][k % 3])
        } else {
            (cal.b[k - 9], cal.b_std[k - 9])
        };
        e[k] = (est - t[k]) / std;
    }
    e
}

/// Mean and standard deviation of the normalized errors of each parameter over `seeds`.
pub fn spreads(refs: &[Vector3<f64>], seeds: u64, opts: &RigOptions) -> Vec<(f64, f64)> {
    let mut all: Vec<[f64; 12]> = Vec::new();
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let obs = observe(refs, 200, &mut rng);
        let fit = fit_rig(&meta(), &obs, opts).unwrap();
        all.push(normalized_errors(&fit.calibration));
    }
    (0..12)
        .map(|k| {
            let n = all.len() as f64;
            let mean = all.iter().map(|e| e[k]).sum::<f64>() / n;
            let var = all.iter().map(|e| (e[k] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (mean, var.sqrt())
        })
        .collect()
}
