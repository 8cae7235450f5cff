//! The plan's temperature schedule on the simulated chamber: each set point is commanded,
//! the recorder waits until every IMU that reports a temperature has settled, then records
//! the poses; a chamber that cannot settle in time ends the run with a fault and the drives
//! at rest; a hardware rig without `[chamber]` is refused before anything opens.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::{Plan, Step, expand};
use imurig_capture::record::{RecordOptions, RecordOutcome, RigSource, record};
use imurig_capture::sim::SimHandle;
use imurig_schemas::topics::{self, TopicKind};
use imurig_schemas::{EventKind, SessionEvent, SessionReader, Temperature};

/// Air ramps at 10 deg C/min, the IMUs lag it by 20 s.
const CHAMBER: &str = "
[sim.temperature]
ambient_c = 20.0
chamber_ramp_c_per_min = 10.0
chamber_lag_s = 20.0
";

fn plan(set_points: &str, timeout_s: f64) -> Plan {
    let text = format!(
        r#"
name = "chamber"
dwell_s = 5.0
[temperature]
set_points_c = {set_points}
band_c = 0.2
stable_s = 30.0
timeout_s = {timeout_s}
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
"#
    );
    Plan::from_toml_str(&text, "chamber.toml").unwrap()
}

fn run(plan: &Plan, out: &std::path::Path) -> RecordOutcome {
    let rig = RigConfig::from_toml_str(&format!("{SIM_RIG_TOML}\n{CHAMBER}"), "sim.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 4).unwrap();
    let mut opts = RecordOptions::new(out, "chamber");
    opts.progress = false;
    opts.quick_fit = false;
    record(
        &rig,
        plan,
        RigSource::Sim {
            handle: sim,
            realtime: false,
        },
        &opts,
    )
    .unwrap()
}

#[test]
fn each_set_point_settles_before_the_poses_are_recorded() {
    let p = plan("[30.0, 15.0]", 3600.0);
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let steps = expand(&p, &rig).unwrap();
    let chambers: Vec<f64> = steps
        .iter()
        .filter_map(|s| match s {
            Step::Chamber { set_c, .. } => Some(*set_c),
            _ => None,
        })
        .collect();
    assert_eq!(chambers, [30.0, 15.0]);
    assert_eq!(
        steps
            .iter()
            .filter(|s| matches!(s, Step::Static { .. }))
            .count(),
        2,
        "the poses once per set point"
    );

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("chamber.mcap");
    let o = run(&p, &out);
    assert!(o.fault.is_none(), "{:?}", o.fault);
    assert!(o.unconfirmed().is_empty(), "{:?}", o.drives);

    let mut r = SessionReader::open(&out).unwrap();
    let mut notes: Vec<(u64, String)> = Vec::new();
    let mut statics: Vec<(u64, u64)> = Vec::new();
    let mut temps: BTreeMap<String, Vec<(u64, f64)>> = BTreeMap::new();
    while let Some(m) = r.next_message().unwrap() {
        let t = m.log_time_ns;
        match topics::parse(m.topic()) {
            Some(TopicKind::SessionEvents) => {
                let e = m.decode::<SessionEvent>().unwrap();
                match e.kind {
                    EventKind::Note if e.message.starts_with("chamber:") => {
                        notes.push((t, e.message));
                    }
                    EventKind::StaticBegin => statics.push((t, 0)),
                    EventKind::StaticEnd => statics.last_mut().unwrap().1 = t,
                    _ => {}
                }
            }
            Some(TopicKind::ImuTemperature(id)) => {
                let v = m.decode::<Temperature>().unwrap();
                temps
                    .entry(id.to_string())
                    .or_default()
                    .push((t, v.temperature));
            }
            _ => {}
        }
    }
    assert_eq!(notes.len(), 4, "{notes:?}");
    assert!(notes[0].1.contains("set point 30"), "{notes:?}");
    assert!(notes[1].1.contains("settled at set point 30"), "{notes:?}");
    // the air needs 60 s for 20 -> 30 deg C at 10 deg C/min, and the readings must then
    // hold for 30 s: no settling before that
    let waited_s = (notes[1].0 - notes[0].0) as f64 * 1e-9;
    eprintln!("{notes:?}");
    assert!(waited_s > 60.0 + 30.0, "settled after only {waited_s} s");
    assert!(waited_s < 600.0, "{waited_s} s");
    // the phone reports no temperature and is not waited for; the three others are
    assert_eq!(temps.len(), 3, "{:?}", temps.keys());
    assert!(!notes[1].1.contains("phone"), "{}", notes[1].1);
    for (k, (set, (b, e))) in [30.0, 15.0].iter().zip(&statics).enumerate() {
        assert!(
            *b > notes[2 * k + 1].0,
            "static window {k} starts after the settling"
        );
        for (id, series) in &temps {
            let inside: Vec<f64> = series
                .iter()
                .filter(|(t, _)| t >= b && t <= e)
                .map(|&(_, c)| c)
                .collect();
            assert!(!inside.is_empty(), "{id}");
            let (lo, hi) = inside
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &c| {
                    (l.min(c), h.max(c))
                });
            assert!(hi - lo <= 0.2, "{id} at {set}: spans {lo}..{hi}");
            // self-heating stays within the plan's 5 deg C of the set point
            assert!((lo - set).abs() < 5.0, "{id} at {set}: {lo}");
        }
    }
}

#[test]
fn a_chamber_that_cannot_settle_in_time_is_a_fault_with_the_drives_at_rest() {
    // 20 -> 50 deg C takes the air 3 min: a 100 s allowance cannot do it
    let p = plan("[50.0]", 100.0);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("timeout.mcap");
    let o = run(&p, &out);
    let fault = o.fault.clone().expect("a fault");
    assert!(
        fault.contains("chamber") && fault.contains("did not settle within 100 s"),
        "{fault}"
    );
    assert!(o.unconfirmed().is_empty(), "{:?}", o.drives);
    assert_eq!(
        o.summary.steps_run, 1,
        "stopped at the chamber step (after home)"
    );
}

#[test]
fn a_hardware_rig_without_a_chamber_section_is_refused_before_anything_opens() {
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut opts = RecordOptions::new(dir.path().join("x.mcap"), "chamber");
    opts.progress = false;
    let err =
        record(&rig, &plan("[30.0]", 3600.0), RigSource::Hardware, &opts).expect_err("refused");
    assert!(err.to_string().contains("[chamber]"), "{err}");
    assert!(!dir.path().join("x.mcap").exists());
}
