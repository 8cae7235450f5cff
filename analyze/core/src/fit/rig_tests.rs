//! Tests of the `rig` fit: the common-frame term's size and honesty.
use super::*;
use crate::fit::Instrument;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

#[test]
fn frame_term_has_the_analytic_size() {
    let sigma = 5e-4;
    let c = frame_covariance(&Matrix3::identity(), sigma);
    for i in 0..3 {
        for j in 0..3 {
            let v = c[(3 * i + j, 3 * i + j)];
            if i == j {
                assert!(v.abs() < 1e-30, "diagonal S[{i}][{j}]: {v}");
            } else {
                assert!(
                    (v.sqrt() - sigma).abs() < 1e-15,
                    "S[{i}][{j}]: {}",
                    v.sqrt()
                );
            }
        }
        assert!(c[(9 + i, 9 + i)].abs() < 1e-30, "b");
    }
    // One rotation about z moves S[0][1] by -theta_z and S[1][0] by +theta_z.
    assert!((c[(1, 3)] + sigma * sigma).abs() < 1e-20);
    // With a scale of 1.1 on the first row, that row's entries scale with it.
    let s = Matrix3::new(1.1, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    let c = frame_covariance(&s, sigma);
    assert!((c[(1, 1)].sqrt() - 1.1 * sigma).abs() < 1e-15);
}

fn observations(theta: Vector3<f64>, rng: &mut ChaCha8Rng) -> Vec<RigObservation> {
    let s = Matrix3::new(1.02, 0.01, -0.02, 0.0, 0.98, 0.015, 0.01, 0.0, 1.01);
    let b = Vector3::new(0.1, -0.2, 0.05);
    let rot = nalgebra::Rotation3::new(theta);
    let noise = 1e-3; // std of each window mean
    let mut refs = Vec::new();
    for i in 0..3 {
        refs.push(Vector3::ith(i, 9.8));
        refs.push(Vector3::ith(i, -9.8));
    }
    refs.push(Vector3::new(1.0, 1.0, 1.0).normalize() * 9.8);
    refs.iter()
        .enumerate()
        .map(|(k, r)| {
            let n = Vector3::from_fn(|_, _| StandardNormal.sample(rng)) * noise;
            RigObservation {
                label: format!("w{k}"),
                mean: s * (rot * r) + b + n,
                cov_of_mean: Matrix3::identity() * noise * noise,
                reference: *r,
                flags: WindowFlags::default(),
                context: WindowContext::default(),
            }
        })
        .collect()
}

#[test]
fn a_common_frame_rotation_is_honest_only_with_the_frame_term() {
    // A 1 mrad common rotation is invisible in the residuals and far above the noise
    // (1e-3 / 9.8 ~ 1e-4 in S): without the term the off-diagonal errors are ~10 reported
    // standard errors; with it their spread is near 1.
    let sigma = 1e-3;
    let meta = CalibrationMeta::new("imu", Instrument::Accelerometer, "2g");
    let truth_s = Matrix3::new(1.02, 0.01, -0.02, 0.0, 0.98, 0.015, 0.01, 0.0, 1.01);
    let spread = |opts: &RigOptions| {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut sq = 0.0;
        let mut n = 0.0;
        for _ in 0..300 {
            let theta = Vector3::from_fn(|_, _| StandardNormal.sample(&mut rng)) * sigma;
            let obs = observations(theta, &mut rng);
            let fit = fit_rig(&meta, &obs, opts).unwrap();
            let c = &fit.calibration;
            for i in 0..3 {
                for j in (0..3).filter(|&j| j != i) {
                    let z = (c.s[i][j] - truth_s[(i, j)]) / c.s_std[i][j];
                    sq += z * z;
                    n += 1.0;
                }
            }
            assert!(
                fit.reduced_chi2.unwrap() < 5.0,
                "invisible in the residuals"
            );
        }
        (sq / n).sqrt()
    };
    let without = spread(&RigOptions::default());
    let with = spread(&RigOptions {
        frame_std_rad: sigma,
        ..RigOptions::default()
    });
    assert!(without > 5.0, "{without}");
    assert!((with - 1.0).abs() < 0.1, "{with}");
}
