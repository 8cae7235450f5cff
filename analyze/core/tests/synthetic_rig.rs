//! Synthetic ground truth for the `rig` fit: known `S`, `b`, the six- and eleven-position plans,
//! gaussian noise through the real accumulators. The key check is honesty: over 200 seeds the
//! errors divided by the reported standard errors must have a spread near 1.

// Test helpers outside #[test] functions panic on bad fixtures, which is what a test wants.
#![allow(clippy::unwrap_used)]

use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{CalibrationMeta, Instrument};
use imurig_core::segment::WindowFlags;
use imurig_core::{Error, Welford3};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

mod synthetic_rig_common;
use synthetic_rig_common::*;

#[test]
fn recovers_s_and_b_within_four_standard_errors() {
    for (name, refs) in [("six", six()), ("eleven", eleven())] {
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let obs = observe(&refs, 500, &mut rng);
        let fit = fit_rig(&meta(), &obs, &RigOptions::default()).unwrap();
        let e = normalized_errors(&fit.calibration);
        assert!(
            e.iter().all(|x| x.abs() < 4.0),
            "{name}: normalized errors {e:?}"
        );
        assert_eq!(fit.calibration.windows_used, refs.len());
        assert_eq!(fit.dof, 3 * refs.len() - 12);
        // The scale-factor errors themselves are small: noise 0.02-0.03 m/s^2, 500 samples.
        assert!(
            (fit.calibration.s_matrix() - true_s()).abs().max() < 1e-3,
            "{name}"
        );
    }
}

#[test]
fn normalized_errors_have_unit_spread_over_200_seeds() {
    // 200 seeds: the sample std of a unit spread has a standard error of 1/sqrt(400) = 0.05,
    // so 0.8..1.25 is a 4-sigma band; the mean's standard error is 0.07, band 0.3.
    for (name, refs) in [("six", six()), ("eleven", eleven())] {
        let s = spreads(&refs, 200, &RigOptions::default());
        for (k, (mean, std)) in s.iter().enumerate() {
            println!("{name} param {k:2}: mean {mean:+.3} std {std:.3}");
            assert!((0.8..1.25).contains(std), "{name} param {k}: spread {std}");
            assert!(mean.abs() < 0.3, "{name} param {k}: mean {mean}");
        }
    }
}

#[test]
fn chi2_scaling_with_six_dof_inflates_the_spread() {
    // The documented reason why scaling is off by default: with 18 - 12 = 6 degrees of freedom
    // the chi-square-scaled errors follow a t distribution with spread sqrt(6/4) = 1.22 even
    // when the noise model is exactly right.
    let opts = RigOptions {
        scale_by_reduced_chi2: true,
        ..RigOptions::default()
    };
    let s = spreads(&six(), 200, &opts);
    let mean_spread = s.iter().map(|x| x.1).sum::<f64>() / 12.0;
    println!("six, chi2-scaled: mean spread {mean_spread:.3}");
    assert!(
        mean_spread > 1.05,
        "t(6) spread expected about 1.22, got {mean_spread}"
    );
}

