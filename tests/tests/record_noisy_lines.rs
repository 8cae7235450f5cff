//! Noisy lines: the real recorder on the simulated rig (fast mode) with bytes lost, garbled
//! or delayed on every line (drives, inclinometers, IMUs). Over many seeds, each session
//! either completes with every pose within the positioning tolerance, judged by the
//! simulator's TRUE gimbal angles (not by what the recorder says), or stops with a FAULT
//! that names the line. Zero silent bad poses.
//!
//! How a pose is judged: a watcher thread samples the simulator's true joint angles while
//! the recorder runs. For every sample inside a `STATIC_BEGIN`..`STATIC_END` window the
//! reading of a noise-free fork inclinometer at those TRUE angles is computed from the
//! simulator's truth (true gimbal chain: base tilt, axis non-orthogonality; the device's
//! true zero offset) and compared with what the recorder expects at the target: that is
//! the space `motion.tolerance_deg` is defined in (the loop stops when every readable axis
//! reads within it). The gimbal-angle error (true angles minus the angles at which that
//! reading would be exact) is printed too; it is larger by the inverse slope of the
//! reading at tilted poses. The last pose (the plan's final home, which also shows whether
//! the encoder zero found at the first home was right) is also checked after the run, on
//! the rig at rest (X and Y stay where they stopped), which does not depend on the
//! watcher's timing.
//!
//! Known and accepted: the IMU drivers do not resynchronise their text commands yet, so a
//! damaged `OK` to `GO` ends a session at the start with a FAULT naming the IMU.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::plan::kinematics::expected_inclinometer_deg;
use imurig_capture::record::{RecordOptions, RecordOutcome, RigSource, record};
use imurig_capture::sim::SimHandle;
use imurig_capture::sim::gimbal::{GimbalChain, JointState, inclinometer_angles_deg};
use imurig_schemas::{EventKind, SessionEvent, SessionReader, topics};
use nalgebra::Vector3;

/// Home, a short spin (the Z line), two tilted poses the fork inclinometer can read.
const PLAN: &str = r#"
name = "noisy-lines"
dwell_s = 1.0
[[poses]]
name = "Z+"
x_deg = 0.0
y_deg = 0.0
spins = [{ rate_dps = 100.0, both_directions = false, dwell_s = 1.0 }]
[[poses]]
name = "tilt-a"
x_deg = 30.0
y_deg = -20.0
spins = []
[[poses]]
name = "tilt-b"
x_deg = -40.0
y_deg = 35.0
spins = []
"#;

/// Lines whose name a FAULT must carry (rig-file device names).
const LINES: [&str; 8] = [
    "drives_xy",
    "drive_z",
    "fork",
    "base",
    "exls3-a",
    "exls3-b",
    "wavetrack1",
    "phone",
];

/// One static window, judged on the simulator's truth.
#[derive(Debug, Clone)]
struct PoseCheck {
    name: String,
    /// Largest true reading error over X and Y and over the samples, degrees.
    max_err_deg: f64,
    /// Largest |true - ideal| gimbal angle over X and Y and over the samples, degrees.
    max_gimbal_err_deg: f64,
    samples: usize,
}

#[derive(Debug)]
struct SeedResult {
    seed: u64,
    fault: Option<String>,
    poses: Vec<PoseCheck>,
    /// The final pose on the rig at rest after the run (completed runs only).
    final_err_deg: Option<f64>,
    /// Damaged fork lines the summary note reports (None: no note).
    fork_rejected: Option<u64>,
    wall_s: f64,
}

/// The simulator's truth needed to judge a pose.
struct Truth {
    chain: GimbalChain,
    offset_deg: [f64; 2],
    range_deg: f64,
}

impl Truth {
    fn new(sim: &SimHandle) -> Self {
        let rig = sim.lock().unwrap();
        Self {
            chain: GimbalChain::new(rig.config()),
            offset_deg: rig.truth().rig.inclinometer_offsets_deg["fork"],
            range_deg: rig.config().inclinometer.range_deg,
        }
    }

