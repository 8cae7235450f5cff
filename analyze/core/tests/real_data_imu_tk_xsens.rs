//! Real data: IMU-TK's Xsens `MTi` test session (Tedaldi, Pretto, Menegatti, ICRA 2014; BSD
//! 2-clause), raw 16-bit counts at 100 Hz, hand-held multi-position procedure with a ~51 s
//! initial rest. Local g 9.81744 m/s^2 (Padova).
//!
//! Checks: segmentation from signals finds about 38 static intervals; the `gravity-norm`
//! accelerometer fit reproduces the dataset author's own Tedaldi fit (`SOURCE.md`) and the
//! Xsens datasheet non-orthogonality to about 0.01; the gyro fit predicts the gravity
//! direction after each motion better than the datasheet gyro calibration does.

// Test helpers outside #[test] functions panic on bad fixtures, which is what a test wants.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use imurig_core::fit::gravity_norm::{
    GravityNormOptions, GyroBias, GyroGravityNormOptions, MotionCollector, fit_accel_gravity_norm,
    fit_gyro_gravity_norm, predict_gravity_direction,
};
use imurig_core::fit::{CalibrationMeta, Instrument, WindowMean};
use imurig_core::segment::{SegmenterConfig, SignalSegmenter, ThresholdMode};
use imurig_core::{Sample, WindowBinner, WindowKind};
use nalgebra::{Matrix3, Vector3};

const G_PADOVA: f64 = 9.81744;

fn dataset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join("datasets")
        .join(rel)
}

fn read_ascii(rel: &str) -> Vec<(f64, [f64; 3])> {
    std::fs::read_to_string(dataset(rel))
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (v[0], [v[1], v[2], v[3]])
        })
        .collect()
}

fn samples() -> Vec<Sample> {
    let acc = read_ascii("imu_tk_xsens/xsens_acc.mat");
    let gyr = read_ascii("imu_tk_xsens/xsens_gyro.mat");
    assert_eq!(acc.len(), 51175);
    assert_eq!(acc.len(), gyr.len());
    acc.iter()
        .zip(&gyr)
        .map(|(a, g)| {
            assert!((a.0 - g.0).abs() < 1e-9);
            Sample::new((a.0 * 1e9).round() as i64, a.1, g.1)
        })
        .collect()
}

/// Segmenter as in IMU-TK / SOURCE.md: 101-sample window, threshold 6x the variance magnitude
/// of the initial 50 s rest, static intervals of at least 1 s. The gyro is unsigned raw counts:
/// its zero is mid-scale, and "spinning" means more than about 0.5 rad/s (2400 counts).
fn segmenter() -> SignalSegmenter {
    SignalSegmenter::new(SegmenterConfig {
        window_samples: 101,
        threshold: ThresholdMode::InitialStatic {
            duration_s: 50.0,
            multiple: 6.0,
        },
        min_static_s: 1.0,
        gyro_zero: [32768.0; 3],
        spin_min_rate: 2400.0,
        ..SegmenterConfig::default()
    })
    .unwrap()
}

struct Analysed {
    statics: Vec<WindowMean>,
    samples: Vec<Sample>,
}

/// Read and segmented once for all tests of this file.
fn analyse() -> &'static Analysed {
    static CELL: std::sync::OnceLock<Analysed> = std::sync::OnceLock::new();
    CELL.get_or_init(analyse_uncached)
}

fn analyse_uncached() -> Analysed {
    let samples = samples();
    let mut seg = segmenter();
    for s in &samples {
        seg.push(s).unwrap();
    }
    let out = seg.finish().unwrap();
    let statics: Vec<_> = out
        .windows
        .into_iter()
        .filter(|w| w.kind == WindowKind::Static)
        .collect();
    let mut bin = WindowBinner::new(statics, None);
    for s in &samples {
        bin.push(s);
    }
    let statics = bin
        .finish()
        .iter()
        .map(|(w, st)| WindowMean::new(w, st))
        .collect();
    Analysed { statics, samples }
}

#[test]
fn segmentation_finds_about_38_static_intervals() {
    let a = analyse();
    let n = a.statics.len();
    let first = &a.statics[0];
    let first_s = (first.span_ns.1 - first.span_ns.0) as f64 * 1e-9;
    println!("static intervals: {n}; first {first_s:.1} s");
    // SOURCE.md: 38 with 6x (3x..10x give 38-39).
    assert!((37..=39).contains(&n), "got {n} static intervals");
    assert!(
        first_s > 45.0,
        "initial rest should be ~51 s, got {first_s}"
    );
}

