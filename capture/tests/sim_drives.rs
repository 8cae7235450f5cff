//! Simulated Faulhaber drives over raw protocol strings: replies, motion profile, arrival
//! notification, limits, velocity mode, errors.
// Tests: exact float values are set, not computed; scenario tests read top to bottom.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::float_cmp,
    clippy::too_many_lines,
    clippy::field_reassign_with_default
)]

mod sim_common;

use std::io::Write;
use std::time::Duration;

use imurig_capture::sim::{SimHandle, SimRigConfig};
use sim_common::{ask, move_to, read_lines, setup_xy, silent};

fn rig() -> SimHandle {
    SimHandle::new(SimRigConfig::default(), 11).unwrap()
}

#[test]
fn answer_modes_queries_and_errors() {
    let sim = rig();
    let mut xy = sim.port("xy").unwrap();
    // power-on: ANSW1, disabled; commands without value are not confirmed
    assert!(silent(&mut xy, "1SOR0").is_empty());
    assert_eq!(ask(&mut xy, "1GST"), "4", "disabled, target reached");
    assert_eq!(ask(&mut xy, "2M"), "Disabled");
    assert_eq!(ask(&mut xy, "2V100"), "Disabled");
    assert_eq!(ask(&mut xy, "1ANSW2"), "OK");
    assert_eq!(ask(&mut xy, "1EN"), "OK");
    assert_eq!(ask(&mut xy, "1GST"), "5");
    assert_eq!(ask(&mut xy, "1CONTMOD"), "OK");
    assert_eq!(ask(&mut xy, "1POS"), "0");
    assert_eq!(ask(&mut xy, "1TPOS"), "0");
    assert_eq!(ask(&mut xy, "1GV"), "0");
    assert_eq!(ask(&mut xy, "1GN"), "0");
    assert!(ask(&mut xy, "1VER").contains("MCBL"));
    assert_eq!(ask(&mut xy, "1XYZ"), "Unknown command");
    assert_eq!(ask(&mut xy, "1LA 100"), "Unknown command");
    assert_eq!(ask(&mut xy, "1LA"), "Invalid parameter");
    assert_eq!(
        ask(&mut xy, "1LAabc"),
        "Unknown command",
        "letters belong to the name"
    );
    assert_eq!(ask(&mut xy, "1LA12x"), "Invalid parameter");
    assert_eq!(ask(&mut xy, "1SP0"), "Invalid parameter");
    assert_eq!(ask(&mut xy, "1AC30001"), "Invalid parameter");
    assert_eq!(ask(&mut xy, "1ANSW3"), "Invalid parameter");
    assert_eq!(ask(&mut xy, "1POS5"), "Invalid parameter");
    assert_eq!(ask(&mut xy, "1LA2147483648"), "Overflow");
    assert_eq!(ask(&mut xy, "1la-5"), "OK", "case-insensitive");
    assert_eq!(ask(&mut xy, "1TPOS"), "-5");
    // node 2 is still in ANSW1: no confirmation, but errors and values answer
    assert!(silent(&mut xy, "2AC10").is_empty());
    assert_eq!(ask(&mut xy, "2FOO"), "Unknown command");
    assert_eq!(ask(&mut xy, "2POS"), "0");
    // ANSW0 still answers queries and errors
    assert!(silent(&mut xy, "2ANSW0").is_empty());
    assert_eq!(ask(&mut xy, "2GST"), "4");
    assert_eq!(ask(&mut xy, "2SP0"), "Invalid parameter");
    // broadcast: executed by all, answered by none
    assert!(silent(&mut xy, "HO100").is_empty());
    assert_eq!(ask(&mut xy, "1POS"), "100");
    assert_eq!(ask(&mut xy, "2POS"), "100");
    sim.advance_to(xy.now_ns().unwrap() + 100_000_000).unwrap();
    let deg = sim.lock().unwrap().joint_angles_deg();
    assert!(
        deg[0].abs() < 1e-12 && deg[1].abs() < 1e-12,
        "HO moves nothing: {deg:?}"
    );
    assert!(silent(&mut xy, "POS").is_empty());
    // unknown node: nobody answers
    assert!(silent(&mut xy, "7POS").is_empty());
}

