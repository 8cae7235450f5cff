//! Prints the honesty figures of the `rig` fit (issue: "the normalized errors of every
//! parameter have a spread near 1"): over 200 seeds of synthetic six- and eleven-position data
//! with known `S` and `b`, the mean and standard deviation of (estimate - truth) / reported
//! standard error for each of the 12 parameters. `cargo bench -p imurig-core --bench
//! honesty`. The test `tests/synthetic_rig.rs` asserts the same figures with a tolerance.

#![allow(clippy::unwrap_used)]

#[path = "../tests/synthetic_rig_common/mod.rs"]
mod synthetic_rig_common;

use imurig_core::fit::rig::RigOptions;
use synthetic_rig_common::{eleven, six, spreads};

const NAMES: [&str; 12] = [
    "S00", "S01", "S02", "S10", "S11", "S12", "S20", "S21", "S22", "b0", "b1", "b2",
];

fn main() {
    // `cargo bench` passes `--bench`; any other argument is ignored.
    let seeds = 200;
    println!("rig fit honesty: normalized errors over {seeds} seeds (want mean ~0, spread ~1)");
    for (name, refs) in [("six-position", six()), ("eleven-position", eleven())] {
        let s = spreads(&refs, seeds, &RigOptions::default());
        let (lo, hi) = s.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), x| {
            (lo.min(x.1), hi.max(x.1))
        });
        println!("{name}: spread {lo:.3} .. {hi:.3}");
        for (k, (mean, std)) in s.iter().enumerate() {
            println!("  {:>4}  mean {mean:+.3}  spread {std:.3}", NAMES[k]);
        }
    }
}
