//! Rig-referenced magnetometer fit: `m_k = S * R_k * h + b` for static windows `k` with
//! known `R_k = sensor_from_world` (from the rig) and the local field
//! `h = F (cos I sin A, cos I cos A, -sin I)` in the rig's world frame (z up), `F` given,
//! inclination `I` and azimuth `A` estimated. 14 unknowns: `S` (9), `b` (3), `I`, `A`.
//!
//! **Start.** Alternating least squares: for a fixed `h` the model is linear in `S` and `b`
//! (the rig fit's design with references `R_k h`); for fixed `S`, `b` it is linear in `h`,
//! which is then scaled to `F`. Started from several field directions, the best one is
//! kept; `(S, h)` and `(-S, -h)` explain the data equally, the one with `det S > 0` is taken.
//!
//! **Solution.** Levenberg-Marquardt on the residuals whitened with each window's
//! covariance `V_k = cov_k / n_k + floor^2 I + S [R_k h]x [R_k h]x^T S^T sigma_theta^2` (noise
//! of the mean, a per-window floor, and optionally a random pointing error of the pose),
//! analytic Jacobian. The parameter covariance is `(J^T J)^-1` of the whitened Jacobian,
//! not scaled by the reduced chi-square (the weights are measured noise, as for the
//! accelerometer `rig` fit; the chi-square is reported so that a misfit shows).
//!
//! What the fitted `S` contains: the soft iron times the misalignment of the magnetometer
//! to the frame of `R_k` (the nominal mounting), because `S E R_k h` cannot be told from
//! `S' R_k h` with `S' = S E`. A common rotation of the whole rig (base tilt, heading) is
//! absorbed by the field direction instead.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::calibration::{FieldEstimate, MagCalibration, MagMethod};
use super::{MagObservation, UT};
use crate::error::{Error, Result};
use crate::fit::chi2::Chi2;
use crate::fit::lm::levenberg_marquardt;
use crate::fit::rank_check;

/// Options of the rig-referenced magnetometer fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MagRigOptions {
    /// Intensity of the local field, tesla (from a geomagnetic model for the site).
    pub field_intensity_t: f64,
    /// Standard deviation floor per axis added to every window mean, tesla.
    pub mean_std_floor_t: f64,
    /// Random pointing error of each pose (1-sigma per axis), rad; 0 = exact.
    pub reference_angle_std_rad: f64,
    /// Largest accepted condition number of the equilibrated, whitened Jacobian.
    pub max_condition: f64,
}

impl Default for MagRigOptions {
    fn default() -> Self {
        Self {
            field_intensity_t: 50e-6,
            mean_std_floor_t: 0.0,
            reference_angle_std_rad: 0.0,
            max_condition: 1e8,
        }
    }
}

