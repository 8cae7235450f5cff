//! The Kalibr and `OpenVINS` exports read an `imurig.noise/1` file (`docs/NOISE.md`): their
//! noise values are the file's (largest axis), they are refused without one, and the binary
//! prints every format to stdout exactly once (also the `ArduPilot` gyro `INS_GYR_CAL,0`).
// Tests: a panic is a failure; exact float equality is intended where a value is copied.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use std::path::Path;
use std::process::Command;

use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{Calibration, CalibrationMeta, Instrument};
use imurig_core::segment::WindowFlags;
use imurig_pipeline::export::{ExportFormat, export, export_with_noise, read_calibration};
use imurig_pipeline::noise_file::NoiseFile;
use nalgebra::{Matrix3, Vector3};

fn calibration(instrument: Instrument) -> Calibration {
    let (mag, range) = match instrument {
        Instrument::Accelerometer => (9.80665, "4g"),
        Instrument::Gyroscope => (4.363, "250dps"),
    };
    let s = Matrix3::new(1.02, 0.001, 0.0, 0.0, 0.99, 0.002, 0.0, 0.0, 1.01);
    let b = Vector3::new(0.01, -0.02, 0.03);
    let obs: Vec<RigObservation> = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ]
    .iter()
    .enumerate()
    .map(|(k, d)| {
        let r = Vector3::from(*d) * mag;
        RigObservation {
            label: format!("w{k}"),
            mean: s * r + b,
            cov_of_mean: Matrix3::identity() * 1e-10,
            reference: r,
            flags: WindowFlags::default(),
            context: imurig_core::fit::window_noise::WindowContext::default(),
        }
    })
    .collect();
    let meta = CalibrationMeta::new("exls3-a", instrument, range);
    fit_rig(&meta, &obs, &RigOptions::default())
        .unwrap()
        .calibration
}

/// A noise file as `docs/NOISE.md` documents it (the `noise` command's output format), with
/// a second gyro range and keys this reader does not know.
const NOISE: &str = r#"{
  "format": "imurig.noise/1",
  "density_convention": "two-sided",
  "units": {"accel": "m/s^2", "gyro": "rad/s"},
  "source": "allan",
  "entries": [
    {"sensor": "exls3-a", "instrument": "accel", "range": 4.0,
     "sample_rate_hz": 200.0, "duration_s": 7200.0,
     "axes": {
       "x": {"N": {"value": 1.1e-3, "std": 1e-5}, "B": null, "K": {"value": 2.0e-5, "std": 1e-6}, "R": null, "Q": null, "tau_c_s": null},
       "y": {"N": {"value": 1.3e-3, "std": 1e-5}, "B": null, "K": {"value": 2.5e-5, "std": 1e-6}, "R": null, "Q": null, "tau_c_s": null},
       "z": {"N": {"value": 1.2e-3, "std": 1e-5}, "B": null, "K": {"value": 2.2e-5, "std": 1e-6}, "R": null, "Q": null, "tau_c_s": null}}},
    {"sensor": "exls3-a", "instrument": "gyro", "range": 250.0,
     "sample_rate_hz": 200.0, "duration_s": 7200.0,
     "axes": {
       "x": {"N": {"value": 1.7e-4, "std": 1e-6}, "K": {"value": 1.9e-6, "std": 1e-7}},
       "y": {"N": {"value": 1.6e-4, "std": 1e-6}, "K": {"value": 2.1e-6, "std": 1e-7}},
       "z": {"N": {"value": 1.5e-4, "std": 1e-6}, "K": {"value": 1.8e-6, "std": 1e-7}}}},
    {"sensor": "exls3-a", "instrument": "gyro", "range": 2000.0,
     "sample_rate_hz": 200.0, "duration_s": 7200.0,
     "axes": {
       "x": {"N": {"value": 9e-4}, "K": {"value": 9e-6}},
       "y": {"N": {"value": 9e-4}, "K": {"value": 9e-6}},
       "z": {"N": {"value": 9e-4}, "K": {"value": 9e-6}}}}
  ]
}"#;

fn noise(dir: &Path) -> (std::path::PathBuf, NoiseFile) {
    let p = dir.join("noise.json");
    std::fs::write(&p, NOISE).unwrap();
    let n = NoiseFile::read(&p).unwrap();
    (p, n)
}

/// `key: value` lines of a flat YAML map (comments cut), as the `yaml.safe_load` of Kalibr sees them.
fn yaml_value(text: &str, key: &str) -> String {
    text.lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .find_map(|l| l.strip_prefix(&format!("{key}:")))
        .unwrap_or_else(|| panic!("no {key} in\n{text}"))
        .trim()
        .to_owned()
}

