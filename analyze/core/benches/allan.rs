//! The streaming overlapping Allan deviation (`imurig_core::noise::allan`): samples per second
//! through one axis's accumulator, with the default `m_exact` (4096). A 24 h recording at
//! 1 kHz is 8.64e7 samples per axis; multiply by the time per sample below (and by 6 axes).
//! `cargo bench -p imurig-core --bench allan`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imurig_core::noise::allan::AllanAccumulator;

fn allan(c: &mut Criterion) {
    let n = 1_000_000u64;
    let y: Vec<f64> = (0..n)
        .map(|i| ((i * 7919 % 1013) as f64 / 1013.0) - 0.5)
        .collect();
    let mut g = c.benchmark_group("allan");
    g.throughput(Throughput::Elements(n));
    g.measurement_time(Duration::from_secs(10));
    g.sample_size(10);
    g.bench_function("push_1e6_samples_one_axis", |b| {
        b.iter(|| {
            let mut a = AllanAccumulator::default();
            for &v in &y {
                a.push(black_box(v)).unwrap();
            }
            black_box(a.curve(1e-3))
        });
    });
    g.finish();
}

criterion_group!(benches, allan);
criterion_main!(benches);
