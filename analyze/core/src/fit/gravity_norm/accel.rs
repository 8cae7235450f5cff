//! Accelerometer gravity-norm fit: 9 unknowns (upper-triangular `C`, `b`), Levenberg-Marquardt
//! with the analytic Jacobian, started from an axis-aligned ellipsoid fit.

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::lm::{covariance, levenberg_marquardt};
use crate::fit::{Calibration, CalibrationMeta, Method, Skipped, WindowMean, skipped_of};

/// Options of the gravity-norm fits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GravityNormOptions {
    /// Local gravity (m/s^2).
    pub gravity_mps2: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Largest accepted condition number of the equilibrated Jacobian.
    pub max_condition: f64,
}

impl Default for GravityNormOptions {
    fn default() -> Self {
        Self {
            gravity_mps2: imurig_units::STANDARD_GRAVITY_MPS2,
            max_iterations: 200,
            max_condition: 1e8,
        }
    }
}

/// Result of [`fit_accel_gravity_norm`].
#[derive(Debug, Clone, PartialEq)]
pub struct AccelGravityNormFit {
    /// `S = C^-1` upper triangular; `residual_rms` is the RMS of |calibrated| - g (m/s^2).
    /// Covariance: sigma^2 (J^T J)^-1 with sigma^2 from the residuals (the norm residuals are
    /// dominated by model error, not white noise, so they set the scale).
    pub calibration: Calibration,
    /// |calibrated mean| - g per used pose (m/s^2).
    pub residuals: Vec<(String, f64)>,
    /// Windows left out.
    pub skipped: Vec<Skipped>,
    /// Levenberg-Marquardt iterations.
    pub iterations: usize,
}

const NAMES: [&str; 9] = [
    "C[0][0]", "C[0][1]", "C[0][2]", "C[1][1]", "C[1][2]", "C[2][2]", "b[0]", "b[1]", "b[2]",
];
const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

fn c_of(p: &DVector<f64>) -> Matrix3<f64> {
    Matrix3::new(p[0], p[1], p[2], 0.0, p[3], p[4], 0.0, 0.0, p[5])
}

/// Fits the accelerometer so that the calibrated norm of every usable static pose is g.
pub fn fit_accel_gravity_norm(
    meta: &CalibrationMeta,
    poses: &[WindowMean],
    opts: &GravityNormOptions,
) -> Result<AccelGravityNormFit> {
    let what = format!("gravity-norm accelerometer fit of {}", meta.sensor_id);
    let g = opts.gravity_mps2;
    if !(g > 0.0 && g.is_finite()) {
        return Err(Error::invalid("gravity_mps2", "a finite value > 0", g));
    }
    let mut skipped = Vec::new();
    let mut used = Vec::new();
    for w in poses {
        if w.is_usable() {
            used.push(w);
        } else {
            skipped.push(skipped_of(&w.label, &w.flags, w.accel.count() == 0));
        }
    }
    if used.len() < 10 {
        return Err(Error::TooFewObservations {
            what,
            expected: 10,
            got: used.len(),
        });
    }
    let means: Vec<Vector3<f64>> = used.iter().map(|w| w.accel.mean()).collect();
    let p0 = initial_guess(&means, g)?;
    let f = |p: &DVector<f64>| {
        let c = c_of(p);
        let b = Vector3::new(p[6], p[7], p[8]);
        DVector::from_iterator(means.len(), means.iter().map(|m| (c * (m - b)).norm() - g))
    };
    let jac = |p: &DVector<f64>| {
        let c = c_of(p);
        let b = Vector3::new(p[6], p[7], p[8]);
        let mut j = DMatrix::<f64>::zeros(means.len(), 9);
        for (k, m) in means.iter().enumerate() {
            let v = m - b;
            let a = c * v;
            let n = a.norm().max(1e-300);
            for (q, &(r, s)) in UPPER.iter().enumerate() {
                j[(k, q)] = a[r] * v[s] / n;
            }
            let db = -(c.transpose() * a) / n;
            for i in 0..3 {
                j[(k, 6 + i)] = db[i];
            }
        }
        j
    };
    let sol = levenberg_marquardt(&what, &f, &jac, p0, opts.max_iterations)?;
    let (cov_p, _) = covariance(&what, &sol, &|k| NAMES[k].to_owned(), opts.max_condition)?;
    let c = c_of(&sol.p);
    let s = c
        .try_inverse()
        .ok_or_else(|| Error::Singular { what: what.clone() })?;
    let b = Vector3::new(sol.p[6], sol.p[7], sol.p[8]);
    // d S = -S dC S maps the C entries to S entries.
    let mut gmap = SMatrix::<f64, 12, 9>::zeros();
    for (q, &(i, j)) in UPPER.iter().enumerate() {
        for k in 0..3 {
            for l in 0..3 {
                gmap[(3 * k + l, q)] = -s[(k, i)] * s[(j, l)];
            }
        }
    }
    for i in 0..3 {
        gmap[(9 + i, 6 + i)] = 1.0;
    }
    let mut cp = SMatrix::<f64, 9, 9>::zeros();
    cp.copy_from(&cov_p);
    let cov = gmap * cp * gmap.transpose();
    let rms = (sol.residuals.norm_squared() / used.len() as f64).sqrt();
    let calibration =
        Calibration::from_parts(meta, Method::GravityNorm, &s, &b, &cov, rms, used.len())?;
    let residuals = used
        .iter()
        .zip(sol.residuals.iter())
        .map(|(w, &r)| (w.label.clone(), r))
        .collect();
    Ok(AccelGravityNormFit {
        calibration,
        residuals,
        skipped,
        iterations: sol.iterations,
    })
}

/// Axis-aligned ellipsoid through the means (linear least squares), falling back to the
/// per-axis min/max midpoint when the poses do not span an ellipsoid.
fn initial_guess(means: &[Vector3<f64>], g: f64) -> Result<DVector<f64>> {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for m in means {
        lo = lo.inf(m);
        hi = hi.sup(m);
    }
    let mut center = (lo + hi) / 2.0;
    let mut radius = (hi - lo) / 2.0;
    let a = DMatrix::from_fn(means.len(), 6, |k, q| {
        let m = means[k] - center;
        if q < 3 { m[q] * m[q] } else { m[q - 3] }
    });
    let ones = DVector::from_element(means.len(), 1.0);
    if let Ok(sol) = a.clone().svd(true, true).solve(&ones, 1e-12) {
        let p = sol;
        if p[0] > 0.0 && p[1] > 0.0 && p[2] > 0.0 {
            let c = Vector3::new(
                -p[3] / (2.0 * p[0]),
                -p[4] / (2.0 * p[1]),
                -p[5] / (2.0 * p[2]),
            );
            let gg = 1.0 + p[0] * c[0] * c[0] + p[1] * c[1] * c[1] + p[2] * c[2] * c[2];
            if gg > 0.0 {
                center += c;
                radius = Vector3::new((gg / p[0]).sqrt(), (gg / p[1]).sqrt(), (gg / p[2]).sqrt());
            }
        }
    }
    if radius.iter().any(|&r| !(r > 0.0 && r.is_finite())) {
        return Err(Error::invalid(
            "static poses",
            "means spanning all three axes",
            format!("radii {radius:?}"),
        ));
    }
    Ok(DVector::from_vec(vec![
        g / radius[0],
        0.0,
        0.0,
        g / radius[1],
        0.0,
        g / radius[2],
        center[0],
        center[1],
        center[2],
    ]))
}
