//! The `imurig-capture` binary: commands, output and exit codes (0 ok, 1 failure, 2 bad
//! usage or input, 3 completed with data lost).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_imurig-capture");

const SHORT_PLAN: &str = include_str!("data/cli_short_plan.toml");

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn sim_rig_with(dir: &Path, extra: &str) -> String {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml"),
    )
    .unwrap();
    let p = dir.join("rig.toml");
    std::fs::write(&p, format!("{base}\n{extra}\n")).unwrap();
    p.display().to_string()
}

/// `record --sim` of `plan` to `out` on the rig of [`sim_rig_with`]`(dir, extra)`.
fn record_sim_rig_with(dir: &Path, extra: &str, plan: &Path, out: &Path) -> Output {
    let rig = sim_rig_with(dir, extra);
    run(&[
        "record",
        "--sim",
        "--rig",
        &rig,
        "--plan",
        plan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn plan_prints_steps_and_duration() {
    let o = run(&["plan", "eleven-position"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("36 steps, estimated duration"), "{out}");
    assert!(out.contains("tilt-xyz"));
}

#[test]
fn bad_usage_and_bad_input_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.mcap");
    let out = out.to_str().unwrap();
    // No rig and no --sim.
    let o = run(&["record", "--plan", "six-position", "--out", out]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("--rig"));
    // Unknown plan file.
    let o = run(&[
        "record",
        "--sim",
        "--plan",
        "/no/such/plan.toml",
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    // A pose outside the limits: refused before anything moves or any file is written.
    let plan = dir.path().join("bad.toml");
    std::fs::write(
        &plan,
        "name = \"bad\"\n[[poses]]\nname = \"far\"\nx_deg = 120.0\ny_deg = 0.0\n",
    )
    .unwrap();
    let o = run(&[
        "record",
        "--sim",
        "--plan",
        plan.to_str().unwrap(),
        "--out",
        out,
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("outside the limits"));
    assert!(!Path::new(out).exists());
    // Unknown flag: clap's usage error.
    let o = run(&["record", "--frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn record_sim_writes_a_session_and_prints_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("short.toml");
    std::fs::write(&plan, SHORT_PLAN).unwrap();
    let out = dir.path().join("sub/s.mcap");
    let o = run(&[
        "record",
        "--sim",
        "--seed",
        "4",
        "--plan",
        plan.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    for want in [
        "exls3-a",
        "wavetrack1",
        "phone",
        "tilt",
        "base inclinometer",
    ] {
        assert!(s.contains(want), "{want} missing from\n{s}");
    }
    assert!(out.exists());
}

#[test]
fn a_fault_exits_1_and_lost_data_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("short.toml");
    std::fs::write(&plan, SHORT_PLAN).unwrap();
    let out = dir.path().join("s.mcap");
    let o = record_sim_rig_with(
        dir.path(),
        "[sim.faults]\nstalls = [{ axis = \"x\", at_s = 1.0 }]",
        &plan,
        &out,
    );
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("recording stopped") && err.contains("readable"),
        "{err}"
    );
    assert!(text(&o.stdout).contains("FAULT:"));

    let o = record_sim_rig_with(
        dir.path(),
        "[sim.faults]\nstream_stops = [{ imu = \"exls3-b\", at_s = 4.0 }]",
        &plan,
        &out,
    );
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("data was lost") && err.contains("exls3-b"),
        "{err}"
    );
}

#[test]
fn help_teaches_with_examples() {
    let o = run(&["record", "--help"]);
    assert_eq!(o.status.code(), Some(0));
    let h = text(&o.stdout);
    assert!(h.contains("record --sim --plan eleven-position"), "{h}");
    assert!(h.contains("--log-serial"));
}

#[test]
fn ctrl_c_stops_the_rig_and_closes_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("short.toml");
    std::fs::write(&plan, SHORT_PLAN).unwrap();
    let out = dir.path().join("s.mcap");
    let child = Command::new(BIN)
        .args([
            "record",
            "--sim",
            "--realtime",
            "--no-fit",
            "--plan",
            plan.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(4));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("interrupted by the operator"), "{err}");
    // The file is complete and ends with FAULT and SESSION_END.
    let mut r = imurig_schemas::SessionReader::open(&out).unwrap();
    assert!(r.truncated().is_none());
    let mut kinds = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == imurig_schemas::topics::SESSION_EVENTS {
            kinds.push(m.decode::<imurig_schemas::SessionEvent>().unwrap().kind);
        }
    }
    let n = kinds.len();
    assert!(n >= 3, "{kinds:?}");
    assert_eq!(kinds[n - 2], imurig_schemas::EventKind::Fault);
    assert_eq!(kinds[n - 1], imurig_schemas::EventKind::SessionEnd);
}
