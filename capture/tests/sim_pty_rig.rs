//! Serving a rig file's simulated devices on pseudo-terminals: the emitted rig TOML (the
//! file with its ports replaced by the pty paths) loads with `RigConfig`, and the real
//! drivers (`RigDrivers::open`, serial transport) read an inclinometer line and IMU frames.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use std::path::Path;
use std::time::Duration;

use imurig_capture::config::{PortSpec, RigConfig};
use imurig_capture::rig_io::RigDrivers;
use imurig_capture::sim::serve_rig_on_ptys;

#[test]
fn rig_file_on_ptys_loads_and_the_drivers_read_it() {
    let rig = RigConfig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml"))
        .unwrap();
    let server = serve_rig_on_ptys(&rig, 9).unwrap();
    let text = server.rig_toml().expect("full rig TOML").to_string();
    let cfg = RigConfig::from_toml_str(&text, "sim-on-ptys.toml").unwrap();
    assert!(!cfg.is_simulated());
    assert_eq!(cfg.imus.len(), rig.imus.len());
    assert_eq!(cfg.axes, rig.axes);
    assert_eq!(cfg.site, rig.site);
    let pts = |p: &PortSpec| matches!(p, PortSpec::Serial(s) if s.starts_with("/dev/pts/"));
    assert!(cfg.lines.values().all(|l| pts(&l.port)), "{text}");
    assert!(cfg.inclinometers.values().all(|i| pts(&i.port)), "{text}");
    assert!(cfg.imus.iter().all(|i| pts(&i.port)), "{text}");
    assert_eq!(
        cfg.lines["drives_xy"].port,
        PortSpec::Serial(server.path("xy").unwrap().display().to_string())
    );
    assert_eq!(
        cfg.imus[0].port,
        PortSpec::Serial(server.path("exls3-a").unwrap().display().to_string())
    );

    let mut drivers = RigDrivers::open(&cfg, None).unwrap();
    let fork = drivers.inclinometers.get_mut("fork").unwrap();
    fork.start_streaming(10).unwrap();
    let r = fork
        .next_reading(Duration::from_secs(3))
        .unwrap()
        .expect("an inclinometer line");
    assert!(r.x_valid && r.y_valid, "{r:?}");
    let imu = drivers.imus.get_mut("exls3-a").unwrap();
    imu.start().unwrap();
    let r = imu
        .next_reading(Duration::from_secs(3))
        .unwrap()
        .expect("an IMU frame");
    assert!((r.accel_mps2[2] - 9.8).abs() < 0.8, "{r:?}");
    assert_eq!(r.accel_range_g, 2);
    imu.stop().unwrap();
    drop(drivers);
    server.stop();
}

#[test]
fn snippet_completed_with_the_rest_of_sim_toml_loads() {
    use imurig_capture::sim::{SimRigConfig, serve_on_ptys};
    let server = serve_on_ptys(SimRigConfig::default(), 4).unwrap();
    let snippet = server.rig_toml_snippet().to_string();
    // The rest of sim.toml: everything but the devices, the axes on the snippet's lines.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml"),
    )
    .unwrap();
    let mut rest: toml::Table = toml::from_str(&text).unwrap();
    for key in ["lines", "inclinometers", "imus"] {
        rest.remove(key);
    }
    let axes = rest["axes"].as_table().cloned().unwrap();
    let mut axes = axes;
    for (name, line) in [("x", "xy"), ("y", "xy"), ("z", "z")] {
        axes[name].as_table_mut().unwrap()["line"] = toml::Value::String(line.into());
    }
    rest.insert("axes".into(), toml::Value::Table(axes));
    let full = toml::to_string(&rest).unwrap() + "\n" + &snippet;
    let cfg =
        RigConfig::from_toml_str(&full, "snippet.toml").unwrap_or_else(|e| panic!("{e}\n{full}"));
    let ids: Vec<&str> = cfg.imus.iter().map(|i| i.id.as_str()).collect();
    assert_eq!(ids, ["wavetrack", "exls3", "s4mini"]);
    // what the snippet says is what the simulator serves
    let exls3 = cfg.imu("exls3").unwrap();
    assert_eq!(exls3.sample_rate_hz, 200.0);
    // the snippet's mounting is the simulator's nominal mounting
    let nominal = server.handle().truth().unwrap().imus[1].nominal_sensor_from_fixture;
    for (a, b) in exls3
        .sensor_from_fixture
        .iter()
        .flatten()
        .zip(nominal.iter().flatten())
    {
        assert!(
            (a - b).abs() < 1e-9,
            "{:?} vs {nominal:?}",
            exls3.sensor_from_fixture
        );
    }
    assert_eq!(
        cfg.imu("s4mini").unwrap().protocol,
        imurig_capture::config::ImuProtocol::Irf1
    );
    let sim = SimRigConfig::from_rig_config(&cfg).unwrap();
    assert_eq!(sim.imus[1].spec().accel_ranges_g, vec![2, 4, 8, 16]);
    server.stop();
}
