//! CDR codec of the IMU hot path: encode a `sensor_msgs/msg/Imu`, decode it into the owned
//! type, and the borrowing, allocation-free `decode_imu_sample` the analyzer uses (fixed-layout
//! path) next to the field-by-field `decode_imu_sample_full` it falls back to.
//! `cargo bench -p imurig-schemas --bench cdr`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use imurig_schemas::{CdrWriter, Header, Imu, Message, decode_imu_sample, decode_imu_sample_full};

fn sample() -> Imu {
    Imu::new(
        Header::new(1_234_567_890_123, "imu07"),
        [0.012, -0.034, 9.8036],
        [0.0012, -0.0007, 1.396],
    )
}

fn cdr(c: &mut Criterion) {
    let imu = sample();
    let bytes = imu.to_cdr();
    let mut g = c.benchmark_group("cdr_imu");
    g.throughput(Throughput::Elements(1));
    g.bench_function("encode_to_vec", |b| b.iter(|| black_box(&imu).to_cdr()));
    let mut w = CdrWriter::new();
    g.bench_function("encode_reused_writer", |b| {
        b.iter(|| {
            w.reset();
            black_box(&imu).encode(&mut w);
            black_box(w.as_bytes().len())
        });
    });
    g.bench_function("decode_owned", |b| {
        b.iter(|| Imu::from_cdr(black_box(&bytes)).map(|m| m.linear_acceleration.z));
    });
    g.bench_function("decode_imu_sample", |b| {
        b.iter(|| decode_imu_sample(black_box(&bytes)).map(|s| s.accel_mps2[2]));
    });
    g.bench_function("decode_imu_sample_full", |b| {
        b.iter(|| decode_imu_sample_full(black_box(&bytes)).map(|s| s.accel_mps2[2]));
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    targets = cdr
}
criterion_main!(benches);
