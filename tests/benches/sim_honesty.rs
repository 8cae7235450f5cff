//! The physical-simulator honesty benchmark (issue 10): `HONESTY_SEEDS` seeds (default 50)
//! of four sessions each, recorded by the real recorder on the shipped simulated rig with one
//! IMU of each preset at every range, fitted by `rig`, scored against the truth record; prints
//! the RMS normalized error per class (target: every class within 0.8-1.25) and per preset
//! and range. Run in release:
//!
//! ```sh
//! CARGO_BUILD_JOBS=1 cargo bench -p imurig-tests --bench sim_honesty
//! HONESTY_SEEDS=8 HONESTY_THREADS=1 cargo bench -p imurig-tests --bench sim_honesty
//! HONESTY_RUNS=3 HONESTY_SEEDS=20 cargo bench -p imurig-tests --bench sim_honesty
//! ```
//!
//! `HONESTY_RUNS` (default 1): each session is recorded that many times on the same rig and
//! the runs are fitted pooled (issue 11). `HONESTY_KEEP=DIR` keeps the recorded sessions
//! (`honesty-<seed>-<session>-<run>.mcap`) there; each seed's line names its largest
//! normalized error.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use imurig_pipeline::pipeline::FitOptions;
use imurig_tests::honesty::{CLASSES, PlanTiming, Scores, run_seed_pooled};

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// `HONESTY_POINTING_DEG` / `HONESTY_RUN_POINTING_DEG` / `HONESTY_FRAME_DEG` override the rig's
/// stated geometry budget (to see how much of a class's spread the budget sets); unset: what
/// the sessions state.
fn fit_options() -> FitOptions {
    let deg = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<f64>().ok());
    let mut opts = FitOptions::default();
    opts.geometry.pointing_std_deg = deg("HONESTY_POINTING_DEG");
    opts.geometry.frame_std_deg = deg("HONESTY_FRAME_DEG");
    opts.geometry.run_pointing_std_deg = deg("HONESTY_RUN_POINTING_DEG");
    opts
}

fn main() {
    let seeds = env("HONESTY_SEEDS", 50);
    let threads = env("HONESTY_THREADS", 2).max(1);
    let first = env("HONESTY_FIRST_SEED", 1000);
    let runs = usize::try_from(env("HONESTY_RUNS", 1).max(1)).unwrap_or(1);
    // HONESTY_KEEP=DIR keeps the recorded sessions there (to look into an outlier's rig).
    let tmp = tempfile::tempdir().unwrap();
    let keep = std::env::var_os("HONESTY_KEEP").map(std::path::PathBuf::from);
    if let Some(k) = &keep {
        std::fs::create_dir_all(k).unwrap();
    }
    let dir = keep.as_deref().unwrap_or(tmp.path());
    let opts = fit_options();
    let next = AtomicU64::new(first);
    let total = Mutex::new(Scores::default());
    let t = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let seed = next.fetch_add(1, Ordering::SeqCst);
                    if seed >= first + seeds {
                        break;
                    }
                    let sc = run_seed_pooled(seed, runs, dir, &opts, &PlanTiming::full());
                    // The seed's largest normalized error, to find an outlier's rig.
                    let worst = sc
                        .groups
                        .iter()
                        .max_by(|a, b| a.1.worst.total_cmp(&b.1.worst))
                        .map(|((g, c), st)| format!("{:.2} ({g} {})", st.worst, c.name()))
                        .unwrap_or_default();
                    total.lock().unwrap().merge(sc);
                    eprintln!(
                        "seed {seed} done ({:.0} s), worst |z| {worst}",
                        t.elapsed().as_secs_f64()
                    );
                }
            });
        }
    });
    let total = total.into_inner().unwrap();
    println!(
        "physical-simulator honesty: {seeds} seeds x 4 sessions x {runs} pooled run(s) ({:.0} s)\n",
        t.elapsed().as_secs_f64()
    );
    print!("{}", total.render(true));
    println!();
    for (label, unit) in [("all", ""), ("accelerometer", "g"), ("gyroscope", "dps")] {
        let mut chi: Vec<f64> = total
            .chi2
            .iter()
            .filter(|(g, _)| g.ends_with(unit))
            .map(|(_, c)| *c)
            .collect();
        chi.sort_by(f64::total_cmp);
        if !chi.is_empty() {
            println!(
                "reduced chi-square, {label}: median {:.2}, 90th percentile {:.2}, max {:.2}",
                chi[chi.len() / 2],
                chi[chi.len() * 9 / 10],
                chi[chi.len() - 1]
            );
        }
    }
    print!("{}", total.render_rate_pattern());
    let n = total.accel_frame_deg.len() as f64;
    let rms = [0, 1, 2].map(|a| {
        (total
            .accel_frame_deg
            .iter()
            .map(|t| t[a] * t[a])
            .sum::<f64>()
            / n)
            .sqrt()
    });
    println!(
        "accelerometer fits' common frame rotation, RMS about fixture x, y, z: \
         {:.4}, {:.4}, {:.4} deg ({n} fits)",
        rms[0], rms[1], rms[2]
    );
    print_geometry(&total);
    let outside: Vec<&str> = CLASSES
        .iter()
        .filter(|c| !(0.8..=1.25).contains(&total.rms(**c)))
        .map(|c| c.name())
        .collect();
    println!(
        "\nclasses outside 0.8-1.25: {}",
        if outside.is_empty() {
            "none".to_owned()
        } else {
            outside.join(", ")
        }
    );
}

/// The rig geometry table: each fit's estimate and the per-session fusion against the truth.
fn print_geometry(total: &Scores) {
    println!(
        "\nrig geometry (fit's estimate against the truth; fused: all fits of a session, \
         jointly; CI: by covariance intersection; err and std of the joint estimate):"
    );
    println!(
        "{:<22} {:>10} {:>10} {:>10} {:>14} {:>14} {:>14}",
        "parameter",
        "RMS z fit",
        "RMS z fused",
        "RMS z CI",
        "RMS err, deg",
        "mean err, deg",
        "mean std, deg"
    );
    let fused = &total.geometry_fused_deg;
    for (i, name) in imurig_core::fit::rig_geometry::GEOMETRY_NAMES
        .iter()
        .enumerate()
    {
        let m = fused.len().max(1) as f64;
        let err = (fused.iter().map(|(e, _)| e[i] * e[i]).sum::<f64>() / m).sqrt();
        let mean = fused.iter().map(|(e, _)| e[i]).sum::<f64>() / m;
        let std = fused.iter().map(|(_, s)| s[i]).sum::<f64>() / m;
        println!(
            "{name:<22} {:>10.3} {:>10.3} {:>10.3} {err:>14.4} {mean:>+14.4} {std:>14.4}",
            total.geometry_fit[i].rms(),
            total.geometry_fused[i].rms(),
            total.geometry_intersection[i].rms()
        );
    }
}
