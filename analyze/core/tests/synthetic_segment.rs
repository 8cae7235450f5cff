//! Segmentation from signals on a synthetic stream with known static and spin intervals.

// Test helpers outside #[test] functions panic on bad fixtures, which is what a test wants.
#![allow(clippy::unwrap_used)]

use imurig_core::segment::{SegmenterConfig, SignalSegmenter, ThresholdMode, ThresholdSource};
use imurig_core::{ClipLimits, Sample, WindowKind};
use nalgebra::{Rotation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const G: f64 = 9.80665;
const HZ: f64 = 100.0;

#[derive(Clone, Copy)]
enum Seg {
    /// Static with gravity direction (sensor frame) for `secs`.
    Still(Vector3<f64>, f64),
    /// Smooth (cosine-profile) rotation of the gravity direction from a to b over `secs`.
    Move(Vector3<f64>, Vector3<f64>, f64),
    /// Spin about sensor z at `rate` with 1 s ramps, `secs` at full rate.
    Spin(f64, f64),
}

struct Truth {
    kind: WindowKind,
    start_s: f64,
    end_s: f64,
}

fn generate(plan: &[Seg], seed: u64) -> (Vec<Sample>, Vec<Truth>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut truth = Vec::new();
    let mut t = 0.0f64;
    let dt = 1.0 / HZ;
    let mut push = |t: f64, a: Vector3<f64>, w: Vector3<f64>, rng: &mut ChaCha8Rng| {
        let n = |rng: &mut ChaCha8Rng, s: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            z * s
        };
        let acc = [
            a[0] + n(rng, 0.01),
            a[1] + n(rng, 0.01),
            a[2] + n(rng, 0.01),
        ];
        let gyr = [
            w[0] + n(rng, 0.003),
            w[1] + n(rng, 0.003),
            w[2] + n(rng, 0.003),
        ];
        out.push(Sample::new((t * 1e9).round() as i64, acc, gyr));
    };
    for seg in plan {
        match *seg {
            Seg::Still(d, secs) => {
                truth.push(Truth {
                    kind: WindowKind::Static,
                    start_s: t,
                    end_s: t + secs,
                });
                let n = (secs * HZ) as usize;
                for _ in 0..n {
                    push(t, d * G, Vector3::zeros(), &mut rng);
                    t += dt;
                }
            }
            Seg::Move(a, b, secs) => {
                let axis = a.cross(&b).normalize();
                let angle = a.angle(&b);
                let n = (secs * HZ) as usize;
                for i in 0..n {
                    let u = i as f64 / n as f64;
                    let frac = 0.5 - 0.5 * (std::f64::consts::PI * u).cos();
                    let rate =
                        angle * 0.5 * std::f64::consts::PI * (std::f64::consts::PI * u).sin()
                            / secs;
                    let r = Rotation3::from_axis_angle(
                        &nalgebra::Unit::new_normalize(axis),
                        angle * frac,
                    );
                    push(t, r * a * G, -axis * rate, &mut rng);
                    t += dt;
                }
            }
            Seg::Spin(rate, secs) => {
                let ramp = (HZ) as usize;
                for i in 0..ramp {
                    push(
                        t,
                        Vector3::z() * G,
                        Vector3::z() * rate * i as f64 / ramp as f64,
                        &mut rng,
                    );
                    t += dt;
                }
                truth.push(Truth {
                    kind: WindowKind::Spin,
                    start_s: t,
                    end_s: t + secs,
                });
                for _ in 0..(secs * HZ) as usize {
                    push(t, Vector3::z() * G, Vector3::z() * rate, &mut rng);
                    t += dt;
                }
                for i in 0..ramp {
                    push(
                        t,
                        Vector3::z() * G,
                        Vector3::z() * rate * (1.0 - i as f64 / ramp as f64),
                        &mut rng,
                    );
                    t += dt;
                }
            }
        }
    }
    (out, truth)
}

fn plan() -> Vec<Seg> {
    let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
    vec![
        Seg::Still(z, 12.0),
        Seg::Move(z, x, 3.0),
        Seg::Still(x, 6.0),
        Seg::Move(x, -y, 2.5),
        Seg::Still(-y, 5.0),
        Seg::Move(-y, z, 3.0),
        Seg::Spin(2.0, 8.0),
        Seg::Still(z, 6.0),
        Seg::Move(z, -x, 3.0),
        Seg::Still(-x, 6.0),
    ]
}

