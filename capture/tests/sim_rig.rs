//! Rig-level behaviour: inclinometers see the pose (and OVR beyond range), the base tilt and
//! wobble, ground truth serialises, and the pure-physics helpers agree with the chain.
// Tests: exact float values are set, not computed; scenario tests read top to bottom.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::float_cmp,
    clippy::too_many_lines,
    clippy::field_reassign_with_default
)]

mod sim_common;

use std::time::Duration;

use imurig_capture::sim::{GroundTruth, Pose, SimHandle, SimRig, SimRigConfig};
use sim_common::{ask, move_to, read_lines, setup_xy};

fn parse(line: &str) -> (Option<f64>, Option<f64>) {
    let mut x = None;
    let mut y = None;
    for kv in line.split(' ') {
        let (k, v) = kv.split_once('=').unwrap();
        match k {
            "X" => x = v.parse().ok(),
            "Y" => y = v.parse().ok(),
            _ => {}
        }
    }
    (x, y)
}

#[test]
fn fork_inclinometer_follows_the_pose_and_overflows() {
    let sim = SimHandle::new(SimRigConfig::default(), 8).unwrap();
    let truth = sim.truth().unwrap();
    let off = truth.rig.inclinometer_offsets_deg["fork"];
    let mut xy = sim.port("xy").unwrap();
    let mut fork = sim.port("incl_fork").unwrap();
    assert_eq!(ask(&mut fork, "S0"), "OK");
    setup_xy(&mut xy, 30, 3000);
    move_to(&mut xy, 2, (30.0 * 1357.2_f64).round() as i64);
    sim.advance_to(sim.now_ns().unwrap() + 100_000_000).unwrap();
    read_lines(&mut fork, 100, Duration::from_millis(1));
    let (x, y) = parse(&ask(&mut fork, "R"));
    let true_x = sim.lock().unwrap().joint_angles_deg()[0];
    assert!(
        (x.unwrap() - (true_x + off[0])).abs() < 0.08,
        "X reads {x:?}, true {true_x} + {}",
        off[0]
    );
    assert!(y.unwrap().abs() < 0.1);
    move_to(&mut xy, 2, (80.0 * 1357.2_f64).round() as i64);
    let line = ask(&mut fork, "R");
    assert!(line.starts_with("X=OVR Y="), "{line}");
    assert!(
        parse(&line).1.is_some(),
        "the other axis still reads: {line}"
    );
    // streaming at 10 Hz by default on the base inclinometer, which sees the base tilt
    let mut base = sim.port("incl_base").unwrap();
    read_lines(&mut base, 1000, Duration::from_millis(1));
    let t0 = base.now_ns().unwrap();
    let lines = read_lines(&mut base, 20, Duration::from_secs(5));
    let dt = (base.now_ns().unwrap() - t0) as f64 * 1e-9;
    assert_eq!(lines.len(), 20);
    assert!((dt - 2.0).abs() < 0.15, "20 lines in {dt} s");
    let boff = truth.rig.inclinometer_offsets_deg["base"];
    let mean_x: f64 = lines.iter().map(|l| parse(l).0.unwrap()).sum::<f64>() / 20.0;
    assert!(
        (mean_x - (truth.rig.base_tilt_deg[0] + boff[0])).abs() < 0.01,
        "base X {mean_x}"
    );
}

