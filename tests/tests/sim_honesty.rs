//! The physical-simulator honesty suite, one seed (the 50-seed version is the bench
//! `tests/benches/sim_honesty.rs`): sessions recorded by the real recorder on the shipped
//! simulated rig, one IMU of each preset of the original rig at every range it offers
//! (including 8 g and 2000 deg/s), on a shorter plan than the bench's (debug builds), fitted by
//! `rig` with the default error model (datasheet noise from the session, quantization floor,
//! shared pointing errors), scored against the truth record. One seed gives each class 30-60
//! normalized errors that are partly correlated (one truth per seed, one rig geometry per
//! session), so the RMS is asserted within 0.5-1.6 here and within 0.8-1.25 only by the
//! 50-seed bench.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use imurig_pipeline::pipeline::FitOptions;
use imurig_tests::honesty::{CLASSES, PlanTiming, Scores, run_seed};

const SEEDS: [u64; 1] = [1000];

#[test]
fn normalized_errors_of_every_class_have_spread_near_one() {
    let t = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    let mut total = Scores::default();
    for seed in SEEDS {
        total.merge(run_seed(
            seed,
            dir.path(),
            &FitOptions::default(),
            &PlanTiming::quick(),
        ));
    }
    eprintln!("{}", total.render(false));
    eprintln!(
        "{} seeds in {:.1} s",
        SEEDS.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(total.failures.is_empty(), "{:?}", total.failures);
    for c in CLASSES {
        let rms = total.rms(c);
        assert!((0.5..=1.6).contains(&rms), "{}: RMS {rms:.3}", c.name());
    }
}
