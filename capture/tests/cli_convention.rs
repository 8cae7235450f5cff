//! The shared command-line convention (docs/CLI.md) through the `imurig-capture` binary:
//! `-q` prints nothing but errors, no ANSI colour when piped or with `NO_COLOR`, `record
//! --json` is one JSON document on stdout, `record --out -` is refused without creating a
//! file named `-`, every subcommand's help has an example, and an error names its file once.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imurig-capture");
const ESC: &str = "\x1b[";

/// Two poses, one short spin: a fast simulated recording of a few seconds.
const SHORT_PLAN: &str = include_str!("data/cli_short_plan.toml");

fn bin(dir: &Path) -> Command {
    let mut c = Command::new(BIN);
    c.current_dir(dir)
        .env_remove("NO_COLOR")
        .env_remove("RUST_LOG");
    c
}

fn run(dir: &Path, args: &[&str]) -> Output {
    bin(dir).args(args).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn plan(dir: &Path) -> String {
    let p = dir.join("short.toml");
    std::fs::write(&p, SHORT_PLAN).unwrap();
    p.display().to_string()
}

#[test]
fn quiet_record_prints_nothing_and_json_is_one_document() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan(dir.path());
    let o = run(
        dir.path(),
        &[
            "-q", "record", "--sim", "--plan", &plan, "-o", "q.mcap", "--no-fit",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(o.stdout.is_empty(), "stdout: {}", text(&o.stdout));
    assert!(o.stderr.is_empty(), "stderr: {}", text(&o.stderr));
    assert!(dir.path().join("q.mcap").is_file());

    let o = run(
        dir.path(),
        &[
            "record", "--sim", "--plan", &plan, "--out", "j.mcap", "--json", "--seed", "2",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout)
        .unwrap_or_else(|e| panic!("not one JSON document ({e}):\n{}", text(&o.stdout)));
    assert_eq!(v["path"], "j.mcap");
    assert_eq!(v["imus"].as_array().unwrap().len(), 4, "{v}");
    assert!(v["imus"][0]["samples"].as_u64().unwrap() > 0);
    let poses: Vec<&str> = v["poses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    assert!(poses.contains(&"tilt"), "{poses:?}");
    // The notes of the run go to stderr, not into the document.
    assert!(text(&o.stderr).contains("recording plan cli-short"));
    // -q with --json: still the document, nothing else.
    let o = run(
        dir.path(),
        &[
            "record", "--sim", "--plan", &plan, "-o", "k.mcap", "--json", "-q", "--no-fit",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(o.stderr.is_empty(), "{}", text(&o.stderr));
    let _: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
}

#[test]
fn record_out_dash_is_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let plan = plan(dir.path());
    let o = run(
        dir.path(),
        &["record", "--sim", "--plan", &plan, "--out", "-"],
    );
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("--out -") && e.contains("stdout") && e.contains("file path"),
        "{e}"
    );
    assert!(o.stdout.is_empty());
    assert!(!dir.path().join("-").exists(), "a file named - was created");
}

#[test]
fn no_colour_when_piped_or_with_no_color() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &["plan", "nope.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    let o = run(dir.path(), &["plan", "nope.toml", "--color", "always"]);
    assert!(text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    let o = run(dir.path(), &["--color", "always", "record", "--frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains(ESC),
        "clap follows --color: {}",
        text(&o.stderr)
    );
    let o = bin(dir.path())
        .env("NO_COLOR", "1")
        .args(["record", "--frobnicate"])
        .output()
        .unwrap();
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
    let o = run(dir.path(), &["--color", "never", "plan", "nope.toml"]);
    assert!(!text(&o.stderr).contains(ESC), "{}", text(&o.stderr));
}

#[test]
fn every_subcommand_help_has_an_example_and_the_global_switches() {
    let dir = tempfile::tempdir().unwrap();
    let help = text(&run(dir.path(), &["--help"]).stdout);
    let cmds: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter(|l| l.starts_with("  ") && !l[2..].starts_with(' '))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    assert!(cmds.len() >= 5, "{cmds:?}");
    for c in cmds {
        let o = run(dir.path(), &[c, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{c}");
        let h = text(&o.stdout);
        assert!(h.contains("Example"), "{c} --help has no example:\n{h}");
        assert!(
            h.contains("imurig-capture "),
            "{c}: the example runs the binary"
        );
        for flag in ["--quiet", "--verbose", "--color", "--no-progress"] {
            assert!(h.contains(flag), "{c} --help lacks {flag}");
        }
    }
}

#[test]
fn an_error_names_its_file_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("broken-rig.toml"), "name = 3\n").unwrap();
    std::fs::write(dir.path().join("broken-plan.toml"), "[[poses]]\nx = 1\n").unwrap();
    std::fs::write(dir.path().join("fit.json"), "{}").unwrap();
    for (args, name) in [
        (
            vec!["plan", "six-position", "--rig", "missing-rig.toml"],
            "missing-rig.toml",
        ),
        (
            vec!["plan", "six-position", "--rig", "broken-rig.toml"],
            "broken-rig.toml",
        ),
        (vec!["plan", "broken-plan.toml"], "broken-plan.toml"),
        (vec!["plan", "missing-plan.toml"], "missing-plan.toml"),
        (
            vec!["write-cal", "fit.json", "--sim", "--dry-run"],
            "fit.json",
        ),
    ] {
        let o = run(dir.path(), &args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let e = text(&o.stderr);
        assert_eq!(e.matches(name).count(), 1, "{args:?}: {e}");
        assert!(e.starts_with("imurig-capture: error: "), "{e}");
    }
}

#[test]
fn verbose_levels_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    for v in ["-v", "-vv"] {
        let o = run(dir.path(), &[v, "plan", "six-position"]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        assert!(text(&o.stdout).contains("six-position"));
    }
}

#[test]
fn sim_devices_writes_its_rig_file_with_out() {
    let dir = tempfile::tempdir().unwrap();
    let rig = dir.path().join("pty-rig.toml");
    let mut child = bin(dir.path())
        .args(["sim-devices", "-o", "pty-rig.toml"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    let toml = loop {
        let t = std::fs::read_to_string(&rig).unwrap_or_default();
        if t.contains("/dev/") && t.ends_with('\n') {
            break t;
        }
        if t0.elapsed() > std::time::Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("no rig file written: {t:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let ok = Command::new("kill")
        .args(["-s", "TERM", &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        o.stdout.is_empty(),
        "the rig file went to the file, not stdout"
    );
    assert!(toml.contains("port"), "{toml}");
    assert!(text(&o.stderr).contains("pty-rig.toml"));
}
