//! Synthetic ground truth for the rig-free methods: `gravity-norm` (accelerometer) and
//! `ferraris` (accelerometer and gyroscope).

// Test helpers outside #[test] functions panic on bad fixtures, which is what a test wants.
#![allow(clippy::unwrap_used)]

use imurig_core::fit::ferraris::{FACE_LABELS, FerrarisOptions, RotationIntegral, fit_ferraris};
use imurig_core::fit::gravity_norm::{GravityNormOptions, fit_accel_gravity_norm};
use imurig_core::fit::{CalibrationMeta, Instrument, WindowMean};
use imurig_core::{Calibration, Error, Sample, Window, WindowKind, WindowStats};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const G: f64 = 9.80665;

fn normal3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::from_fn(|_, _| StandardNormal.sample(rng))
}

/// A static window: `n` samples of `s * f + b + sigma * noise` for accel, `gyro` for gyro.
fn window(
    label: &str,
    accel: Vector3<f64>,
    gyro: Vector3<f64>,
    sigma: f64,
    n: usize,
    rng: &mut ChaCha8Rng,
) -> WindowMean {
    let mut st = WindowStats::default();
    for i in 0..n {
        let a = accel + normal3(rng) * sigma;
        let g = gyro + normal3(rng) * sigma;
        st.push(
            &Sample::new(i as i64, [a[0], a[1], a[2]], [g[0], g[1], g[2]]),
            false,
        );
    }
    WindowMean::new(&Window::new(WindowKind::Static, 0, n as i64, label), &st)
}

fn upper_s() -> Matrix3<f64> {
    Matrix3::new(1.02, 0.01, -0.02, 0.0, 0.98, 0.015, 0.0, 0.0, 1.01)
}

fn b_true() -> Vector3<f64> {
    Vector3::new(0.2, -0.3, 0.1)
}

fn random_poses(s: &Matrix3<f64>, n: usize, rng: &mut ChaCha8Rng) -> Vec<WindowMean> {
    (0..n)
        .map(|k| {
            let d = normal3(rng).normalize();
            window(
                &format!("pose{k}"),
                s * d * G + b_true(),
                Vector3::zeros(),
                0.02,
                200,
                rng,
            )
        })
        .collect()
}

fn accel_meta() -> CalibrationMeta {
    CalibrationMeta::new("synthetic", Instrument::Accelerometer, "2g")
}

/// Normalized errors of the parameters with a non-zero standard error.
fn normalized(cal: &Calibration, s: &Matrix3<f64>, b: &Vector3<f64>) -> Vec<f64> {
    let mut e = Vec::new();
    for i in 0..3 {
        for j in 0..3 {
            if cal.s_std[i][j] > 0.0 {
                e.push((cal.s[i][j] - s[(i, j)]) / cal.s_std[i][j]);
            }
        }
        e.push((cal.b[i] - b[i]) / cal.b_std[i]);
    }
    e
}

