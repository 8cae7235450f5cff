//! `imurig-demo` through the binary: the summary on stdout ends with the path of the
//! report, progress goes to stderr, and the exit codes follow `docs/CONTRACTS.md`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_imurig-demo");

#[test]
fn quick_demo_prints_the_summary_and_ends_with_the_report_path() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let o = Command::new(BIN)
        .args(["--out", out.to_str().unwrap(), "--quick", "--runs", "1"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(0),
        "stdout:\n{stdout}\nstderr:\n{stderr}"
    );
    let html = out.join("report").join("report.html");
    assert_eq!(stdout.lines().last(), Some(html.to_str().unwrap()));
    assert!(html.is_file());
    assert!(out.join("sessions/run-1.mcap").is_file());
    assert!(out.join("fits/summary.json").is_file());
    assert!(out.join("fits/run-1/summary.json").is_file());
    // The summary: every sensor of the fleet, fitted against true values.
    for id in ["exls3-a", "exls3-b", "wavetrack1", "phone"] {
        assert!(stdout.contains(&format!("{id} accelerometer")), "{stdout}");
        assert!(stdout.contains(&format!("{id} gyroscope")), "{stdout}");
    }
    assert!(stdout.contains("run-to-run"));
    // One progress line per run on stderr, none on stdout.
    assert!(stderr.contains("run 1/1: "), "{stderr}");
    assert!(!stdout.contains("run 1/1: "));
}

#[test]
fn zero_runs_is_bad_usage() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["--out", dir.path().to_str().unwrap(), "--runs", "0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--runs"));
    let o = Command::new(BIN).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "--out is required");
}
