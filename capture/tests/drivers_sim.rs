//! The drivers against the simulator's devices (the same byte protocols): a check that both
//! sides read `docs/PROTOCOLS.md` the same way.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::Duration;

use imurig_capture::config::RigConfig;
use imurig_capture::drivers::faulhaber::{Axis, FaulhaberLine, LineOptions, shared};
use imurig_capture::drivers::imu::{ImuSource, Irf1Imu};
use imurig_capture::drivers::inclinometer::{DefaultParser, Inclinometer, LineParser};
use imurig_capture::rig_io::axis_params;
use imurig_capture::sim::inclinometer::SimInclinometer;
use imurig_capture::sim::{Device, InclinometerConfig, SimHandle, SimRigConfig};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rig() -> RigConfig {
    RigConfig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml")).unwrap()
}

fn opts() -> LineOptions {
    LineOptions {
        reply_timeout: Duration::from_millis(200),
        ..LineOptions::default()
    }
}

#[test]
fn drives_init_move_and_spin_on_the_simulator() {
    let cfg = rig();
    let sim = SimHandle::new(SimRigConfig::default(), 3).unwrap();
    let xy = shared(FaulhaberLine::new(
        Box::new(sim.port("xy").unwrap()),
        "drives_xy",
        opts(),
    ));
    let z_line = shared(FaulhaberLine::new(
        Box::new(sim.port("z").unwrap()),
        "drive_z",
        opts(),
    ));
    let x = Axis::new(xy.clone(), axis_params(&cfg, "x").unwrap());
    let y = Axis::new(xy, axis_params(&cfg, "y").unwrap());
    let z = Axis::new(z_line, axis_params(&cfg, "z").unwrap());
    x.init().unwrap();
    y.init().unwrap();
    z.init().unwrap();
    // Both tilt axes move at once on the shared line; arrival resolved per node.
    x.start_move_to(30.0).unwrap();
    y.start_move_to(-45.0).unwrap();
    let ax = x.wait_arrival(Duration::from_secs(30)).unwrap();
    let ay = y.wait_arrival(Duration::from_secs(30)).unwrap();
    assert!((ax - 30.0).abs() < 0.01, "x at {ax}");
    assert!((ay + 45.0).abs() < 0.01, "y at {ay}");
    assert!((x.position_deg().unwrap() - 30.0).abs() < 0.01);
    // Software limits: refused before sending.
    assert!(matches!(
        y.start_move_to(181.0),
        Err(imurig_capture::Error::Limit { .. })
    ));
    // Z spin and stop.
    let commanded = z.start_spin(250.0).unwrap();
    let rate = z.wait_rate(Duration::from_secs(30)).unwrap();
    assert!((rate - commanded).abs() < 1.0, "{rate} vs {commanded}");
    let stopped = z.stop_spin(Duration::from_secs(30)).unwrap();
    assert!(stopped.abs() < 1.0, "{stopped}");
    for a in [&x, &y, &z] {
        a.disable().unwrap();
    }
}

#[test]
fn inclinometer_reads_the_simulated_fork() {
    let sim = SimHandle::new(SimRigConfig::default(), 4).unwrap();
    let mut inc = Inclinometer::new(
        Box::new(sim.port("incl_fork").unwrap()),
        "fork",
        Box::new(DefaultParser),
        Duration::from_millis(500),
        2,
    );
    inc.stop_streaming().unwrap();
    let r = inc.read_once().unwrap();
    assert!(r.x_valid && r.y_valid, "{r:?}");
    // At home the fork is level to within the simulated offsets and base tilt.
    assert!(
        r.angle_x_rad.abs() < 2f64.to_radians() && r.angle_y_rad.abs() < 2f64.to_radians(),
        "{r:?}"
    );
    inc.start_streaming(10).unwrap();
    assert!(inc.next_reading(Duration::from_secs(1)).unwrap().is_some());
}

#[test]
fn irf1_imu_streams_and_changes_ranges_on_the_simulator() {
    let sim = SimHandle::new(SimRigConfig::default(), 5).unwrap();
    let mut imu = Irf1Imu::new(
        Box::new(sim.port("exls3").unwrap()),
        "exls3",
        Duration::from_millis(500),
        2,
    );
    let (model, serial) = imu.id().unwrap();
    assert!(
        !model.is_empty() && serial == "EXL-0001",
        "{model} {serial}"
    );
    imu.start().unwrap();
    let mut n = 0;
    let mut az = 0.0;
    while n < 50 {
        let r = imu
            .next_reading(Duration::from_secs(1))
            .unwrap()
            .expect("a sample");
        az += r.accel_mps2[2];
        n += 1;
    }
    // Home pose: +z up, about +1 g (scale and bias errors are a few percent at most).
    let az = az / f64::from(n);
    assert!((az - 9.8).abs() < 0.6, "mean az {az}");
    imu.set_ranges(Some(8), Some(1000)).unwrap();
    let r = imu.next_reading(Duration::from_secs(1)).unwrap().unwrap();
    let r = if r.accel_range_g == 8 {
        r
    } else {
        // a frame in flight before the stop
        imu.next_reading(Duration::from_secs(1)).unwrap().unwrap()
    };
    assert_eq!((r.accel_range_g, r.gyro_range_dps), (8, 1000));
    let s = imu.stats();
    assert_eq!(s.bad_frames, 0, "{s:?}");
    imu.stop().unwrap();
}

/// Every line the simulated inclinometer prints passes the drivers' strict parser.
#[test]
fn every_printed_line_passes_the_strict_driver_parser() {
    let cfg = InclinometerConfig {
        noise_deg: 0.3,
        stream_hz: 0.0,
        temperature_c: -4.3,
        ..InclinometerConfig::default()
    };
    let mut d = SimInclinometer::new(&cfg, 0, ChaCha8Rng::seed_from_u64(9));
    let mut both = 0;
    for i in 0..400 {
        let (a, b) = (f64::from(i) * 0.7, f64::from(i) * 0.31);
        let up = Vector3::new(a.sin() * b.cos(), a.cos() * b.cos(), b.sin());
        d.set_up(up.normalize());
        d.on_bytes(0, b"R\r");
        d.step(0);
        let mut bytes = Vec::new();
        d.poll_output(0, &mut bytes);
        let out = String::from_utf8(bytes).unwrap();
        let line = out.strip_suffix("\r\n").unwrap();
        let r = DefaultParser
            .parse(line)
            .unwrap_or_else(|| panic!("{line:?}"));
        let want = d.true_reading_deg();
        assert_eq!(r.x_valid, want[0].is_some(), "{line}");
        assert_eq!(r.y_valid, want[1].is_some(), "{line}");
        assert_eq!(r.temperature_c, Some(-4.3), "{line}");
        both += usize::from(r.x_valid && r.y_valid);
    }
    assert!(both > 50, "{both} lines with both axes");
}
