//! `ferraris` method (Ferraris et al. 1995, as implemented in imucal): six faces plus one full
//! turn about each axis, known only as "this face up" and "one full turn about this axis".
//!
//! Accelerometer, from the face means `m_{j+}`, `m_{j-}` (axis j up / down):
//! - column j of `S` = `(m_{j+} - m_{j-}) / (2 g)`, which is imucal's `K_a R_a` (its
//!   `U_a_d / 2g`);
//! - `b_i = (m_{i+}[i] + m_{i-}[i]) / 2`, each bias component from the pair along its own axis
//!   (imucal's `diag(U_a_s) / 2`, Ferraris eq. 20).
//!
//! Gyroscope: `b` = pooled mean of the static faces (earth rate ignored, as in imucal);
//! column j of `S` = `(integral of w dt - b T_j) / (2 pi n_j)` with `n_j` signed turns about
//! +j (right-handed; imucal's default is -1). The integral is the trapezoid over time stamps,
//! accumulated by [`RotationIntegral`] while streaming. imucal also fits a gyro
//! g-sensitivity `K_ga` that we do not model.
//!
//! Covariances are linear propagation of the window means' covariances (and, for the gyro, of
//! the white noise integrated over each turn); the turn angle itself is assumed exact, which for a
//! hand-made turn it is not: treat the gyro `S_std` as a lower bound.
//!
//! The direction of each turn can be inferred from the data ([`infer_turn_directions`]): a
//! turn about +j integrates to a positive `j` component for an axis that is not flipped.

use std::f64::consts::PI;

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::gravity_norm::GyroBias;
use crate::fit::{Calibration, CalibrationMeta, Method, WindowMean};

/// Face labels in order: x up, x down, y up, y down, z up, z down (imucal's names).
pub const FACE_LABELS: [&str; 6] = ["x_p", "x_a", "y_p", "y_a", "z_p", "z_a"];
/// Turn labels about x, y, z.
pub const TURN_LABELS: [&str; 3] = ["x_rot", "y_rot", "z_rot"];

/// Streaming integral of the raw gyro over one turn.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RotationIntegral {
    /// Label (`x_rot`, ...).
    pub label: String,
    /// Trapezoidal integral of raw gyro over time (raw units x s).
    pub integral: [f64; 3],
    /// Time from the first to the last sample (s).
    pub duration_s: f64,
    /// Samples.
    pub samples: u64,
    last: Option<(i64, [f64; 3])>,
}

impl RotationIntegral {
    /// An empty integral.
    pub fn new(label: impl Into<String>) -> Self {
        Self {
            label: label.into(),
            ..Self::default()
        }
    }

    /// Adds one gyro sample (time order).
    pub fn push(&mut self, t_ns: i64, gyro: [f64; 3]) {
        if let Some((t0, g0)) = self.last {
            let dt = (t_ns - t0) as f64 * 1e-9;
            for k in 0..3 {
                self.integral[k] += 0.5 * (g0[k] + gyro[k]) * dt;
            }
            self.duration_s += dt;
        }
        self.samples += 1;
        self.last = Some((t_ns, gyro));
    }
}

/// Options of [`fit_ferraris`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FerrarisOptions {
    /// Gravity (m/s^2) the faces see (imucal's default is 9.81).
    pub gravity_mps2: f64,
    /// Signed number of turns about +x, +y, +z (right-handed).
    pub turns: [f64; 3],
}

impl Default for FerrarisOptions {
    fn default() -> Self {
        Self {
            gravity_mps2: imurig_units::STANDARD_GRAVITY_MPS2,
            turns: [1.0; 3],
        }
    }
}

/// Result of [`fit_ferraris`].
#[derive(Debug, Clone, PartialEq)]
pub struct FerrarisFit {
    /// Accelerometer; `residual_rms` over the six faces' components (raw units).
    pub accel: Calibration,
    /// Gyroscope; `residual_rms` of the static faces' gyro means about `b` (raw units).
    pub gyro: Calibration,
}

