//! Simulator step throughput in fast mode: IMUs at 1 kHz streaming IRF1, X and Y moving, Z
//! spinning, both inclinometers streaming; the host side drains every line. One iteration is
//! one second of virtual time advanced in 10 ms steps, so `time per iteration` is the inverse
//! of the speed-up over real time (the `benches/run.sh` figure comes from
//! `capture/tests/sim_speed.rs`, which does the same over 60 s).
//! `cargo bench -p imurig-capture --bench sim`.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
#[path = "../tests/sim_load/mod.rs"]
mod sim_load;
use sim_load::moving_rig;

fn sim_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("sim_fast_1s_virtual");
    for imus in [8usize, 16] {
        let mut rig = moving_rig(imus);
        let lines = rig.line_names().len();
        let mut t_ns = rig.now_ns();
        // Throughput in IMU samples (imus x 1000 per virtual second).
        g.throughput(Throughput::Elements(imus as u64 * 1000));
        g.bench_function(BenchmarkId::new("imus_1khz", imus), |b| {
            b.iter(|| {
                let mut bytes = 0usize;
                for _ in 0..100 {
                    t_ns += 10_000_000;
                    rig.advance_to(t_ns);
                    for l in 0..lines {
                        bytes += rig.drain_host_bytes(l).len();
                    }
                }
                black_box(bytes)
            });
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = sim_step
}
criterion_main!(benches);
