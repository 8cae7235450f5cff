//! Safety: a fault in the middle of a plan (a stalled motor, a device that disconnects)
//! ends the run with an error, every drive stopped and disabled (checked on the simulator's
//! drive state), a FAULT event with the reason, and a complete, readable file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RecordOutcome, RigSource, record};
use imurig_capture::sim::SimHandle;
use imurig_schemas::{EventKind, SessionEvent, SessionReader, topics};

const PLAN: &str = r#"
name = "fault-test"
dwell_s = 3.0
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [{ rate_dps = 150.0, both_directions = false, dwell_s = 6.0 }]
[[poses]]
name = "tilt"
x_deg = 30.0
y_deg = -20.0
spins = []
"#;

fn run(faults: &str) -> (RecordOutcome, SimHandle, Vec<SessionEvent>) {
    run_plan(faults, PLAN)
}

fn run_plan(faults: &str, plan: &str) -> (RecordOutcome, SimHandle, Vec<SessionEvent>) {
    let text = format!("{SIM_RIG_TOML}\n[sim.faults]\n{faults}\n");
    let rig = RigConfig::from_toml_str(&text, "sim-faults.toml").unwrap();
    let plan = Plan::from_toml_str(plan, "fault-test.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 5).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fault.mcap");
    let mut opts = RecordOptions::new(&out, "fault-test");
    opts.progress = false;
    opts.quick_fit = false;
    let outcome = record(
        &rig,
        &plan,
        RigSource::Sim {
            handle: sim.clone(),
            realtime: false,
        },
        &opts,
    )
    .unwrap();
    // The file is complete (summary and footer), not merely truncated-readable.
    let mut r = SessionReader::open(&out).unwrap();
    assert!(r.truncated().is_none(), "{:?}", r.truncated());
    let mut events = Vec::new();
    let mut imu = 0;
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == topics::SESSION_EVENTS {
            events.push(m.decode::<SessionEvent>().unwrap());
        } else if m.topic().starts_with("/imu/") {
            imu += 1;
        }
    }
    assert!(imu > 100, "samples before the fault are in the file");
    if outcome.fault.is_some() {
        assert!(
            r.z_rate().unwrap().is_none(),
            "no Z ratio from an aborted step"
        );
    }
    (outcome, sim, events)
}

fn assert_safe(sim: &SimHandle) {
    let rig = sim.lock().unwrap();
    for axis in ["x", "y", "z"] {
        let d = rig.drive(axis).unwrap();
        assert!(!d.motor.enabled, "drive {axis} still enabled");
    }
    let z = rig.drive("z").unwrap();
    assert!(
        z.motor.out_vel.abs() < 1.0,
        "z still turning: {}",
        z.motor.out_vel
    );
}

fn fault_message(events: &[SessionEvent]) -> String {
    let faults: Vec<&SessionEvent> = events
        .iter()
        .filter(|e| e.kind == EventKind::Fault)
        .collect();
    assert_eq!(faults.len(), 1, "{events:?}");
    assert_eq!(events.last().unwrap().kind, EventKind::SessionEnd);
    assert!(events.last().unwrap().message.starts_with("aborted"));
    faults[0].message.clone()
}

#[test]
fn stalled_x_during_a_move_stops_the_rig_and_keeps_the_file() {
    // X stalls from 9 s on: during the static window at Z+, before the move to `tilt`.
    let (out, sim, events) = run(r#"stalls = [{ axis = "x", at_s = 9.0 }]"#);
    let fault = out.fault.clone().expect("a fault");
    assert!(fault.contains("move to x 30.000"), "{fault}");
    assert_eq!(fault_message(&events), fault);
    assert!(out.summary.steps_run < out.summary.steps_planned);
    assert_safe(&sim);
}

#[test]
fn stalled_z_during_a_spin_is_a_fault() {
    // Z stalls in the middle of the 6 s spin at Z+.
    let (out, sim, events) = run(r#"stalls = [{ axis = "z", at_s = 12.0 }]"#);
    let fault = out.fault.clone().expect("a fault");
    assert!(
        fault.contains("axis z") && fault.contains("stalled"),
        "{fault}"
    );
    assert!(fault_message(&events).contains("150"));
    assert!(events.iter().any(|e| e.kind == EventKind::SpinBegin));
    assert!(!events.iter().any(|e| e.kind == EventKind::SpinEnd));
    assert_safe(&sim);
}

#[test]
fn stalled_z_during_the_z_ratio_step_is_a_fault_with_the_rig_at_rest() {
    // A short `[z_rate]` step: X moves until about 25 s, then Z turns; Z stalls from 30 s.
    let plan = format!("{PLAN}\n[z_rate]\nx_moves = 2\nz_moves = 2\n");
    let (out, sim, events) = run_plan(r#"stalls = [{ axis = "z", at_s = 30.0 }]"#, &plan);
    let fault = out.fault.clone().expect("a fault");
    assert!(fault.contains("z turning"), "{fault}");
    assert_eq!(fault_message(&events), fault);
    assert_eq!(out.summary.steps_run, 1, "home only");
    assert!(!events.iter().any(|e| e.kind == EventKind::StaticBegin));
    assert_safe(&sim);
}

#[test]
fn disconnected_imu_is_a_fault() {
    // The exls3-b line closes (end of file) during the static window.
    let (out, sim, events) = run(r#"disconnects = [{ line = "exls3-b", at_s = 6.0, eof = true }]"#);
    let fault = out.fault.clone().expect("a fault");
    assert!(fault.contains("exls3-b"), "{fault}");
    assert!(fault_message(&events).contains("exls3-b"));
    assert_safe(&sim);
}

#[test]
fn a_drive_line_that_stops_answering_is_a_fault_and_the_others_are_disabled() {
    // The Z line goes silent during the static window at Z+ (Z is not spinning then).
    let (out, sim, events) = run(r#"disconnects = [{ line = "z", at_s = 6.0 }]"#);
    let fault = out.fault.clone().expect("a fault");
    assert!(fault.contains("drive_z"), "{fault}");
    assert!(fault_message(&events).contains("drive_z"));
    // X and Y are reachable: stopped and disabled. Z cannot be told anything any more; the
    // summary says the safe stop could not reach it.
    let rig = sim.lock().unwrap();
    for axis in ["x", "y"] {
        assert!(
            !rig.drive(axis).unwrap().motor.enabled,
            "drive {axis} still enabled"
        );
    }
    assert!(rig.drive("z").unwrap().motor.out_vel.abs() < 1.0);
    assert!(
        out.summary
            .warnings
            .iter()
            .any(|w| w.contains("safe stop met errors") && w.contains("drive_z")),
        "{:?}",
        out.summary.warnings
    );
}
