//! `imurig-analyze noise` on an imported static log (no window markers: the whole recording):
//! `noise.json` follows the contract (docs/NOISE.md) and reads the white noise it was made
//! with; the curve CSV and the figures are written; bad input is refused clearly.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use imurig_pipeline::import::units::GyroUnit;
use imurig_pipeline::import::{ImportOptions, import_file};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
        .args(args)
        .output()
        .expect("run imurig-analyze")
}

/// A static log at 100 Hz of `rows` rows: accel white sigma 0.02 m/s^2 about (0, 0, 9.81),
/// gyro white sigma 0.001 rad/s; imported into `dir/static.mcap`.
fn static_session(dir: &Path, rows: usize) -> PathBuf {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut text = String::from("time,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z\n");
    for i in 0..rows {
        let mut n = || rng.sample::<f64, _>(StandardNormal);
        let _ = writeln!(
            text,
            "{:.2},{},{},{},{},{},{}",
            i as f64 / 100.0,
            0.02 * n(),
            0.02 * n(),
            9.81 + 0.02 * n(),
            0.001 * n(),
            0.001 * n(),
            0.001 * n()
        );
    }
    let csv = dir.join("static.csv");
    std::fs::write(&csv, text).unwrap();
    let opts = ImportOptions {
        gyro_unit: GyroUnit::Radps,
        ..ImportOptions::default()
    };
    let out = dir.join("static.mcap");
    import_file(&csv, &opts, &out).unwrap();
    out
}

#[test]
fn noise_of_an_imported_static_log_follows_the_contract() {
    let dir = tempfile::tempdir().unwrap();
    let session = static_session(dir.path(), 60_000);
    let out =
        std::env::var("IMURIG_NOISE_OUT").map_or_else(|_| dir.path().join("noise"), PathBuf::from);
    let o = run(&[
        "noise",
        session.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("two-sided") && stdout.contains("m/s^2"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("noise.json")).unwrap()).unwrap();
    assert_eq!(v["format"], "imurig.noise/1");
    assert_eq!(v["density_convention"], "two-sided");
    assert_eq!(v["source"], "allan");
    assert_eq!(v["units"]["gyro"], "rad/s");
    let entries = v["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 2, "{v}");
    for e in entries {
        let sigma = if e["instrument"] == "accel" {
            0.02
        } else {
            0.001
        };
        let want = sigma / 100f64.sqrt();
        assert!((e["sample_rate_hz"].as_f64().unwrap() - 100.0).abs() < 0.01);
        assert!(e["duration_s"].as_f64().unwrap() > 599.0);
        for axis in ["x", "y", "z"] {
            let a = &e["axes"][axis];
            let n = a["N"]["value"].as_f64().unwrap();
            assert!(
                (n / want - 1.0).abs() < 0.03,
                "{axis}: {n} vs {want}\n{stdout}"
            );
            assert!(a["N"]["std"].as_f64().unwrap() > 0.0);
            // white noise only: nothing else is resolved
            for term in ["B", "K", "R", "Q", "tau_c_s"] {
                assert!(a[term].is_null(), "{axis} {term}: {a}");
            }
        }
    }
    let csv = std::fs::read_to_string(out.join("allan.csv")).unwrap();
    assert!(csv.starts_with("sensor,instrument,range,axis,unit,m,tau_s,adev,ci_lo,ci_hi"));
    assert!(csv.lines().count() > 2 * 3 * 10, "{}", csv.lines().count());
    let figures: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("allan_"))
        .collect();
    assert_eq!(figures.len(), 4, "{figures:?}");
    let svg = figures
        .iter()
        .find(|n| Path::new(n).extension().is_some_and(|e| e == "svg"))
        .unwrap();
    assert!(
        std::fs::read_to_string(out.join(svg))
            .unwrap()
            .contains("<svg")
    );
}

#[test]
fn too_short_or_missing_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let session = static_session(dir.path(), 500);
    let out = dir.path().join("noise");
    let o = run(&[
        "noise",
        session.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("too short") && err.contains("500 samples"),
        "{err}"
    );
    let o = run(&["noise", "/no/such.mcap", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no such file"));
}
