//! Rig configuration: the example files parse, values land where they should, and mistakes
//! are reported with the file and the field.
#![allow(clippy::unwrap_used, clippy::expect_used)]
// Mountings parsed from axis maps are exact: compared exactly on purpose.
#![allow(clippy::float_cmp)]

use std::path::{Path, PathBuf};

use imurig_capture::config::Error;
use imurig_capture::config::{ImuProtocol, PortSpec, RigConfig};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs")
}

#[test]
fn every_example_rig_file_parses() {
    let mut n = 0;
    for entry in std::fs::read_dir(examples()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let cfg = RigConfig::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(!cfg.name.is_empty());
            assert_eq!(cfg.source_path, path);
            assert!(!cfg.source_text.is_empty());
            n += 1;
        }
    }
    assert!(n >= 2, "expected thesis.toml and sim.toml, found {n} files");
}

#[test]
fn thesis_rig_values() {
    let cfg = RigConfig::load(examples().join("thesis.toml")).unwrap();
    assert_eq!(cfg.axes.x.line, cfg.axes.y.line, "X and Y share one line");
    assert_eq!((cfg.axes.y.node, cfg.axes.x.node), (1, 2));
    assert!((cfg.axes.x.counts_per_degree() - 1357.2).abs() < 1e-12);
    // Z: counts per degree from the gear: 4096 * 14 / 360.
    assert!((cfg.axes.z.counts_per_degree() - 4096.0 * 14.0 / 360.0).abs() < 1e-9);
    assert_eq!(cfg.limits_deg("x"), Some((-90.0, 90.0)));
    assert_eq!(cfg.limits_deg("y"), Some((-90.0, 180.0)));
    assert_eq!(cfg.chain.order, ["z", "x", "y"]);
    assert!((cfg.motion.tolerance_deg - 0.02).abs() < 1e-12);
    assert_eq!(cfg.loop_inclinometer().map(|(n, _)| n), Some("fork"));
    assert_eq!(
        cfg.lines["drives_xy"].port,
        PortSpec::Serial("/dev/ttyUSB0".into())
    );
    let wt = cfg.imu("wavetrack1").unwrap();
    assert_eq!(wt.accel_ranges_g, [2, 6, 8]);
    assert_eq!(wt.adc_bits, 10);
    assert!((wt.accel_lsb_per_g - 256.0).abs() < 1e-12);
    assert!(!cfg.is_simulated());
    let names = cfg.device_names();
    for n in ["drives_xy", "drive_z", "fork", "base", "wavetrack1"] {
        assert!(names.contains(&n.to_string()), "{names:?}");
    }
}

