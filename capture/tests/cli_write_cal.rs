//! `imurig-capture write-cal`: the checks on the fit files, `--dry-run`, the write with
//! read-back on the simulator, and the refusals (exit code 2 with what to do).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imurig-capture");

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A fit file as `imurig-analyze fit` writes it (the keys write-back reads, plus one it
/// ignores).
fn fit(dir: &Path, sensor: &str, instrument: &str, range: &str, c00: f64) -> PathBuf {
    let units = if instrument == "gyroscope" {
        "rad/s"
    } else {
        "m/s^2"
    };
    let p = dir.join(format!("{sensor}_{instrument}_{range}.json"));
    std::fs::write(
        &p,
        format!(
            r#"{{"sensor_id": "{sensor}", "instrument": "{instrument}", "range": "{range}",
                "units": "{units}", "method": "rig",
                "C": [[{c00}, 0.001, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.98]],
                "b": [0.01, -0.02, 0.03]}}"#
        ),
    )
    .unwrap();
    p
}

#[test]
fn dry_run_prints_every_register_and_opens_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let f = fit(dir.path(), "exls3-a", "accelerometer", "2g", 1.01);
    let out = run(&["write-cal", f.to_str().unwrap(), "--sim", "--dry-run"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    // 1.01 as f32 is 0x3F8147AE; C[2][2] = 0.98 is register 8.
    assert!(s.contains("CWA2,00,3F8147AE"), "{s}");
    assert!(s.contains("CWA2,08,3F7AE148"), "{s}");
    assert_eq!(s.matches("CWA2,").count(), 12, "{s}");
    assert!(s.contains("nothing written"), "{s}");
}

#[test]
fn a_write_on_the_simulator_reads_back_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let a = fit(dir.path(), "wavetrack1", "accelerometer", "2g", 1.01);
    let g = fit(dir.path(), "wavetrack1", "gyroscope", "250dps", 0.999);
    let out = run(&[
        "write-cal",
        a.to_str().unwrap(),
        g.to_str().unwrap(),
        "--sim",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("wavetrack1: wrote, read back (bit-exact), stored and applied 2g, 250dps"),
        "{s}"
    );
}

#[test]
fn bad_files_and_devices_without_memory_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases: Vec<(PathBuf, &str)> = vec![
        (
            fit(d, "phone", "gyroscope", "500dps", 1.0),
            "cannot store a calibration",
        ),
        (
            fit(d, "nobody", "gyroscope", "250dps", 1.0),
            "is not in rig",
        ),
        (
            fit(d, "exls3-a", "gyroscope", "300dps", 1.0),
            "offers no gyroscope range 300dps",
        ),
        (
            fit(d, "exls3-b", "accelerometer", "2g", -1.0),
            "flipped or dead axis",
        ),
    ];
    for (f, why) in cases {
        let out = run(&["write-cal", f.to_str().unwrap(), "--sim"]);
        assert_eq!(out.status.code(), Some(2), "{}", f.display());
        let e = text(&out.stderr);
        assert!(e.contains(why), "{}: {e}", f.display());
    }
    let twice = fit(d, "exls3-a", "accelerometer", "2g", 1.0);
    let copy = d.join("copy.json");
    std::fs::copy(&twice, &copy).unwrap();
    let out = run(&[
        "write-cal",
        twice.to_str().unwrap(),
        copy.to_str().unwrap(),
        "--sim",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("one calibration per bank"));
}