    /// Noise-free fork reading at true joint angles `j` (degrees); None where it cannot
    /// read (a pose far off the test's readable targets).
    fn reading(&self, j: [f64; 3]) -> Option<[f64; 2]> {
        let js = JointState {
            angle_rad: j.map(f64::to_radians),
            ..JointState::default()
        };
        let up = self.chain.world_from_fork(&js).inverse() * Vector3::z();
        let a = inclinometer_angles_deg(&up, self.range_deg);
        Some([a[0]? + self.offset_deg[0], a[1]? + self.offset_deg[1]])
    }

    /// The true X, Y at which the fork reads `want` (Newton from `j`), degrees.
    fn ideal(&self, j: [f64; 3], want: [f64; 2]) -> Option<[f64; 2]> {
        let (mut x, mut y) = (j[0], j[1]);
        for _ in 0..8 {
            let f = |x: f64, y: f64| {
                let r = self.reading([x, y, j[2]])?;
                Some([r[0] - want[0], r[1] - want[1]])
            };
            let h = 1e-3;
            let f0 = f(x, y)?;
            let fx = f(x + h, y)?;
            let fy = f(x, y + h)?;
            let a = [(fx[0] - f0[0]) / h, (fy[0] - f0[0]) / h];
            let b = [(fx[1] - f0[1]) / h, (fy[1] - f0[1]) / h];
            let det = a[0] * b[1] - a[1] * b[0];
            x -= (f0[0] * b[1] - a[1] * f0[1]) / det;
            y -= (a[0] * f0[1] - f0[0] * b[0]) / det;
        }
        Some([x, y])
    }

    /// The true error at true joints `j` for pose target `t`, degrees: in the space the
    /// positioning tolerance is defined in, the largest |noise-free fork reading - expected
    /// reading| over X and Y; and in gimbal angles, the largest |true - ideal|.
    fn error_deg(&self, rig: &RigConfig, j: [f64; 3], t: [f64; 2]) -> (f64, f64) {
        let e = expected_inclinometer_deg(rig, "fork", t[0], t[1]).unwrap();
        let want = [e[0].unwrap(), e[1].unwrap()];
        // A pose where the fork cannot even read is as bad as it gets.
        let incl = self.reading(j).map_or(f64::INFINITY, |r| {
            (r[0] - want[0]).abs().max((r[1] - want[1]).abs())
        });
        let gimbal = self.ideal(j, want).map_or(f64::INFINITY, |i| {
            (j[0] - i[0]).abs().max((j[1] - i[1]).abs())
        });
        (incl, gimbal)
    }
}

fn rig_with(faults: &str) -> RigConfig {
    let text = format!("{SIM_RIG_TOML}\n[sim.faults]\n{faults}\n");
    RigConfig::from_toml_str(&text, "sim-noisy.toml").unwrap()
}

/// Sample (virtual time, true joint angles) until `done`.
fn watch(sim: &SimHandle, done: &AtomicBool) -> Vec<(u64, [f64; 3])> {
    let mut out: Vec<(u64, [f64; 3])> = Vec::new();
    while !done.load(Ordering::Relaxed) {
        {
            let rig = sim.lock().unwrap();
            let t = rig.now_ns();
            if out.last().is_none_or(|(l, _)| *l != t) {
                out.push((t, rig.joint_angles_deg()));
            }
        }
        // About as many samples per virtual second in both builds (debug runs slower; the
        // measured ratio is in benches/README.md).
        std::thread::sleep(if cfg!(debug_assertions) {
            Duration::from_micros(500)
        } else {
            Duration::from_micros(50)
        });
    }
    out
}

