//! Real data: imucal's annotated Ferraris session (MaD-Lab Erlangen, MIT license), raw counts at
//! 204.8 Hz, segmented by its `part` column. Our `ferraris` fit must reproduce imucal's
//! published result (`reference/annotated_session_expected_cal.json`) after converting
//! conventions.
//!
//! imucal: `acc_cal = R_a^-1 K_a^-1 (acc - b_a)`, so our `S_acc = K_a R_a` (counts per m/s^2)
//! and `b_acc = b_a`; it uses g = 9.81. Gyro: `gyr_cal = R_g^-1 K_g^-1 (gyr - K_ga acc_cal - b_g)`
//! with turns of -360 deg (deg/s). The turns in this session are positive, so with our +1 turn
//! `S_gyr = -K_g R_g * 180/pi` (counts per rad/s), up to the g-sensitivity `K_ga` we do not model.

// Test helpers outside #[test] functions panic on bad fixtures, which is what a test wants.
#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use imurig_analyze::fit::ferraris::{FerrarisOptions, RotationIntegral, fit_ferraris};
use imurig_analyze::fit::{CalibrationMeta, Instrument, WindowMean};
use imurig_analyze::{Sample, Window, WindowKind, WindowStats};
use nalgebra::{Matrix3, Vector3};

const HZ: f64 = 204.8;

fn dataset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("datasets")
        .join(rel)
}

fn m3(v: &serde_json::Value) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| v[i][j].as_f64().unwrap())
}

fn v3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::from_fn(|i, _| v[i].as_f64().unwrap())
}

struct Session {
    windows: Vec<WindowMean>,
    turns: Vec<RotationIntegral>,
    /// Raw accelerometer samples of each turn (for the `K_ga` term of the comparison).
    turn_accel: BTreeMap<String, Vec<Vector3<f64>>>,
}

fn load() -> Session {
    let mut rdr = csv::Reader::from_path(dataset("imucal_ferraris/annotated_session.csv")).unwrap();
    let mut stats: BTreeMap<String, (WindowStats, i64, i64)> = BTreeMap::new();
    let mut turns: BTreeMap<String, RotationIntegral> = BTreeMap::new();
    let mut turn_accel: BTreeMap<String, Vec<Vector3<f64>>> = BTreeMap::new();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let part = rec[0].to_owned();
        let n: f64 = rec[1].parse().unwrap();
        let f = |i: usize| -> f64 { rec[i].parse().unwrap() };
        let t_ns = (n * 1e9 / HZ).round() as i64;
        let s = Sample::new(t_ns, [f(2), f(3), f(4)], [f(5), f(6), f(7)]);
        if part.ends_with("_rot") {
            turns
                .entry(part.clone())
                .or_insert_with(|| RotationIntegral::new(&part))
                .push(t_ns, s.gyro);
            turn_accel
                .entry(part)
                .or_default()
                .push(Vector3::from(s.accel));
        } else {
            let e = stats
                .entry(part)
                .or_insert((WindowStats::default(), t_ns, t_ns));
            e.0.push(&s, false);
            e.1 = e.1.min(t_ns);
            e.2 = e.2.max(t_ns);
        }
    }
    let windows = stats
        .iter()
        .map(|(label, (st, a, b))| {
            WindowMean::new(&Window::new(WindowKind::Static, *a, *b, label), st)
        })
        .collect();
    Session {
        windows,
        turns: turns.into_values().collect(),
        turn_accel,
    }
}

#[test]
fn ferraris_reproduces_imucal_published_calibration() {
    let s = load();
    let reference: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dataset(
            "imucal_ferraris/reference/annotated_session_expected_cal.json",
        ))
        .unwrap(),
    )
    .unwrap();
    let opts = FerrarisOptions {
        gravity_mps2: 9.81,
        turns: [1.0; 3],
    };
    let mut am = CalibrationMeta::new("imucal", Instrument::Accelerometer, "16g");
    am.sessions = vec!["annotated_session".to_owned()];
    let gm = CalibrationMeta::new("imucal", Instrument::Gyroscope, "2000dps");
    let fit = fit_ferraris(&am, &gm, &s.windows, &s.turns, &opts).unwrap();

    // Accelerometer: the same formulas, so agreement is to rounding.
    let (k_a, r_a, b_a) = (
        m3(&reference["K_a"]),
        m3(&reference["R_a"]),
        v3(&reference["b_a"]),
    );
    let s_acc_ref = k_a * r_a;
    let s_acc = fit.accel.s_matrix();
    let rel = (s_acc - s_acc_ref).abs().max() / s_acc_ref.abs().max();
    let db = (fit.accel.b_vector() - b_a).abs().max();
    println!("accel: S rel diff {rel:.2e}, b diff {db:.2e} counts");
    println!("accel S = {s_acc:.4}, b = {:.4}", fit.accel.b_vector());
    assert!(
        rel < 1e-9,
        "accel S differs from imucal by {rel:e} relative"
    );
    assert!(db < 1e-9, "accel b differs from imucal by {db:e} counts");

    // Gyroscope bias: pooled mean of the six faces in both.
    let b_g = v3(&reference["b_g"]);
    let dbg = (fit.gyro.b_vector() - b_g).abs().max();
    println!("gyro: b diff {dbg:.2e} counts");
    assert!(dbg < 1e-9);

    // Gyroscope S. imucal subtracts K_ga * acc_cal before integrating. Its effect on column j
    // is K_ga * integral(acc_cal) / (2 pi) (counts per rad/s), computed here from the published
    // K_ga and accelerometer calibration: that is the tolerance for the direct comparison.
    let (k_g, r_g, k_ga) = (
        m3(&reference["K_g"]),
        m3(&reference["R_g"]),
        m3(&reference["K_ga"]),
    );
    let s_gyr_ref = -(k_g * r_g) * (180.0 / std::f64::consts::PI);
    let acc_cal = (k_a * r_a).try_inverse().unwrap();
    let mut kga_term = Matrix3::zeros();
    for (j, label) in ["x_rot", "y_rot", "z_rot"].iter().enumerate() {
        let integral: Vector3<f64> = s.turn_accel[*label]
            .iter()
            .map(|a| acc_cal * (a - b_a))
            .sum::<Vector3<f64>>()
            / HZ;
        kga_term.set_column(j, &(k_ga * integral / (2.0 * std::f64::consts::PI)));
    }
    let s_gyr = fit.gyro.s_matrix();
    let diff = s_gyr - s_gyr_ref;
    let scale = s_gyr_ref.abs().max();
    println!("gyro S = {s_gyr:.4}");
    println!("gyro S - imucal = {diff:.4}");
    println!("K_ga term        = {kga_term:.4}");
    for i in 0..3 {
        for j in 0..3 {
            let bound = kga_term[(i, j)].abs() + 1e-4 * scale;
            assert!(
                diff[(i, j)].abs() <= bound,
                "gyro S[{i}][{j}]: diff {} > bound {bound}",
                diff[(i, j)]
            );
        }
    }
    // ours - imucal = +K_ga term (imucal integrates gyr - K_ga acc_cal). With it removed, the rest is the trapezoid (ours) versus rectangle (imucal)
    // integration: the turns start and end near rest, so that is below 1e-4 relative.
    let rest = (diff - kga_term).abs().max() / scale;
    println!(
        "gyro S rel diff after K_ga term: {rest:.2e}; raw rel diff {:.2e}",
        diff.abs().max() / scale
    );
    assert!(rest < 1e-4, "{rest}");
}
