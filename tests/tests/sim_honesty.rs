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
//! the 10-bit `WaveTrack` far off, and the fits' estimates of the rig geometry itself honest.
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
    // and the fusion over a session's fits, which share the pose errors, never claims more
    // than it knows.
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
    for ((group, class), s) in &total.groups {
        if group.starts_with("wavetrack") {
            let rms = s.rms();
            assert!(rms <= 2.0, "{group} {}: RMS {rms:.3}", class.name());
        }
    }
}