fn check(cfg: SegmenterConfig, expect_source: ThresholdSource) {
    let (samples, truth) = generate(&plan(), 11);
    let mut seg = SignalSegmenter::new(cfg).unwrap();
    for s in &samples {
        seg.push(s).unwrap();
    }
    let out = seg.finish().unwrap();
    assert_eq!(out.source, expect_source);
    let found: Vec<_> = out.windows.iter().filter(|w| w.is_usable()).collect();
    for w in &out.windows {
        println!(
            "{:?} {:.2}..{:.2} {}",
            w.kind,
            w.start_ns as f64 * 1e-9,
            w.end_ns as f64 * 1e-9,
            w.label
        );
    }
    assert_eq!(found.len(), truth.len(), "windows {:?}", out.windows);
    // Half a moving window (101 samples) is 0.5 s: the detector is conservative by that much.
    let half = 0.5;
    for (w, t) in found.iter().zip(&truth) {
        assert_eq!(w.kind, t.kind);
        let (s, e) = (w.start_ns as f64 * 1e-9, w.end_ns as f64 * 1e-9);
        let tol = 0.25;
        // Inside the true interval, and no more than half a window + tolerance inside it.
        let ds = s - t.start_s;
        let de = t.end_s - e;
        assert!(
            ds >= -0.01 && ds <= half + tol,
            "{:?} start {s} vs true {}",
            t.kind,
            t.start_s
        );
        assert!(
            de >= -0.01 && de <= half + tol,
            "{:?} end {e} vs true {}",
            t.kind,
            t.end_s
        );
    }
}

#[test]
fn finds_static_and_spin_windows_with_initial_static_threshold() {
    let cfg = SegmenterConfig {
        threshold: ThresholdMode::InitialStatic {
            duration_s: 10.0,
            multiple: 6.0,
        },
        ..SegmenterConfig::default()
    };
    check(cfg, ThresholdSource::InitialStatic);
}

#[test]
fn finds_static_and_spin_windows_with_automatic_threshold() {
    check(SegmenterConfig::default(), ThresholdSource::Auto);
}

#[test]
fn flags_windows_with_clipped_samples_and_gaps() {
    let (mut samples, _) = generate(&plan(), 5);
    // In the x-up pose (15..21 s) the x axis reads 0.2 m/s^2 more and saturates at 9.9.
    for s in &mut samples {
        if (15e9..21e9).contains(&(s.t_ns as f64)) {
            s.accel[0] = (s.accel[0] + 0.2).min(9.9);
        }
    }
    // Drop 20 samples in the middle of the static window after the spin (41..47 s).
    let idx = samples
        .iter()
        .position(|s| s.t_ns >= 44_000_000_000)
        .unwrap();
    samples.drain(idx..idx + 20);
    let cfg = SegmenterConfig {
        clip: Some(ClipLimits {
            accel: (-9.9, 9.9),
            gyro: (-30.0, 30.0),
        }),
        ..SegmenterConfig::default()
    };
    let mut seg = SignalSegmenter::new(cfg).unwrap();
    for s in &samples {
        seg.push(s).unwrap();
    }
    let out = seg.finish().unwrap();
    assert_eq!(out.dropped, 20);
    let clipped: Vec<_> = out.windows.iter().filter(|w| w.flags.clipped > 0).collect();
    assert_eq!(clipped.len(), 1, "{:?}", out.windows);
    let c = clipped[0];
    assert!(
        c.start_ns as f64 * 1e-9 > 15.0 && (c.end_ns as f64 * 1e-9) < 21.0,
        "{c:?}"
    );
    assert!(!c.is_usable());
    // The gap splits its static window in two clean pieces (a window never spans a gap).
    let pieces: Vec<_> = out
        .windows
        .iter()
        .filter(|w| w.start_ns > 41_000_000_000 && w.end_ns < 47_500_000_000)
        .collect();
    assert_eq!(pieces.len(), 2, "{:?}", out.windows);
    assert!(pieces.iter().all(|w| w.is_usable()));
    assert!(pieces[0].end_ns < 44_000_000_000 && pieces[1].start_ns >= 44_200_000_000);
}