#[test]
fn sim_rig_has_four_mixed_imus() {
    let cfg = RigConfig::load(examples().join("sim.toml")).unwrap();
    assert!(cfg.is_simulated());
    assert_eq!(cfg.imu_specs.len(), 4);
    let models: std::collections::BTreeSet<_> =
        cfg.imu_specs.iter().map(|s| s.model.as_str()).collect();
    assert!(models.len() >= 3, "{models:?}");
    let b = cfg.imu("exls3-b").unwrap();
    assert_eq!(
        b.sensor_from_fixture,
        [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    );
    assert_eq!(b.mounting_csv(), "0,1,0,-1,0,0,0,0,1");
    // Preset defaults filled in.
    assert_eq!(b.gyro_ranges_dps, [250, 500, 1000, 2000]);
    assert_eq!(b.protocol, ImuProtocol::Irf1);
    assert!((b.accel_lsb_per_g - 16384.0).abs() < 1e-9);
    let phone = cfg.imu("phone").unwrap();
    assert_eq!(phone.protocol, ImuProtocol::Csv);
    assert!(phone.csv.is_some());
    let wt = cfg.imu("wavetrack1").unwrap();
    assert_eq!(wt.sensor_from_fixture[2], [0.0, 0.0, -1.0]);
}

fn thesis_text() -> String {
    std::fs::read_to_string(examples().join("thesis.toml")).unwrap()
}

fn config_error(text: &str) -> String {
    match RigConfig::from_toml_str(text, "bad-rig.toml") {
        Err(Error::Invalid { path, problem }) => {
            assert_eq!(path, Path::new("bad-rig.toml"));
            problem.to_string()
        }
        Err(Error::Parse { path, source }) => {
            assert_eq!(path, Path::new("bad-rig.toml"));
            source.to_string()
        }
        other => panic!("expected a rig file error, got {other:?}"),
    }
}

#[test]
fn unknown_keys_are_errors() {
    let text = thesis_text().replace("gear_ratio = 14", "gear_ratio = 14\ngear_ration = 14");
    let msg = config_error(&text);
    assert!(msg.contains("gear_ration"), "{msg}");
}

#[test]
fn inconsistent_values_name_the_field() {
    let cases: Vec<(String, &str)> = vec![
        (
            thesis_text().replace("line = \"drive_z\"", "line = \"drive_q\""),
            "axes.z.line",
        ),
        (thesis_text().replace("node = 2", "node = 1"), "axes.y.node"),
        (
            thesis_text().replace("gravity_mps2 = 9.8036", "gravity_mps2 = 98.036"),
            "site.gravity_mps2",
        ),
        (
            thesis_text().replace("accel_range_g = 2", "accel_range_g = 4"),
            "accel_range_g",
        ),
        (
            thesis_text().replace(
                "mounting = \"x=+x y=+y z=+z\"",
                "mounting = \"x=+y y=+x z=+z\"",
            ),
            "determinant",
        ),
        (
            thesis_text().replace(
                "mounting = \"x=+x y=+y z=+z\"",
                "mounting = \"x=+x y=+x z=+z\"",
            ),
            "mounting",
        ),
        (
            thesis_text().replace("protocol = \"irf1\"", "protocol = \"csv\""),
            "csv",
        ),
        (
            thesis_text().replace("order = [\"z\", \"x\", \"y\"]", "order = [\"z\", \"x\"]"),
            "chain.order",
        ),
        (
            thesis_text().replace("port = \"/dev/ttyUSB3\"", "port = \"/dev/ttyUSB2\""),
            "already used",
        ),
        (
            thesis_text().replace("port = \"/dev/ttyUSB1\"", "port = \"udp://x:1\""),
            "scheme",
        ),
        (
            thesis_text().replace("port = \"/dev/ttyUSB1\"", "port = \"tcp://host\""),
            "tcp://host:port",
        ),
        (
            thesis_text().replace(
                "min_deg = -90.0\nmax_deg = 90.0",
                "min_deg = 10.0\nmax_deg = 90.0",
            ),
            "home pose",
        ),
        (thesis_text().replace("sp = 200", "sp = 0"), "sp"),
        (
            thesis_text().replace("max_rate_dps = 1000.0", "max_rate_dps = 5000.0"),
            "max_rate_dps",
        ),
        (
            thesis_text().replace("id = \"wavetrack1\"", "id = \"Wave Track\""),
            "id",
        ),
        (
            thesis_text().replace("y_axis = \"+y\"", "y_axis = \"+x\""),
            "perpendicular",
        ),
        (
            thesis_text().replace("mounted_on = \"base\"", "mounted_on = \"floor\""),
            "mounted_on",
        ),
    ];
    for (text, want) in cases {
        let msg = config_error(&text);
        assert!(msg.contains(want), "expected `{want}` in: {msg}");
    }
}

#[test]
fn ports_parse() {
    assert_eq!(PortSpec::parse("sim").unwrap(), PortSpec::Sim);
    assert_eq!(
        PortSpec::parse("tcp://10.0.0.2:5000").unwrap(),
        PortSpec::Tcp("10.0.0.2:5000".into())
    );
    assert_eq!(
        PortSpec::parse("/dev/pts/7").unwrap(),
        PortSpec::Serial("/dev/pts/7".into())
    );
    assert!(PortSpec::parse("tcp://h:0").is_err());
    assert!(PortSpec::parse("").is_err());
    assert_eq!(PortSpec::Tcp("h:1".into()).to_string(), "tcp://h:1");
}

#[test]
fn drivers_open_from_config_through_an_opener() {
    use imurig_capture::rig_io::RigDrivers;
    use std::collections::BTreeMap;
    use std::os::unix::net::UnixStream;
    let cfg = RigConfig::load(examples().join("sim.toml")).unwrap();
    let mut peers: BTreeMap<String, UnixStream> = BTreeMap::new();
    let mut opener = |device: &str, port: &PortSpec, _baud: u32| {
        assert_eq!(*port, PortSpec::Sim);
        let (a, b) = UnixStream::pair().unwrap();
        peers.insert(device.to_string(), b);
        Ok(Box::new(a) as Box<dyn imurig_capture::drivers::Transport>)
    };
    let rig = RigDrivers::open_with(&cfg, None, &mut opener).unwrap();
    assert_eq!(rig.imus.len(), 4);
    assert_eq!(rig.inclinometers.len(), 2);
    assert_eq!(rig.lines.len(), 2);
    assert_eq!(rig.x.params().node, 2);
    assert_eq!(rig.y.params().limits_deg, Some((-90.0, 180.0)));
    assert_eq!(peers.len(), 8);
    // A real-port open of a sim rig is refused with a clear message.
    let err = RigDrivers::open(&cfg, None).err().unwrap();
    assert!(err.to_string().contains("--sim"), "{err}");
}

#[test]
fn sim_table_is_passed_through_unparsed() {
    let text = std::fs::read_to_string(examples().join("sim.toml")).unwrap()
        + "\n[sim]\nseed = 7\nbase_tilt_deg = [0.04, -0.025]\n";
    let cfg = RigConfig::from_toml_str(&text, "sim-plus.toml").unwrap();
    let sim = cfg.sim.unwrap();
    assert_eq!(sim["seed"].as_integer(), Some(7));
    assert!(
        RigConfig::load(examples().join("thesis.toml"))
            .unwrap()
            .sim
            .is_none()
    );
}

#[test]
fn ids_and_device_names_outside_the_safe_set_are_refused_naming_them() {
    for (from, to, field) in [
        ("id = \"wavetrack1\"", "id = \"wave\\ntrack\"", "imus[0].id"),
        ("id = \"wavetrack1\"", "id = \"wave\\ttrack\"", "imus[0].id"),
        ("id = \"wavetrack1\"", "id = \"a/b\"", "imus[0].id"),
        ("id = \"wavetrack1\"", "id = \"\"", "imus[0].id"),
        ("id = \"wavetrack1\"", "id = \"w\\u0007\"", "imus[0].id"),
        ("[lines.drive_z]", "[lines.\"drive z\"]", "device name"),
        (
            "[inclinometers.fork]",
            "[inclinometers.\"fo/rk\"]",
            "device name",
        ),
    ] {
        let text = thesis_text().replace(from, to);
        let text = if from.starts_with("[lines") {
            text.replace("line = \"drive_z\"", "line = \"drive z\"")
        } else {
            text
        };
        let msg = config_error(&text);
        assert!(msg.starts_with(field), "{to}: {msg}");
        assert!(msg.contains("A-Z a-z 0-9 _ -"), "{to}: {msg}");
        assert!(!msg.contains('\n') && !msg.contains('\t'), "{msg:?}");
    }
    let long = format!("id = \"{}\"", "w".repeat(65));
    let msg = config_error(&thesis_text().replace("id = \"wavetrack1\"", &long));
    assert!(
        msg.starts_with("imus[0].id") && msg.contains("too long"),
        "{msg}"
    );
    // 64 characters are fine.
    let ok = format!("id = \"{}\"", "w".repeat(64));
    RigConfig::from_toml_str(
        &thesis_text().replace("id = \"wavetrack1\"", &ok),
        "ok.toml",
    )
    .unwrap();
}

#[test]
fn spin_rate_limits_must_be_positive_and_finite() {
    for v in ["-100.0", "nan", "inf", "0.0"] {
        let text = thesis_text().replace("max_rate_dps = 1000.0", &format!("max_rate_dps = {v}"));
        let msg = config_error(&text);
        assert!(msg.starts_with("axes.z.max_rate_dps"), "{v}: {msg}");
    }
}

#[test]
fn datasheet_noise_comes_from_the_file_or_the_preset() {
    // thesis.toml states the wave_track figures explicitly; sim.toml leaves them to the preset.
    let thesis = RigConfig::load(examples().join("thesis.toml")).unwrap();
    let sim = RigConfig::load(examples().join("sim.toml")).unwrap();
    let from_file = thesis.imu_specs[0].noise;
    let preset = sim
        .imu_specs
        .iter()
        .find(|s| s.model == "wave_track")
        .unwrap()
        .noise;
    let (a, b) = (from_file.gyro.unwrap(), preset.gyro.unwrap());
    for (x, y) in [(a.n, b.n), (a.b, b.b), (a.k, b.k)] {
        assert!((x - y).abs() <= 1e-4 * y, "{x} vs {y}");
    }
    assert!(from_file.accel.is_some() && a.tau_s.is_some());
    // a bad value is refused
    let bad = thesis_text().replace("B = 4.9033e-4", "B = -1.0");
    assert!(RigConfig::from_toml_str(&bad, "bad.toml").is_err());
}

#[test]
fn failed_checks_are_typed_with_their_values() {
    use imurig_capture::config::{ImuProblem, Problem};
    let problem = |text: String| match RigConfig::from_toml_str(&text, "bad-rig.toml") {
        Err(Error::Invalid { problem, .. }) => problem,
        other => panic!("expected a failed check, got {other:?}"),
    };
    assert_eq!(
        problem(thesis_text().replace("node = 2", "node = 1")),
        Problem::NodeTwice {
            axis: "y",
            node: 1,
            line: "drives_xy".into()
        }
    );
    assert_eq!(
        problem(thesis_text().replace("gravity_mps2 = 9.8036", "gravity_mps2 = 98.036")),
        Problem::Gravity { got: 98.036 }
    );
    match problem(thesis_text().replace("accel_range_g = 2", "accel_range_g = 4")) {
        Problem::Imu {
            problem: ImuProblem::AccelRange { range: 4, .. },
            ..
        } => {}
        other => panic!("expected the accel range check, got {other:?}"),
    }
}
