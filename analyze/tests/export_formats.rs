//! Every export format against its documented field layout: the output is parsed back and its
//! names, order and values are checked, and so is the target's own correction formula.
// Index loops walk matrix rows and columns; exact float equality is intended where a value
// is copied verbatim.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::needless_range_loop,
    clippy::float_cmp
)]

use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{Calibration, CalibrationMeta, Instrument};
use imurig_core::segment::WindowFlags;
use imurig_pipeline::export::{ExportArgs, ExportFormat, export, run_export};
use nalgebra::{Matrix3, Vector3};

fn calibration(instrument: Instrument, s: Matrix3<f64>, b: Vector3<f64>) -> Calibration {
    let mag = match instrument {
        Instrument::Accelerometer => 9.80665,
        Instrument::Gyroscope => 4.363,
    };
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let dirs = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
        [h, h, 0.0],
        [0.0, h, h],
        [h, 0.0, h],
    ];
    let obs: Vec<RigObservation> = dirs
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let r = Vector3::from(*d) * mag;
            RigObservation {
                label: format!("w{k}"),
                mean: s * r + b + Vector3::repeat(1e-5 * (k as f64 - 4.0)),
                cov_of_mean: Matrix3::identity() * 1e-10,
                reference: r,
                flags: WindowFlags::default(),
                context: imurig_core::fit::window_noise::WindowContext::default(),
            }
        })
        .collect();
    let range = if instrument == Instrument::Accelerometer {
        "4g"
    } else {
        "250dps"
    };
    let mut meta = CalibrationMeta::new("imu-7", instrument, range);
    meta.sessions = vec!["run1".into()];
    fit_rig(&meta, &obs, &RigOptions::default())
        .unwrap()
        .calibration
}

fn accel() -> Calibration {
    calibration(
        Instrument::Accelerometer,
        Matrix3::new(1.03, 0.02, -0.01, 0.005, 0.97, 0.015, -0.012, 0.008, 1.05),
        Vector3::new(0.21, -0.13, 0.32),
    )
}

fn gyro() -> Calibration {
    calibration(
        Instrument::Gyroscope,
        Matrix3::new(1.01, 0.004, 0.0, -0.003, 0.99, 0.006, 0.0, 0.002, 1.02),
        Vector3::new(0.004, -0.003, 0.002),
    )
}

/// A calibration with an exactly diagonal S (no misalignment), where the autopilots'
/// diagonal model is exact.
fn diagonal_accel() -> Calibration {
    let mut c = accel();
    let d = [1.03, 0.97, 1.05];
    for i in 0..3 {
        for j in 0..3 {
            c.s[i][j] = if i == j { d[i] } else { 0.0 };
            c.c[i][j] = if i == j { 1.0 / d[i] } else { 0.0 };
        }
    }
    c
}

