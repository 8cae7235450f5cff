//! Bounded spins (the dead-man of Z): Z spins as a positioning move at the spin rate to a
//! target `motion.spin_horizon_s` ahead, moved on by the recorder while it lives.
//!
//! - The steady rate is the commanded rate (from `/rig/joints` of a recorded session), the
//!   target really is moved on (`LA`/`M` on the Z line during the spin), and the stall check
//!   still fires (a stalled Z in `record_faults`).
//! - On the simulated drive, through the real driver: re-targeting keeps the speed, and a
//!   drive nobody talks to any more reaches its last target and comes to rest by itself,
//!   within the horizon (plus the deceleration) of the last extension.
//! - A Z line that dies mid-spin: the recorder cannot confirm Z; `record` exits with code 4
//!   and names the drive and what to do, and the simulated Z still stops by itself.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use std::process::Command;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::rig_io::RigDrivers;
use imurig_capture::sim::SimHandle;
use imurig_schemas::{
    Direction, EventKind, JointState, SerialTraffic, SessionEvent, SessionReader, topics,
};

const PLAN: &str = r#"
name = "spin-rate"
dwell_s = 1.0
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [
  { rate_dps = 100.0, both_directions = false, dwell_s = 5.0 },
  { rate_dps = 200.0, both_directions = true, dwell_s = 5.0 },
]
"#;

fn sim_rig(extra: &str) -> RigConfig {
    RigConfig::from_toml_str(&format!("{SIM_RIG_TOML}\n{extra}"), "sim.toml").unwrap()
}

