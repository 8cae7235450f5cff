//! The analyzer's numeric kernels: the `rig` fit (weighted linear least squares with its
//! 12x12 covariance) on window means, and the Welford accumulators every sample goes through.
//! `cargo bench -p imurig-core --bench fit`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{CalibrationMeta, Instrument};
use imurig_core::segment::WindowFlags;
use imurig_core::{Sample, Welford3, WindowStats};
use nalgebra::{Matrix3, Vector3};

/// `n` static windows whose references cycle over the eleven-position directions.
fn observations(n: usize) -> Vec<RigObservation> {
    let s = Matrix3::new(1.02, 0.01, -0.02, 0.005, 0.98, 0.01, 0.0, 0.015, 1.01);
    let b = Vector3::new(0.2, -0.1, 0.05);
    let g = 9.8036;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let dirs = [
        Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, -1.0),
        Vector3::new(-1.0, 0.0, 0.0),
        Vector3::new(0.0, -1.0, 0.0),
        Vector3::new(0.0, 1.0, 0.0),
        Vector3::new(h, 0.0, h),
        Vector3::new(0.0, h, h),
        Vector3::new(-h, 0.0, -h),
        Vector3::new(0.0, h, -h),
        Vector3::new(0.5, h, 0.5),
    ];
    (0..n)
        .map(|k| {
            let reference = dirs[k % dirs.len()] * g;
            let wiggle = 1e-4 * ((k * 7919 % 13) as f64 - 6.0);
            RigObservation {
                label: format!("w{k}"),
                mean: s * reference + b + Vector3::repeat(wiggle),
                cov_of_mean: Matrix3::identity() * 1e-8,
                reference,
                flags: WindowFlags::default(),
                context: imurig_core::fit::window_noise::WindowContext::default(),
            }
        })
        .collect()
}

fn rig_fit(c: &mut Criterion) {
    let meta = CalibrationMeta::new("imu0", Instrument::Accelerometer, "2g");
    let opts = RigOptions::default();
    let mut g = c.benchmark_group("fit_rig");
    // 11: one eleven-position session; 22: two pooled sessions; 110: ten sessions.
    for n in [11, 22, 110] {
        let obs = observations(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &obs, |b, obs| {
            b.iter(|| fit_rig(&meta, black_box(obs), &opts).unwrap());
        });
    }
    g.finish();
}

/// `m` fits' geometry estimates of one rig, each sharing 30 poses' pointing with the others.
fn geometry_estimates(m: usize) -> Vec<imurig_core::fit::rig_geometry::GeometryEstimate> {
    use imurig_core::fit::rig_geometry::{GEOMETRY_NAMES, GeometryEstimate, SharedError};
    use imurig_core::fit::shared_errors::SharedSource;
    (0..m)
        .map(|i| {
            let std = 2e-4 * (1.0 + 0.1 * (i % 7) as f64);
            let mut covariance = [[0.0; 6]; 6];
            for (k, row) in covariance.iter_mut().enumerate() {
                row[k] = std * std;
            }
            let shared_errors = (0..30u32)
                .map(|pose| SharedError {
                    source: SharedSource::Pose { pose },
                    projection: (0..3)
                        .map(|c| {
                            std::array::from_fn(|k| {
                                50.0 * ((i * 31 + pose as usize * 7 + c * 3 + k) as f64).sin()
                            })
                        })
                        .collect(),
                })
                .collect();
            GeometryEstimate {
                parameters: GEOMETRY_NAMES.iter().map(|n| (*n).to_owned()).collect(),
                value_rad: std::array::from_fn(|k| 1e-4 * ((i + k) as f64).cos()),
                std_rad: [std; 6],
                prior_std_rad: [5e-4; 6],
                covariance,
                fits: 1,
                shared_errors,
                recordings: Vec::new(),
                joint: false,
                rig: None,
            }
        })
        .collect()
}

/// The joint geometry over `m` fits (`imurig_core::fit::geometry_fusion::joint`): 14 is one
/// simulated session, 300 the cap.
fn geometry_joint(c: &mut Criterion) {
    let mut g = c.benchmark_group("geometry_joint");
    g.sample_size(10);
    for m in [14, 100, 300] {
        let all = geometry_estimates(m);
        let refs: Vec<_> = all.iter().collect();
        g.throughput(Throughput::Elements(m as u64));
        g.bench_with_input(BenchmarkId::from_parameter(m), &refs, |b, refs| {
            b.iter(|| imurig_core::fit::geometry_fusion::joint(black_box(refs)).unwrap());
        });
    }
    g.finish();
}

fn welford(c: &mut Criterion) {
    const N: usize = 10_000;
    let samples: Vec<Sample> = (0..N)
        .map(|i| {
            let x = (i as f64 * 0.618).fract() - 0.5;
            Sample::new(
                i as i64 * 1_000_000,
                [0.01 * x, -0.02 * x, 9.8 + 0.01 * x],
                [0.001 * x, 0.002 * x, 1.4 - 0.001 * x],
            )
        })
        .collect();
    let mut g = c.benchmark_group("welford");
    g.throughput(Throughput::Elements(N as u64));
    g.bench_function("welford3_push_10k", |b| {
        b.iter(|| {
            let mut w = Welford3::new();
            for s in &samples {
                w.push(black_box(s.accel));
            }
            w.mean()
        });
    });
    g.bench_function("window_stats_push_10k", |b| {
        b.iter(|| {
            let mut w = WindowStats::default();
            for s in &samples {
                w.push(black_box(s), false);
            }
            w.count()
        });
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = rig_fit, geometry_joint, welford
}
criterion_main!(benches);
