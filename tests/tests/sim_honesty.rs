//! The physical-simulator honesty suite on a few seeds (the 50-seed version is the bench
//! `tests/benches/sim_honesty.rs`): sessions recorded by the real recorder on the shipped
//! simulated rig (each seed another rig drawn from the tolerances its `[geometry]` states),
//! one IMU of each preset of the original rig at every range it offers (including 8 g and
//! 2000 deg/s), on a shorter plan than the bench's (debug builds), fitted by `rig` with the
//! default error model (datasheet noise from the session, quantization floor, the rig
//! geometry mapped through every window's joint angles, shared pointing errors), scored
//! against the truth record. Every class's RMS normalized error must be within 0.7-1.35 over
//! these seeds (0.8-1.25 is the 50-seed bench's target: fewer seeds, wider tolerance; each
//! seed gives a class 27-60 values that share one rig and one sensor truth), no group of
//! the 10-bit `WaveTrack` far off, the fits' estimates of the rig geometry itself honest,
//! and the gyroscope's spin windows fitted as well as its static ones (no residual growing
//! with the rate).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

use imurig_pipeline::pipeline::FitOptions;
use imurig_tests::honesty::{CLASSES, PlanTiming, RigVariant, Scores, scores_on_two_threads};

const SEEDS: std::ops::Range<u64> = 1000..1008;

fn scores() -> Scores {
    let t = Instant::now();
    let seeds: Vec<u64> = SEEDS.collect();
    let opts = FitOptions::default();
    let total = scores_on_two_threads(&seeds, (&opts, &PlanTiming::quick()), RigVariant::default());
    eprintln!("{}", total.render(true));
    eprintln!(
        "{} seed(s) in {:.1} s",
        SEEDS.count(),
        t.elapsed().as_secs_f64()
    );
    total
}

#[test]
fn normalized_errors_of_every_class_have_spread_near_one() {
    let total = scores();
    for c in CLASSES {
        let rms = total.rms(c);
        assert!((0.7..=1.35).contains(&rms), "{}: RMS {rms:.3}", c.name());
    }
    // The rig's geometry as the fits estimate it (docs/NOISE.md, "Rig geometry"): each fit's
    // estimate against the truth has about the spread it states (only 8 rigs: wide bounds),
    // and the joint estimate over a session's fits, which share the pose errors, does not
    // claim more than it knows (some parameters are conservative by design: one value per
    // rig, so only an upper bound).
    for (i, name) in imurig_core::fit::rig_geometry::GEOMETRY_NAMES
        .iter()
        .enumerate()
    {
        let (fit, fused) = (total.geometry_fit[i].rms(), total.geometry_fused[i].rms());
        eprintln!(
            "geometry {name}: RMS z per fit {fit:.3} (n {}), fused per session {fused:.3} (n {})",
            total.geometry_fit[i].n, total.geometry_fused[i].n
        );
        assert!(
            (0.5..=1.4).contains(&fit),
            "geometry {name} per fit: RMS {fit:.3}"
        );
        assert!(fused <= 1.3, "geometry {name} fused: RMS {fused:.3}");
    }
    // No error growing with the rate that the model leaves out (issue 11: a spin-axis tilt
    // left Y residuals of +-0.08 deg/s per 100 deg/s in every IMU): the spin windows'
    // chi-square per component (each window's own block) is not above the static windows'
    // by half (an unmodelled error proportional to the rate would multiply it). It is below
    // them here: a spin window's variance is more of it shared with other windows (its
    // pose's pointing, the geometry), which the fitted parameters partly absorb.
    eprint!("{}", total.render_rate_pattern());
    let mean = |rate: u32| total.gyro_window_chi2_mean(rate).unwrap();
    let (still, spin) = (mean(0), mean(150));
    assert!(
        spin < 1.5 * still,
        "spin windows' chi-square {spin:.3} against static {still:.3}"
    );
    for ((group, class), s) in &total.groups {
        if group.starts_with("wavetrack") {
            let rms = s.rms();
            assert!(rms <= 2.0, "{group} {}: RMS {rms:.3}", class.name());
        }
    }
}

/// The check above can fail: the same sessions fitted without the rig geometry term and
/// without the spin-axis tilt estimate (the budget's spin axis set to 0 as well) leave the
/// tilt in the spin windows' residuals, and their chi-square rises far above the static
/// windows'.
#[test]
fn an_unmodelled_spin_axis_tilt_shows_in_the_spin_windows_chi_square() {
    use imurig_pipeline::pipeline::GeometryOverride;
    let seeds: Vec<u64> = SEEDS.collect();
    let mut opts = FitOptions {
        geometry: GeometryOverride {
            inclinometer_accuracy_deg: Some(0.0),
            non_orthogonality_std_deg: Some(0.0),
            spin_axis_std_deg: Some(0.0),
            ..GeometryOverride::default()
        },
        ..FitOptions::default()
    };
    opts.rig_gyro.estimate_spin_tilt = false;
    let total = scores_on_two_threads(&seeds, (&opts, &PlanTiming::quick()), RigVariant::default());
    eprint!("{}", total.render_rate_pattern());
    let mean = |rate: u32| total.gyro_window_chi2_mean(rate).unwrap();
    let (still, spin) = (mean(0), mean(150));
    assert!(
        spin > 3.0 * still,
        "spin windows' chi-square {spin:.3} against static {still:.3}"
    );
}
