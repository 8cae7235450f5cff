//! Writes a synthetic rate record and our overlapping Allan deviation of it, for the interop
//! check against `allantools.oadev` (`tests/interop/allan_check.py`).
//!
//! `cargo run -p imurig-core --example allan_dump -- SAMPLES.txt CURVE.json [EXACT_MAX_M]`
//!
//! The record is 200 000 samples at 100 Hz of white noise, a rate random walk and a
//! Gauss-Markov bias (seeded, so the same on every machine), one value per line. The curve is a
//! JSON object `{"rate_hz", "n", "exact_max_m", "points": [{"m", "tau_s", "adev", "exact"}]}`.

use std::fmt::Write as _;

use imurig_core::noise::allan::AllanAccumulator;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(samples_path), Some(curve_path)) = (args.get(1), args.get(2)) else {
        return Err("usage: allan_dump SAMPLES.txt CURVE.json [EXACT_MAX_M]".into());
    };
    let exact_max_m: usize = match args.get(3) {
        Some(s) => s.parse()?,
        None => imurig_core::noise::allan::DEFAULT_EXACT_MAX_M,
    };
    let (n, rate_hz) = (200_000usize, 100.0f64);
    let mut rng = ChaCha8Rng::seed_from_u64(952);
    let phi = (-1.0 / (rate_hz * 30.0)).exp();
    let (mut rw, mut gm) = (0.0f64, 0.0f64);
    let mut text = String::with_capacity(n * 24);
    let mut acc = AllanAccumulator::new(exact_max_m);
    for _ in 0..n {
        let w: f64 = rng.sample(StandardNormal);
        let r: f64 = rng.sample(StandardNormal);
        let g: f64 = rng.sample(StandardNormal);
        rw += 2e-4 * r / rate_hz.sqrt();
        gm = phi * gm + 5e-3 * (1.0 - phi * phi).sqrt() * g;
        // an offset like a gravity reading, to exercise the precision of the phase sums
        let y = 9.81 + 0.05 * w + rw + gm;
        acc.push(y)?;
        writeln!(text, "{y:.17e}")?;
    }
    std::fs::write(samples_path, text)?;
    let points: Vec<serde_json::Value> = acc
        .curve(1.0 / rate_hz)
        .iter()
        .map(|p| serde_json::json!({"m": p.m, "tau_s": p.tau_s, "adev": p.adev, "exact": p.exact}))
        .collect();
    let curve = serde_json::json!({
        "rate_hz": rate_hz, "n": n, "exact_max_m": exact_max_m, "points": points
    });
    std::fs::write(curve_path, serde_json::to_string_pretty(&curve)?)?;
    Ok(())
}