fn data_lines(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

#[test]
fn ros_imu_calib_yaml_has_sm_and_bias_in_imu_calib_convention() {
    let cal = accel();
    let out = export(&cal, ExportFormat::Ros, 0).unwrap();
    let lines = data_lines(&out.text);
    assert_eq!(lines.len(), 2);
    let parse = |l: &str, key: &str| -> Vec<f64> {
        let rest = l
            .strip_prefix(&format!("{key}: ["))
            .unwrap()
            .strip_suffix(']')
            .unwrap();
        rest.split(',').map(|v| v.trim().parse().unwrap()).collect()
    };
    let sm = parse(lines[0], "SM");
    let bias = parse(lines[1], "bias");
    assert_eq!((sm.len(), bias.len()), (9, 3));
    for i in 0..3 {
        for j in 0..3 {
            assert_eq!(sm[3 * i + j], cal.c[i][j]);
        }
    }
    // imu_calib: corrected = SM * raw - bias must equal our C * (raw - b).
    let sm_m = Matrix3::from_row_slice(&sm);
    let raw = Vector3::new(0.5, -9.7, 1.2);
    let theirs = sm_m * raw - Vector3::from_row_slice(&bias);
    let ours = Vector3::from(cal.apply([raw[0], raw[1], raw[2]]));
    assert!((theirs - ours).norm() < 1e-12, "{theirs} vs {ours}");
    assert!(out.text.contains("corrected = SM * raw - bias"));
    assert!(out.warnings.is_empty());
    // Gyroscope: same layout, with a warning that imu_calib only applies it to the accelerometer.
    let g = export(&gyro(), ExportFormat::Ros, 0).unwrap();
    assert_eq!(g.warnings.len(), 1);
    assert!(g.text.contains("# WARNING: imu_calib"));
}

fn c_array(text: &str, name: &str) -> Vec<f64> {
    let start = text.find(&format!("static const float {name}")).unwrap();
    let body = &text[start..];
    let open = body.find('=').unwrap();
    let close = body.find(';').unwrap();
    body[open + 1..close]
        .replace(['{', '}'], " ")
        .split(',')
        .map(|v| v.trim().trim_end_matches('f').parse().unwrap())
        .collect()
}

#[test]
fn c_header_has_guard_convention_and_float_arrays() {
    let cal = accel();
    let out = export(&cal, ExportFormat::CHeader, 0).unwrap();
    let t = &out.text;
    let guard = "IMURIG_IMU_7_ACCEL_4G_H";
    let code: Vec<&str> = t.lines().filter(|l| l.starts_with('#')).collect();
    assert_eq!(code[0], format!("#ifndef {guard}"));
    assert_eq!(code[1], format!("#define {guard}"));
    assert_eq!(*code.last().unwrap(), format!("#endif /* {guard} */"));
    assert!(t.contains("calibrated = C * (raw - b), C = S^-1"));
    assert!(t.contains("m/s^2"));
    let c = c_array(t, "IMURIG_IMU_7_ACCEL_4G_C[3][3]");
    let b = c_array(t, "IMURIG_IMU_7_ACCEL_4G_B[3]");
    assert_eq!((c.len(), b.len()), (9, 3));
    for i in 0..3 {
        assert!(close(b[i], cal.b[i], 1e-8));
        for j in 0..3 {
            assert!(
                close(c[3 * i + j], cal.c[i][j], 1e-8),
                "{} vs {}",
                c[3 * i + j],
                cal.c[i][j]
            );
        }
    }
    assert!(t.contains(
        "static inline void imurig_imu_7_accel_4g_apply(const float raw[3], float out[3])"
    ));
}

#[test]
fn c_header_compiles_and_applies_the_correction_when_a_compiler_is_present() {
    let Some(cc) = ["cc", "gcc", "clang"].into_iter().find(|c| {
        std::process::Command::new(c)
            .arg("--version")
            .output()
            .is_ok()
    }) else {
        eprintln!("no C compiler: skipped");
        return;
    };
    let cal = accel();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("cal.h"),
        export(&cal, ExportFormat::CHeader, 0).unwrap().text,
    )
    .unwrap();
    std::fs::write(
        dir.path().join("main.c"),
        "#include <stdio.h>\n#include \"cal.h\"\n#include \"cal.h\"\nint main(void){const float raw[3]={0.5f,-9.7f,1.2f};float o[3];\
         imurig_imu_7_accel_4g_apply(raw,o);printf(\"%.6f %.6f %.6f\\n\",o[0],o[1],o[2]);return 0;}\n",
    )
    .unwrap();
    let exe = dir.path().join("t");
    let st = std::process::Command::new(cc)
        .args(["-std=c99", "-Wall", "-Werror", "-o"])
        .arg(&exe)
        .arg(dir.path().join("main.c"))
        .status()
        .unwrap();
    assert!(st.success());
    let out = std::process::Command::new(&exe).output().unwrap();
    let got: Vec<f64> = String::from_utf8(out.stdout)
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let want = cal.apply([0.5, -9.7, 1.2]);
    for k in 0..3 {
        assert!((got[k] - want[k]).abs() < 1e-4, "{got:?} vs {want:?}");
    }
}

fn px4_params(text: &str) -> Vec<(String, f64)> {
    data_lines(text)
        .iter()
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            assert_eq!(f.len(), 5, "{l}");
            assert_eq!((f[0], f[1], f[4]), ("1", "1", "9"), "{l}");
            (f[2].to_owned(), f[3].parse().unwrap())
        })
        .collect()
}

#[test]
fn px4_parameter_file_layout_and_convention() {
    let cal = accel();
    let out = export(&cal, ExportFormat::Px4, 0).unwrap();
    let p = px4_params(&out.text);
    let names: Vec<&str> = p.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "CAL_ACC0_XOFF",
            "CAL_ACC0_YOFF",
            "CAL_ACC0_ZOFF",
            "CAL_ACC0_XSCALE",
            "CAL_ACC0_YSCALE",
            "CAL_ACC0_ZSCALE"
        ]
    );
    for k in 0..3 {
        assert!(close(p[k].1, cal.b[k], 1e-15));
        assert!(close(p[3 + k].1, cal.c[k][k], 1e-15));
    }
    assert!(out.warnings.iter().any(|w| w.contains("misalignment")));
    assert!(
        out.text
            .contains("# WARNING: PX4 holds a diagonal scale only")
    );
    assert!(
        out.text
            .contains("# Vehicle-Id\tComponent-Id\tName\tValue\tType")
    );
    // With a diagonal S, PX4's (raw - OFF) .* SCALE equals our correction exactly.
    let d = diagonal_accel();
    let p = px4_params(&export(&d, ExportFormat::Px4, 0).unwrap().text);
    let raw = [0.4, -9.9, 0.8];
    let ours = d.apply(raw);
    for k in 0..3 {
        assert!(((raw[k] - p[k].1) * p[3 + k].1 - ours[k]).abs() < 1e-9);
    }
    // Gyroscope: offsets only, instance number in the name, and the dropped scale is said.
    let g = gyro();
    let out = export(&g, ExportFormat::Px4, 1).unwrap();
    let p = px4_params(&out.text);
    let names: Vec<&str> = p.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        ["CAL_GYRO1_XOFF", "CAL_GYRO1_YOFF", "CAL_GYRO1_ZOFF"]
    );
    assert!(close(p[2].1, g.b[2], 1e-12));
    assert!(
        out.warnings
            .iter()
            .any(|w| w.contains("no gyroscope scale"))
    );
    assert!(export(&g, ExportFormat::Px4, 4).is_err());
}