#[test]
fn gravity_norm_recovers_upper_triangular_s_with_honest_errors() {
    let opts = GravityNormOptions {
        gravity_mps2: G,
        ..GravityNormOptions::default()
    };
    let mut all: Vec<Vec<f64>> = Vec::new();
    for seed in 0..100 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let poses = random_poses(&upper_s(), 40, &mut rng);
        let fit = fit_accel_gravity_norm(&accel_meta(), &poses, &opts).unwrap();
        let e = normalized(&fit.calibration, &upper_s(), &b_true());
        assert_eq!(e.len(), 9, "6 free S entries and 3 biases");
        if seed == 0 {
            assert!(e.iter().all(|x| x.abs() < 4.0), "{e:?}");
        }
        all.push(e);
    }
    // 100 seeds: a unit spread is estimated to +-0.07; band 0.75..1.3.
    for k in 0..9 {
        let n = all.len() as f64;
        let mean = all.iter().map(|e| e[k]).sum::<f64>() / n;
        let sd = (all.iter().map(|e| (e[k] - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        println!("gravity-norm param {k}: mean {mean:+.3} spread {sd:.3}");
        assert!((0.75..1.3).contains(&sd), "param {k}: spread {sd}");
    }
}

#[test]
fn gravity_norm_of_a_general_s_recovers_it_up_to_a_rotation() {
    // The norm cannot see a rotation of the calibrated frame: S S^T and b are what it fixes.
    let s = Matrix3::new(1.02, 0.01, -0.02, -0.012, 0.98, 0.015, 0.018, -0.01, 1.01);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let poses = random_poses(&s, 60, &mut rng);
    let opts = GravityNormOptions {
        gravity_mps2: G,
        ..GravityNormOptions::default()
    };
    let fit = fit_accel_gravity_norm(&accel_meta(), &poses, &opts).unwrap();
    let sf = fit.calibration.s_matrix();
    let d = (sf * sf.transpose() - s * s.transpose()).abs().max();
    assert!(d < 1e-3, "S S^T differs by {d}");
    let db = (fit.calibration.b_vector() - b_true()).abs().max();
    assert!(
        db < 4.0 * fit.calibration.b_std.iter().copied().fold(0.0, f64::max),
        "{db}"
    );
}

#[test]
fn gravity_norm_with_poses_in_one_plane_is_undetermined() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let poses: Vec<_> = (0..20)
        .map(|k| {
            let a = k as f64 * 0.3;
            let d = Vector3::new(a.cos(), a.sin(), 0.0);
            window(
                &format!("p{k}"),
                upper_s() * d * G + b_true(),
                Vector3::zeros(),
                0.02,
                200,
                &mut rng,
            )
        })
        .collect();
    let opts = GravityNormOptions {
        gravity_mps2: G,
        ..GravityNormOptions::default()
    };
    match fit_accel_gravity_norm(&accel_meta(), &poses, &opts) {
        Err(Error::Undetermined { undetermined, .. }) => {
            assert!(
                undetermined.iter().any(|p| p == "C[2][2]" || p == "b[2]"),
                "{undetermined:?}"
            );
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    assert!(matches!(
        fit_accel_gravity_norm(&accel_meta(), &poses[..5], &opts),
        Err(Error::TooFewObservations { got: 5, .. })
    ));
}

#[test]
fn ferraris_recovers_accel_and_gyro_from_faces_and_turns() {
    let sa = Matrix3::new(1.02, 0.01, -0.02, -0.012, 0.98, 0.015, 0.018, -0.01, 1.01);
    let sg = Matrix3::new(0.97, 0.02, 0.01, -0.015, 1.03, -0.02, 0.01, 0.025, 0.99);
    let bg = Vector3::new(0.01, -0.02, 0.015);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut windows = Vec::new();
    for (k, label) in FACE_LABELS.iter().enumerate() {
        let f = Vector3::ith(k / 2, if k % 2 == 0 { G } else { -G });
        windows.push(window(label, sa * f + b_true(), bg, 0.02, 1000, &mut rng));
    }
    // One full turn about each axis at a varying rate (sin^2 profile over 4 s), 200 Hz.
    let hz = 200.0;
    let mut turns = Vec::new();
    for (j, label) in ["x_rot", "y_rot", "z_rot"].iter().enumerate() {
        let mut r = RotationIntegral::new(*label);
        let secs = 4.0;
        let n = (secs * hz) as usize;
        for i in 0..=n {
            let t = i as f64 / hz;
            let rate = 2.0 * std::f64::consts::PI / secs
                * 2.0
                * (std::f64::consts::PI * t / secs).sin().powi(2);
            let g = sg * Vector3::ith(j, rate) + bg + normal3(&mut rng) * 0.02;
            r.push((t * 1e9).round() as i64, [g[0], g[1], g[2]]);
        }
        turns.push(r);
    }
    let am = accel_meta();
    let gm = CalibrationMeta::new("synthetic", Instrument::Gyroscope, "250dps");
    let opts = FerrarisOptions {
        gravity_mps2: G,
        turns: [1.0; 3],
    };
    let fit = fit_ferraris(&am, &gm, &windows, &turns, &opts).unwrap();
    let ea = normalized(&fit.accel, &sa, &b_true());
    let eg = normalized(&fit.gyro, &sg, &bg);
    println!("accel {ea:.2?}\ngyro {eg:.2?}");
    assert!(ea.iter().all(|x| x.abs() < 4.0), "{ea:?}");
    assert!(eg.iter().all(|x| x.abs() < 4.0), "{eg:?}");
    // A missing face is named.
    let missing: Vec<_> = windows
        .iter()
        .filter(|w| w.label != "y_a")
        .cloned()
        .collect();
    assert!(matches!(
        fit_ferraris(&am, &gm, &missing, &turns, &opts),
        Err(Error::MissingWindow { label }) if label == "y_a"
    ));
}