#[test]
fn steady_spin_rate_is_the_commanded_rate_and_the_target_moves_on() {
    let rig = sim_rig("");
    let plan = Plan::from_toml_str(PLAN, "spin-rate.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 3).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("spin.mcap");
    let mut opts = RecordOptions::new(&out, "spin-rate");
    opts.progress = false;
    opts.quick_fit = false;
    opts.log_serial = true;
    let o = record(
        &rig,
        &plan,
        RigSource::Sim {
            handle: sim,
            realtime: false,
        },
        &opts,
    )
    .unwrap();
    assert!(o.fault.is_none(), "{:?}", o.fault);
    assert!(o.unconfirmed().is_empty(), "{:?}", o.drives);

    let mut r = SessionReader::open(&out).unwrap();
    let mut windows: Vec<(u64, f64)> = Vec::new(); // (spin begin ns, commanded deg/s)
    let mut spans: Vec<(u64, u64, f64)> = Vec::new();
    let mut joints: Vec<(u64, f64, f64)> = Vec::new(); // (t, z deg, z deg/s)
    let mut z_moves: Vec<u64> = Vec::new(); // times of `M` sent on the Z line
    while let Some(m) = r.next_message().unwrap() {
        let t = m.log_time_ns;
        match m.topic() {
            topics::SESSION_EVENTS => {
                let e = m.decode::<SessionEvent>().unwrap();
                match e.kind {
                    EventKind::SpinBegin => windows.push((t, e.spin_rate_radps.to_degrees())),
                    EventKind::SpinEnd => {
                        let (b, cmd) = windows.pop().unwrap();
                        spans.push((b, t, cmd));
                    }
                    _ => {}
                }
            }
            topics::RIG_JOINTS => {
                let j = m.decode::<JointState>().unwrap();
                let i = j.name.iter().position(|n| n == "z").unwrap();
                joints.push((t, j.position[i].to_degrees(), j.velocity[i].to_degrees()));
            }
            tp if tp == topics::serial("drive_z") => {
                let s = m.decode::<SerialTraffic>().unwrap();
                if s.direction == Direction::Tx && s.data.ends_with(b"M\r") {
                    z_moves.push(t);
                }
            }
            _ => {}
        }
    }
    assert_eq!(spans.len(), 3, "three spins");
    for &(b, e, cmd) in &spans {
        let w: Vec<&(u64, f64, f64)> = joints.iter().filter(|j| j.0 >= b && j.0 <= e).collect();
        assert!(w.len() > 100, "{} polls", w.len());
        let (first, last) = (w[0], w[w.len() - 1]);
        let mean = (last.1 - first.1) / ((last.0 - first.0) as f64 * 1e-9);
        let worst = w.iter().map(|j| (j.2 - cmd).abs()).fold(0.0, f64::max);
        eprintln!(
            "spin {cmd:+.3} deg/s from {:.1} s: mean encoder rate {mean:+.4} deg/s over {:.1} s, worst poll {worst:.3} deg/s off",
            b as f64 * 1e-9,
            (last.0 - first.0) as f64 * 1e-9
        );
        // Commanded: 100 deg/s -> 233 rpm -> 99.857 deg/s; the drive cruises at exactly that.
        assert!((mean - cmd).abs() < 1e-3 * cmd.abs(), "{mean} vs {cmd}");
        // Every poll within 1 %: no dips at the extensions.
        assert!(worst < 0.01 * cmd.abs(), "{worst}");
        // The target was moved on about once a second during the spin.
        let n = z_moves.iter().filter(|&&t| t >= b && t <= e).count();
        let secs = (e - b) as f64 * 1e-9;
        assert!(
            n as f64 >= secs - 1.0,
            "{n} target moves in {secs:.1} s of spin"
        );
    }
}

fn sim_drivers(rig: &RigConfig) -> (SimHandle, RigDrivers) {
    let sim = SimHandle::from_rig(rig, 8).unwrap();
    let d = RigDrivers::open_sim(rig, &sim, None).unwrap();
    d.init_axes().unwrap();
    (sim, d)
}

fn z_rpm(sim: &SimHandle) -> f64 {
    sim.lock().unwrap().drive("z").unwrap().motor.rpm()
}

fn advance(sim: &SimHandle, s: f64) {
    let now = sim.now_ns().unwrap();
    sim.advance_to(now + (s * 1e9) as u64).unwrap();
}

#[test]
fn a_bounded_spin_keeps_its_speed_when_moved_on_and_stops_by_itself_at_the_horizon() {
    let rig = sim_rig("");
    let (sim, d) = sim_drivers(&rig);
    let h = 8.0;
    let cmd =
        d.z.start_bounded_spin(200.0, d.z.position_deg().unwrap(), h)
            .unwrap();
    assert!((cmd - 200.0).abs() < 0.2, "{cmd}");
    advance(&sim, 1.0);
    let cruise = z_rpm(&sim);
    assert_eq!(cruise, d.z.rpm_for(200.0) as f64, "cruising at SP");
    // Move the target on a few times: the speed never changes.
    for _ in 0..3 {
        d.z.extend_spin(cmd, d.z.position_deg().unwrap(), h)
            .unwrap();
        for _ in 0..10 {
            advance(&sim, 0.1);
            assert_eq!(z_rpm(&sim), cruise);
        }
    }
    // The last extension; then nobody talks to the drive any more.
    d.z.extend_spin(cmd, d.z.position_deg().unwrap(), h)
        .unwrap();
    let last = sim.now_ns().unwrap();
    let mut rest_at = None;
    for _ in 0..100 {
        advance(&sim, 0.1);
        if z_rpm(&sim) == 0.0 {
            rest_at = Some((sim.now_ns().unwrap() - last) as f64 * 1e-9);
            break;
        }
    }
    let rest_at = rest_at.expect("z at rest within 10 s");
    eprintln!("bounded spin: at rest {rest_at:.2} s after the last extension (horizon {h} s)");
    // Decelerating from 467 rpm at DEC 100 rev/s^2 takes 0.08 s beyond the horizon.
    assert!(rest_at > h - 0.2 && rest_at < h + 0.3, "{rest_at}");
    // It stays at rest, still enabled: the drive reached its target.
    advance(&sim, 2.0);
    assert_eq!(z_rpm(&sim), 0.0);
    assert!(d.z.status().unwrap().enabled());
    assert!(d.safe_stop(std::time::Duration::from_secs(5)).is_empty());
}

/// The event kinds of a complete session, and the lines of its `SESSION_END` message.
fn kinds_and_notes(path: &std::path::Path) -> (Vec<EventKind>, Vec<String>) {
    let mut r = SessionReader::open(path).unwrap();
    assert!(r.truncated().is_none());
    let mut kinds = Vec::new();
    let mut notes = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == topics::SESSION_EVENTS {
            let e = m.decode::<SessionEvent>().unwrap();
            if e.kind == EventKind::SessionEnd {
                notes.extend(e.message.lines().map(str::to_string));
            }
            kinds.push(e.kind);
        }
    }
    (kinds, notes)
}