fn find<'a>(windows: &'a [WindowMean], label: &str) -> Result<&'a WindowMean> {
    windows
        .iter()
        .find(|w| w.label == label && w.is_usable())
        .ok_or_else(|| Error::MissingWindow {
            label: label.to_owned(),
        })
}

/// Fits accelerometer and gyroscope from the six face windows (labelled [`FACE_LABELS`]) and the
/// three turn integrals (labelled [`TURN_LABELS`]). Without a turn, use
/// [`fit_ferraris_accel`] alone.
pub fn fit_ferraris(
    accel_meta: &CalibrationMeta,
    gyro_meta: &CalibrationMeta,
    windows: &[WindowMean],
    turns: &[RotationIntegral],
    opts: &FerrarisOptions,
) -> Result<FerrarisFit> {
    let accel = fit_ferraris_accel(accel_meta, windows, opts)?;
    let faces: Vec<WindowMean> = FACE_LABELS
        .iter()
        .map(|l| find(windows, l).cloned())
        .collect::<Result<_>>()?;
    let bias = GyroBias::pooled(&faces).ok_or_else(|| Error::TooFewObservations {
        what: "ferraris gyro bias".to_owned(),
        expected: 2,
        got: 0,
    })?;
    let mut noise = crate::stats::Welford3::new();
    for f in &faces {
        noise.merge(&f.gyro);
    }
    let sample_cov = noise.covariance();
    // q = [I_x, I_y, I_z, b] (12), S_ij = (I_j[i] - b_i T_j) / theta_j.
    let mut q_cov = SMatrix::<f64, 12, 12>::zeros();
    let mut jmap = SMatrix::<f64, 12, 12>::zeros();
    let mut s = Matrix3::zeros();
    for j in 0..3 {
        let t = turns
            .iter()
            .find(|r| r.label == TURN_LABELS[j] && r.samples >= 2)
            .ok_or_else(|| Error::MissingWindow {
                label: TURN_LABELS[j].to_owned(),
            })?;
        let theta = 2.0 * PI * opts.turns[j];
        if theta == 0.0 || !theta.is_finite() {
            return Err(Error::invalid(
                "turns",
                "a finite non-zero number of turns",
                opts.turns[j],
            ));
        }
        let dt = t.duration_s / (t.samples - 1) as f64;
        q_cov
            .fixed_view_mut::<3, 3>(3 * j, 3 * j)
            .copy_from(&(sample_cov * t.duration_s * dt));
        for i in 0..3 {
            s[(i, j)] = (t.integral[i] - bias.b[i] * t.duration_s) / theta;
            jmap[(3 * i + j, 3 * j + i)] = 1.0 / theta;
            jmap[(3 * i + j, 9 + i)] = -t.duration_s / theta;
        }
    }
    q_cov.fixed_view_mut::<3, 3>(9, 9).copy_from(&bias.cov);
    for i in 0..3 {
        jmap[(9 + i, 9 + i)] = 1.0;
    }
    let cov = jmap * q_cov * jmap.transpose();
    let sq: f64 = faces
        .iter()
        .map(|f| (f.gyro.mean() - bias.b).norm_squared())
        .sum();
    let rms = (sq / 18.0).sqrt();
    let gyro = Calibration::from_parts(gyro_meta, Method::Ferraris, &s, &bias.b, &cov, rms, 9)?;
    Ok(FerrarisFit { accel, gyro })
}