#[test]
fn kalibr_values_are_the_noise_files_largest_axis() {
    let dir = tempfile::tempdir().unwrap();
    let (_, n) = noise(dir.path());
    let gyro = calibration(Instrument::Gyroscope);
    let out = export_with_noise(&gyro, ExportFormat::Kalibr, 0, Some(&n)).unwrap();
    let num = |k: &str| yaml_value(&out.text, k).parse::<f64>().unwrap();
    assert_eq!(num("accelerometer_noise_density"), 1.3e-3);
    assert_eq!(num("accelerometer_random_walk"), 2.5e-5);
    // The gyro calibration's own range (250 dps) picks among the two gyro entries.
    assert_eq!(num("gyroscope_noise_density"), 1.7e-4);
    assert_eq!(num("gyroscope_random_walk"), 2.1e-6);
    assert_eq!(num("update_rate"), 200.0);
    assert_eq!(yaml_value(&out.text, "rostopic"), "/imu/exls3_a");

    // The accelerometer calibration cannot tell the two gyro ranges apart: refused, named.
    let accel = calibration(Instrument::Accelerometer);
    let e = export_with_noise(&accel, ExportFormat::Kalibr, 0, Some(&n))
        .unwrap_err()
        .to_string();
    assert!(e.contains("ranges 250, 2000"), "{e}");

    let ov = export_with_noise(&gyro, ExportFormat::OpenVins, 0, Some(&n)).unwrap();
    assert!(ov.text.starts_with("%YAML:1.0\n"), "{}", ov.text);
    assert!(ov.text.contains("\nimu0:\n  T_i_b:\n"), "{}", ov.text);
    let inner = |k: &str| yaml_value(&ov.text, k);
    assert_eq!(
        inner("gyroscope_noise_density").parse::<f64>().unwrap(),
        1.7e-4
    );
    assert_eq!(inner("model"), "\"kalibr\"");
    for k in ["Tw", "R_IMUtoGYRO", "Ta", "R_IMUtoACC", "Tg", "time_offset"] {
        assert!(ov.text.contains(&format!("\n  {k}:")), "{k}");
    }
}

#[test]
fn vio_formats_are_refused_without_a_noise_file() {
    for f in [ExportFormat::Kalibr, ExportFormat::OpenVins] {
        let e = export(&calibration(Instrument::Gyroscope), f, 0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--noise") && e.contains("imurig.noise/1") && e.contains("docs/NOISE.md"),
            "{e}"
        );
    }
}

#[test]
fn the_binary_prints_each_format_once() {
    let dir = tempfile::tempdir().unwrap();
    let (noise_path, _) = noise(dir.path());
    let cal_path = dir.path().join("gyro.json");
    let gyro = calibration(Instrument::Gyroscope);
    std::fs::write(&cal_path, serde_json::to_string(&gyro).unwrap()).unwrap();
    for format in [
        "ros",
        "c-header",
        "px4",
        "ardupilot",
        "json",
        "kalibr",
        "openvins",
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
            .args(["export", cal_path.to_str().unwrap(), "--format", format])
            .args(["--noise", noise_path.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{format}: {o:?}");
        let stdout = String::from_utf8(o.stdout).unwrap();
        let lib = match format {
            "ros" => ExportFormat::Ros,
            "c-header" => ExportFormat::CHeader,
            "px4" => ExportFormat::Px4,
            "ardupilot" => ExportFormat::Ardupilot,
            "json" => ExportFormat::Json,
            "kalibr" => ExportFormat::Kalibr,
            _ => ExportFormat::OpenVins,
        };
        let n = NoiseFile::read(&noise_path).unwrap();
        // The calibration as the binary reads it (JSON round trip).
        let read = read_calibration(&cal_path).unwrap();
        let want = export_with_noise(&read, lib, 0, Some(&n)).unwrap();
        assert_eq!(stdout, want.text, "{format}: printed once, as rendered");
        if format == "json" {
            let v: serde_json::Value = serde_json::from_str(&stdout).expect("one JSON document");
            assert_eq!(v["sensor_id"], "exls3-a");
        }
        if format == "ardupilot" {
            assert!(stdout.lines().any(|l| l == "INS_GYR_CAL,0"), "{stdout}");
        }
        let stderr = String::from_utf8(o.stderr).unwrap();
        for w in &want.warnings {
            assert_eq!(stderr.matches(w.as_str()).count(), 1, "{format}: {stderr}");
        }
    }
    // Without --noise, kalibr is exit 2 with the reason.
    let o = Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
        .args(["export", cal_path.to_str().unwrap(), "--format", "kalibr"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--noise"));
}