fn ardu_params(text: &str) -> Vec<(String, f64)> {
    data_lines(text)
        .iter()
        .map(|l| {
            let (n, v) = l.split_once(',').unwrap();
            (n.to_owned(), v.parse().unwrap())
        })
        .collect()
}

#[test]
fn ardupilot_parameter_file_layout_and_convention() {
    let cal = accel();
    let out = export(&cal, ExportFormat::Ardupilot, 0).unwrap();
    let p = ardu_params(&out.text);
    let names: Vec<&str> = p.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "INS_ACCOFFS_X",
            "INS_ACCOFFS_Y",
            "INS_ACCOFFS_Z",
            "INS_ACCSCAL_X",
            "INS_ACCSCAL_Y",
            "INS_ACCSCAL_Z"
        ]
    );
    for k in 0..3 {
        assert!(close(p[k].1, cal.b[k], 1e-8));
        assert!(close(p[3 + k].1, cal.c[k][k], 1e-8));
    }
    assert!(
        out.text
            .contains("# WARNING: ArduPilot holds a diagonal scale only")
    );
    let p2 = ardu_params(&export(&cal, ExportFormat::Ardupilot, 1).unwrap().text);
    assert_eq!(p2[0].0, "INS_ACC2OFFS_X");
    assert_eq!(p2[5].0, "INS_ACC2SCAL_Z");
    let g = export(&gyro(), ExportFormat::Ardupilot, 0).unwrap();
    let names: Vec<String> = ardu_params(&g.text).into_iter().map(|(n, _)| n).collect();
    // INS_GYR_CAL 0: ArduPilot keeps the offsets instead of re-estimating them at boot.
    assert_eq!(
        names,
        [
            "INS_GYROFFS_X",
            "INS_GYROFFS_Y",
            "INS_GYROFFS_Z",
            "INS_GYR_CAL"
        ]
    );
    assert_eq!(ardu_params(&g.text)[3].1, 0.0);
    assert!(g.warnings.iter().any(|w| w.contains("no gyroscope scale")));
    let g3 = ardu_params(&export(&gyro(), ExportFormat::Ardupilot, 2).unwrap().text);
    assert_eq!(g3[0].0, "INS_GYR3OFFS_X");
    // ArduPilot: (raw - OFFS) .* SCAL equals our correction for a diagonal S.
    let d = diagonal_accel();
    let p = ardu_params(&export(&d, ExportFormat::Ardupilot, 0).unwrap().text);
    let raw = [0.4, -9.9, 0.8];
    let ours = d.apply(raw);
    for k in 0..3 {
        assert!(((raw[k] - p[k].1) * p[3 + k].1 - ours[k]).abs() < 1e-7);
    }
}

#[test]
fn json_is_canonical_validated_and_round_trips() {
    let cal = gyro();
    let out = export(&cal, ExportFormat::Json, 0).unwrap();
    let back: Calibration = serde_json::from_str(&out.text).unwrap();
    // serde_json's default float parser may differ from the printed value in the last bit.
    assert_eq!(
        (
            &back.sensor_id,
            back.instrument,
            &back.range,
            &back.sessions
        ),
        (&cal.sensor_id, cal.instrument, &cal.range, &cal.sessions)
    );
    for i in 0..3 {
        assert!(close(back.b[i], cal.b[i], 1e-15));
        for j in 0..3 {
            assert!(
                close(back.s[i][j], cal.s[i][j], 1e-15) && close(back.c[i][j], cal.c[i][j], 1e-15)
            );
        }
    }
    assert_eq!(back.covariance.len(), 12);
    let v: serde_json::Value = serde_json::from_str(&out.text).unwrap();
    assert!(
        out.text.contains("\n  \"sensor_id\": \"imu-7\""),
        "pretty-printed"
    );
    let order: Vec<usize> = [
        "\"sensor_id\"",
        "\"instrument\"",
        "\"range\"",
        "\"method\"",
        "\"units\"",
        "\"convention\"",
        "\"S\"",
        "\"C\"",
        "\"b\"",
        "\"S_std\"",
        "\"b_std\"",
        "\"residual_rms\"",
        "\"windows_used\"",
        "\"sessions\"",
        "\"software_version\"",
        "\"covariance\"",
    ]
    .iter()
    .map(|k| out.text.find(k).unwrap())
    .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
    assert_eq!(v["units"], "rad/s");
    let mut bad = cal.clone();
    bad.c[0][1] += 0.01;
    assert!(
        export(&bad, ExportFormat::Json, 0)
            .unwrap_err()
            .to_string()
            .contains("inverse of S")
    );
    let mut bad = cal.clone();
    bad.convention = "raw = S^-1 * ref".into();
    assert!(export(&bad, ExportFormat::Ros, 0).is_err());
    let mut bad = cal;
    bad.units = "m/s^2".into();
    assert!(export(&bad, ExportFormat::Px4, 0).is_err());
}