#[test]
fn automatic_threshold_without_the_initial_rest_also_finds_the_poses() {
    // The rule for archived data without a known initial rest: 6x the 5 % quantile.
    let mut seg = SignalSegmenter::new(SegmenterConfig {
        gyro_zero: [32768.0; 3],
        spin_min_rate: 2400.0,
        ..SegmenterConfig::default()
    })
    .unwrap();
    for s in &analyse().samples {
        seg.push(s).unwrap();
    }
    let out = seg.finish().unwrap();
    let n = out
        .windows
        .iter()
        .filter(|w| w.kind == WindowKind::Static)
        .count();
    println!(
        "auto: {n} static intervals, threshold {:.2} (floor {:.2})",
        out.threshold, out.noise_floor
    );
    assert!((36..=40).contains(&n), "got {n}");
}

#[test]
fn gravity_norm_accel_matches_published_tedaldi_fit_and_datasheet() {
    let a = analyse();
    let meta = CalibrationMeta::new("xsens_mti", Instrument::Accelerometer, "raw");
    let opts = GravityNormOptions {
        gravity_mps2: G_PADOVA,
        ..GravityNormOptions::default()
    };
    let fit = fit_accel_gravity_norm(&meta, &a.statics, &opts).unwrap();
    let cal = &fit.calibration;
    let s = cal.s_matrix();
    let b = cal.b_vector();
    println!(
        "poses {}, iterations {}, rms |a|-g {:.5} m/s^2",
        cal.windows_used, fit.iterations, cal.residual_rms
    );
    println!("b = {b:.2} +- {:.2?}", cal.b_std);
    println!(
        "diag S = [{:.3}, {:.3}, {:.3}] +- {:.3?}",
        s[(0, 0)],
        s[(1, 1)],
        s[(2, 2)],
        [cal.s_std[0][0], cal.s_std[1][1], cal.s_std[2][2]]
    );
    // Tedaldi's T = C K^-1 with K^-1 = diag(S): a_yz = -T01, a_zy = T02, a_zx = -T12.
    let c = cal.c_matrix();
    let t = c * Matrix3::from_diagonal(&s.diagonal());
    let (a_yz, a_zy, a_zx) = (-t[(0, 1)], t[(0, 2)], -t[(1, 2)]);
    println!("(a_yz, a_zy, a_zx) = ({a_yz:.5}, {a_zy:.5}, {a_zx:.5})");

    // Author's fit (SOURCE.md): b = [33123.8, 33275.2, 32364.5], 1/K = [414.42, 412.03, 414.62],
    // (0.0034, -0.0092, 0.0214), rms 0.00098. The same detection rule finds the same 38
    // intervals, so agreement is expected at the precision of the published numbers: they are
    // rounded to 0.1 count, 0.01 count per m/s^2 and 1e-4. Tolerances: bias 0.15 count (rounding
    // plus 0.1, under half our standard error of 0.14-0.24 count, for sample-level differences
    // in the interval edges), scale 0.01 count per m/s^2, misalignment 2e-4.
    let b_ref = Vector3::new(33123.8, 33275.2, 32364.5);
    let k_ref = Vector3::new(414.42, 412.03, 414.62);
    for i in 0..3 {
        assert!(
            (b[i] - b_ref[i]).abs() < 0.15,
            "b[{i}] = {} vs {}",
            b[i],
            b_ref[i]
        );
        assert!(
            (s[(i, i)] - k_ref[i]).abs() < 0.01,
            "S[{i}][{i}] = {} vs {}",
            s[(i, i)],
            k_ref[i]
        );
    }
    for (got, want) in [(a_yz, 0.0034), (a_zy, -0.0092), (a_zx, 0.0214)] {
        assert!((got - want).abs() < 2e-4, "misalignment {got} vs {want}");
    }
    assert!(cal.residual_rms < 0.0015, "rms {}", cal.residual_rms);
    // Lower triangle fixed to 0 by the convention.
    assert_eq!((s[(1, 0)], s[(2, 0)], s[(2, 1)]), (0.0, 0.0, 0.0));

    // Datasheet (frame-independent comparison): the cosines between the sensing axes (rows of
    // S) do not depend on the choice of calibrated frame. Datasheet S = M diag(415, 413, 415).
    let m = Matrix3::new(1.00, 0.00, -0.01, 0.01, 1.00, 0.01, 0.02, 0.01, 1.00);
    let ds = m * Matrix3::from_diagonal(&Vector3::new(415.0, 413.0, 415.0));
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let cos = |x: &Matrix3<f64>| x.row(i).dot(&x.row(j)) / (x.row(i).norm() * x.row(j).norm());
        println!(
            "cos(axis {i}, axis {j}): ours {:.4}, datasheet {:.4}",
            cos(&s),
            cos(&ds)
        );
        assert!((cos(&s) - cos(&ds)).abs() < 0.01);
    }
    for i in 0..3 {
        let (ours, sheet): (f64, f64) = (s.row(i).norm(), ds.row(i).norm());
        println!("sensitivity {i}: ours {ours:.2}, datasheet {sheet:.2} counts per m/s^2");
        assert!((ours / sheet - 1.0).abs() < 0.005);
    }
}

