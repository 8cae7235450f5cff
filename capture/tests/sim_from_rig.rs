//! The simulated rig built from a rig file (`SimRigConfig::from_rig_config`): the drivers
//! opened on it with `RigDrivers::open_sim` read every IMU of `examples/rigs/sim.toml`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use std::path::Path;
use std::time::Duration;

use imurig_capture::config::RigConfig;
use imurig_capture::rig_io::RigDrivers;
use imurig_capture::sim::{ImuPreset, SimHandle, SimRigConfig};

fn sim_toml() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml"))
        .unwrap()
}

fn rig() -> RigConfig {
    RigConfig::load(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rigs/sim.toml")).unwrap()
}

#[test]
fn sim_mirrors_the_rig_file() {
    let rig = rig();
    let cfg = SimRigConfig::from_rig_config(&rig).unwrap();
    let ids: Vec<&str> = cfg.imus.iter().map(|i| i.id.as_str()).collect();
    assert_eq!(ids, ["exls3-a", "exls3-b", "wavetrack1", "phone"]);
    assert_eq!(cfg.gravity_mps2, 9.8036);
    assert_eq!(cfg.latitude_deg, 44.4949);
    assert_eq!((cfg.x.node, cfg.y.node, cfg.z.node), (2, 1, 3));
    assert_eq!(cfg.x.counts_per_deg(), 1357.2);
    let presets: Vec<ImuPreset> = cfg.imus.iter().map(|i| i.preset).collect();
    assert_eq!(
        presets,
        [
            ImuPreset::Exls3,
            ImuPreset::Exls3,
            ImuPreset::WaveTrack,
            ImuPreset::GalaxyS4Mini
        ]
    );
    for (sim, spec) in cfg.imus.iter().zip(&rig.imu_specs) {
        assert_eq!(sim.sample_rate_hz, Some(spec.sample_rate_hz), "{}", sim.id);
        assert_eq!(sim.spec().accel_ranges_g, spec.accel_ranges_g, "{}", sim.id);
        assert_eq!(
            sim.spec().gyro_ranges_dps,
            spec.gyro_ranges_dps,
            "{}",
            sim.id
        );
        assert_eq!(sim.spec().adc_bits, spec.adc_bits, "{}", sim.id);
        assert_eq!(sim.accel_range_g, Some(spec.accel_range_g), "{}", sim.id);
        assert_eq!(
            sim.mounting_matrix,
            Some(spec.sensor_from_fixture),
            "{}",
            sim.id
        );
        assert!(sim.mounting_error_deg > 0.0);
        assert_eq!(sim.serial, spec.serial.clone().unwrap());
    }
    assert_eq!(cfg.imus[1].lever_arm_m[0], 0.03);
    assert!(cfg.imus[3].csv.is_some() && cfg.imus[3].streaming_at_start);
}

#[test]
fn drivers_read_every_imu_of_the_rig_file_on_the_simulator() {
    let rig = rig();
    let sim = SimHandle::from_rig(&rig, 11).unwrap();
    let mut drivers = RigDrivers::open_sim(&rig, &sim, None).unwrap();
    assert_eq!(drivers.imus.len(), 4);
    for (id, imu) in &mut drivers.imus {
        imu.start().unwrap();
        let mut az = 0.0;
        for _ in 0..5 {
            let r = imu
                .next_reading(Duration::from_secs(1))
                .unwrap()
                .unwrap_or_else(|| panic!("{id}: no reading"));
            az += r.accel_mps2[2] / 5.0;
        }
        // At home the fixture is level: |az| about 1 g (sign from the mounting:
        // wavetrack1 is upside down).
        assert!((az.abs() - 9.8).abs() < 0.8, "{id}: mean az {az}");
        if id == "wavetrack1" {
            assert!(az < 0.0, "upside-down mounting: az {az}");
        } else {
            assert!(az > 0.0, "{id}: az {az}");
        }
        assert_eq!(imu.stats().bad_frames, 0, "{id}: {:?}", imu.stats());
    }
    let truth = sim.truth().unwrap();
    let mut truth_ids: Vec<&str> = truth.imus.iter().map(|i| i.id.as_str()).collect();
    let mut rig_ids: Vec<&str> = rig.imus.iter().map(|i| i.id.as_str()).collect();
    truth_ids.sort_unstable();
    rig_ids.sort_unstable();
    assert_eq!(truth_ids, rig_ids);
    // The inclinometers of the file are served too.
    let fork = drivers.inclinometers.get_mut("fork").unwrap();
    assert!(fork.next_reading(Duration::from_secs(1)).unwrap().is_some());
}

#[test]
fn sim_table_overrides_apply_and_unknown_keys_are_refused() {
    let text = sim_toml()
        + "\n[sim]\nseed = 7\nbase_tilt_deg = [0.1, 0.2]\n\
           [sim.imus.exls3-b]\nclock_drift_ppm = 12.5\nmounting_error_deg = 0.0\n\
           [sim.axes.x]\nbacklash_deg = 0.05\n\
           [sim.faults]\nstream_stops = [{ imu = \"phone\", at_s = 3.0 }]\n";
    let rig = RigConfig::from_toml_str(&text, "sim-plus.toml").unwrap();
    let cfg = SimRigConfig::from_rig_config(&rig).unwrap();
    assert_eq!(cfg.base_tilt_deg, [0.1, 0.2]);
    assert_eq!(cfg.imus[1].clock_drift_ppm, Some(12.5));
    assert_eq!(cfg.imus[1].mounting_error_deg, 0.0);
    assert_eq!(cfg.x.backlash_deg, 0.05);
    assert_eq!(cfg.faults.stream_stop_time("phone"), Some(3.0));

    for bad in [
        "\n[sim]\nbase_tilt = [0.1, 0.2]\n",
        "\n[sim.imus.nope]\nbias_drift = false\n",
        "\n[sim.axes.w]\nbacklash_deg = 0.0\n",
    ] {
        let rig = RigConfig::from_toml_str(&(sim_toml() + bad), "bad.toml").unwrap();
        let err = SimRigConfig::from_rig_config(&rig).unwrap_err().to_string();
        assert!(err.contains("sim"), "{bad}: {err}");
    }
}

#[test]
fn what_the_simulator_cannot_model_is_refused() {
    let cases = [
        (
            sim_toml().replace(
                "order = [\"z\", \"x\", \"y\"]",
                "order = [\"z\", \"y\", \"x\"]",
            ),
            "chain.order",
        ),
        (
            sim_toml().replace("node = 2\n", "node = 2\ndirection = -1\n"),
            "axes.x.direction",
        ),
    ];
    for (text, field) in cases {
        let rig = RigConfig::from_toml_str(&text, "unsupported.toml").unwrap();
        let err = SimRigConfig::from_rig_config(&rig).unwrap_err().to_string();
        assert!(err.contains(field), "{field}: {err}");
    }
}

#[test]
fn documented_sim_table_example_is_accepted() {
    // The commented `[sim]` example at the end of sim.toml, uncommented, must load.
    let text = sim_toml();
    let start = text.find("# [sim]\n").expect("documented [sim] example");
    let example: String = text[start..]
        .lines()
        .map(|l| l.strip_prefix("# ").unwrap_or(l.trim_start_matches('#')))
        .collect::<Vec<_>>()
        .join("\n");
    let rig = RigConfig::from_toml_str(&(text.clone() + "\n" + &example), "doc.toml").unwrap();
    let cfg = SimRigConfig::from_rig_config(&rig).unwrap();
    assert_eq!(cfg.base_tilt_deg, [0.04, -0.025]);
    assert_eq!(cfg.faults.stall_time("x"), Some(120.0));
    assert_eq!(cfg.imus[1].clock_drift_ppm, Some(20.0));
}

#[test]
fn unknown_fault_knobs_and_out_of_range_rates_are_refused_naming_the_field() {
    let refused = |sim: &str| -> String {
        let text = sim_toml() + sim;
        match RigConfig::from_toml_str(&text, "faulty.toml") {
            Err(e) => e.to_string(),
            Ok(rig) => SimRigConfig::from_rig_config(&rig).unwrap_err().to_string(),
        }
    };
    // Misspelt knobs, at the top of [sim.faults] and inside a fault entry.
    for (sim, knob) in [
        ("\n[sim.faults]\ndrop_bytes_rate = 0.1\n", "drop_bytes_rate"),
        (
            "\n[sim.faults]\nstream_stops = [{ imu = \"phone\", at = 3.0 }]\n",
            "at",
        ),
        (
            "\n[sim.faults]\nstal = [{ axis = \"x\", at_s = 1.0 }]\n",
            "stal",
        ),
    ] {
        let e = refused(sim);
        assert!(
            e.starts_with("faulty.toml: [sim]") && e.contains(&format!("`{knob}`")),
            "{sim}: {e}"
        );
    }
    for (sim, field) in [
        (
            "\n[sim.faults]\ndrop_byte_rate = 1.5\n",
            "faults.drop_byte_rate",
        ),
        (
            "\n[sim.faults]\ngarble_byte_rate = -0.5\n",
            "faults.garble_byte_rate",
        ),
        (
            "\n[sim.faults]\ndrop_byte_rate = nan\n",
            "faults.drop_byte_rate",
        ),
        (
            "\n[sim.faults]\nreply_delay_ms = inf\n",
            "faults.reply_delay_ms",
        ),
        (
            "\n[sim.faults]\nstream_stops = [{ imu = \"nope\", at_s = 3.0 }]\n",
            "faults.stream_stops[0].imu",
        ),
        (
            "\n[sim.faults]\nstalls = [{ axis = \"x\", at_s = -1.0 }]\n",
            "faults.stalls[0].at_s",
        ),
        (
            "\n[sim.faults]\ndisconnects = [{ line = \"drive_z\", at_s = 1.0 }]\n",
            "faults.disconnects[0].line",
        ),
        (
            "\n[sim.imus.phone]\ndrop_sample_rate = 2.0\n",
            "imus.phone.drop_sample_rate",
        ),
        (
            "\n[sim.imus.phone]\nclock_drift_ppm = inf\n",
            "imus.phone.clock_drift_ppm",
        ),
        (
            "\n[sim]\nwobble_deg_at_250dps = -1.0\n",
            "wobble_deg_at_250dps",
        ),
        ("\n[sim.axes.x]\nbacklash_deg = nan\n", "x.backlash_deg"),
        (
            "\n[sim.inclinometer]\nnoise_deg = -0.1\n",
            "inclinometer.noise_deg",
        ),
    ] {
        let e = refused(sim);
        assert!(
            e.starts_with("faulty.toml: simulating this rig: ")
                && e.contains(&format!("{field}: expected")),
            "{sim}: {e}"
        );
    }
    // In range: accepted.
    let ok = sim_toml()
        + "\n[sim.faults]\ndrop_byte_rate = 1.0\nreply_delay_ms = 0.0\n\
           disconnects = [{ line = \"incl_fork\", at_s = 0.0 }]\n";
    let rig = RigConfig::from_toml_str(&ok, "ok.toml").unwrap();
    SimRigConfig::from_rig_config(&rig).unwrap();
}
