//! The Z rate's uncertainty reaches the gyroscope scales (issue 11): a rig file that states
//! its Z counts per degree to 300 ppm (`[axes.z] counts_per_degree_std`, as `imurig-capture
//! calibrate-rig --z-rate --write` puts it) on simulated rigs whose true Z ratio is drawn
//! from that statement, one per seed. Every spin rate the recorder commands is off by the
//! rig's error, so every gyroscope diagonal `S` is; the sessions state the uncertainty
//! (`z_rate_std_ppm`) and the `rig` fit shares it between all spin windows. Scored against
//! the simulator's truth, the gyro diagonal's normalized errors then have an RMS near 1;
//! the same sessions fitted as if the ratio were exact (`--z-rate-std-ppm 0`) are far off.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use imurig_pipeline::pipeline::FitOptions;
use imurig_tests::honesty::{Class, PlanTiming, RigVariant, Scores, scores_on_two_threads};

const SEEDS: std::ops::Range<u64> = 1100..1106;

fn scores(opts: &FitOptions) -> Scores {
    let variant = RigVariant {
        z_rate_std_ppm: 300.0,
    };
    let seeds: Vec<u64> = SEEDS.collect();
    scores_on_two_threads(&seeds, (opts, &PlanTiming::quick()), variant)
}

#[test]
fn a_stated_z_rate_uncertainty_keeps_the_gyro_scales_honest() {
    let with = scores(&FitOptions::default());
    eprintln!("with the Z rate term:\n{}", with.render(false));
    let diag = with.rms(Class::GyroDiagS);
    assert!((0.6..=1.5).contains(&diag), "gyro diag S: RMS {diag:.3}");
    // The Z ratio moves the diagonal only; the other gyro classes stay where they are.
    for c in [Class::GyroOffS, Class::GyroB] {
        let rms = with.rms(c);
        assert!((0.6..=1.5).contains(&rms), "{}: RMS {rms:.3}", c.name());
    }
    let mut exact = FitOptions::default();
    exact.geometry.z_rate_std_ppm = Some(0.0);
    let without = scores(&exact);
    let bare = without.rms(Class::GyroDiagS);
    eprintln!("gyro diag S: RMS {diag:.3} with the term, {bare:.3} without");
    assert!(
        bare > 2.0 * diag && bare > 2.5,
        "without the term: {bare:.3}"
    );
}
