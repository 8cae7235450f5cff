//! Rig-free magnetometer fit: readings `m_i` of a sensor turned through many orientations
//! (hand-held, or imported data without poses) lie on the ellipsoid `|C (m_i - b)| = F`.
//! Unknowns: `b` (3) and a symmetric `C` (6), so `S = C^-1` is symmetric: with
//! `S_true = P Q` (`P` symmetric positive definite, `Q` orthogonal) the data only show `P`,
//! because `Q u` is on the sphere whenever `u` is. This is the soft-iron form autopilots
//! store (diagonal and symmetric off-diagonal).
//!
//! Levenberg-Marquardt on the radial residuals `|C (m_i - b)| - F` from the box centre and
//! the mean radius; the covariance is `sigma^2 (J^T J)^-1` with `sigma^2` from the residuals
//! (no per-reading weights are known), propagated to `S` by `dS = -S dC S`.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::UT;
use super::calibration::{FieldEstimate, MagCalibration, MagMethod};
use crate::error::{Error, Result};
use crate::fit::lm::{covariance, levenberg_marquardt};

/// Fewest readings accepted.
pub const MIN_READINGS: usize = 12;

/// Symmetric-matrix basis of parameter `k` (0..6: xx, yy, zz, xy, xz, yz).
fn basis(k: usize) -> Matrix3<f64> {
    let (i, j) = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)][k];
    let mut e = Matrix3::zeros();
    e[(i, j)] = 1.0;
    e[(j, i)] = 1.0;
    e
}

fn unpack(p: &DVector<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    let b = Vector3::new(p[0], p[1], p[2]);
    let c = (0..6).fold(Matrix3::zeros(), |acc, k| acc + basis(k) * p[3 + k]);
    (b, c)
}

fn name(k: usize) -> String {
    if k < 3 {
        format!("b[{k}]")
    } else {
        [
            "C[0][0]", "C[1][1]", "C[2][2]", "C[0][1]", "C[0][2]", "C[1][2]",
        ][k - 3]
            .to_owned()
    }
}

/// Ellipsoid fit of `readings_t` (tesla) for a field of `field_intensity_t` (tesla).
pub fn fit_mag_ellipsoid(
    sensor_id: &str,
    readings_t: &[Vector3<f64>],
    field_intensity_t: f64,
) -> Result<MagCalibration> {
    let what = format!("magnetometer ellipsoid fit of {sensor_id}");
    if readings_t.len() < MIN_READINGS {
        return Err(Error::TooFewObservations {
            what,
            expected: MIN_READINGS,
            got: readings_t.len(),
        });
    }
    let f = field_intensity_t * UT;
    if !(f.is_finite() && f > 0.0) {
        return Err(Error::invalid(
            "field_intensity_t",
            "a finite intensity > 0 (tesla)",
            field_intensity_t,
        ));
    }
    let m: Vec<Vector3<f64>> = readings_t.iter().map(|v| v * UT).collect();
    let lo = m
        .iter()
        .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v));
    let hi = m
        .iter()
        .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
    let b0 = (lo + hi) / 2.0;
    let r0 = m.iter().map(|v| (v - b0).norm()).sum::<f64>() / m.len() as f64;
    let mut p0 = DVector::zeros(9);
    p0.fixed_rows_mut::<3>(0).copy_from(&b0);
    for k in 0..3 {
        p0[3 + k] = f / r0;
    }
    let resid = |p: &DVector<f64>| {
        let (b, c) = unpack(p);
        DVector::from_iterator(m.len(), m.iter().map(|v| (c * (v - b)).norm() - f))
    };
    let jac = |p: &DVector<f64>| {
        let (b, c) = unpack(p);
        let mut j = DMatrix::zeros(m.len(), 9);
        for (i, v) in m.iter().enumerate() {
            let d = v - b;
            let w = c * d;
            let n = w / w.norm().max(1e-300);
            let db = -(c.transpose() * n);
            for k in 0..3 {
                j[(i, k)] = db[k];
            }
            for k in 0..6 {
                j[(i, 3 + k)] = n.dot(&(basis(k) * d));
            }
        }
        j
    };
    let sol = levenberg_marquardt(&what, &resid, &jac, p0, 200)?;
    let (cov9, sigma2) = covariance(&what, &sol, &name, 1e8)?;
    let (b, c) = unpack(&sol.p);
    let s = c.try_inverse().ok_or_else(|| Error::Singular {
        what: format!("{what}: C"),
    })?;
    // 12 x 9 map from (b, C params) to (S row-major, b in tesla)
    let mut g = DMatrix::zeros(12, 9);
    for k in 0..6 {
        let ds = -(s * basis(k) * s);
        for r in 0..3 {
            for col in 0..3 {
                g[(3 * r + col, 3 + k)] = ds[(r, col)];
            }
        }
    }
    for k in 0..3 {
        g[(9 + k, k)] = 1.0 / UT;
    }
    let cov12 = &g * cov9 * g.transpose();
    let field = FieldEstimate {
        intensity_t: field_intensity_t,
        inclination_deg: None,
        inclination_std_deg: None,
        azimuth_deg: None,
        azimuth_std_deg: None,
    };
    let mut cal = MagCalibration::from_parts(
        sensor_id,
        MagMethod::Ellipsoid,
        &s,
        &(b / UT),
        &cov12,
        field,
    )?;
    cal.residual_rms = sigma2.sqrt() / UT;
    cal.windows_used = m.len();
    Ok(cal)
}