/// The signed number of turns about +x, +y, +z inferred from the data: `magnitude` turns in
/// the direction of each turn's bias-corrected integral along its own axis
/// (`I_j[j] - b_j T_j`, bias from the static faces), which is the direction of the turn for
/// any sensor whose axis `j` is not flipped (`S_jj > 0`). A turn whose integral along its
/// axis is not clearly away from zero (below a fifth of its norm) is refused: the turn was
/// not about that axis, or the axis is dead.
pub fn infer_turn_directions(
    windows: &[WindowMean],
    turns: &[RotationIntegral],
    magnitude: f64,
) -> Result<[f64; 3]> {
    if !(magnitude.is_finite() && magnitude > 0.0) {
        return Err(Error::invalid(
            "turns",
            "a finite number of turns > 0",
            magnitude,
        ));
    }
    let faces: Vec<WindowMean> = FACE_LABELS
        .iter()
        .map(|l| find(windows, l).cloned())
        .collect::<Result<_>>()?;
    let bias = GyroBias::pooled(&faces).ok_or_else(|| Error::TooFewObservations {
        what: "ferraris gyro bias".to_owned(),
        expected: 2,
        got: 0,
    })?;
    let mut out = [0.0; 3];
    for j in 0..3 {
        let t = turns
            .iter()
            .find(|r| r.label == TURN_LABELS[j] && r.samples >= 2)
            .ok_or_else(|| Error::MissingWindow {
                label: TURN_LABELS[j].to_owned(),
            })?;
        let v = Vector3::from(t.integral) - bias.b * t.duration_s;
        let along = v[j];
        if along.is_nan() || along.abs() <= 0.2 * v.norm() {
            return Err(Error::invalid(
                TURN_LABELS[j],
                "a turn about its own axis (integral along the axis at least a fifth of its norm)",
                format!("integral {:?} about the bias", [v[0], v[1], v[2]]),
            ));
        }
        out[j] = magnitude * along.signum();
    }
    Ok(out)
}

/// Accelerometer part of the Ferraris method from the six faces.
pub fn fit_ferraris_accel(
    meta: &CalibrationMeta,
    windows: &[WindowMean],
    opts: &FerrarisOptions,
) -> Result<Calibration> {
    let g = opts.gravity_mps2;
    if !(g > 0.0 && g.is_finite()) {
        return Err(Error::invalid("gravity_mps2", "a finite value > 0", g));
    }
    let faces: Vec<&WindowMean> = FACE_LABELS
        .iter()
        .map(|l| find(windows, l))
        .collect::<Result<_>>()?;
    let m: Vec<Vector3<f64>> = faces.iter().map(|w| w.accel.mean()).collect();
    // Linear map from the 18 stacked means to the 12 parameters.
    let mut l = DMatrix::<f64>::zeros(12, 18);
    let mut mcov = DMatrix::<f64>::zeros(18, 18);
    for (k, w) in faces.iter().enumerate() {
        mcov.view_mut((3 * k, 3 * k), (3, 3))
            .copy_from(&w.accel.covariance_of_mean());
    }
    let mut s = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for j in 0..3 {
        let (p, a) = (2 * j, 2 * j + 1);
        for i in 0..3 {
            s[(i, j)] = (m[p][i] - m[a][i]) / (2.0 * g);
            l[(3 * i + j, 3 * p + i)] = 1.0 / (2.0 * g);
            l[(3 * i + j, 3 * a + i)] = -1.0 / (2.0 * g);
        }
        b[j] = f64::midpoint(m[p][j], m[a][j]);
        l[(9 + j, 3 * p + j)] = 0.5;
        l[(9 + j, 3 * a + j)] = 0.5;
    }
    let cov_d = &l * mcov * l.transpose();
    let mut cov = SMatrix::<f64, 12, 12>::zeros();
    cov.copy_from(&cov_d);
    let mut sq = 0.0;
    for j in 0..3 {
        let e = Vector3::ith(j, g);
        sq += (m[2 * j] - (s * e + b)).norm_squared();
        sq += (m[2 * j + 1] - (-(s * e) + b)).norm_squared();
    }
    let rms = (sq / 18.0).sqrt();
    Calibration::from_parts(meta, Method::Ferraris, &s, &b, &cov, rms, 6)
}
