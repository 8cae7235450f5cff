//! The `imurig-analyze` binary: exit codes, output files and their fields, determinism across
//! thread counts, truncated files, bad input, `segments --json`.

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{SessionSpec, s, session, text, write_session};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run imurig-analyze")
}

use imurig_core::fit::calibration::CONTRACT_FIELDS;

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).expect("read")).expect("json")
}

#[test]
fn fit_writes_contract_json_summary_csv_and_table_with_exit_0() {
    let dir = tempfile::tempdir().expect("tmp");
    let a = session(dir.path(), "run1", 21);
    let b = session(dir.path(), "run2", 22);
    let out = dir.path().join("cal");
    let o = run(&["fit", s(&a), s(&b), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "stderr: {}", text(&o.stderr));
    let stdout = text(&o.stdout);
    for needle in [
        "imu0",
        "imu1",
        "accelerometer",
        "gyroscope",
        "2g",
        "500dps",
        "S_xx",
    ] {
        assert!(stdout.contains(needle), "{needle} missing in\n{stdout}");
    }
    for (sensor, inst, range, units) in [
        ("imu0", "accelerometer", "2g", "m/s^2"),
        ("imu0", "gyroscope", "250dps", "rad/s"),
        ("imu1", "accelerometer", "4g", "m/s^2"),
        ("imu1", "gyroscope", "500dps", "rad/s"),
    ] {
        let v = read_json(&out.join(format!("{sensor}_{inst}_{range}.json")));
        let obj = v.as_object().expect("object");
        for k in CONTRACT_FIELDS {
            assert!(obj.contains_key(k), "{sensor} {inst}: missing {k}");
        }
        assert_eq!(v["sensor_id"], sensor);
        assert_eq!(v["instrument"], inst);
        assert_eq!(v["range"], range);
        assert_eq!(v["method"], "rig");
        assert_eq!(v["units"], units);
        assert_eq!(
            v["convention"],
            "raw = S * ref + b; calibrated = C * (raw - b); C = S^-1"
        );
        assert_eq!(v["sessions"], serde_json::json!(["run1", "run2"]));
        assert_eq!(v["covariance"].as_array().expect("cov").len(), 12);
        assert_eq!(v["S"].as_array().expect("S").len(), 3);
        // C is the inverse of S.
        let m = |k: &str, i: usize, j: usize| v[k][i][j].as_f64().expect("number");
        for i in 0..3 {
            for j in 0..3 {
                let sc: f64 = (0..3).map(|k| m("S", i, k) * m("C", k, j)).sum();
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((sc - id).abs() < 1e-9);
            }
        }
    }
    let summary = read_json(&out.join("summary.json"));
    assert_eq!(summary["calibrations"].as_array().expect("list").len(), 4);
    assert_eq!(summary["skipped_fits"].as_array().expect("list").len(), 0);
    assert_eq!(summary["problems"].as_array().expect("list").len(), 0);
    assert_eq!(summary["sessions"].as_array().expect("list").len(), 2);
    assert!(summary["sessions"][0]["truncated"].is_null());
    assert_eq!(
        summary["calibrations"][0]["file"],
        "imu0_accelerometer_2g.json"
    );
    // Window CSV: header plus (11 static x 2 instruments + 12 spins) x 2 sessions.
    let csv = std::fs::read_to_string(out.join("imu0_windows.csv")).expect("csv");
    let mut lines = csv.lines();
    let header = lines.next().expect("header");
    assert!(header.starts_with("session,step,window,kind,instrument,range"));
    assert!(header.contains("ref_x") && header.ends_with("used,reason"));
    assert_eq!(lines.count(), 2 * (11 * 2 + 12));
}

#[test]
fn output_is_byte_identical_with_one_and_two_jobs() {
    let dir = tempfile::tempdir().expect("tmp");
    let a = session(dir.path(), "run2", 31);
    let b = session(dir.path(), "run1", 32);
    let mut outs = Vec::new();
    for jobs in ["1", "2"] {
        let out = dir.path().join(format!("out{jobs}"));
        // Give the files in a different order too: the output order must not depend on it.
        let (x, y) = if jobs == "1" { (&a, &b) } else { (&b, &a) };
        let o = run(&["fit", s(x), s(y), "--out", s(&out), "--jobs", jobs]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        outs.push((out, text(&o.stdout)));
    }
    assert_eq!(outs[0].1, outs[1].1, "stdout differs");
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .expect("dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let n1 = names(&outs[0].0);
    assert_eq!(n1, names(&outs[1].0));
    assert!(n1.len() >= 7, "{n1:?}");
    for n in &n1 {
        if n == "summary.json" {
            // Paths are listed in session-id order, so the summaries are identical too.
            let x = read_json(&outs[0].0.join(n));
            let y = read_json(&outs[1].0.join(n));
            assert_eq!(x["calibrations"], y["calibrations"]);
            assert_eq!(x["sessions"], y["sessions"]);
        }
        let x = std::fs::read(outs[0].0.join(n)).expect("read");
        let y = std::fs::read(outs[1].0.join(n)).expect("read");
        assert!(x == y, "{n} differs between --jobs 1 and --jobs 2");
    }
}

#[test]
fn a_truncated_file_exits_3_reports_the_truncation_and_still_fits() {
    let dir = tempfile::tempdir().expect("tmp");
    let full = session(dir.path(), "run1", 41);
    let bytes = std::fs::read(&full).expect("read");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 7 / 10]).expect("write");
    let out = dir.path().join("cal");
    let o = run(&["fit", s(&cut), "--out", s(&out)]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "stderr: {stderr}");
    assert!(stderr.contains("truncated"), "{stderr}");
    assert!(stderr.contains("cut.mcap"), "{stderr}");
    let summary = read_json(&out.join("summary.json"));
    let t = &summary["sessions"][0]["truncated"];
    assert!(t.is_object(), "{summary}");
    assert!(t["complete_chunks"].as_u64().expect("chunks") > 10);
    let problems = summary["problems"].as_array().expect("problems");
    assert!(
        problems
            .iter()
            .any(|p| p.as_str().is_some_and(|p| p.contains("truncated")))
    );
    // Enough complete chunks remain for the accelerometer fits.
    let cal = read_json(&out.join("imu0_accelerometer_2g.json"));
    let used = cal["windows_used"].as_u64().expect("windows");
    assert!((4..11).contains(&used), "windows used {used}");
}

#[test]
fn missing_or_wrong_files_exit_2_naming_the_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("cal");
    let missing = dir.path().join("nope.mcap");
    let o = run(&["fit", s(&missing), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("nope.mcap"), "{}", text(&o.stderr));

    let not_mcap = dir.path().join("notes.mcap");
    std::fs::write(&not_mcap, "just some text, not a session\n").expect("write");
    let o = run(&["fit", s(&not_mcap), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("notes.mcap") && e.contains("not an MCAP"), "{e}");

    // A newer major format version: patch the version string in the (uncompressed) metadata.
    let good = session(dir.path(), "run1", 51);
    let mut bytes = std::fs::read(&good).expect("read");
    let key = b"format_version\x03\x00\x00\x002.0";
    let at = bytes
        .windows(key.len())
        .position(|w| w == key)
        .expect("version in metadata");
    bytes[at + key.len() - 3] = b'9';
    let newer = dir.path().join("newer.mcap");
    std::fs::write(&newer, &bytes).expect("write");
    let o = run(&["segments", s(&newer)]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("newer.mcap") && e.contains("9.0"), "{e}");

    // Bad usage.
    let o = run(&["fit", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    let o = run(&["fit", s(&good), "--out", s(&out), "--method", "magic"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn segments_json_parses_and_lists_every_window() {
    let dir = tempfile::tempdir().expect("tmp");
    let p = session(dir.path(), "run1", 61);
    let o = run(&["segments", s(&p), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("segments --json parses");
    assert_eq!(v["session_id"], "run1");
    assert_eq!(v["segmentation"]["from"], "markers");
    let ws = v["windows"].as_array().expect("windows");
    assert_eq!(ws.len(), 2 * (11 + 12));
    for w in ws {
        for k in [
            "sensor_id",
            "kind",
            "label",
            "start_s",
            "end_s",
            "duration_s",
            "n",
            "flags",
        ] {
            assert!(w.get(k).is_some(), "missing {k}");
        }
        // The pose is recorded, inclinometer included (NaN beyond its range is JSON null).
        let pose = &w["pose"];
        assert_eq!(
            pose["encoder_angles_rad"].as_array().expect("angles").len(),
            3
        );
        assert_eq!(
            pose["inclinometer_angles_rad"]
                .as_array()
                .expect("incl")
                .len(),
            2
        );
    }
    // Table form, and markers versus signals.
    let o = run(&["segments", s(&p), "--from", "both"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let t = text(&o.stdout);
    assert!(
        t.contains("z_up") && t.contains("signals") && t.contains("markers"),
        "{t}"
    );
    let o = run(&["segments", s(&p), "--from", "both", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let sig = v["signal_windows"].as_array().expect("signal windows");
    assert!(sig.len() >= 2 * 11, "{} signal windows", sig.len());
    assert!(
        v["disagreements"]
            .as_object()
            .expect("map")
            .contains_key("imu0")
    );
}

#[test]
fn windows_csv_marks_only_the_flagged_windows_and_exit_is_3() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut spec = SessionSpec::new("run1", 71);
    spec.drop = Some(common::Drop {
        sensor: "imu1".into(),
        pose: 2,
        count: 4,
    });
    let p = write_session(&spec, &dir.path().join("gap.mcap"));
    let out = dir.path().join("cal");
    let o = run(&["fit", s(&p), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("4 samples dropped"),
        "{}",
        text(&o.stderr)
    );
    let rows = |sensor: &str| -> Vec<csv::StringRecord> {
        let mut r = csv::Reader::from_path(out.join(format!("{sensor}_windows.csv"))).expect("csv");
        r.records().map(|x| x.expect("row")).collect()
    };
    let unused = |rows: &[csv::StringRecord]| -> Vec<String> {
        rows.iter()
            .filter(|r| &r[18] != "yes")
            .map(|r| format!("{} {} {}", &r[2], &r[4], &r[19]))
            .collect()
    };
    assert!(
        unused(&rows("imu0")).is_empty(),
        "{:?}",
        unused(&rows("imu0"))
    );
    let u1 = unused(&rows("imu1"));
    assert_eq!(
        u1,
        vec![
            "z_down accelerometer 4 dropped samples".to_owned(),
            "z_down gyroscope 4 dropped samples".to_owned()
        ]
    );
}

#[test]
fn an_empty_file_or_a_session_without_imu_samples_exits_2() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("cal");
    let empty = dir.path().join("empty.mcap");
    std::fs::write(&empty, b"").expect("write");
    let o = run(&["fit", s(&empty), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("empty.mcap"),
        "{}",
        text(&o.stderr)
    );

    let mut spec = SessionSpec::new("no-imu", 81);
    spec.sensors.clear();
    let p = write_session(&spec, &dir.path().join("no_imu.mcap"));
    for args in [
        vec!["fit", s(&p), "--out", s(&out)],
        vec!["segments", s(&p)],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = text(&o.stderr);
        assert!(
            e.contains("no_imu.mcap") && e.contains("no IMU topic"),
            "{e}"
        );
    }
}

#[test]
fn a_flipped_axis_exits_2_unless_allowed() {
    // imu0's accelerometer y axis wired backwards: S[1][1] = -0.98.
    let dir = tempfile::tempdir().expect("tempdir");
    let mut spec = SessionSpec::new("flip", 3);
    spec.sensors[0].s_a[(1, 1)] = -0.98;
    let path = write_session(&spec, &dir.path().join("flip.mcap"));
    let out = dir.path().join("cal");
    let o = run(&["fit", s(&path), "--out", s(&out)]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("imu0 accelerometer") && err.contains("S[1][1]"),
        "{err}"
    );
    assert!(err.contains("mounting"), "{err}");
    assert!(!out.join("imu0_accelerometer_2g.json").exists());
    let o = run(&["fit", s(&path), "--out", s(&out), "--allow-flip"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let cal = read_json(&out.join("imu0_accelerometer_2g.json"));
    assert!(cal["S"][1][1].as_f64().expect("S") < 0.0);
    // every rig calibration states its chi-square and noise source
    assert!(cal["chi2"]["p_value"].as_f64().is_some(), "{cal}");
    assert!(cal["noise_source"].as_str().is_some(), "{cal}");
}

#[test]
fn noise_file_is_read_and_named_in_every_calibration() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = session(dir.path(), "noise", 5);
    let noise = dir.path().join("noise.json");
    std::fs::write(
        &noise,
        r#"{"format": "imurig.noise/1", "density_convention": "two-sided", "source": "allan",
            "unknown": 1, "entries": [{"sensor": "imu0", "instrument": "accel", "range": 2,
            "axes": {"x": {"B": {"value": 1e-3, "std": 1e-4}, "K": null},
                     "y": {"B": {"value": 1e-3, "std": 1e-4}},
                     "z": {"B": {"value": 1e-3, "std": 1e-4}}}}]}"#,
    )
    .expect("write");
    let plain = dir.path().join("plain");
    let with = dir.path().join("with");
    let o = run(&["fit", s(&path), "--out", s(&plain)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(&["fit", s(&path), "--out", s(&with), "--noise", s(&noise)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let (a, b) = (
        read_json(&plain.join("imu0_accelerometer_2g.json")),
        read_json(&with.join("imu0_accelerometer_2g.json")),
    );
    let src = b["noise_source"].as_str().expect("noise_source");
    assert!(src.contains("noise.json") && src.contains("allan"), "{src}");
    assert!(a["noise_source"].as_str().expect("src").starts_with("none"));
    // a 1e-3 m/s^2 instability common to the windows widens b_std
    let std = |v: &serde_json::Value| v["b_std"][0].as_f64().expect("b_std");
    assert!(
        std(&b) > std(&a) && std(&b) > 5e-4,
        "{} vs {}",
        std(&b),
        std(&a)
    );
    // a file in another format is refused with exit 2
    std::fs::write(&noise, r#"{"format": "imurig.noise/9"}"#).expect("write");
    let o = run(&["fit", s(&path), "--out", s(&with), "--noise", s(&noise)]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}
