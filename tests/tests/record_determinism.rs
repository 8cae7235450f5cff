//! The same seed writes the same session: two fast-mode recordings of a plan on the
//! simulator with the same seed (and start time) are byte-identical; another seed differs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::SimHandle;

const PLAN: &str = r#"
name = "det"
dwell_s = 1.5
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [{ rate_dps = 120.0, both_directions = true, dwell_s = 1.0 }]
[[poses]]
name = "tilt"
x_deg = 30.0
y_deg = -30.0
spins = []
"#;

fn session(dir: &Path, name: &str, seed: u64) -> Vec<u8> {
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let plan = Plan::from_toml_str(PLAN, "det.toml").unwrap();
    let out = dir.join(name);
    let mut opts = RecordOptions::new(&out, "det");
    opts.progress = false;
    opts.quick_fit = false;
    opts.log_serial = true;
    opts.start_unix_s = Some(1_800_000_000);
    let o = record(
        &rig,
        &plan,
        RigSource::Sim {
            handle: SimHandle::from_rig(&rig, seed).unwrap(),
            realtime: false,
        },
        &opts,
    )
    .unwrap();
    assert!(o.fault.is_none());
    std::fs::read(out).unwrap()
}

#[test]
fn same_seed_same_file() {
    let dir = tempfile::tempdir().unwrap();
    let a = session(dir.path(), "a.mcap", 17);
    let b = session(dir.path(), "b.mcap", 17);
    let c = session(dir.path(), "c.mcap", 18);
    assert!(a.len() > 100_000);
    assert!(a == b, "same seed, different bytes");
    assert!(a != c, "different seeds, same bytes");
}
