//! Throughput of the simulator: 8 IMUs at 1 kHz streaming, drives moving, inclinometers
//! streaming. Run with `cargo test --release -p imurig-capture --test sim_speed -- --ignored
//! --nocapture`; the benchmark target is >= 200x real time.
// Tests: unwrap is fine here.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Instant;

mod sim_load;
use sim_load::moving_rig;

fn speedup(virtual_s: u64) -> f64 {
    let mut rig = moving_rig(8);
    let lines = rig.line_names().len();
    let t0 = Instant::now();
    let mut bytes = 0usize;
    for k in 1..=virtual_s * 100 {
        rig.advance_to(k * 10_000_000);
        for l in 0..lines {
            bytes += rig.drain_host_bytes(l).len();
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    assert!(
        bytes > 8 * 46 * 1000 * virtual_s as usize * 99 / 100,
        "{bytes} bytes"
    );
    virtual_s as f64 / wall
}

#[test]
fn runs_faster_than_real_time() {
    // debug builds are slow; even so the simulator must outrun the wall clock
    let s = speedup(2);
    assert!(s > 1.0, "speed-up {s}");
}

#[test]
#[ignore = "benchmark: run in release"]
fn eight_imus_at_1khz_at_least_200x_real_time() {
    let s = speedup(60);
    println!("speed-up: {s:.0}x real time");
    assert!(s >= 200.0, "speed-up {s:.0}x");
}
