//! Synthetic report inputs shared by the report tests: sessions of window means generated from
//! known `S` and `b` with seeded noise, and the test's own independent computations.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use imurig_core::fit::Instrument;
use imurig_core::segment::WindowKind;
use imurig_report::{SessionWindows, WindowRecord};
use nalgebra::{Matrix3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

pub const G: f64 = 9.8063;

/// Eleven static poses: six faces and five 45-degree tilts, as unit vectors.
pub fn eleven_poses() -> Vec<(String, Vector3<f64>)> {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    vec![
        ("z_p".into(), Vector3::new(0.0, 0.0, 1.0)),
        ("x_p".into(), Vector3::new(1.0, 0.0, 0.0)),
        ("z_n".into(), Vector3::new(0.0, 0.0, -1.0)),
        ("x_n".into(), Vector3::new(-1.0, 0.0, 0.0)),
        ("y_n".into(), Vector3::new(0.0, -1.0, 0.0)),
        ("y_p".into(), Vector3::new(0.0, 1.0, 0.0)),
        ("xz".into(), Vector3::new(s, 0.0, s)),
        ("yz".into(), Vector3::new(0.0, s, s)),
        ("xy".into(), Vector3::new(s, s, 0.0)),
        ("nxz".into(), Vector3::new(-s, 0.0, s)),
        ("nyz".into(), Vector3::new(0.0, -s, s)),
    ]
}

/// One session of accelerometer windows: `mean = S ref + b + noise`.
pub fn accel_session(
    session: &str,
    sensor: &str,
    s: &Matrix3<f64>,
    b: &Vector3<f64>,
    noise: f64,
    seed: u64,
) -> SessionWindows {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, noise).unwrap();
    let windows = eleven_poses()
        .into_iter()
        .map(|(label, u)| {
            let r = u * G;
            let m = s * r
                + b
                + Vector3::new(n.sample(&mut rng), n.sample(&mut rng), n.sample(&mut rng));
            WindowRecord {
                label,
                kind: WindowKind::Static,
                n: 1000,
                mean: [m[0], m[1], m[2]],
                cov_of_mean: diag(noise * noise),
                reference: [r[0], r[1], r[2]],
                used: true,
                reference_magnitude: Some(G),
                turn_rad: None,
                geometry: None,
                context: None,
            }
        })
        .collect();
    SessionWindows {
        session: session.into(),
        sensor_id: sensor.into(),
        instrument: Instrument::Accelerometer,
        range: "2g".into(),
        windows,
        bias_drift: None,
        rig: None,
    }
}

/// One session of gyroscope windows: spins of +/- 250 deg/s about each axis (the percent
/// rows) and six static windows with a small Earth-rate reference.
pub fn gyro_session(
    session: &str,
    sensor: &str,
    s: &Matrix3<f64>,
    b: &Vector3<f64>,
    noise: f64,
    seed: u64,
) -> SessionWindows {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, noise).unwrap();
    let rate = 250f64.to_radians();
    let mut windows = Vec::new();
    let earth = 7.292e-5;
    for (k, (label, u)) in eleven_poses().into_iter().take(6).enumerate() {
        for (kind, r, tag, mag) in [
            (WindowKind::Static, u * earth, "static", None),
            (WindowKind::Spin, u * rate, "spin", Some(rate)),
        ] {
            let m = s * r
                + b
                + Vector3::new(n.sample(&mut rng), n.sample(&mut rng), n.sample(&mut rng));
            windows.push(WindowRecord {
                label: format!("{k:02}_{label}_{tag}"),
                kind,
                n: 2000,
                mean: [m[0], m[1], m[2]],
                cov_of_mean: diag(noise * noise),
                reference: [r[0], r[1], r[2]],
                used: true,
                reference_magnitude: mag,
                turn_rad: None,
                geometry: None,
                context: None,
            });
        }
    }
    SessionWindows {
        session: session.into(),
        sensor_id: sensor.into(),
        instrument: Instrument::Gyroscope,
        range: "250dps".into(),
        windows,
        bias_drift: None,
        rig: None,
    }
}

pub fn diag(v: f64) -> [[f64; 3]; 3] {
    [[v, 0.0, 0.0], [0.0, v, 0.0], [0.0, 0.0, v]]
}

pub fn s_accel() -> Matrix3<f64> {
    Matrix3::new(
        1.021, 0.012, -0.008, 0.004, 0.978, 0.015, -0.006, 0.009, 1.034,
    )
}

pub fn b_accel() -> Vector3<f64> {
    Vector3::new(0.18, -0.11, 0.07)
}

pub fn s_gyro() -> Matrix3<f64> {
    Matrix3::new(1.012, 0.006, 0.0, -0.004, 0.991, 0.008, 0.003, 0.0, 1.018)
}

pub fn b_gyro() -> Vector3<f64> {
    Vector3::new(0.004, -0.002, 0.003)
}

/// Parses a CSV file into header and rows.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(str::to_owned).collect())
        .collect();
    (header, rows)
}

/// Sample mean and standard deviation (n - 1).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)).sqrt();
    (m, s)
}

/// Relative-or-absolute closeness.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}