#[test]
fn positioning_follows_the_trapezoid_and_notifies() {
    let sim = rig();
    let mut xy = sim.port("xy").unwrap();
    setup_xy(&mut xy, 20, 3000);
    // 122148 counts = 90 deg at 1357.2 counts/deg. AC=DEC=20 rev/s^2, SP=3000 rpm = 50 rev/s.
    // distance 40.716 rev: triangular profile (50 rev/s would need 125 rev): t = 2*sqrt(d/a)
    let target = 122_148_i64;
    let d_rev = target as f64 / 3000.0;
    let t_expected = 2.0 * (d_rev / 20.0).sqrt();
    assert_eq!(ask(&mut xy, &format!("2LA{target}")), "OK");
    assert_eq!(ask(&mut xy, "2NP"), "OK");
    let t0 = xy.now_ns().unwrap();
    assert_eq!(ask(&mut xy, "2M"), "OK");
    // sample POS along the move: first half follows x = a t^2 / 2
    let mut samples = Vec::new();
    for _ in 0..8 {
        sim.advance_to(xy.now_ns().unwrap() + 200_000_000).unwrap();
        let t = (xy.now_ns().unwrap() - t0) as f64 * 1e-9;
        let pos: f64 = ask(&mut xy, "2POS").parse().unwrap();
        samples.push((t, pos));
    }
    for w in samples.windows(2) {
        assert!(w[1].1 >= w[0].1, "position must not go back: {samples:?}");
    }
    for &(t, pos) in &samples {
        if t < t_expected / 2.0 - 0.01 {
            let ideal = 0.5 * 20.0 * 3000.0 * t * t;
            assert!(
                (pos - ideal).abs() < 0.02 * ideal + 200.0,
                "t={t}: pos {pos} vs {ideal}"
            );
        }
    }
    assert_eq!(
        ask(&mut xy, "2GST").parse::<u32>().unwrap() & 0b110,
        0b010,
        "moving, not reached"
    );
    let l = read_lines(&mut xy, 1, Duration::from_secs(20));
    assert_eq!(l, vec!["p"]);
    let t_arr = (xy.now_ns().unwrap() - t0) as f64 * 1e-9;
    assert!(
        (t_arr - t_expected).abs() < 0.1,
        "arrived after {t_arr} s, expected about {t_expected}"
    );
    let pos: i64 = ask(&mut xy, "2POS").parse().unwrap();
    assert!((pos - target).abs() <= 10, "pos {pos}");
    assert_eq!(
        ask(&mut xy, "2GST").parse::<u32>().unwrap() & 0b110,
        0b100,
        "reached, not moving"
    );
    let deg = sim.lock().unwrap().joint_angles_deg();
    assert!((deg[0] - 90.0).abs() < 0.02, "x at {deg:?}");
    assert!(deg[1].abs() < 1e-9, "y did not move");
    // LR is relative to the last target; node 1 (Y) moves independently
    assert!(move_to(&mut xy, 1, 1357) > 0.0);
    assert_eq!(ask(&mut xy, "1LR1357"), "OK");
    assert_eq!(ask(&mut xy, "1TPOS"), "2714");
}

#[test]
fn np_with_position_fires_when_passing() {
    let sim = rig();
    let mut xy = sim.port("xy").unwrap();
    setup_xy(&mut xy, 30, 3000);
    assert_eq!(ask(&mut xy, "1LA50000"), "OK");
    assert_eq!(ask(&mut xy, "1NP20000"), "OK");
    assert_eq!(ask(&mut xy, "1M"), "OK");
    assert_eq!(read_lines(&mut xy, 1, Duration::from_secs(10)), vec!["p"]);
    let pos: i64 = ask(&mut xy, "1POS").parse().unwrap();
    assert!(
        (20_000..30_000).contains(&pos),
        "passed 20000, now at {pos}"
    );
}

