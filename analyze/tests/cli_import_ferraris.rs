//! The archived-data workflow through the binary: `import` the imucal annotated session (raw
//! counts, label column), then `fit --method ferraris`; the result must be imucal's published
//! calibration converted to our units (`reference/annotated_session_expected_cal.json`).

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

use std::path::PathBuf;
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
}

fn dataset(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../datasets/imucal_ferraris")
        .join(p)
}

fn mat(v: &serde_json::Value) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = v[i][j].as_f64().expect("number");
        }
    }
    m
}

fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            m[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    m
}

#[test]
fn import_then_ferraris_fit_reproduces_imucal() {
    let dir = tempfile::tempdir().expect("tmp");
    let session = dir.path().join("imucal.mcap");
    let csv = dataset("annotated_session.csv");
    let o = bin()
        .args(["import", csv.to_str().expect("path"), "--out"])
        .arg(&session)
        .args([
            "--rate",
            "204.8",
            "--columns",
            "label,_,ax,ay,az,gx,gy,gz",
            "--accel-unit",
            "counts:2048",
            "--gyro-unit",
            "counts:16.384",
            "--gravity",
            "9.81",
        ])
        .output()
        .expect("import");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let out = dir.path().join("cal");
    // imucal uses the whole labelled sections: no margins.
    let o = bin()
        .arg("fit")
        .arg(&session)
        .arg("--out")
        .arg(&out)
        .args(["--method", "ferraris", "--settle-s", "0", "--tail-s", "0"])
        .args(["--min-window-s", "0"])
        .output()
        .expect("fit");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(out.join(name)).expect("read")).expect("json")
    };
    let reference: serde_json::Value = serde_json::from_slice(
        &std::fs::read(dataset("reference/annotated_session_expected_cal.json")).expect("ref"),
    )
    .expect("json");
    let files: Vec<String> = read("summary.json")["calibrations"]
        .as_array()
        .expect("list")
        .iter()
        .map(|c| c["file"].as_str().expect("file").to_owned())
        .collect();
    assert_eq!(files.len(), 2, "{files:?}");
    // Accelerometer: our raw is counts / 2048 g, so S = K_a R_a * 9.80665 / 2048, b = b_a * that.
    let c_a = 9.80665 / 2048.0;
    let s_ref = mul(&mat(&reference["K_a"]), &mat(&reference["R_a"]));
    let accel = read(&files[0]);
    assert_eq!(accel["instrument"], "accelerometer");
    assert_eq!(accel["method"], "ferraris");
    let s = mat(&accel["S"]);
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (s[i][j] - s_ref[i][j] * c_a).abs() < 1e-9,
                "accel S[{i}][{j}] {} vs {}",
                s[i][j],
                s_ref[i][j] * c_a
            );
        }
        let b = accel["b"][i].as_f64().expect("b");
        let br = reference["b_a"][i].as_f64().expect("b_a") * c_a;
        assert!((b - br).abs() < 1e-9, "accel b[{i}] {b} vs {br}");
    }
    // Gyroscope: raw is counts / 16.384 deg/s in rad/s; S = -K_g R_g / 16.384 (positive turns),
    // up to imucal's g-sensitivity term (2.1e-4 relative, see datasets/README.md).
    let g_ref = mul(&mat(&reference["K_g"]), &mat(&reference["R_g"]));
    let gyro = read(&files[1]);
    assert_eq!(gyro["instrument"], "gyroscope");
    let s = mat(&gyro["S"]);
    for i in 0..3 {
        for j in 0..3 {
            let r = -g_ref[i][j] / 16.384;
            assert!(
                (s[i][j] - r).abs() < 5e-4,
                "gyro S[{i}][{j}] {} vs {r}",
                s[i][j]
            );
        }
        let b = gyro["b"][i].as_f64().expect("b");
        let br = (reference["b_g"][i].as_f64().expect("b_g") / 16.384).to_radians();
        assert!((b - br).abs() < 1e-9, "gyro b[{i}] {b} vs {br}");
    }
}