#[test]
fn gravity_norm_gyro_beats_the_datasheet_gyro_calibration() {
    let a = analyse();
    let ameta = CalibrationMeta::new("xsens_mti", Instrument::Accelerometer, "raw");
    let opts = GravityNormOptions {
        gravity_mps2: G_PADOVA,
        ..GravityNormOptions::default()
    };
    let accel = fit_accel_gravity_norm(&ameta, &a.statics, &opts)
        .unwrap()
        .calibration;
    let mut col = MotionCollector::new(&a.statics);
    for s in &a.samples {
        col.push(s);
    }
    let motions = col.finish();
    let bias = GyroBias::from_window(&a.statics[0]);
    println!("motions {}, gyro bias {:.1}", motions.len(), bias.b);
    let gmeta = CalibrationMeta::new("xsens_mti", Instrument::Gyroscope, "raw");
    // Start from IMU-TK's guess 1/6258 rad/s per count (its gravity predictions are ~36 deg off).
    let g0 = 1.0 / 6258.0;
    let gopts = GyroGravityNormOptions {
        initial_c: [[g0, 0.0, 0.0], [0.0, g0, 0.0], [0.0, 0.0, g0]],
        ..GyroGravityNormOptions::default()
    };
    let fit = fit_gyro_gravity_norm(&gmeta, &accel, &bias, &motions, &gopts).unwrap();
    let deg = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64 * 180.0 / std::f64::consts::PI;
    let s = fit.calibration.s_matrix();
    println!(
        "iterations {}, mean angle error: start {:.2} deg, fit {:.3} deg",
        fit.iterations,
        deg(&fit.initial_angle_errors_rad),
        deg(&fit.angle_errors_rad)
    );
    println!("S_g = {s:.1}");
    println!("S_g std = {:.1?}", fit.calibration.s_std);
    // SOURCE.md: IMU-TK's starting guess is about 36 deg off (checks our integrator and pairing).
    assert!((35.0..38.0).contains(&deg(&fit.initial_angle_errors_rad)));
    // The datasheet gyro calibration, integrated the same way with the same bias and gravity
    // directions (SOURCE.md measured 1.23 deg mean with its own integrator), must do worse.
    let ds = Matrix3::new(1.00, -0.01, -0.02, 0.00, 1.00, 0.04, -0.01, 0.01, 1.00)
        * Matrix3::from_diagonal(&Vector3::new(4778.0, 4758.0, 4766.0));
    let c_ds = ds.try_inverse().unwrap();
    let dir = |raw: &Vector3<f64>| Vector3::from(accel.apply([raw[0], raw[1], raw[2]])).normalize();
    let sheet_err: Vec<f64> = motions
        .iter()
        .map(|m| {
            predict_gravity_direction(&c_ds, &bias.b, &m.samples, &dir(&m.accel_from))
                .angle(&dir(&m.accel_to))
        })
        .collect();
    println!(
        "datasheet gyro calibration: mean angle error {:.3} deg",
        deg(&sheet_err)
    );
    assert!(
        (deg(&sheet_err) - 1.23).abs() < 0.3,
        "datasheet error should be near SOURCE.md's 1.23 deg"
    );
    assert!(deg(&fit.angle_errors_rad) < 0.5 * deg(&sheet_err));
    // Datasheet sensitivities 4778, 4758, 4766 counts per rad/s (row norms, frame-free): the
    // factory values are stated to 4 digits; our standard errors are 3-7 counts. Within 0.5 %.
    for i in 0..3 {
        let (ours, sheet): (f64, f64) = (s.row(i).norm(), ds.row(i).norm());
        println!("gyro sensitivity {i}: ours {ours:.1}, datasheet {sheet:.1}");
        assert!((ours / sheet - 1.0).abs() < 0.005);
    }
}