#[test]
fn limits_refuse_targets_outside() {
    let sim = rig();
    let mut xy = sim.port("xy").unwrap();
    setup_xy(&mut xy, 30, 3000);
    assert_eq!(ask(&mut xy, "2LL122148"), "OK");
    assert_eq!(ask(&mut xy, "2LL-122148"), "OK");
    assert_eq!(ask(&mut xy, "2LA130000"), "OK", "limits not yet enabled");
    assert_eq!(ask(&mut xy, "2APL1"), "OK");
    assert_eq!(ask(&mut xy, "2M"), "Limit", "loaded target now outside");
    assert_eq!(ask(&mut xy, "2LA-130000"), "Limit");
    assert_eq!(ask(&mut xy, "2LA100000"), "OK");
    assert_eq!(
        ask(&mut xy, "2LR30000"),
        "Limit",
        "relative to the last target"
    );
    assert_eq!(ask(&mut xy, "2TPOS"), "100000");
    assert_eq!(ask(&mut xy, "2LL0"), "Invalid parameter");
    // velocity mode stops at the limit
    assert_eq!(ask(&mut xy, "2V3000"), "OK");
    sim.advance_to(xy.now_ns().unwrap() + 5_000_000_000)
        .unwrap();
    let pos: i64 = ask(&mut xy, "2POS").parse().unwrap();
    assert!(pos <= 122_148 && pos > 120_000, "stopped at {pos}");
    assert_ne!(
        ask(&mut xy, "2GST").parse::<u32>().unwrap() & 8,
        0,
        "limit bit"
    );
    assert_eq!(ask(&mut xy, "2GV"), "0");
}

#[test]
fn z_velocity_mode_reaches_rate_and_notifies() {
    let sim = rig();
    let mut z = sim.port("z").unwrap();
    assert_eq!(ask(&mut z, "3ANSW2"), "OK");
    for c in ["SOR0", "CONTMOD", "EN", "AC50", "DEC50"] {
        assert_eq!(ask(&mut z, &format!("3{c}")), "OK");
    }
    // 583 rpm at the motor = 41.6 rpm at the output = 249.9 deg/s
    assert_eq!(ask(&mut z, "3NV583"), "OK");
    let t0 = z.now_ns().unwrap();
    assert_eq!(ask(&mut z, "3V583"), "OK");
    assert_eq!(ask(&mut z, "3GN"), "583");
    assert_eq!(read_lines(&mut z, 1, Duration::from_secs(5)), vec!["v"]);
    let t = (z.now_ns().unwrap() - t0) as f64 * 1e-9;
    let t_ideal = 583.0 / 60.0 / 50.0;
    assert!(
        (t - t_ideal).abs() < 0.02,
        "reached after {t}, expected {t_ideal}"
    );
    assert_eq!(ask(&mut z, "3GV"), "583");
    sim.advance_to(z.now_ns().unwrap() + 1_000_000_000).unwrap();
    let rate = sim.lock().unwrap().joint_rates_dps()[2];
    assert!(
        (rate - 583.0 / 60.0 / 14.0 * 360.0).abs() < 0.05,
        "rate {rate}"
    );
    // V0 decelerates to a stop, DI coasts
    assert_eq!(ask(&mut z, "3V0"), "OK");
    sim.advance_to(z.now_ns().unwrap() + 300_000_000).unwrap();
    assert_eq!(ask(&mut z, "3GV"), "0");
    assert_eq!(ask(&mut z, "3V1000"), "OK");
    sim.advance_to(z.now_ns().unwrap() + 1_000_000_000).unwrap();
    assert_eq!(ask(&mut z, "3DI"), "OK");
    sim.advance_to(z.now_ns().unwrap() + 100_000_000).unwrap();
    let gv: i64 = ask(&mut z, "3GV").parse().unwrap();
    assert!(gv > 0 && gv < 1000, "coasting at {gv}");
    assert_eq!(
        ask(&mut z, "3GST").parse::<u32>().unwrap() & 1,
        0,
        "disabled"
    );
}

#[test]
fn replies_take_the_configured_latency() {
    let sim = rig();
    let mut xy = sim.port("xy").unwrap();
    let t0 = xy.now_ns().unwrap();
    xy.write_all(b"1POS\r").unwrap();
    let mut buf = [0u8; 16];
    let (n, t) = xy.read_timed(&mut buf).unwrap();
    assert_eq!(&buf[..n], b"0\r\n");
    assert!(
        t - t0 >= 2_000_000 && t - t0 <= 3_000_000,
        "latency {} ns",
        t - t0
    );
}