#[test]
fn run_export_reads_the_file_and_writes_out() {
    let dir = tempfile::tempdir().unwrap();
    let cal = accel();
    let input = dir.path().join("cal.json");
    std::fs::write(&input, serde_json::to_string(&cal).unwrap()).unwrap();
    let out = dir.path().join("cal.parm");
    let r = run_export(&ExportArgs {
        calibration: input.clone(),
        format: ExportFormat::Ardupilot,
        out: Some(out.clone()),
        instance: 0,
        noise: None,
    })
    .unwrap();
    assert_eq!(r.path.as_deref(), Some(out.as_path()));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), r.text);
    std::fs::write(&input, "{\"S\": 1}").unwrap();
    let e = run_export(&ExportArgs {
        calibration: input,
        format: ExportFormat::Json,
        out: None,
        instance: 0,
        noise: None,
    })
    .unwrap_err();
    assert!(e.to_string().contains("cal.json"), "{e}");
}

const ALL_FORMATS: [ExportFormat; 5] = [
    ExportFormat::Ros,
    ExportFormat::CHeader,
    ExportFormat::Px4,
    ExportFormat::Ardupilot,
    ExportFormat::Json,
];

#[test]
fn non_finite_numbers_are_an_error_in_every_format_never_written() {
    type Spoil = fn(&mut Calibration);
    let spoils: [(&str, Spoil); 5] = [
        ("b", |c| c.b[1] = f64::NAN),
        ("residual_rms", |c| c.residual_rms = f64::NAN),
        ("S_std", |c| c.s_std[2][2] = f64::INFINITY),
        ("b_std", |c| c.b_std[0] = f64::NEG_INFINITY),
        ("covariance", |c| c.covariance[3][4] = f64::NAN),
    ];
    for (field, spoil) in spoils {
        let mut cal = accel();
        spoil(&mut cal);
        for format in ALL_FORMATS {
            let e = export(&cal, format, 0).unwrap_err().to_string();
            assert!(e.contains(field) && e.contains("finite"), "{format:?}: {e}");
        }
    }
}

#[test]
fn numbers_a_format_cannot_hold_are_an_error() {
    // b beyond a 32-bit float: fine as a double (ROS YAML, JSON), not as a C float or an
    // autopilot parameter.
    let mut cal = accel();
    cal.b = [1e39, 0.0, 0.0];
    for format in [
        ExportFormat::CHeader,
        ExportFormat::Px4,
        ExportFormat::Ardupilot,
    ] {
        let e = export(&cal, format, 0).unwrap_err().to_string();
        assert!(e.contains("32-bit float"), "{format:?}: {e}");
    }
    for format in [ExportFormat::Ros, ExportFormat::Json] {
        let out = export(&cal, format, 0).unwrap();
        assert!(!out.text.contains("inf") && !out.text.contains("NaN"));
    }
    // ROS writes bias = C * b: finite inputs whose product overflows.
    let mut cal = accel();
    cal.s = [[1e-300, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    cal.c = [[1e300, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    cal.b = [1e300, 0.0, 0.0];
    let e = export(&cal, ExportFormat::Ros, 0).unwrap_err().to_string();
    assert!(e.contains("bias = C * b") && e.contains("finite"), "{e}");
}

#[test]
fn a_sensor_id_unsafe_in_a_file_is_refused() {
    for id in ["imu\n#define X", "a/b", "imu 0", ""] {
        let mut cal = accel();
        cal.sensor_id = id.into();
        for format in ALL_FORMATS {
            let e = export(&cal, format, 0).unwrap_err().to_string();
            assert!(e.contains("sensor_id"), "{format:?}: {e}");
            assert!(!e.contains('\n'), "{e:?}");
        }
    }
}