#[test]
fn a_z_line_that_dies_mid_spin_exits_4_naming_the_drive_and_z_stops_by_itself() {
    // Z line silent from 12 s on: during the 100 deg/s spin of PLAN (10.1 to 15.1 s).
    let faults = "[sim.faults]\ndisconnects = [{ line = \"z\", at_s = 12.0 }]\n";
    // A short reply timeout on the Z line, so that the recorder gives up on it quickly.
    let base = SIM_RIG_TOML.replace(
        "[lines.drive_z]\nport = \"sim\"\n",
        "[lines.drive_z]\nport = \"sim\"\ntimeout_ms = 100\nretries = 0\n",
    );
    assert_ne!(base, SIM_RIG_TOML);
    let rig_text = format!("{base}\n{faults}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("rig.toml"), &rig_text).unwrap();
    std::fs::write(dir.path().join("plan.toml"), PLAN).unwrap();
    let out = dir.path().join("s.mcap");
    let o = Command::new(env!("CARGO_BIN_EXE_imurig-capture"))
        .args(["record", "--sim", "--no-fit", "--seed", "5"])
        .arg("--rig")
        .arg(dir.path().join("rig.toml"))
        .arg("--plan")
        .arg(dir.path().join("plan.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(err.contains("THE RIG MAY STILL BE MOVING"), "{err}");
    assert!(
        err.contains("axis z (drive_z node 3): NOT confirmed"),
        "{err}"
    );
    assert!(
        err.contains("switch off the drive power of axis z"),
        "{err}"
    );
    assert!(
        !err.contains("switch off the drive power of axis x"),
        "{err}"
    );
    let (kinds, notes) = kinds_and_notes(&out);
    assert!(
        kinds.contains(&EventKind::SpinBegin) && kinds.contains(&EventKind::Fault),
        "{kinds:?} {notes:?}"
    );
    assert_eq!(kinds.last(), Some(&EventKind::SessionEnd));
    assert!(
        notes
            .iter()
            .any(|n| n.starts_with("safe stop: axis z") && n.contains("NOT confirmed")),
        "{notes:?}"
    );

    // The same on the library side, where the simulator outlives the recording: Z was
    // never told to stop, and comes to rest by itself within the horizon.
    let rig = RigConfig::from_toml_str(&rig_text, "faults.toml").unwrap();
    let plan = Plan::from_toml_str(PLAN, "spin-rate.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 5).unwrap();
    let mut opts = RecordOptions::new(dir.path().join("lib.mcap"), "spin-rate");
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
    let un: Vec<&str> = outcome
        .unconfirmed()
        .iter()
        .map(|d| d.axis.as_str())
        .collect();
    assert_eq!(un, ["z"], "{:?}", outcome.drives);
    assert!(sim.lock().unwrap().drive("z").unwrap().motor.enabled);
    let back = sim.now_ns().unwrap() as f64 * 1e-9;
    let rpm = z_rpm(&sim);
    eprintln!("recording returned at {back:.2} s, z at {rpm} rpm");
    assert!(
        rpm > 200.0,
        "z still spinning when the recorder gave up: {rpm}"
    );
    let died = 12e9 as u64;
    let mut rest_at = None;
    while sim.now_ns().unwrap() < died + 12_000_000_000 {
        if z_rpm(&sim) == 0.0 {
            rest_at = Some((sim.now_ns().unwrap() - died) as f64 * 1e-9);
            break;
        }
        advance(&sim, 0.05);
    }
    let rest_at = rest_at.expect("z comes to rest");
    eprintln!("z line dead at 12 s: z at rest {rest_at:.2} s later");
    // Still turning well after the line died (the spin was on), at rest within the horizon.
    assert!(rest_at > 6.5 && rest_at <= 8.0 + 0.3, "{rest_at}");
}
