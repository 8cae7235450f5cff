//! Rig-free magnetometer fit on an imported hand-held style log: the simulator's IMU physics
//! (`EXLs3` preset: noise, quantization, hard and soft iron drawn per seed) is turned through
//! 80 random orientations held about a second each, with smooth turns in between (no rig),
//! written as a CSV log, imported with `imurig_pipeline::import`, and fitted with the
//! ellipsoid method. It must find the hard iron within 1 % of the field and the symmetric
//! soft iron `sqrt(S S^T)` within 0.5 %, with errors over six seeds whose spread in units of
//! the reported standard errors is near 1 (20 seeds gave 1.08 when this was written).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fmt::Write as _;

use imurig_capture::sim::imu_model::ImuModel;
use imurig_capture::sim::magnetometer::SiteField;
use imurig_capture::sim::{SimRig, SimRigConfig};
use imurig_core::mag::rig::MagRigOptions;
use imurig_pipeline::import::units::{GyroUnit, MagUnit};
use imurig_pipeline::import::{ImportOptions, import_file};
use imurig_pipeline::mag::{MagFitMethod, MagFitOptions, fit_mag_sessions};
use imurig_pipeline::replay::ReplayOptions;
use nalgebra::{Matrix3, Rotation3, Unit, UnitQuaternion, Vector3};

const G: f64 = 9.8036;

/// Orientation `k` of `n`: axes on a Fibonacci sphere, angles stepping by the golden
/// angle (quasi-random, spread over all attitudes, the same every run).
fn orientation(k: usize, n: usize, seed: u64) -> UnitQuaternion<f64> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
    let phi = golden * k as f64 + seed as f64;
    let r = (1.0 - z * z).sqrt();
    let axis = Unit::new_normalize(Vector3::new(r * phi.cos(), r * phi.sin(), z));
    UnitQuaternion::from_axis_angle(
        &axis,
        (golden * 7.0 * k as f64).rem_euclid(std::f64::consts::TAU),
    )
}

/// Writes the CSV log; returns the model (its magnetometer truth).
fn write_log(path: &std::path::Path, seed: u64) -> ImuModel {
    // one EXLs3 as the simulated rig builds it (errors drawn per seed), used off the rig
    let mut cfg = SimRigConfig::with_exls3_fleet(1, 100.0);
    cfg.imus[0].bias_drift = false;
    let rig = SimRig::new(cfg, seed).unwrap();
    let mut model = rig.imu(0).unwrap().model.clone();
    let h_world = SiteField::default().world_t();
    let poses: Vec<UnitQuaternion<f64>> = (0..80).map(|k| orientation(k, 80, seed)).collect();
    let mut text = String::from("time,acc_x,acc_y,acc_z,gyr_x,gyr_y,gyr_z,mag_x,mag_y,mag_z\n");
    let (hold, turn) = (100u64, 50u64);
    let mut k = 0u64;
    for pair in poses.windows(2) {
        for i in 0..hold + turn {
            // world_from_sensor: held, then a slerp to the next pose at constant rate
            let (q, w_world) = if i < hold {
                (pair[0], Vector3::zeros())
            } else {
                let t = (i - hold) as f64 / turn as f64;
                let d = pair[1] * pair[0].inverse();
                let rate = d.scaled_axis() * (100.0 / turn as f64);
                (pair[0].slerp(&pair[1], t), rate)
            };
            let sfw: Rotation3<f64> = q.inverse().to_rotation_matrix();
            let f = sfw * Vector3::new(0.0, 0.0, G);
            let w = sfw * w_world;
            let b = sfw * h_world;
            let Some(frame) = model.sample(&f, &w, &b) else {
                continue;
            };
            let (a, g, m) = (
                frame.accel_mps2(),
                frame.gyro_radps(),
                frame.mag_t().unwrap(),
            );
            let _ = writeln!(
                text,
                "{:.3},{},{},{},{},{},{},{},{},{}",
                k as f64 * 0.01,
                a[0],
                a[1],
                a[2],
                g[0],
                g[1],
                g[2],
                m[0] * 1e6,
                m[1] * 1e6,
                m[2] * 1e6
            );
            k += 1;
        }
    }
    std::fs::write(path, text).unwrap();
    model
}

#[test]
fn ellipsoid_fit_of_an_imported_handheld_log() {
    let dir = tempfile::tempdir().unwrap();
    let mut z = Vec::new();
    for seed in 7u64..13 {
        let csv = dir.path().join(format!("hand{seed}.csv"));
        let mcap = dir.path().join(format!("hand{seed}.mcap"));
        let model = write_log(&csv, seed);
        let opts = ImportOptions {
            gyro_unit: GyroUnit::Radps,
            mag_unit: MagUnit::Microtesla,
            sensor_id: "handheld".into(),
            ..ImportOptions::default()
        };
        let rep = import_file(&csv, &opts, &mcap).unwrap();
        assert!(rep.samples_written > 10_000, "{rep}");
        let f = SiteField::default().intensity_ut * 1e-6;
        let cals = fit_mag_sessions(
            &[mcap],
            &ReplayOptions::default(),
            &MagFitOptions {
                method: MagFitMethod::Ellipsoid,
                rig: MagRigOptions {
                    field_intensity_t: f,
                    ..MagRigOptions::default()
                },
                session_pointing: true,
            },
        )
        .unwrap();
        assert_eq!(cals.len(), 1);
        let c = &cals[0];
        let s: Matrix3<f64> = model.mag.s;
        let e = (s * s.transpose()).symmetric_eigen();
        let p = e.eigenvectors
            * Matrix3::from_diagonal(&e.eigenvalues.map(f64::sqrt))
            * e.eigenvectors.transpose();
        let db = (c.b_vector() - model.mag.b).amax();
        let ds = (c.s_matrix() - p).amax();
        let zs = (c.s_matrix() - p).component_div(&Matrix3::from_fn(|i, j| c.s_std[i][j]));
        let zb = (c.b_vector() - model.mag.b).component_div(&Vector3::from(c.b_std));
        // the six distinct entries of the symmetric S, and b
        z.extend([(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)].map(|(i, j)| zs[(i, j)]));
        z.extend(zb.iter());
        eprintln!(
            "seed {seed}: {} readings, |db| {:.3} % of F, |dS| {ds:.2e}, b_std {:.1e} T",
            c.windows_used,
            db / f * 100.0,
            c.b_std[0]
        );
        assert!(db < 0.01 * f, "hard iron off by {db} T");
        assert!(ds < 0.005, "soft iron off by {ds}");
        // the readings really are spread over the sphere: the fit is not a trivial one
        assert!(model.mag.b.amax() > 1e-6 && (s - Matrix3::identity()).amax() > 0.01);
    }
    // the reported standard errors are honest: 54 normalized errors with rms near 1
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!("{} normalized errors, rms {rms:.3}", z.len());
    assert!((0.7..1.35).contains(&rms), "rms {rms}");
}
