//! The physical-simulator honesty suite, one seed (the 50-seed version is the bench
//! `tests/benches/sim_honesty.rs`): sessions recorded by the real recorder on the shipped
//! simulated rig, one IMU of each preset of the original rig at every range it offers
//! (including 8 g and 2000 deg/s), on a shorter plan than the bench's (debug builds), fitted by
//! `rig` with the default error model (datasheet noise from the session, quantization floor,
//! shared pointing errors), scored against the truth record. One seed gives each class 30-60
//! normalized errors that are partly correlated (one truth per seed, one rig geometry per
//! session), so the RMS is asserted within 0.5-1.6 here, 0.6-1.4 for the classes whose seed
//! allows it (0.8-1.25 is the 50-seed bench's target). Only the classes that meet the target today, or come within a few hundredths of
//! it on the 50-seed bench (the gyro diagonal and bias, 0.80 and 0.78), and the accelerometer
//! off-diagonal (0.72 since the simulator draws its inclinometer offsets from the stated
//! accuracy; 0.46 before) are asserted; the full target is the ignored test below, whose doc
//! comment says what is missing.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use imurig_pipeline::pipeline::FitOptions;
use imurig_tests::honesty::{CLASSES, Class, PlanTiming, Scores, run_seed};

const SEEDS: [u64; 1] = [1000];

fn scores() -> Scores {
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
    eprintln!("{}", total.render(true));
    eprintln!(
        "{} seed(s) in {:.1} s",
        SEEDS.len(),
        t.elapsed().as_secs_f64()
    );
    assert!(total.failures.is_empty(), "{:?}", total.failures);
    total
}

/// What holds today (50-seed bench, `benches/README.md`): the accelerometer's diagonal and
/// bias over every preset and range, and the gyro bias of the 16-bit presets at every range;
/// the accelerometer off-diagonal (50 seeds 0.72, this seed 0.89) within 0.6-1.4.
#[test]
fn accel_diagonal_and_bias_and_16_bit_gyro_bias_have_spread_near_one() {
    let total = scores();
    for c in [Class::AccelDiagS, Class::AccelB] {
        let rms = total.rms(c);
        assert!((0.5..=1.6).contains(&rms), "{}: RMS {rms:.3}", c.name());
    }
    let rms = total.rms(Class::AccelOffS);
    assert!((0.6..=1.4).contains(&rms), "accel off-diag S: RMS {rms:.3}");
    for ((group, class), s) in &total.groups {
        if *class == Class::GyroB && !group.starts_with("wavetrack") {
            let rms = s.rms();
            assert!((0.4..=1.8).contains(&rms), "{group} gyro b: RMS {rms:.3}");
        }
    }
    gyro_diagonal_and_bias_and_10_bit_top_ranges(&total);
}

/// Since the quantization floor takes its dither from the noise model and shares rounding
/// errors between windows by their predicted lag (`docs/NOISE.md`, "Quantization floor"):
/// the gyro diagonal and bias classes over every preset and range, within 0.6-1.4 (50-seed
/// bench 0.80 and 0.78, at and just below the 0.8 target; this seed 0.95 and 0.85; they were 1.81 and 3.52, held up by the `WaveTrack` at 2000 deg/s at 4.3 and 11.7),
/// and no `WaveTrack` class at any range far off (each had 1.6-11.7 at 500 and 2000 deg/s
/// and at 6 and 8 g; at most 1.9 on one seed now, three values per group, so the bound is
/// loose).
fn gyro_diagonal_and_bias_and_10_bit_top_ranges(total: &Scores) {
    for c in [Class::GyroDiagS, Class::GyroB] {
        let rms = total.rms(c);
        assert!((0.6..=1.4).contains(&rms), "{}: RMS {rms:.3}", c.name());
    }
    for ((group, class), s) in &total.groups {
        if group.starts_with("wavetrack") {
            let rms = s.rms();
            assert!(rms <= 2.5, "{group} {}: RMS {rms:.3}", class.name());
        }
    }
}

/// The target for every class. Not met yet (50-seed bench): off-diagonal S is too
/// wide (accelerometer 0.72, gyroscope 0.65; this seed's gyroscope 0.48): the frame budget is
/// one isotropic rotation of `frame_std_deg` per axis, but of the home level only the
/// rotation about the fixture's y axis is a common rotation of that size; the X encoder zero
/// is partly seen by the poses at Y = +-90 deg, and about z the frame is the gimbal axes'
/// orthogonality (see `docs/RIG_SELF_CALIBRATION.md`, "Which frame the fit's S is in").
#[test]
#[ignore = "issue 10: not every class is within target yet (see the doc comment)"]
fn normalized_errors_of_every_class_have_spread_near_one() {
    let total = scores();
    for c in CLASSES {
        let rms = total.rms(c);
        assert!((0.5..=1.6).contains(&rms), "{}: RMS {rms:.3}", c.name());
    }
}