#[test]
fn base_wobbles_while_z_spins() {
    let mut cfg = SimRigConfig::default();
    cfg.wobble_deg_at_250dps = 0.2;
    cfg.inclinometer.noise_deg = 0.0;
    let sim = SimHandle::new(cfg, 1).unwrap();
    let mut base = sim.port("incl_base").unwrap();
    assert_eq!(ask(&mut base, "S50"), "OK");
    let still = read_lines(&mut base, 50, Duration::from_secs(2));
    let spread = |ls: &[String]| {
        let v: Vec<f64> = ls.iter().map(|l| parse(l).0.unwrap()).collect();
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    assert!(spread(&still) < 0.015, "still: {}", spread(&still));
    let mut z = sim.port("z").unwrap();
    for c in ["ANSW2", "EN", "AC50", "V583"] {
        assert_eq!(ask(&mut z, &format!("3{c}")), "OK");
    }
    sim.advance_to(sim.now_ns().unwrap() + 1_000_000_000)
        .unwrap();
    read_lines(&mut base, 1000, Duration::from_millis(1));
    let spinning = read_lines(&mut base, 100, Duration::from_secs(3));
    assert!(spread(&spinning) > 0.3, "wobble: {}", spread(&spinning));
}

#[test]
fn truth_round_trips_and_matches_the_thesis_magnitudes() {
    let rig = SimRig::new(SimRigConfig::default(), 77).unwrap();
    let t = rig.truth();
    let json = t.to_json().unwrap();
    assert!(json.contains("\"S\""));
    let back = GroundTruth::from_json(&json).unwrap();
    // serde_json may differ in the last bit of a float; compare within 1e-12
    assert_eq!(back.seed, t.seed);
    assert_eq!(back.imus.len(), t.imus.len());
    for (a, b) in back.imus.iter().zip(&t.imus) {
        for (ra, rb) in a
            .accel
            .iter()
            .chain(&a.gyro)
            .zip(b.accel.iter().chain(&b.gyro))
        {
            assert_eq!(ra.label, rb.label);
            for i in 0..3 {
                assert!((ra.b[i] - rb.b[i]).abs() < 1e-12);
                for j in 0..3 {
                    assert!((ra.s[i][j] - rb.s[i][j]).abs() < 1e-12);
                }
            }
        }
    }
    assert_eq!(t.rig.axes["x"].true_counts_per_deg, 1357.2);
    assert!((t.rig.axes["x"].gear_counts_per_deg - 1341.666).abs() < 0.01);
    assert_eq!(t.imus.len(), 3);
    for imu in &t.imus {
        for r in imu.accel.iter().chain(&imu.gyro) {
            for i in 0..3 {
                assert!(
                    (0.96..1.09).contains(&r.s[i][i]),
                    "{} {} diag {}",
                    imu.id,
                    r.label,
                    r.s[i][i]
                );
                for j in 0..3 {
                    if i != j {
                        assert!(r.s[i][j].abs() <= 0.035);
                    }
                }
            }
        }
        for r in &imu.accel {
            assert!(r.b.iter().all(|b| b.abs() <= 0.025 * 9.80665 * 1.2 + 1e-12));
        }
        for r in &imu.gyro {
            assert!(
                r.b.iter()
                    .all(|b| b.abs() <= 0.25f64.to_radians() * 1.2 + 1e-12)
            );
        }
        assert_eq!(
            imu.accel.len(),
            imu.accel
                .iter()
                .map(|r| r.range)
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        );
    }
    assert_eq!(
        t.imus[0].accel.iter().map(|r| r.range).collect::<Vec<_>>(),
        vec![2, 6, 8]
    );
    // per-range truth differs (each range has its own calibration)
    assert_ne!(t.imus[1].accel[0].s, t.imus[1].accel[1].s);
}

#[test]
fn expected_reading_uses_sensor_from_world() {
    let rig = SimRig::new(SimRigConfig::default(), 3).unwrap();
    let pose = Pose {
        x_deg: 90.0,
        y_deg: 0.0,
        z_deg: 0.0,
        z_rate_dps: 0.0,
    };
    for i in 0..rig.imu_count() {
        let e = rig.expected_raw(i, &pose).unwrap();
        let r = rig.sensor_from_world_at(i, &pose).unwrap();
        let g = r * nalgebra::Vector3::new(0.0, 0.0, 9.8036);
        for k in 0..3 {
            assert!((e.accel_ref_mps2[k] - g[k]).abs() < 1e-9);
        }
        let truth = &rig.truth().imus[i];
        let s = truth.accel[0].s;
        let b = truth.accel[0].b;
        for k in 0..3 {
            let raw = (0..3).map(|j| s[k][j] * g[j]).sum::<f64>() + b[k];
            assert!((raw - e.accel_mps2[k]).abs() < 1e-9);
        }
    }
    // with identity mounting, X = +90 deg puts gravity on +y of the sensor
    let e = rig.expected_raw(0, &pose).unwrap();
    assert!(e.accel_ref_mps2[1] > 9.7, "{:?}", e.accel_ref_mps2);
    assert!(rig.sensor_from_world(0).is_some() && rig.sensor_from_world(99).is_none());
}

#[test]
fn paced_and_passive_ports() {
    use imurig_capture::sim::ClockMode;
    use std::io::{Read, Write};
    use std::time::Instant;

    // paced at 20x: a 1 s virtual wait takes about 50 ms of wall time
    let sim = SimHandle::new(SimRigConfig::default(), 4).unwrap();
    sim.lock()
        .unwrap()
        .set_clock_mode(ClockMode::Paced { speed: 20.0 });
    let mut base = sim.port("incl_base").unwrap();
    let wall = Instant::now();
    let lines = read_lines(&mut base, 10, Duration::from_secs(3));
    let w = wall.elapsed().as_secs_f64();
    assert_eq!(lines.len(), 10, "10 Hz stream");
    // Pacing is proven by the lower bound (it cannot run faster than 20x); no upper bound,
    // because a busy machine may run it arbitrarily slower.
    assert!(w > 0.03, "wall {w} s for 1 s virtual at 20x: not paced");

    // fast mode: a passive reader waits for another thread to drive the clock
    let sim = SimHandle::new(SimRigConfig::default(), 4).unwrap();
    let mut passive = sim.port("incl_fork").unwrap();
    passive.set_drives_clock(false);
    passive.set_timeout(Duration::from_millis(500));
    let driver = sim.clone();
    let h = std::thread::spawn(move || {
        for k in 1..=20 {
            std::thread::sleep(Duration::from_millis(2));
            driver.advance_to(k * 100_000_000).unwrap();
        }
    });
    let mut buf = [0u8; 64];
    let (n, t) = passive.read_timed(&mut buf).unwrap();
    assert!(n > 0 && t >= 100_000_000, "first line at {t}");
    h.join().unwrap();
    // nobody drives the clock now: the virtual timeout still applies once time moves
    let mut z = sim.port("z").unwrap();
    z.set_drives_clock(false);
    z.set_timeout(Duration::from_millis(10));
    z.write_all(b"9POS\r").unwrap();
    let d = sim.clone();
    let h = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(20));
        d.advance_to(3_000_000_000).unwrap();
    });
    assert!(z.read(&mut buf).is_err(), "no node 9: timed out");
    h.join().unwrap();
}
