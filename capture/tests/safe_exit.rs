//! Safe to leave running: a real `imurig-capture record` child process is stopped by
//! SIGTERM, SIGHUP, SIGINT or SIGQUIT at seeded random moments, or killed outright
//! (`kill -9`) during a spin, and the drives are checked by their own answers:
//!
//! - signals, in-process simulator (`record --sim --realtime`): exit code 1, the file
//!   complete with `FAULT` and `SESSION_END`, and every drive's read-back (`GV` = 0, `GST`
//!   disabled, logged by the recorder in the `SESSION_END` message) at rest and disabled;
//! - signals, simulated devices on pseudo-terminals served by this test process (what
//!   `sim-devices` runs): the same, and after the recorder has exited this test opens the
//!   drive lines itself and asks every drive `GV` and `GST`;
//! - the same against a separate `imurig-capture sim-devices` process, which itself ends
//!   cleanly on SIGTERM afterwards;
//! - a second signal skips the wait for rest but the stops and `DI` still reach every drive;
//! - `kill -9` during a spin, on pseudo-terminals: Z (default spin horizon, 8 s) reads 0 rpm
//!   over its line within 10 s of the kill, 20 runs out of 20.
//!
//! Runs are concurrent ([`MAX_RUNS`] recorders at a time over all tests) to keep the wall
//! time short.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::BufRead as _;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::{PortSpec, RigConfig};
use imurig_capture::sim::pty::{PtyServer, serve_rig_on_ptys};
use imurig_schemas::{EventKind, SessionEvent, SessionReader, topics};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const BIN: &str = env!("CARGO_BIN_EXE_imurig-capture");

/// At most this many recorder runs at once over all the tests of this file: more starve
/// the real-time simulators on a two-core machine (their drives then really turn unevenly,
/// and the recorder's stall check rightly stops the run).
const MAX_RUNS: usize = 4;

static RUNS: (Mutex<usize>, Condvar) = (Mutex::new(0), Condvar::new());

/// A slot for one run; released on drop.
struct Slot;

fn slot() -> Slot {
    let (m, cv) = &RUNS;
    let mut n = m.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    while *n >= MAX_RUNS {
        n = cv
            .wait(n)
            .unwrap_or_else(std::sync::PoisonError::into_inner);
    }
    *n += 1;
    Slot
}

impl Drop for Slot {
    fn drop(&mut self) {
        let (m, cv) = &RUNS;
        *m.lock().unwrap_or_else(std::sync::PoisonError::into_inner) -= 1;
        cv.notify_one();
    }
}

/// Home, a static window, a 200 deg/s spin, a tilt, home: about 14 s of rig time.
const PLAN: &str = r#"
name = "safe-exit"
dwell_s = 1.0
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [{ rate_dps = 200.0, both_directions = false, dwell_s = 6.0 }]
[[poses]]
name = "tilt"
x_deg = 20.0
y_deg = -10.0
spins = []
"#;

/// The simulated rig with one IMU, short settle times and a 2 ms physics step (the spin
/// horizon is the default).
fn light_rig_toml() -> String {
    let mut t: toml::Table = toml::from_str(SIM_RIG_TOML).unwrap();
    let first = t["imus"].as_array().unwrap()[0].clone();
    t.insert("imus".into(), toml::Value::Array(vec![first]));
    let m = t["motion"].as_table_mut().unwrap();
    m.insert("settle_s".into(), toml::Value::Float(0.3));
    m.insert("spin_settle_s".into(), toml::Value::Float(0.3));
    // A coarser physics step: several real-time simulators share two cores.
    let mut sim = toml::Table::new();
    sim.insert("physics_step_us".into(), toml::Value::Integer(2000));
    t.insert("sim".into(), toml::Value::Table(sim));
    toml::to_string(&t).unwrap()
}

fn light_rig() -> RigConfig {
    let rig = RigConfig::from_toml_str(&light_rig_toml(), "light.toml").unwrap();
    assert!(
        (rig.motion.spin_horizon_s - 8.0).abs() < 1e-12,
        "default horizon"
    );
    rig
}

struct Dir {
    _tmp: tempfile::TempDir,
    path: PathBuf,
}

fn dir_with(files: &[(&str, &str)]) -> Dir {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().to_path_buf();
    for (name, text) in files {
        std::fs::write(path.join(name), text).unwrap();
    }
    Dir { _tmp: tmp, path }
}

