//! Z counts per degree over many simulated rigs (issue 11): `calibrate-rig --z-rate` on the
//! shipped simulated rig with the original rig's gear error (1.16 %), one truth seed per run,
//! scored against the simulator's true counts per degree. Prints the RMS error (ppm), the
//! mean reported standard error (ppm) and the RMS normalized error (want about 1). Run in
//! release:
//!
//! ```sh
//! ZRATE_SEEDS=20 cargo bench -p imurig-tests --bench z_rate
//! ZRATE_X_MOVES=96 ZRATE_Z_MOVES=24 ZRATE_Z_TURNS=8 cargo bench -p imurig-tests --bench z_rate
//! ```
//!
//! Knobs: `ZRATE_SEEDS` (default 20), `ZRATE_FIRST_SEED` (100), `ZRATE_THREADS` (2); the
//! procedure's `ZRATE_X_MOVES`, `ZRATE_Z_MOVES`, `ZRATE_Z_TURNS`, `ZRATE_REST_S`,
//! `ZRATE_RATE_DPS` and `ZRATE_ALIGN` (0: no alignment probe), each defaulting to
//! `ZRateOptions::default()`; `ZRATE_SIM` (TOML appended to the rig file, e.g. `[sim]`
//! tables) and `ZRATE_RIG` (another rig file than the shipped `sim.toml`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Mutex;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::record::calibrate::calibrate_z;
use imurig_capture::record::calibrate::z_rate::ZRateOptions;
use imurig_capture::rig_io::RigDrivers;
use imurig_capture::sim::SimHandle;

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Error (ppm), reported standard error (ppm), per IMU: normalized error.
type Row = (f64, f64, Vec<(String, f64)>);

fn main() {
    let seeds: u64 = env("ZRATE_SEEDS", 20);
    let first: u64 = env("ZRATE_FIRST_SEED", 100);
    let threads: usize = env("ZRATE_THREADS", 2);
    let d = ZRateOptions::default();
    let opts = ZRateOptions {
        x_moves: env("ZRATE_X_MOVES", d.x_moves),
        z_moves: env("ZRATE_Z_MOVES", d.z_moves),
        z_turns: env("ZRATE_Z_TURNS", d.z_turns),
        rest_s: env("ZRATE_REST_S", d.rest_s),
        z_rate_dps: env("ZRATE_RATE_DPS", d.z_rate_dps),
        align: env::<u8>("ZRATE_ALIGN", 1) != 0,
        ..d
    };
    let extra = std::env::var("ZRATE_SIM").unwrap_or_default();
    let base = std::env::var("ZRATE_RIG").map_or_else(
        |_| SIM_RIG_TOML.to_string(),
        |p| std::fs::read_to_string(p).unwrap(),
    );
    let text = format!("{base}\n[sim.axes.z]\ngear_error_ppm = 11600.0\n{extra}\n");
    let rig = RigConfig::from_toml_str(&text, "sim-z.toml").unwrap();
    let rows = Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .unwrap();
    pool.scope(|s| {
        for seed in first..first + seeds {
            let (rig, opts, rows) = (&rig, &opts, &rows);
            s.spawn(move |_| {
                let sim = SimHandle::from_rig(rig, seed).unwrap();
                let true_cpd = sim.truth().unwrap().rig.axes["z"].true_counts_per_deg;
                let mut drivers = RigDrivers::open_sim(rig, &sim, None).unwrap();
                let r = calibrate_z(rig, &mut drivers, opts).unwrap();
                let err = (r.counts_per_degree / true_cpd - 1.0) * 1e6;
                let std = r.std_error / true_cpd * 1e6;
                let per: Vec<String> = r
                    .per_imu
                    .iter()
                    .map(|(id, c, s)| {
                        format!(
                            "{id} {:+.1}/{:.1}",
                            (c / true_cpd - 1.0) * 1e6,
                            s / true_cpd * 1e6
                        )
                    })
                    .collect();
                println!(
                    "seed {seed}: {err:+.1} +/- {std:.1} ppm ({})",
                    per.join(", ")
                );
                let per_z: Vec<(String, f64)> = r
                    .per_imu
                    .iter()
                    .map(|(id, c, s)| (id.clone(), (c / true_cpd - 1.0) / (s / true_cpd)))
                    .collect();
                rows.lock().unwrap().push((err, std, per_z));
            });
        }
    });
    let rows = rows.into_inner().unwrap();
    let n = rows.len() as f64;
    let rms = |f: &dyn Fn(&Row) -> f64| (rows.iter().map(|r| f(r).powi(2)).sum::<f64>() / n).sqrt();
    let mut per: std::collections::BTreeMap<&str, Vec<f64>> = std::collections::BTreeMap::new();
    for (_, _, z) in &rows {
        for (id, v) in z {
            per.entry(id).or_default().push(*v);
        }
    }
    for (id, v) in &per {
        let r = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        println!("{id}: RMS normalized {r:.2}, mean normalized {m:+.2}");
    }
    let within = rows.iter().filter(|r| r.0.abs() <= 20.0).count();
    println!(
        "{} seeds, {} X moves, {} Z moves of {} turns: RMS error {:.1} ppm, mean std {:.1} ppm, \
         RMS normalized {:.2}, within 20 ppm {within}/{}",
        rows.len(),
        opts.x_moves,
        opts.z_moves,
        opts.z_turns,
        rms(&|r| r.0),
        rows.iter().map(|r| r.1).sum::<f64>() / n,
        rms(&|r| r.0 / r.1),
        rows.len()
    );
}