/// Like [`observe`], but each window's true orientation is off by a random small rotation
/// (positioning error, `angle_std` rad per axis) while the fit is told the nominal reference.
fn observe_with_positioning_error(
    refs: &[Vector3<f64>],
    n: usize,
    angle_std: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<RigObservation> {
    let (s, b, l) = (true_s(), true_b(), noise_l());
    refs.iter()
        .enumerate()
        .map(|(k, r)| {
            let tilt = nalgebra::Rotation3::new(
                Vector3::from_fn(|_, _| StandardNormal.sample(rng)) * angle_std,
            );
            let clean = s * (tilt * r) + b;
            let mut acc = Welford3::new();
            for _ in 0..n {
                let x = clean + l * Vector3::from_fn(|_, _| StandardNormal.sample(rng));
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

#[test]
fn positioning_error_is_honest_only_when_modelled() {
    // 1 mrad positioning error moves the reference by ~0.01 m/s^2, seven times the noise of a
    // 200-sample mean: ignoring it makes the reported errors far too small; modelling it with
    // `reference_angle_std_rad` restores a spread near 1.
    let refs = eleven();
    let run = |opts: &RigOptions| -> (f64, f64) {
        let mut all = Vec::new();
        for seed in 0..200 {
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
            let obs = observe_with_positioning_error(&refs, 200, 1e-3, &mut rng);
            all.push(normalized_errors(
                &fit_rig(&meta(), &obs, opts).unwrap().calibration,
            ));
        }
        let n = all.len() as f64;
        let sd: Vec<f64> = (0..12)
            .map(|k| {
                let m = all.iter().map(|e| e[k]).sum::<f64>() / n;
                (all.iter().map(|e| (e[k] - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            })
            .collect();
        (
            sd.iter().copied().fold(f64::INFINITY, f64::min),
            sd.iter().copied().fold(0.0, f64::max),
        )
    };
    let ignored = run(&RigOptions::default());
    let modelled = run(&RigOptions {
        reference_angle_std_rad: 1e-3,
        ..RigOptions::default()
    });
    println!(
        "spreads (min, max): positioning error ignored {ignored:.2?}, modelled {modelled:.2?}"
    );
    assert!(ignored.1 > 2.0, "{ignored:?}");
    assert!(modelled.0 > 0.8 && modelled.1 < 1.25, "{modelled:?}");
}

#[test]
fn degenerate_poses_give_the_rank_error_naming_the_parameters() {
    let refs = vec![
        Vector3::new(0.0, 0.0, G),
        Vector3::new(0.0, 0.0, -G),
        Vector3::new(G, 0.0, 0.0),
        Vector3::new(-G, 0.0, 0.0),
        Vector3::new(G, 0.0, G).normalize() * G,
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let obs = observe(&refs, 100, &mut rng);
    match fit_rig(&meta(), &obs, &RigOptions::default()) {
        Err(Error::Undetermined { undetermined, .. }) => {
            for p in ["S[0][1]", "S[1][1]", "S[2][1]"] {
                assert!(undetermined.contains(&p.to_owned()), "{undetermined:?}");
            }
            assert!(
                !undetermined.contains(&"S[0][0]".to_owned()),
                "{undetermined:?}"
            );
        }
        other => panic!("expected Undetermined, got {other:?}"),
    }
    let few = observe(&six()[..3], 100, &mut rng);
    assert!(matches!(
        fit_rig(&meta(), &few, &RigOptions::default()),
        Err(Error::TooFewObservations {
            expected: 4,
            got: 3,
            ..
        })
    ));
}

#[test]
fn flagged_windows_are_left_out_and_listed() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut obs = observe(&eleven(), 200, &mut rng);
    obs[3].flags.clipped = 12;
    obs[3].mean += Vector3::new(5.0, 0.0, 0.0); // garbage that must not enter the fit
    let fit = fit_rig(&meta(), &obs, &RigOptions::default()).unwrap();
    assert_eq!(fit.calibration.windows_used, 10);
    assert_eq!(fit.skipped.len(), 1);
    assert_eq!(fit.skipped[0].label, "pose3");
    assert!(fit.skipped[0].reasons[0].contains("clipped"));
    let e = normalized_errors(&fit.calibration);
    assert!(e.iter().all(|x| x.abs() < 4.0), "{e:?}");
}

#[test]
fn gyro_rig_fit_from_spin_rates() {
    // Spins of +-3 rad/s about each axis plus two static windows (reference: earth rate ~ 0).
    let mut refs = Vec::new();
    for i in 0..3 {
        refs.push(Vector3::ith(i, 3.0));
        refs.push(Vector3::ith(i, -3.0));
    }
    refs.push(Vector3::zeros());
    refs.push(Vector3::zeros());
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let obs = observe(&refs, 300, &mut rng);
    let meta = CalibrationMeta::new("synthetic", Instrument::Gyroscope, "250dps");
    let fit = fit_rig(&meta, &obs, &RigOptions::default()).unwrap();
    let e = normalized_errors(&fit.calibration);
    assert!(e.iter().all(|x| x.abs() < 4.0), "{e:?}");
    assert_eq!(fit.calibration.units, "rad/s");
}