/// `record` on the in-process simulator in real time.
fn spawn_sim(dir: &Path) -> Child {
    Command::new(BIN)
        .args(["record", "--sim", "--realtime", "--no-fit", "--seed", "4"])
        .arg("--rig")
        .arg(dir.join("rig.toml"))
        .arg("--plan")
        .arg(dir.join("plan.toml"))
        .arg("--out")
        .arg(dir.join("s.mcap"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// `record` on real ports (the pseudo-terminals of a [`PtyServer`]).
fn spawn_pty(dir: &Path) -> Child {
    Command::new(BIN)
        .args(["record", "--no-fit"])
        .arg("--rig")
        .arg(dir.join("rig.toml"))
        .arg("--plan")
        .arg(dir.join("plan.toml"))
        .arg("--out")
        .arg(dir.join("s.mcap"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn send(child: &Child, signal: &str) {
    let ok = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill -s {signal}");
}

fn stderr_of(child: &mut Child) -> String {
    let mut s = String::new();
    child.stderr.take().unwrap().read_to_string(&mut s).unwrap();
    s
}

/// The recorder must still be running when the signal is sent (else say why not).
fn ensure_running(child: &mut Child, run: usize) {
    if let Some(st) = child.try_wait().unwrap() {
        panic!(
            "run {run}: ended ({st}) before the signal:\n{}",
            stderr_of(child)
        );
    }
}

/// The session's events; the file must be complete (summary and footer).
fn events(path: &Path) -> Vec<SessionEvent> {
    let mut r = SessionReader::open(path).unwrap();
    assert!(r.truncated().is_none(), "{:?}", r.truncated());
    let mut ev = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == topics::SESSION_EVENTS {
            ev.push(m.decode::<SessionEvent>().unwrap());
        }
    }
    ev
}

/// `FAULT` naming the signal, `SESSION_END` last with the recorder's read-back of every
/// drive; returns the read-back lines.
fn check_file(path: &Path, signal_name: &str) -> Vec<String> {
    let ev = events(path);
    let faults: Vec<&SessionEvent> = ev.iter().filter(|e| e.kind == EventKind::Fault).collect();
    assert_eq!(faults.len(), 1, "{ev:?}");
    assert!(
        faults[0].message.contains(signal_name),
        "{}",
        faults[0].message
    );
    let last = ev.last().unwrap();
    assert_eq!(last.kind, EventKind::SessionEnd);
    assert!(last.message.starts_with("aborted"), "{}", last.message);
    // The read-back of every drive: one line each in the SESSION_END message.
    let notes: Vec<String> = last
        .message
        .lines()
        .filter(|l| l.starts_with("safe stop: axis"))
        .map(str::to_string)
        .collect();
    for axis in ["x", "y", "z"] {
        assert!(
            notes
                .iter()
                .any(|n| n.starts_with(&format!("safe stop: axis {axis} "))),
            "no read-back of {axis}: {notes:?}"
        );
    }
    notes
}

/// A probe on one drive line: what this test asks the drives itself.
struct Probe {
    port: Box<dyn serialport::SerialPort>,
}

impl Probe {
    fn open(path: &Path) -> Self {
        let mut port = serialport::new(path.to_string_lossy(), 9600)
            .timeout(Duration::from_millis(100))
            .open()
            .unwrap();
        // Drop whatever the recorder's last commands left unread on the line.
        let mut buf = [0u8; 256];
        while port.read(&mut buf).is_ok_and(|n| n > 0) {}
        Self { port }
    }

    /// `<node><cmd>`: the first integer line that comes back (notifications and stray
    /// `OK`s are skipped); asked again after a second without one, five times at most.
    fn query(&mut self, node: u8, cmd: &str) -> i64 {
        for _ in 0..5 {
            if let Some(v) = self.ask(node, cmd) {
                return v;
            }
        }
        panic!("no answer to {node}{cmd} in 5 attempts");
    }

    fn ask(&mut self, node: u8, cmd: &str) -> Option<i64> {
        self.port
            .write_all(format!("{node}{cmd}\r").as_bytes())
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(1);
        let mut line = Vec::new();
        let mut b = [0u8; 1];
        while Instant::now() < deadline {
            match self.port.read(&mut b) {
                Ok(1) if b[0] == b'\n' => {
                    let text = String::from_utf8_lossy(&line).trim().to_string();
                    line.clear();
                    if let Ok(v) = text.parse::<i64>() {
                        return Some(v);
                    }
                }
                Ok(1) => line.push(b[0]),
                _ => {}
            }
        }
        None
    }
}

/// Nodes of the rig: (axis, line in the pty server, node).
const NODES: [(&str, &str, u8); 3] = [("z", "z", 3), ("x", "xy", 2), ("y", "xy", 1)];

/// Ask every drive `GV` and `GST` over its pseudo-terminal: at rest and disabled.
fn assert_drives_at_rest_and_disabled(server: &PtyServer, run: usize) {
    for (axis, line, node) in NODES {
        let mut p = Probe::open(server.path(line).unwrap());
        let gv = p.query(node, "GV");
        let gst = p.query(node, "GST");
        assert_eq!(gv, 0, "run {run}: axis {axis} answers GV {gv}");
        assert_eq!(
            gst & 1,
            0,
            "run {run}: axis {axis} still enabled (GST {gst})"
        );
    }
}

fn pick_signal(rng: &mut ChaCha8Rng, i: usize) -> (&'static str, &'static str) {
    if i % 6 == 5 {
        return ("QUIT", "SIGQUIT");
    }
    match rng.random_range(0..3) {
        0 => ("TERM", "SIGTERM"),
        1 => ("HUP", "SIGHUP"),
        _ => ("INT", "SIGINT"),
    }
}

/// Runs `f` on every item in its own thread (the number of recorders at once is bounded by
/// [`slot`]) and returns the results in order; a panic in any run fails the test.
fn run_concurrently<T: Sync, R: Send>(items: &[T], f: impl Fn(usize, &T) -> R + Sync) -> Vec<R> {
    std::thread::scope(|s| {
        let hs: Vec<_> = items
            .iter()
            .enumerate()
            .map(|(k, item)| {
                let f = &f;
                s.spawn(move || f(k, item))
            })
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// One signal run on the in-process simulator; returns the read-back lines.
fn signal_run_sim(i: usize, signal: &str, name: &str, delay: Duration) -> Vec<String> {
    let _slot = slot();
    let dir = dir_with(&[("rig.toml", &light_rig_toml()), ("plan.toml", PLAN)]);
    let mut child = spawn_sim(&dir.path);
    std::thread::sleep(delay);
    ensure_running(&mut child, i);
    send(&child, signal);
    let err = stderr_of(&mut child);
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(1), "run {i} ({name} after {delay:?}):\n{err}");
    assert!(err.contains("read back at rest and disabled"), "{err}");
    let notes = check_file(&dir.path.join("s.mcap"), name);
    for n in &notes {
        assert!(n.contains("at rest (0 rpm) and disabled"), "run {i}: {n}");
    }
    notes
}

#[test]
fn twenty_signals_on_the_in_process_simulator_stop_and_disable_every_drive() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let runs: Vec<(usize, &str, &str, Duration)> = (0..20)
        .map(|i| {
            let (sig, name) = pick_signal(&mut rng, i);
            // Start-up, homing, the spin and the tilt: the whole plan is about 14 s.
            let d = Duration::from_secs_f64(rng.random_range(0.3..10.0));
            (i, sig, name, d)
        })
        .collect();
    let t0 = Instant::now();
    run_concurrently(&runs, |_, &(i, sig, name, d)| {
        signal_run_sim(i, sig, name, d)
    });
    eprintln!(
        "20/20 signal runs (in-process simulator) exited 1 with every drive read back at rest and disabled, {:.1} s",
        t0.elapsed().as_secs_f64()
    );
}

/// One signal run on pseudo-terminals; the drives are asked by this test after the exit.
fn signal_run_pty(i: usize, signal: &str, name: &str, delay: Duration) {
    let _slot = slot();
    let server = serve_rig_on_ptys(&light_rig(), 20 + i as u64).unwrap();
    let dir = dir_with(&[
        ("rig.toml", server.rig_toml().unwrap()),
        ("plan.toml", PLAN),
    ]);
    let mut child = spawn_pty(&dir.path);
    std::thread::sleep(delay);
    ensure_running(&mut child, i);
    send(&child, signal);
    let err = stderr_of(&mut child);
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(1), "run {i} ({name} after {delay:?}):\n{err}");
    check_file(&dir.path.join("s.mcap"), name);
    assert_drives_at_rest_and_disabled(&server, i);
    // And the simulator's own state agrees.
    let rig = server.handle().lock().unwrap();
    for (axis, _, _) in NODES {
        let d = rig.drive(axis).unwrap();
        assert!(!d.motor.enabled && d.motor.vel == 0.0, "run {i}: {axis}");
    }
    drop(rig);
    server.stop();
}

#[test]
fn signals_over_pseudo_terminals_leave_every_drive_at_rest_and_disabled_by_its_own_answer() {
    let mut rng = ChaCha8Rng::seed_from_u64(34);
    let runs: Vec<(usize, &str, &str, Duration)> = (0..6)
        .map(|i| {
            let (sig, name) = pick_signal(&mut rng, i);
            let d = Duration::from_secs_f64(rng.random_range(0.5..10.0));
            (i, sig, name, d)
        })
        .collect();
    run_concurrently(&runs, |_, &(i, sig, name, d)| {
        signal_run_pty(i, sig, name, d);
    });
    eprintln!("6/6 signal runs over ptys: every drive answered GV 0 and a disabled GST");
}

/// `imurig-capture sim-devices` on the light rig: the child and the rig file it printed.
// The child is handed to the caller, which ends it and waits for it.
#[allow(clippy::zombie_processes)]
fn spawn_sim_devices(dir: &Path, seed: u64) -> (Child, String) {
    let mut child = Command::new(BIN)
        .args(["sim-devices", "--seed", &seed.to_string()])
        .arg("--rig")
        .arg(dir.join("light.toml"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let text = Arc::new(Mutex::new(String::new()));
    let out = child.stdout.take().unwrap();
    let sink = Arc::clone(&text);
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(out).lines() {
            let Ok(line) = line else { break };
            let mut t = sink.lock().unwrap();
            t.push_str(&line);
            t.push('\n');
        }
    });
    let t0 = Instant::now();
    loop {
        let t = text.lock().unwrap().clone();
        if let Ok(cfg) = RigConfig::from_toml_str(&t, "pty.toml")
            && cfg.imus.len() == 1
            && !cfg.is_simulated()
        {
            return (child, t);
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "sim-devices printed:\n{t}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn pty_path(cfg: &RigConfig, line: &str) -> PathBuf {
    match &cfg.lines[line].port {
        PortSpec::Serial(p) => PathBuf::from(p),
        other => panic!("{other:?}"),
    }
}

/// One signal run against a `sim-devices` process; the drives are asked over its ptys.
fn signal_run_sim_devices(i: usize, signal: &str, name: &str, delay: Duration) {
    let _slot = slot();
    let dir = dir_with(&[("light.toml", &light_rig_toml()), ("plan.toml", PLAN)]);
    let (mut devices, rig_text) = spawn_sim_devices(&dir.path, 80 + i as u64);
    std::fs::write(dir.path.join("rig.toml"), &rig_text).unwrap();
    let cfg = RigConfig::from_toml_str(&rig_text, "pty.toml").unwrap();
    let mut child = spawn_pty(&dir.path);
    std::thread::sleep(delay);
    ensure_running(&mut child, i);
    send(&child, signal);
    let err = stderr_of(&mut child);
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(1), "run {i} ({name} after {delay:?}):\n{err}");
    check_file(&dir.path.join("s.mcap"), name);
    for (axis, line, node) in [
        ("z", "drive_z", 3),
        ("x", "drives_xy", 2),
        ("y", "drives_xy", 1),
    ] {
        let mut p = Probe::open(&pty_path(&cfg, line));
        let gv = p.query(node, "GV");
        let gst = p.query(node, "GST");
        assert_eq!(gv, 0, "run {i}: axis {axis} answers GV {gv}");
        assert_eq!(gst & 1, 0, "run {i}: axis {axis} enabled (GST {gst})");
    }
    send(&devices, "TERM");
    let derr = stderr_of(&mut devices);
    assert_eq!(devices.wait().unwrap().code(), Some(0), "{derr}");
    assert!(derr.contains("sim-devices: stopped"), "{derr}");
}

#[test]
fn signals_with_a_sim_devices_process_leave_its_drives_at_rest_and_disabled() {
    let runs = [
        (0, "TERM", "SIGTERM", 7.0),
        (1, "HUP", "SIGHUP", 9.5),
        (2, "QUIT", "SIGQUIT", 4.0),
    ];
    run_concurrently(&runs, |_, &(i, sig, name, d)| {
        signal_run_sim_devices(i, sig, name, Duration::from_secs_f64(d));
    });
    eprintln!("3/3 signal runs against sim-devices: every drive answered GV 0 and a disabled GST");
}

#[test]
fn a_second_signal_skips_the_wait_but_every_drive_is_still_stopped_and_disabled() {
    let _slot = slot();
    let server = serve_rig_on_ptys(&light_rig(), 41).unwrap();
    let dir = dir_with(&[
        ("rig.toml", server.rig_toml().unwrap()),
        ("plan.toml", PLAN),
    ]);
    let mut child = spawn_pty(&dir.path);
    wait_for_spin(&server, &mut child, 0);
    std::thread::sleep(Duration::from_millis(500));
    send(&child, "TERM");
    send(&child, "TERM");
    let err = stderr_of(&mut child);
    let code = child.wait().unwrap().code();
    eprintln!("second signal: exit {code:?}\n{err}");
    // Without the wait Z may still coast when it is read back: then the recorder must say
    // so (exit code 4, naming the drive); otherwise it is a plain fault stop.
    match code {
        Some(4) => assert!(
            err.contains("THE RIG MAY STILL BE MOVING")
                && err.contains("switch off the drive power of axis z"),
            "{err}"
        ),
        Some(1) => assert!(err.contains("read back at rest and disabled"), "{err}"),
        other => panic!("exit {other:?}\n{err}"),
    }
    let notes = check_file(&dir.path.join("s.mcap"), "SIGTERM");
    for n in &notes {
        // DI reached every drive: each is read back disabled or still coasting (DI sent).
        assert!(
            n.contains("and disabled") || n.contains("still turning"),
            "{n}"
        );
    }
    // The stops were sent: every drive is disabled and Z comes to rest (it coasts).
    let t0 = Instant::now();
    loop {
        let mut p = Probe::open(server.path("z").unwrap());
        if p.query(3, "GV") == 0 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "z does not stop");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert_drives_at_rest_and_disabled(&server, 0);
    server.stop();
}

/// Wait until the simulated Z turns at the plan's 200 deg/s (simulator truth).
fn wait_for_spin(server: &PtyServer, child: &mut Child, run: usize) {
    let t0 = Instant::now();
    loop {
        let rpm = server
            .handle()
            .lock()
            .unwrap()
            .drive("z")
            .unwrap()
            .motor
            .rpm();
        // 200 deg/s * 60 * 14 / 360 = 466.7 -> 467 rpm
        if (rpm.abs() - 467.0).abs() < 1.0 {
            return;
        }
        ensure_running(child, run);
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "run {run}: no spin"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// One `kill -9` run: seconds from the kill to the first `GV` = 0 answer of Z.
fn kill9_run(i: usize, delay: Duration) -> f64 {
    let _slot = slot();
    let server = serve_rig_on_ptys(&light_rig(), 60 + i as u64).unwrap();
    let dir = dir_with(&[
        ("rig.toml", server.rig_toml().unwrap()),
        ("plan.toml", PLAN),
    ]);
    let mut child = spawn_pty(&dir.path);
    wait_for_spin(&server, &mut child, i);
    std::thread::sleep(delay);
    ensure_running(&mut child, i);
    let rpm = server
        .handle()
        .lock()
        .unwrap()
        .drive("z")
        .unwrap()
        .motor
        .rpm();
    assert!(
        rpm.abs() > 400.0,
        "run {i}: z not spinning at the kill ({rpm})"
    );
    child.kill().unwrap();
    let killed = Instant::now();
    child.wait().unwrap();
    let mut p = Probe::open(server.path("z").unwrap());
    let at_rest = loop {
        if p.query(3, "GV") == 0 {
            break killed.elapsed().as_secs_f64();
        }
        assert!(
            killed.elapsed() < Duration::from_secs(10),
            "run {i}: z still turning 10 s after kill -9"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(at_rest <= 10.0, "run {i}: at rest after {at_rest:.2} s");
    // It stays at rest (the drive reached its last target; nothing restarts it).
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(p.query(3, "GV"), 0, "run {i}");
    server.stop();
    at_rest
}

#[test]
fn z_comes_to_rest_within_10_s_after_kill_9_during_a_spin() {
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    // Kill anywhere in the first 3.5 s of the steady spin (it lasts 0.3 + 6 s).
    let delays: Vec<Duration> = (0..20)
        .map(|_| Duration::from_secs_f64(rng.random_range(0.0..3.5)))
        .collect();
    let times = run_concurrently(&delays, |k, &d| kill9_run(k, d));
    let max = times.iter().copied().fold(0.0, f64::max);
    let min = times.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "kill -9: {}/20 runs Z at rest within 10 s; after {min:.2} .. {max:.2} s",
        times.len()
    );
    assert_eq!(times.len(), 20);
}