/// Field direction for inclination `i` and azimuth `a` (rad), scaled by `f`.
fn field(f: f64, i: f64, a: f64) -> Vector3<f64> {
    Vector3::new(i.cos() * a.sin(), i.cos() * a.cos(), -i.sin()) * f
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Linear least squares of `m_k = S r_k + b` (unweighted); `None` when singular.
fn solve_s_b(m: &[Vector3<f64>], r: &[Vector3<f64>]) -> Option<(Matrix3<f64>, Vector3<f64>)> {
    // per axis i: m_k[i] = S_i . r_k + b_i: the same 4-column design for all three rows
    let n = m.len();
    let a = DMatrix::from_fn(n, 4, |k, j| if j < 3 { r[k][j] } else { 1.0 });
    let svd = a.svd(true, true);
    let mut s = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for i in 0..3 {
        let y = DVector::from_fn(n, |k, _| m[k][i]);
        let x = svd.solve(&y, 1e-12).ok()?;
        for j in 0..3 {
            s[(i, j)] = x[j];
        }
        b[i] = x[3];
    }
    Some((s, b))
}

/// A start: `S`, `b`, `h` and the unweighted cost.
struct Start {
    s: Matrix3<f64>,
    b: Vector3<f64>,
    h: Vector3<f64>,
    cost: f64,
}

/// Alternating least squares from the start direction `h0`.
fn als(m: &[Vector3<f64>], rot: &[Matrix3<f64>], f: f64, h0: Vector3<f64>) -> Option<Start> {
    let mut h = h0.normalize() * f;
    let mut sb = (Matrix3::identity(), Vector3::zeros());
    for _ in 0..200 {
        let r: Vec<Vector3<f64>> = rot.iter().map(|q| q * h).collect();
        sb = solve_s_b(m, &r)?;
        let (s, b) = sb;
        let mut lhs = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for (mk, q) in m.iter().zip(rot) {
            let a = s * q;
            lhs += a.transpose() * a;
            rhs += a.transpose() * (mk - b);
        }
        let hn = lhs.try_inverse()? * rhs;
        if hn.norm() == 0.0 || !hn.norm().is_finite() {
            return None;
        }
        let hn = hn.normalize() * f;
        let done = (hn - h).norm() < 1e-12 * f;
        h = hn;
        if done {
            break;
        }
    }
    let (s, b) = sb;
    let cost = m
        .iter()
        .zip(rot)
        .map(|(mk, q)| (mk - s * q * h - b).norm_squared())
        .sum();
    Some(Start { s, b, h, cost })
}

/// Rig-referenced fit of one magnetometer (see the module docs).
// Long: the fit reads top to bottom: start, weights, solve, covariance, result.
#[allow(clippy::too_many_lines)]
pub fn fit_mag_rig(
    sensor_id: &str,
    obs: &[MagObservation],
    opts: &MagRigOptions,
) -> Result<MagCalibration> {
    let what = format!("magnetometer rig fit of {sensor_id}");
    if obs.len() < 6 {
        return Err(Error::TooFewObservations {
            what,
            expected: 6,
            got: obs.len(),
        });
    }
    let f = opts.field_intensity_t * UT;
    if !(f.is_finite() && f > 0.0) {
        return Err(Error::invalid(
            "field_intensity_t",
            "a finite intensity > 0 (tesla)",
            opts.field_intensity_t,
        ));
    }
    let m: Vec<Vector3<f64>> = obs.iter().map(|o| o.mean_t * UT).collect();
    let rot: Vec<Matrix3<f64>> = obs.iter().map(|o| o.sensor_from_world).collect();
    let starts = [
        Vector3::new(0.0, 0.5, -0.87),
        Vector3::new(0.0, 0.5, 0.87),
        Vector3::new(0.87, 0.0, -0.5),
        Vector3::new(-0.87, 0.0, -0.5),
        Vector3::new(0.0, -0.87, -0.5),
        Vector3::new(0.6, 0.6, 0.5),
    ];
    let Start {
        s: mut s0,
        b: b0,
        h: mut h0,
        ..
    } = starts
        .iter()
        .filter_map(|h| als(&m, &rot, f, *h))
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .ok_or_else(|| Error::Singular {
            what: format!("{what}: start"),
        })?;
    if s0.determinant() < 0.0 {
        s0 = -s0;
        h0 = -h0;
    }
    // weights: Cholesky of each window's covariance (uT^2), inverted
    let floor2 = (opts.mean_std_floor_t * UT).powi(2);
    let sig2 = opts.reference_angle_std_rad.powi(2);
    let mut whiten = Vec::with_capacity(obs.len());
    for (o, q) in obs.iter().zip(&rot) {
        let k = skew(&(q * h0));
        let v = o.cov_of_mean * (UT * UT)
            + Matrix3::identity() * floor2
            + s0 * k * k.transpose() * s0.transpose() * sig2;
        let l = v
            .cholesky()
            .ok_or_else(|| Error::NonPositiveCovariance {
                window: o.label.clone(),
            })?
            .l();
        let li = l
            .try_inverse()
            .ok_or_else(|| Error::NonPositiveCovariance {
                window: o.label.clone(),
            })?;
        whiten.push(li);
    }
    let unpack = |p: &DVector<f64>| {
        let s = Matrix3::from_fn(|r, c| p[3 * r + c]);
        let b = Vector3::new(p[9], p[10], p[11]);
        (s, b, p[12], p[13])
    };
    let resid = |p: &DVector<f64>| {
        let (s, b, i, a) = unpack(p);
        let h = field(f, i, a);
        let mut out = DVector::zeros(3 * obs.len());
        for (k, (mk, q)) in m.iter().zip(&rot).enumerate() {
            let e = whiten[k] * (mk - s * q * h - b);
            out.fixed_rows_mut::<3>(3 * k).copy_from(&e);
        }
        out
    };
    let jac = |p: &DVector<f64>| {
        let (s, _, i, a) = unpack(p);
        let h = field(f, i, a);
        let dh_di = Vector3::new(-i.sin() * a.sin(), -i.sin() * a.cos(), -i.cos()) * f;
        let dh_da = Vector3::new(i.cos() * a.cos(), -i.cos() * a.sin(), 0.0) * f;
        let mut j = DMatrix::zeros(3 * obs.len(), 14);
        for (k, q) in rot.iter().enumerate() {
            // d(model)/dp, then residual = -whiten * that
            let mut d = nalgebra::SMatrix::<f64, 3, 14>::zeros();
            let r = q * h;
            for row in 0..3 {
                for col in 0..3 {
                    d[(row, 3 * row + col)] = r[col];
                }
                d[(row, 9 + row)] = 1.0;
            }
            d.set_column(12, &(s * q * dh_di));
            d.set_column(13, &(s * q * dh_da));
            let w = -(whiten[k] * d);
            j.view_mut((3 * k, 0), (3, 14)).copy_from(&w);
        }
        j
    };
    let i0 = (-h0.z / f).clamp(-1.0, 1.0).asin();
    let a0 = h0.x.atan2(h0.y);
    let mut p0 = DVector::zeros(14);
    for r in 0..3 {
        for c in 0..3 {
            p0[3 * r + c] = s0[(r, c)];
        }
        p0[9 + r] = b0[r];
    }
    p0[12] = i0;
    p0[13] = a0;
    let sol = levenberg_marquardt(&what, &resid, &jac, p0, 200)?;
    let check = rank_check(&sol.jacobian, opts.max_condition);
    if !check.undetermined.is_empty()
        || check.condition.is_nan()
        || check.condition > opts.max_condition
    {
        return Err(Error::Undetermined {
            what,
            undetermined: check.undetermined.iter().map(|&k| param_name(k)).collect(),
            condition: check.condition,
            max_condition: opts.max_condition,
        });
    }
    let jtj = sol.jacobian.transpose() * &sol.jacobian;
    let cov = jtj.try_inverse().ok_or_else(|| Error::Singular {
        what: format!("{what}: J^T J"),
    })?;
    let (s, b, i, a) = unpack(&sol.p);
    // S dimensionless, b from uT to T
    let scale = |k: usize| if (9..12).contains(&k) { 1.0 / UT } else { 1.0 };
    let cov12 = DMatrix::from_fn(12, 12, |r, c| cov[(r, c)] * scale(r) * scale(c));
    let deg = f64::to_degrees;
    let field_est = FieldEstimate {
        intensity_t: opts.field_intensity_t,
        inclination_deg: Some(deg(i)),
        inclination_std_deg: Some(deg(cov[(12, 12)].max(0.0).sqrt())),
        azimuth_deg: Some(deg(a).rem_euclid(360.0)),
        azimuth_std_deg: Some(deg(cov[(13, 13)].max(0.0).sqrt())),
    };
    let mut cal =
        MagCalibration::from_parts(sensor_id, MagMethod::Rig, &s, &(b / UT), &cov12, field_est)?;
    let h = field(f, i, a);
    let ss: f64 = m
        .iter()
        .zip(&rot)
        .map(|(mk, q)| (mk - s * q * h - b).norm_squared())
        .sum();
    cal.residual_rms = (ss / (3 * obs.len()) as f64).sqrt() / UT;
    cal.windows_used = obs.len();
    cal.chi2 = Chi2::new(sol.residuals.norm_squared(), 3 * obs.len() - 14);
    Ok(cal)
}

fn param_name(k: usize) -> String {
    match k {
        0..9 => format!("S[{}][{}]", k / 3, k % 3),
        9..12 => format!("b[{}]", k - 9),
        12 => "inclination".to_owned(),
        _ => "azimuth".to_owned(),
    }
}
