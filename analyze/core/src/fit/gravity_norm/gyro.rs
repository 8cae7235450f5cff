//! Gyroscope gravity-norm fit: full `C_g` (9 unknowns) such that the integrated rotation
//! between consecutive static poses maps the calibrated gravity direction of one pose onto the
//! next. Integration: per sample interval, rotation by `C_g ((w_i + w_i+1)/2 - b) dt`
//! (exponential map, right-multiplied: the body-frame rate), and gravity in the body frame
//! after the motion is `R^T u_before`. Numeric Jacobian (central differences).

use nalgebra::{DVector, Matrix3, SMatrix, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::gravity_norm::GyroMotion;
use crate::fit::lm::{covariance, levenberg_marquardt, numeric_jacobian};
use crate::fit::{Calibration, CalibrationMeta, Method, WindowMean};

/// Gyro bias with the covariance of its estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GyroBias {
    /// Bias, raw units.
    pub b: Vector3<f64>,
    /// Covariance of the bias estimate.
    pub cov: Matrix3<f64>,
}

impl GyroBias {
    /// Mean gyro of one static window (Tedaldi: the initial rest), ignoring earth rate.
    pub fn from_window(w: &WindowMean) -> Self {
        Self {
            b: w.gyro.mean(),
            cov: w.gyro.covariance_of_mean(),
        }
    }

    /// Pooled mean gyro of all usable static windows (Ferraris/imucal: all six faces).
    pub fn pooled(windows: &[WindowMean]) -> Option<Self> {
        let mut acc = crate::stats::Welford3::new();
        for w in windows.iter().filter(|w| w.is_usable()) {
            acc.merge(&w.gyro);
        }
        (acc.count() > 1).then(|| Self {
            b: acc.mean(),
            cov: acc.covariance_of_mean(),
        })
    }
}

/// Options of [`fit_gyro_gravity_norm`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GyroGravityNormOptions {
    /// Starting `C_g` (rad/s per raw unit), e.g. the inverse nominal sensitivity.
    pub initial_c: [[f64; 3]; 3],
    /// Iteration limit.
    pub max_iterations: usize,
    /// Largest accepted condition number of the equilibrated Jacobian.
    pub max_condition: f64,
}

impl Default for GyroGravityNormOptions {
    fn default() -> Self {
        Self {
            initial_c: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            max_iterations: 100,
            max_condition: 1e8,
        }
    }
}

/// Result of [`fit_gyro_gravity_norm`].
#[derive(Debug, Clone, PartialEq)]
pub struct GyroGravityNormFit {
    /// `S_g = C_g^-1`, `b` from the bias; `residual_rms` is the RMS angle between predicted and
    /// observed gravity directions (rad). Covariance of `S` from sigma^2 (J^T J)^-1 (sigma^2
    /// from the residuals); of `b` from the bias windows; their cross-covariance is not modelled.
    pub calibration: Calibration,
    /// Angle (rad) between predicted and observed gravity direction per motion, after the fit.
    pub angle_errors_rad: Vec<f64>,
    /// Same with the starting `C_g`.
    pub initial_angle_errors_rad: Vec<f64>,
    /// Levenberg-Marquardt iterations.
    pub iterations: usize,
}

/// Predicted body-frame gravity direction after a motion: integrates `c (raw - bias)` over
/// `samples` (trapezoid rate per interval, exponential map) and rotates `u0` (the direction
/// before the motion) into the frame after it.
pub fn predict_gravity_direction(
    c: &Matrix3<f64>,
    bias: &Vector3<f64>,
    samples: &[(i64, [f64; 3])],
    u0: &Vector3<f64>,
) -> Vector3<f64> {
    let mut q = UnitQuaternion::identity();
    for pair in samples.windows(2) {
        let dt = (pair[1].0 - pair[0].0) as f64 * 1e-9;
        let w = (Vector3::from(pair[0].1) + Vector3::from(pair[1].1)) * 0.5 - bias;
        q *= UnitQuaternion::from_scaled_axis(c * w * dt);
    }
    q.inverse() * u0
}

fn c_of(p: &DVector<f64>) -> Matrix3<f64> {
    Matrix3::from_row_slice(p.as_slice())
}

