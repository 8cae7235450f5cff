//! Edge cases of `imurig-analyze` on session files (issue 12, "safe to leave running"): a file
//! cut right after its first chunk, the same session given twice, a sensor stream that stops
//! mid-session, and errors that name the file once.

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{SessionSpec, s, session, text, write_session};
use imurig_schemas::SessionReader;

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
        .args(args)
        .output()
        .expect("run imurig-analyze")
}

/// Complete chunks of a prefix of a session (0 when the prefix cannot even be opened).
fn complete_chunks(bytes: &[u8], scratch: &Path) -> u64 {
    std::fs::write(scratch, bytes).expect("write");
    SessionReader::open(scratch)
        .ok()
        .and_then(|r| r.truncated().map(|t| t.complete_chunks))
        .unwrap_or(0)
}

/// The shortest prefix of `full` holding `n` complete chunks: the file cut right after them.
fn cut_after_chunks(full: &Path, n: u64, out: &Path) -> PathBuf {
    let bytes = std::fs::read(full).expect("read");
    let scratch = out.with_extension("scratch");
    // The count grows with the prefix length: bisect for the first length with `n` chunks.
    let (mut lo, mut hi) = (0usize, bytes.len() - 1);
    assert!(complete_chunks(&bytes[..hi], &scratch) > n);
    while hi - lo > 1 {
        let mid = usize::midpoint(lo, hi);
        if complete_chunks(&bytes[..mid], &scratch) >= n {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    assert_eq!(complete_chunks(&bytes[..hi], &scratch), n);
    std::fs::write(out, &bytes[..hi]).expect("write");
    out.to_owned()
}

fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

#[test]
fn a_file_cut_after_its_first_chunk_is_an_error_naming_the_file_and_the_cut() {
    let dir = tempfile::tempdir().expect("tmp");
    let full = session(dir.path(), "run1", 61);
    // One chunk: no window marker yet (the signals find nothing either). Four chunks: the
    // first static window has begun but not ended.
    for n in [1, 4] {
        let name = format!("cut_{n}.mcap");
        let cut = cut_after_chunks(&full, n, &dir.path().join(&name));
        for cmd in ["fit", "report"] {
            let out = dir.path().join(format!("out_{cmd}_{n}"));
            let o = run(&[cmd, s(&cut), "--out", s(&out)]);
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
            assert_eq!(count(&err, &name), 1, "{cmd}: {err}");
            assert!(
                err.contains("truncated at byte")
                    && err.contains(&format!("after {n} complete chunk(s)"))
                    && err.contains("before the cut"),
                "{cmd}: {err}"
            );
            assert!(!err.contains("panicked"), "{cmd}: {err}");
        }
    }
}

#[test]
fn the_same_session_twice_is_refused_naming_the_session_and_both_files() {
    let dir = tempfile::tempdir().expect("tmp");
    let a = session(dir.path(), "run1", 71);
    let copy = dir.path().join("copy_of_run1.mcap");
    std::fs::copy(&a, &copy).expect("copy");
    let out = dir.path().join("cal");
    // The same path twice, and a copy under another name: one session id either way.
    for second in [&a, &copy] {
        let o = run(&["fit", s(&a), s(second), "--out", s(&out)]);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("session run1 twice"), "{err}");
        assert!(err.contains(s(second)), "{err}");
        assert!(!out.join("summary.json").exists(), "nothing is written");
    }
    // Two different sessions still pool.
    let b = session(dir.path(), "run2", 72);
    let o = run(&["fit", s(&a), s(&b), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // `report` refuses the same way (the same function finds the repeat).
    let o = run(&[
        "report",
        s(&a),
        s(&copy),
        "--out",
        s(&dir.path().join("rep")),
    ]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("session run1 twice"), "{err}");
}

#[test]
fn a_stream_that_stops_mid_session_warns_naming_the_sensor_and_exits_3() {
    let dir = tempfile::tempdir().expect("tmp");
    let mut spec = SessionSpec::new("run1", 81);
    spec.stream_stop = Some(("imu1".into(), 60.0));
    let path = write_session(&spec, &dir.path().join("stops.mcap"));
    let out = dir.path().join("cal");
    let o = run(&["fit", s(&path), "--out", s(&out)]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("stops.mcap: sensor imu1: stream stopped at"),
        "{err}"
    );
    assert!(!err.contains("sensor imu0: stream stopped"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).expect("summary"))
            .expect("json");
    let problems = summary["problems"].as_array().expect("problems");
    assert!(
        problems.iter().any(|p| p
            .as_str()
            .is_some_and(|p| p.contains("imu1: stream stopped"))),
        "{problems:?}"
    );
    // `report` lists it among what was skipped, and exits 3 too.
    let o = run(&[
        "report",
        s(&path),
        "--out",
        s(&dir.path().join("rep")),
        "--no-progress",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains("skipped: run1: sensor imu1: stream stopped at"),
        "{stdout}"
    );
    // The full session: no such warning.
    let full = session(dir.path(), "run2", 82);
    let o = run(&["fit", s(&full), "--out", s(&dir.path().join("cal2"))]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stderr).contains("stream stopped"));
}

#[test]
fn errors_name_the_file_once() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("cal");
    let not_mcap = dir.path().join("notes.mcap");
    std::fs::write(&not_mcap, "just some text, not a session\n").expect("write");
    let missing = dir.path().join("nope.mcap");
    // A session whose imurig.session record has a bad `source` value.
    let good = session(dir.path(), "run1", 91);
    let mut bytes = std::fs::read(&good).expect("read");
    let key = b"source\x03\x00\x00\x00sim";
    let at = bytes
        .windows(key.len())
        .position(|w| w == key)
        .expect("source key in the uncompressed metadata");
    bytes[at + key.len() - 3..at + key.len()].copy_from_slice(b"xyz");
    let bad_meta = dir.path().join("bad_meta.mcap");
    std::fs::write(&bad_meta, &bytes).expect("write");
    for (file, what) in [
        (&not_mcap, "not an MCAP file"),
        (&missing, "no such file"),
        (&bad_meta, "expected rig, sim or import"),
    ] {
        for cmd in ["fit", "segments"] {
            let o = if cmd == "fit" {
                run(&["fit", s(file), "--out", s(&out)])
            } else {
                run(&["segments", s(file)])
            };
            let err = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd}: {err}");
            let name = file.file_name().and_then(|n| n.to_str()).expect("name");
            assert_eq!(count(&err, name), 1, "{cmd}: {err}");
            assert!(err.contains(what), "{cmd}: {err}");
        }
    }
}
