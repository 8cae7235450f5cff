//! The shared command-line convention (docs/CLI.md) through the `imurig-analyze` binary:
//! `-q` prints nothing but errors, no ANSI colour when piped or with `NO_COLOR` (and colour
//! with `--color always`), `--json` is one document on stdout for `fit`, `segments`, `noise`,
//! `report` and `verify`, `-` is stdout where one file is written and refused where a directory is,
//! every subcommand's help has an example, and an error names its file once.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{SessionSpec, s, session, text, write_session};

const ESC: &str = "\x1b[";

fn bin(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_imurig-analyze"));
    c.current_dir(dir)
        .env_remove("NO_COLOR")
        .env_remove("RUST_LOG");
    c
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin(dir).args(args).output().expect("run imurig-analyze")
}

/// The whole of stdout as one JSON document (fails on anything else on stdout).
fn json(o: &Output) -> serde_json::Value {
    assert_eq!(o.status.code(), Some(0), "stderr: {}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON document ({e}):\n{}",
            text(&o.stdout)
        )
    })
}

#[test]
fn quiet_prints_nothing_but_errors() {
    let dir = tempfile::tempdir().unwrap();
    let a = session(dir.path(), "run1", 31);
    let out = dir.path().join("cal");
    // Without -q the fit prints a table and notes.
    let o = run(dir.path(), &["fit", s(&a), "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!o.stdout.is_empty() && !o.stderr.is_empty());
    // The printed unit style (docs/CLI.md): S and b with standard errors, b in mg or deg/s.
    let table = text(&o.stdout);
    for want in ["S_xx", "b_z", "+/-", " mg\n", " deg/s\n", "residual rms"] {
        assert!(table.contains(want), "{want:?} missing in\n{table}");
    }
    for args in [
        vec!["-q", "fit", s(&a), "--out", s(&out)],
        vec!["fit", s(&a), "--out", s(&out), "--quiet"],
        vec!["segments", s(&a), "-q"],
        vec!["-q", "report", s(&out), "-o", "rep"],
    ] {
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", text(&o.stderr));
        assert!(o.stdout.is_empty(), "{args:?} stdout: {}", text(&o.stdout));
        assert!(o.stderr.is_empty(), "{args:?} stderr: {}", text(&o.stderr));
    }
    assert!(out.join("summary.json").is_file());
    assert!(dir.path().join("rep/report.html").is_file());
    // Errors still show, naming the file.
    let o = run(dir.path(), &["-q", "fit", "nope.mcap", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
    assert!(text(&o.stderr).contains("nope.mcap"), "{}", text(&o.stderr));
    // Data lost (exit 3): the reason still shows with -q, on stderr.
    let mut spec = SessionSpec::new("stops", 35);
    spec.stream_stop = Some(("imu1".into(), 60.0));
    let stops = write_session(&spec, &dir.path().join("stops.mcap"));
    let o = run(dir.path(), &["-q", "fit", s(&stops), "-o", "cal-stops"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert!(o.stdout.is_empty());
    assert!(
        text(&o.stderr).contains("imu1: stream stopped"),
        "{}",
        text(&o.stderr)
    );
    // -q and -v contradict each other: a usage error.
    let o = run(dir.path(), &["-q", "-v", "segments", s(&a)]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn no_colour_when_piped_or_with_no_color_and_colour_when_forced() {
    let dir = tempfile::tempdir().unwrap();
    let a = session(dir.path(), "run1", 32);
    let out = s(&dir.path().join("cal")).to_owned();
    // stdout and stderr are pipes here: auto means no colour, in diagnostics and errors.
    let o = run(dir.path(), &["fit", s(&a), "--out", &out]);
    assert!(!text(&o.stderr).is_empty());
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    assert!(!text(&o.stdout).contains(ESC));
    let o = run(dir.path(), &["fit", "nope.mcap", "--out", &out]);
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    // Forced: the diagnostics, the error and clap's usage errors are coloured ...
    let o = run(
        dir.path(),
        &["fit", s(&a), "--out", &out, "--color", "always"],
    );
    assert!(text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    let o = run(
        dir.path(),
        &["--color=always", "fit", "nope.mcap", "--out", &out],
    );
    assert!(text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    let o = run(dir.path(), &["--color", "always", "fit", "--frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    // ... NO_COLOR turns auto off (the streams here are not terminals anyway, so this checks
    // that NO_COLOR does not turn anything on), and never is never.
    let o = bin(dir.path())
        .env("NO_COLOR", "1")
        .args(["fit", s(&a), "--out", &out])
        .output()
        .unwrap();
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    let o = run(
        dir.path(),
        &["fit", s(&a), "--out", &out, "--color", "never"],
    );
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
}

#[test]
fn json_is_one_document_on_stdout_for_fit_segments_noise_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let a = session(dir.path(), "run1", 33);
    let cal = dir.path().join("cal");

    let v = json(&run(dir.path(), &["fit", s(&a), "-o", s(&cal), "--json"]));
    let cals = v["calibrations"].as_array().unwrap();
    assert_eq!(cals.len(), 4, "two sensors x two instruments");
    assert_eq!(
        cals.len(),
        v["summary"]["calibrations"].as_array().unwrap().len()
    );
    assert!(
        cals[0]["b_std"][0].as_f64().unwrap() > 0.0,
        "standard errors included"
    );
    assert!(!v["files"].as_array().unwrap().is_empty());

    let ver = dir.path().join("ver");
    let v = json(&run(
        dir.path(),
        &["verify", s(&a), "--fits", s(&cal), "-o", s(&ver), "--json"],
    ));
    assert_eq!(v["fit"]["calibrations"].as_array().unwrap().len(), 4);
    assert!(v["verification"]["banks"].is_array(), "{v}");

    let v = json(&run(dir.path(), &["segments", s(&a), "--json"]));
    assert!(!v["windows"].as_array().unwrap().is_empty());

    let noise = dir.path().join("noise");
    let v = json(&run(
        dir.path(),
        &[
            "noise",
            s(&a),
            "-o",
            s(&noise),
            "--json",
            "--settle-s",
            "1",
            "--min-samples",
            "200",
            "--no-plots",
        ],
    ));
    assert!(!v["entries"].as_array().unwrap().is_empty(), "{v}");
    assert!(noise.join("noise.json").is_file());

    let v = json(&run(
        dir.path(),
        &[
            "report",
            s(&cal),
            "-o",
            s(&dir.path().join("rep")),
            "--json",
        ],
    ));
    assert_eq!(v["groups"], 4);
    let verdicts = v["verdicts"].as_array().unwrap();
    assert_eq!(verdicts.len(), 4);
    assert!(verdicts[0]["pass"].is_boolean());
    assert!(Path::new(v["html"].as_str().unwrap()).is_file());
}

#[test]
fn dash_is_stdout_for_one_file_and_refused_for_a_directory() {
    let dir = tempfile::tempdir().unwrap();
    let a = session(dir.path(), "run1", 34);
    let cal = dir.path().join("cal");
    let o = run(dir.path(), &["-q", "fit", s(&a), "-o", s(&cal)]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let dash = dir.path().join("-");

    let calib = cal.join("imu0_accelerometer_2g.json");
    let o = run(
        dir.path(),
        &["export", s(&calib), "--format", "ros", "-o", "-"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("SM"), "{}", text(&o.stdout));
    assert!(!dash.exists(), "export -o - created a file named -");

    let o = run(
        dir.path(),
        &[
            "certificate",
            "--fits",
            s(&cal),
            "--sensor",
            "imu0",
            "--session",
            s(&a),
            "-o",
            "-",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stdout).starts_with("<!DOCTYPE html>"));
    assert!(!dash.exists(), "certificate -o - created a file named -");

    for args in [
        vec!["fit", s(&a), "--out", "-"],
        vec!["report", s(&cal), "--out", "-"],
        vec!["noise", s(&a), "--out", "-"],
        vec!["import", "x.csv", "--out", "-", "--rate", "100"],
    ] {
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = text(&o.stderr);
        assert!(
            e.contains("--out -") && e.contains("stdout"),
            "{args:?}: {e}"
        );
        assert!(!dash.exists(), "{args:?} created a file named -");
    }
}

/// The subcommands listed by `--help` (so that a new one is checked too).
fn subcommands(dir: &Path) -> Vec<String> {
    let help = text(&run(dir, &["--help"]).stdout);
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        // Wrapped descriptions continue further indented.
        .filter(|l| l.starts_with("  ") && !l[2..].starts_with(' '))
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .filter(|c| c != "help")
        .collect()
}

#[test]
fn every_subcommand_help_has_an_example_and_the_global_switches() {
    let dir = tempfile::tempdir().unwrap();
    let cmds = subcommands(dir.path());
    assert!(cmds.len() >= 8, "{cmds:?}");
    for c in &cmds {
        let o = run(dir.path(), &[c, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{c}");
        let h = text(&o.stdout);
        assert!(h.contains("Example"), "{c} --help has no example:\n{h}");
        assert!(
            h.contains("imurig-analyze "),
            "{c}: the example runs the binary"
        );
        for flag in ["--quiet", "--verbose", "--color", "--no-progress"] {
            assert!(h.contains(flag), "{c} --help lacks {flag}");
        }
        // every command that writes takes -o as well as --out (docs/CLI.md)
        let long_only = h.lines().any(|l| l.trim_start().starts_with("--out <"));
        assert!(!long_only, "{c}: --out without -o:\n{h}");
    }
}

#[test]
fn an_error_names_its_file_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("garbage.mcap"), b"not an mcap file").unwrap();
    std::fs::write(dir.path().join("cal.json"), b"{}").unwrap();
    for (args, name) in [
        (vec!["fit", "missing.mcap", "-o", "c"], "missing.mcap"),
        (vec!["fit", "garbage.mcap", "-o", "c"], "garbage.mcap"),
        (vec!["segments", "garbage.mcap"], "garbage.mcap"),
        (vec!["export", "cal.json", "--format", "ros"], "cal.json"),
        (
            vec!["import", "missing.csv", "-o", "x.mcap", "--rate", "10"],
            "missing.csv",
        ),
    ] {
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = text(&o.stderr);
        assert_eq!(e.matches(name).count(), 1, "{args:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{args:?}: one line: {e}");
        assert!(e.starts_with("imurig-analyze: error: "), "{e}");
    }
}

#[test]
fn no_progress_is_kept_as_a_switch() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("log.csv"),
        "t,ax,ay,az\n0,0,0,9.8\n0.01,0,0,9.8\n",
    )
    .unwrap();
    let o = run(
        dir.path(),
        &["import", "log.csv", "--out", "s.mcap", "--no-progress"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.path().join("s.mcap").is_file());
}