/// Fits `C_g` from the motions; `accel` is the accelerometer calibration used to get gravity
/// directions from the poses' raw accelerometer means.
pub fn fit_gyro_gravity_norm(
    meta: &CalibrationMeta,
    accel: &Calibration,
    bias: &GyroBias,
    motions: &[GyroMotion],
    opts: &GyroGravityNormOptions,
) -> Result<GyroGravityNormFit> {
    let what = format!("gravity-norm gyroscope fit of {}", meta.sensor_id);
    // 9 unknowns, 2 independent equations per motion (directions are unit vectors).
    if motions.len() < 5 {
        return Err(Error::TooFewObservations {
            what,
            expected: 5,
            got: motions.len(),
        });
    }
    let dir = |raw: &Vector3<f64>| {
        let v = Vector3::from(accel.apply([raw[0], raw[1], raw[2]]));
        v / v.norm().max(1e-300)
    };
    let pairs: Vec<(Vector3<f64>, Vector3<f64>)> = motions
        .iter()
        .map(|m| (dir(&m.accel_from), dir(&m.accel_to)))
        .collect();
    let b = bias.b;
    let f = |p: &DVector<f64>| {
        let c = c_of(p);
        let mut r = DVector::<f64>::zeros(3 * motions.len());
        for (k, (m, (u0, u1))) in motions.iter().zip(&pairs).enumerate() {
            let pred = predict_gravity_direction(&c, &b, &m.samples, u0);
            r.rows_mut(3 * k, 3).copy_from(&(u1 - pred));
        }
        r
    };
    let c0 = crate::fit::calibration::from_rows(&opts.initial_c);
    let scale = c0.abs().max().max(1e-300);
    let steps = vec![1e-6 * scale; 9];
    let jac = |p: &DVector<f64>| numeric_jacobian(&f, p, &steps);
    let p0 = DVector::from_row_slice(&[
        c0[(0, 0)],
        c0[(0, 1)],
        c0[(0, 2)],
        c0[(1, 0)],
        c0[(1, 1)],
        c0[(1, 2)],
        c0[(2, 0)],
        c0[(2, 1)],
        c0[(2, 2)],
    ]);
    let angles = |p: &DVector<f64>| -> Vec<f64> {
        let c = c_of(p);
        motions
            .iter()
            .zip(&pairs)
            .map(|(m, (u0, u1))| predict_gravity_direction(&c, &b, &m.samples, u0).angle(u1))
            .collect()
    };
    let initial_angle_errors_rad = angles(&p0);
    let sol = levenberg_marquardt(&what, &f, &jac, p0, opts.max_iterations)?;
    let names = |k: usize| format!("C[{}][{}]", k / 3, k % 3);
    let (cov_p, _) = covariance(&what, &sol, &names, opts.max_condition)?;
    let c = c_of(&sol.p);
    let s = c
        .try_inverse()
        .ok_or_else(|| Error::Singular { what: what.clone() })?;
    let mut gmap = SMatrix::<f64, 9, 9>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                for l in 0..3 {
                    gmap[(3 * k + l, 3 * i + j)] = -s[(k, i)] * s[(j, l)];
                }
            }
        }
    }
    let mut cp = SMatrix::<f64, 9, 9>::zeros();
    cp.copy_from(&cov_p);
    let cs = gmap * cp * gmap.transpose();
    let mut cov = SMatrix::<f64, 12, 12>::zeros();
    cov.fixed_view_mut::<9, 9>(0, 0).copy_from(&cs);
    cov.fixed_view_mut::<3, 3>(9, 9).copy_from(&bias.cov);
    let angle_errors_rad = angles(&sol.p);
    let rms = (angle_errors_rad.iter().map(|a| a * a).sum::<f64>() / angle_errors_rad.len() as f64)
        .sqrt();
    let calibration =
        Calibration::from_parts(meta, Method::GravityNorm, &s, &b, &cov, rms, motions.len())?;
    Ok(GyroGravityNormFit {
        calibration,
        angle_errors_rad,
        initial_angle_errors_rad,
        iterations: sol.iterations,
    })
}
