//! A session written by the recorder decodes completely with the Python `mcap` reader and
//! `mcap-ros2-support` (`tests/interop/decode_recorded.py`): same topics and message counts
//! as our reader, every metadata record and both attachments. Needs the interop virtualenv
//! (`tests/interop/run.sh` creates it); without it the test says so and passes.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::SimHandle;
use imurig_schemas::SessionReader;

const PLAN: &str = r#"
name = "interop"
dwell_s = 1.5
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [{ rate_dps = 90.0, both_directions = true, dwell_s = 1.0 }]
[[poses]]
name = "X+"
up = "+x"
spins = []
"#;

#[test]
fn recorded_session_decodes_with_the_python_readers() {
    let interop = Path::new(env!("CARGO_MANIFEST_DIR")).join("interop");
    let python = interop.join(".venv/bin/python");
    if !python.exists() {
        eprintln!(
            "skipped: no {} (run tests/interop/run.sh once to create it)",
            python.display()
        );
        return;
    }
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let plan = Plan::from_toml_str(PLAN, "interop.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("interop.mcap");
    let mut opts = RecordOptions::new(&out, "interop");
    opts.progress = false;
    opts.quick_fit = false;
    opts.log_serial = true;
    let o = record(
        &rig,
        &plan,
        RigSource::Sim {
            handle: SimHandle::from_rig(&rig, 9).unwrap(),
            realtime: false,
        },
        &opts,
    )
    .unwrap();
    assert!(o.fault.is_none());
    let run = Command::new(&python)
        .arg(interop.join("decode_recorded.py"))
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "python decode failed: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let mut ours: BTreeMap<String, u64> = BTreeMap::new();
    let mut r = SessionReader::open(&out).unwrap();
    while let Some(m) = r.next_message().unwrap() {
        *ours.entry(m.topic().to_string()).or_default() += 1;
    }
    let theirs: BTreeMap<String, u64> = serde_json::from_value(got["counts"].clone()).unwrap();
    assert_eq!(theirs, ours);
    assert!(ours.keys().any(|t| t.starts_with("/serial/")));
    let meta: Vec<String> = serde_json::from_value(got["metadata"].clone()).unwrap();
    for name in [
        "imurig.session",
        "imurig.site",
        "imurig.rig",
        "imurig.truth",
        "imurig.imu.exls3-a",
        "imurig.imu.phone",
    ] {
        assert!(meta.iter().any(|m| m == name), "{name} missing: {meta:?}");
    }
    let att: Vec<String> = serde_json::from_value(got["attachments"].clone()).unwrap();
    assert_eq!(att, vec!["plan.toml", "rig.toml"]);
    assert!(got["imu_checked"].as_u64().unwrap() > 1000);
}