fn events(path: &std::path::Path) -> Vec<SessionEvent> {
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

/// Target X, Y of the last `POSE_REACHED` named `pose` before `t_ns`.
fn target_of(ev: &[SessionEvent], rig: &RigConfig, pose: &str, t_ns: i64) -> Option<[f64; 2]> {
    let e = ev
        .iter()
        .filter(|e| e.kind == EventKind::PoseReached && e.pose_name == pose)
        .rfind(|e| e.stamp.as_ns() <= t_ns)?;
    let ix = rig.chain.order.iter().position(|n| n == "x")?;
    let iy = rig.chain.order.iter().position(|n| n == "y")?;
    Some([
        e.target_angles_rad[ix].to_degrees(),
        e.target_angles_rad[iy].to_degrees(),
    ])
}

fn judge(
    rig: &RigConfig,
    truth: &Truth,
    ev: &[SessionEvent],
    samples: &[(u64, [f64; 3])],
) -> Vec<PoseCheck> {
    let mut out = Vec::new();
    for (i, b) in ev.iter().enumerate() {
        if b.kind != EventKind::StaticBegin {
            continue;
        }
        let Some(end) = ev[i..].iter().find(|e| e.kind == EventKind::StaticEnd) else {
            continue;
        };
        let (t0, t1) = (b.stamp.as_ns(), end.stamp.as_ns());
        let target = target_of(ev, rig, &b.pose_name, t0).expect("a pose before a static");
        let inside: Vec<&(u64, [f64; 3])> = samples
            .iter()
            .filter(|(t, _)| (t0..=t1).contains(&(*t as i64)))
            .collect();
        let errs: Vec<(f64, f64)> = inside
            .iter()
            .map(|(_, j)| truth.error_deg(rig, *j, target))
            .collect();
        out.push(PoseCheck {
            name: b.pose_name.clone(),
            max_err_deg: errs.iter().map(|e| e.0).fold(0.0, f64::max),
            max_gimbal_err_deg: errs.iter().map(|e| e.1).fold(0.0, f64::max),
            samples: inside.len(),
        });
    }
    out
}

fn run_seed(rig: &RigConfig, plan: &Plan, seed: u64) -> SeedResult {
    let wall = Instant::now();
    let sim = SimHandle::from_rig(rig, seed).unwrap();
    let truth = Truth::new(&sim);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("noisy.mcap");
    let mut opts = RecordOptions::new(&out, "noisy-lines");
    opts.progress = false;
    opts.quick_fit = false;
    opts.start_unix_s = Some(1_700_000_000);
    let done = Arc::new(AtomicBool::new(false));
    let watcher = {
        let (sim, done) = (sim.clone(), done.clone());
        std::thread::spawn(move || watch(&sim, &done))
    };
    let outcome: RecordOutcome = record(
        rig,
        plan,
        RigSource::Sim {
            handle: sim.clone(),
            realtime: false,
        },
        &opts,
    )
    .unwrap();
    done.store(true, Ordering::Relaxed);
    let samples = watcher.join().unwrap();
    let ev = events(&out);
    let poses = judge(rig, &truth, &ev, &samples);
    let final_err_deg = outcome.fault.is_none().then(|| {
        let last = ev
            .iter()
            .rfind(|e| e.kind == EventKind::PoseReached)
            .expect("a completed run reached its poses");
        let target = target_of(&ev, rig, &last.pose_name, i64::MAX).unwrap();
        let j = sim.lock().unwrap().joint_angles_deg();
        truth.error_deg(rig, j, target).0
    });
    if let Some(f) = &outcome.fault {
        let faults: Vec<&SessionEvent> = ev.iter().filter(|e| e.kind == EventKind::Fault).collect();
        assert_eq!(faults.len(), 1, "seed {seed}: one FAULT event");
        assert_eq!(&faults[0].message, f, "seed {seed}");
    }
    let fork_rejected = outcome.summary.notes.iter().find_map(|n| {
        let rest = n.strip_prefix("inclinometer fork: line faults: ")?;
        rest.split(' ').next()?.parse().ok()
    });
    SeedResult {
        seed,
        fork_rejected,
        fault: outcome.fault,
        poses,
        final_err_deg,
        wall_s: wall.elapsed().as_secs_f64(),
    }
}

/// Run `seeds` with `faults` on a few threads.
fn run_case(faults: &str, seeds: std::ops::Range<u64>) -> Vec<SeedResult> {
    let rig = Arc::new(rig_with(faults));
    let plan = Arc::new(Plan::from_toml_str(PLAN, "noisy-lines.toml").unwrap());
    let queue = Arc::new(Mutex::new(seeds.collect::<Vec<_>>()));
    let results = Arc::new(Mutex::new(Vec::new()));
    let threads: Vec<_> = (0..2)
        .map(|_| {
            let (rig, plan, queue, results) =
                (rig.clone(), plan.clone(), queue.clone(), results.clone());
            std::thread::spawn(move || {
                loop {
                    let Some(seed) = queue.lock().unwrap().pop() else {
                        return;
                    };
                    let r = run_seed(&rig, &plan, seed);
                    results.lock().unwrap().push(r);
                }
            })
        })
        .collect();
    for t in threads {
        t.join().unwrap();
    }
    let mut r = std::mem::take(&mut *results.lock().unwrap());
    r.sort_by_key(|s| s.seed);
    r
}

/// The bound a true pose is held to: the positioning tolerance, plus what the recorder
/// cannot see of it: the mean of 10 readings of a 0.01-deg-resolution device with
/// 0.004 deg noise is itself uncertain by about 0.002 deg (3 sigma plus quantisation).
fn pose_bound_deg(rig: &RigConfig) -> f64 {
    rig.motion.tolerance_deg + 0.003
}

/// Print the figures and assert: no silent bad pose, every FAULT names a line.
fn check(label: &str, faults: &str, results: &[SeedResult]) -> (usize, usize, f64) {
    let rig = rig_with(faults);
    let bound = pose_bound_deg(&rig);
    let mut completed = 0;
    let mut faulted = 0;
    let mut worst: f64 = 0.0;
    for r in results {
        let max = r
            .poses
            .iter()
            .map(|p| p.max_err_deg)
            .chain(r.final_err_deg)
            .fold(0.0, f64::max);
        let gimbal = r
            .poses
            .iter()
            .map(|p| p.max_gimbal_err_deg)
            .fold(0.0, f64::max);
        eprintln!(
            "{label} seed {:>2}: {:>5.1} s wall, {} poses checked ({} samples), max true error {max:.4} deg (gimbal {gimbal:.4} deg), {}",
            r.seed,
            r.wall_s,
            r.poses.len(),
            r.poses.iter().map(|p| p.samples).sum::<usize>(),
            r.fault.as_deref().unwrap_or("completed")
        );
        match &r.fault {
            None => {
                completed += 1;
                worst = worst.max(max);
                for p in &r.poses {
                    assert!(
                        p.max_err_deg <= bound,
                        "{label} seed {}: SILENT BAD POSE {} off by {:.4} deg (bound {bound:.3})",
                        r.seed,
                        p.name,
                        p.max_err_deg
                    );
                }
                let f = r.final_err_deg.unwrap();
                assert!(
                    f <= bound,
                    "{label} seed {}: SILENT BAD final pose, off by {f:.4} deg",
                    r.seed
                );
            }
            Some(f) => {
                faulted += 1;
                assert!(
                    LINES.iter().any(|l| f.contains(l)),
                    "{label} seed {}: FAULT names no line: {f}",
                    r.seed
                );
                // Poses reached before the fault were good too.
                for p in &r.poses {
                    assert!(
                        p.max_err_deg <= bound,
                        "{label} seed {}: bad pose {} ({:.4} deg) before the fault",
                        r.seed,
                        p.name,
                        p.max_err_deg
                    );
                }
            }
        }
    }
    // The watcher must actually have seen the poses. It samples on its own thread, so how
    // many samples fall into a window depends on the machine (a window of 1 s of virtual
    // time lasts about 10 ms in a release build); the final pose of every completed run is
    // checked after the run regardless.
    let windows: Vec<&PoseCheck> = results.iter().flat_map(|r| &r.poses).collect();
    let seen = windows.iter().filter(|p| p.samples > 0).count();
    assert!(
        seen * 2 >= windows.len(),
        "{label}: only {seen} of {} static windows sampled",
        windows.len()
    );
    eprintln!(
        "{label}: {completed} completed within tolerance (max true pose error {worst:.4} deg), {faulted} stopped with a FAULT naming the line, 0 silent bad poses; {seen} of {} static windows sampled",
        windows.len()
    );
    (completed, faulted, worst)
}

#[test]
fn clean_lines_complete_within_tolerance() {
    // The baseline, and a check of the judge: without faults every session completes and
    // every pose is within the bound.
    let r = run_case("", 100..102);
    let (completed, _, _) = check("clean", "", &r);
    assert_eq!(completed, 2);
    assert!(
        r.iter().all(|s| s.fork_rejected.is_none()),
        "no line faults, no note"
    );
}

#[test]
fn one_percent_byte_loss_on_every_line() {
    let faults = "drop_byte_rate = 0.01";
    let r = run_case(faults, 0..20);
    let (completed, _, _) = check("1% loss", faults, &r);
    // The point of resynchronisation: most sessions survive 1 % loss.
    assert!(completed >= 15, "only {completed} of 20 completed");
    // Damaged fork lines were met, rejected and reported in the summary.
    for s in r.iter().filter(|s| s.fault.is_none()) {
        assert!(
            s.fork_rejected.is_some_and(|n| n > 0),
            "seed {}: {:?}",
            s.seed,
            s.fork_rejected
        );
    }
}

#[test]
fn one_percent_garbled_bytes_on_every_line() {
    let faults = "garble_byte_rate = 0.01";
    let r = run_case(faults, 20..40);
    let (completed, _, _) = check("1% garble", faults, &r);
    assert!(completed >= 12, "only {completed} of 20 completed");
}

#[test]
fn light_and_heavy_loss() {
    let light = "drop_byte_rate = 0.001";
    let r = run_case(light, 40..44);
    let (completed, _, _) = check("0.1% loss", light, &r);
    assert!(completed >= 3, "only {completed} of 4 completed");
    // 2 %: sessions may stop; none may end with a bad pose.
    let heavy = "drop_byte_rate = 0.02";
    let r = run_case(heavy, 48..52);
    check("2% loss", heavy, &r);
}

#[test]
fn delayed_replies_with_loss_and_garble() {
    // Every drive and inclinometer reply 150 ms late (under the 500 ms reply timeout).
    let faults = "reply_delay_ms = 150.0\ndrop_byte_rate = 0.005\ngarble_byte_rate = 0.005";
    let r = run_case(faults, 56..60);
    let (completed, _, _) = check("150 ms delay + 0.5% loss + 0.5% garble", faults, &r);
    assert!(completed >= 3, "only {completed} of 4 completed");
}

#[test]
fn replies_later_than_the_timeout_end_with_the_line_named_and_the_rig_at_rest() {
    // 700 ms late, after the 500 ms reply timeout: every request times out or is answered
    // by the late reply of its previous attempt. Either the drives cannot be initialised
    // (an error before the session) or the run stops with a FAULT; both name a drive line,
    // and the drives end disabled (commands reach them; only the answers are late).
    let rig = rig_with("reply_delay_ms = 700.0");
    let plan = Plan::from_toml_str(PLAN, "noisy-lines.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut opts = RecordOptions::new(dir.path().join("late.mcap"), "noisy-lines");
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
    );
    let msg = match outcome {
        Err(e) => e.to_string(),
        Ok(o) => o.fault.expect("a FAULT"),
    };
    assert!(
        msg.contains("drives_xy") || msg.contains("drive_z"),
        "{msg}"
    );
    let rig = sim.lock().unwrap();
    for axis in ["x", "y", "z"] {
        assert!(!rig.drive(axis).unwrap().motor.enabled, "{axis} enabled");
    }
    assert!(rig.drive("z").unwrap().motor.out_vel.abs() < 1.0);
}
