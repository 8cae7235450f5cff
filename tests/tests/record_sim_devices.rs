//! The same recorder through the real serial drivers: the simulated rig served on
//! pseudo-terminals in real time (what `imurig-capture sim-devices` runs), a rig file
//! pointing at them, and a short plan (two poses and a short spin) recorded on host time.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::{PortSpec, RigConfig};
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::pty::serve_rig_on_ptys;
use imurig_schemas::{EventKind, SessionEvent, SessionReader, Source, topics};

const PLAN: &str = r#"
name = "pty-short"
dwell_s = 1.0
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [{ rate_dps = 60.0, both_directions = false, dwell_s = 1.0 }]
[[poses]]
name = "tilt"
x_deg = 10.0
y_deg = -10.0
spins = []
"#;

#[test]
fn short_plan_through_pseudo_terminals_in_real_time() {
    let sim_rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let server = serve_rig_on_ptys(&sim_rig, 3).unwrap();
    let text = server.rig_toml().unwrap().to_string();
    let mut rig = RigConfig::from_toml_str(&text, "pty-rig.toml").unwrap();
    assert!(!rig.is_simulated());
    assert!(
        rig.imus
            .iter()
            .all(|i| matches!(&i.port, PortSpec::Serial(p) if p.starts_with("/dev/")))
    );
    // Shorter waits than the example rig, so the real-time run takes seconds.
    rig.motion.settle_s = 0.3;
    rig.motion.spin_settle_s = 0.3;
    let plan = Plan::from_toml_str(PLAN, "pty-short.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pty.mcap");
    let mut opts = RecordOptions::new(&out, "pty-short");
    opts.progress = false;
    opts.quick_fit = false;
    opts.log_serial = true;
    let outcome = record(&rig, &plan, RigSource::Hardware, &opts).unwrap();
    eprintln!("{}", outcome.summary.render());
    server.stop();
    assert!(outcome.fault.is_none(), "{:?}", outcome.fault);
    assert_eq!(outcome.summary.steps_run, outcome.summary.steps_planned);

    let mut r = SessionReader::open(&out).unwrap();
    assert!(r.truncated().is_none());
    assert_eq!(r.session().unwrap().source, Source::Rig);
    let mut per_topic: BTreeMap<String, u64> = BTreeMap::new();
    let mut kinds = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        *per_topic.entry(m.topic().to_string()).or_default() += 1;
        if m.topic() == topics::SESSION_EVENTS {
            kinds.push(m.decode::<SessionEvent>().unwrap().kind);
        }
    }
    eprintln!("{per_topic:?}");
    let secs = outcome.summary.session_s;
    assert!(secs > 3.0 && secs < 60.0, "{secs}");
    // Every IMU streamed at about its rate through the serial drivers.
    for spec in &rig.imu_specs {
        let n = per_topic.get(&topics::imu(&spec.id)).copied().unwrap_or(0) as f64;
        assert!(
            n > 0.5 * spec.sample_rate_hz * secs,
            "{}: {n} samples in {secs:.1} s",
            spec.id
        );
    }
    assert!(per_topic[topics::RIG_JOINTS] as f64 > 5.0 * secs);
    assert!(per_topic[&topics::inclinometer("fork")] as f64 > 5.0 * secs);
    assert!(per_topic.keys().any(|t| t.starts_with("/serial/")));
    for k in [
        EventKind::SessionBegin,
        EventKind::PoseReached,
        EventKind::StaticBegin,
        EventKind::StaticEnd,
        EventKind::SpinBegin,
        EventKind::SpinEnd,
        EventKind::SessionEnd,
    ] {
        assert!(kinds.contains(&k), "{k:?} missing: {kinds:?}");
    }
    assert!(!kinds.contains(&EventKind::Fault));
}
