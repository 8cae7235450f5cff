//! Temperature model of an accelerometer or gyroscope: `raw = S(T) * ref + b(T)`,
//! `calibrated = C(T) * (raw - b(T))`, `C(T) = S(T)^-1`, fitted from calibrations made at
//! several temperatures (sessions in a chamber, or windows grouped by temperature).
//!
//! - `b_i(T) = sum_p c_p (T - T_ref)^p` per axis, SI units.
//! - `S(T) = D(T) * S_bar` with `D(T) = diag(d_i(T) / S_bar_ii)`, `d_i(T)` a polynomial in
//!   `T - T_ref` fitted to the diagonal `S_ii` of the calibrations, and `S_bar` the
//!   weighted mean of the calibrations' `S` (its off-diagonal misalignment taken as constant):
//!   a temperature scale change scales each sensor axis (row of `S`).
//!
//! Every polynomial is fitted by weighted least squares with the calibrations' standard
//! errors (`b_std`, `S_std`), so the coefficient covariance is `(A^T W A)^-1`. The order is
//! chosen by the data: starting from a constant, the order is raised while the next
//! coefficient lowers the chi-square by more than [`ORDER_DELTA_CHI2`] (the new coefficient
//! is significant at about 3 sigma) and at least one degree of freedom remains, up to
//! [`MAX_ORDER`].

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::Calibration;
use crate::fit::calibration::{from_rows, to_rows};

/// Highest polynomial order fitted.
pub const MAX_ORDER: usize = 3;
/// Chi-square drop a new order must bring (about a 3-sigma coefficient).
pub const ORDER_DELTA_CHI2: f64 = 9.0;

/// One polynomial `y(T) = sum_p coeffs[p] (T - reference_c)^p`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Poly {
    /// Order chosen (coefficients = order + 1).
    pub order: usize,
    /// Coefficients, constant first.
    pub coeffs: Vec<f64>,
    /// Their standard errors.
    pub coeffs_std: Vec<f64>,
    /// Their covariance.
    pub covariance: Vec<Vec<f64>>,
    /// Chi-square of the fit and its degrees of freedom.
    pub chi2: f64,
    /// Degrees of freedom (points minus coefficients).
    pub dof: usize,
}

impl Poly {
    /// The value at `dt = T - reference`.
    pub fn eval(&self, dt: f64) -> f64 {
        self.coeffs.iter().rev().fold(0.0, |acc, c| acc * dt + c)
    }
}

/// Weighted polynomial fit of order `order` of `y` (std `sigma`) at `x`.
fn poly_of_order(x: &[f64], y: &[f64], sigma: &[f64], order: usize) -> Option<Poly> {
    let n = x.len();
    let k = order + 1;
    let a = DMatrix::from_fn(n, k, |i, j| x[i].powi(j as i32) / sigma[i]);
    let w = DVector::from_fn(n, |i, _| y[i] / sigma[i]);
    let ata = a.transpose() * &a;
    let cov = ata.try_inverse()?;
    let p = &cov * (a.transpose() * &w);
    let chi2 = (&a * &p - &w).norm_squared();
    Some(Poly {
        order,
        coeffs: p.iter().copied().collect(),
        coeffs_std: (0..k).map(|j| cov[(j, j)].max(0.0).sqrt()).collect(),
        covariance: (0..k)
            .map(|i| (0..k).map(|j| cov[(i, j)]).collect())
            .collect(),
        chi2,
        dof: n - k,
    })
}

/// Weighted polynomial of the order the data support (see the module docs).
pub fn fit_poly(x: &[f64], y: &[f64], sigma: &[f64]) -> Result<Poly> {
    if x.len() < 2 || x.len() != y.len() || x.len() != sigma.len() {
        return Err(Error::TooFewObservations {
            what: "temperature polynomial".to_owned(),
            expected: 2,
            got: x.len(),
        });
    }
    if sigma.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::invalid(
            "temperature polynomial sigma",
            "finite standard errors > 0",
            "a zero or non-finite one",
        ));
    }
    let mut best = poly_of_order(x, y, sigma, 0).ok_or_else(|| Error::Singular {
        what: "temperature polynomial of order 0".to_owned(),
    })?;
    for order in 1..=MAX_ORDER.min(x.len().saturating_sub(2)) {
        let Some(next) = poly_of_order(x, y, sigma, order) else {
            break;
        };
        if best.chi2 - next.chi2 > ORDER_DELTA_CHI2 {
            best = next;
        } else {
            break;
        }
    }
    Ok(best)
}

/// One calibration and the temperature it was made at.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalPoint {
    /// Mean temperature of the data, deg C.
    pub temperature_c: f64,
    /// The calibration at that temperature.
    pub calibration: Calibration,
}

/// The temperature model of one sensor, instrument and range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThermalModel {
    /// Sensor id.
    pub sensor_id: String,
    /// Instrument name.
    pub instrument: String,
    /// Range label.
    pub range: String,
    /// Unit of `b` (SI).
    pub units: String,
    /// Model sentence.
    pub convention: String,
    /// `T_ref`, deg C.
    pub reference_c: f64,
    /// Coldest and warmest calibration temperature, deg C (the model's valid range).
    pub t_min_c: f64,
    /// Warmest calibration temperature, deg C.
    pub t_max_c: f64,
    /// `b_i(T)` per axis.
    pub bias: Vec<Poly>,
    /// `S_ii(T)` per axis.
    pub scale: Vec<Poly>,
    /// `S_bar`, row-major.
    #[serde(rename = "S_bar")]
    pub s_bar: [[f64; 3]; 3],
    /// Temperatures of the calibrations used, deg C.
    pub temperatures_c: Vec<f64>,
}

/// Model sentence of [`ThermalModel`].
pub const THERMAL_CONVENTION: &str = "raw = S(T) * ref + b(T); calibrated = C(T) * (raw - b(T)); \
     C(T) = S(T)^-1; S(T) = diag(scale_i(T) / S_bar_ii) * S_bar; polynomials in T - reference_c";

impl ThermalModel {
    /// `b(T)`.
    pub fn b_at(&self, t_c: f64) -> Vector3<f64> {
        let dt = t_c - self.reference_c;
        Vector3::from_fn(|i, _| self.bias[i].eval(dt))
    }

    /// `S(T)`.
    pub fn s_at(&self, t_c: f64) -> Matrix3<f64> {
        let dt = t_c - self.reference_c;
        let s = from_rows(&self.s_bar);
        let d = Vector3::from_fn(|i, _| self.scale[i].eval(dt) / s[(i, i)]);
        Matrix3::from_diagonal(&d) * s
    }

    /// `C(T) * (raw - b(T))`; `None` when `S(T)` is singular.
    pub fn apply(&self, raw: [f64; 3], t_c: f64) -> Option<[f64; 3]> {
        let c = self.s_at(t_c).try_inverse()?;
        Some((c * (Vector3::from(raw) - self.b_at(t_c))).into())
    }
}

/// Fits the temperature model from calibrations of one sensor, instrument and range at
/// `points.len() >= 2` temperatures, polynomials in `T - reference_c`.
pub fn fit_thermal(points: &[ThermalPoint], reference_c: f64) -> Result<ThermalModel> {
    let Some(first) = points.first() else {
        return Err(Error::TooFewObservations {
            what: "temperature model".to_owned(),
            expected: 2,
            got: 0,
        });
    };
    let x: Vec<f64> = points
        .iter()
        .map(|p| p.temperature_c - reference_c)
        .collect();
    let mut bias = Vec::new();
    let mut scale = Vec::new();
    for i in 0..3 {
        let yb: Vec<f64> = points.iter().map(|p| p.calibration.b[i]).collect();
        let sb: Vec<f64> = points.iter().map(|p| p.calibration.b_std[i]).collect();
        bias.push(fit_poly(&x, &yb, &sb)?);
        let ys: Vec<f64> = points.iter().map(|p| p.calibration.s[i][i]).collect();
        let ss: Vec<f64> = points.iter().map(|p| p.calibration.s_std[i][i]).collect();
        scale.push(fit_poly(&x, &ys, &ss)?);
    }
    // weighted mean of S, entry by entry
    let mut s_bar = Matrix3::zeros();
    for r in 0..3 {
        for c in 0..3 {
            let (mut num, mut den) = (0.0, 0.0);
            for p in points {
                let w = 1.0 / p.calibration.s_std[r][c].max(1e-12).powi(2);
                num += w * p.calibration.s[r][c];
                den += w;
            }
            s_bar[(r, c)] = num / den;
        }
    }
    let temps: Vec<f64> = points.iter().map(|p| p.temperature_c).collect();
    let cal = &first.calibration;
    Ok(ThermalModel {
        sensor_id: cal.sensor_id.clone(),
        instrument: cal.instrument.name().to_owned(),
        range: cal.range.clone(),
        units: cal.units.clone(),
        convention: THERMAL_CONVENTION.to_owned(),
        reference_c,
        t_min_c: temps.iter().copied().fold(f64::INFINITY, f64::min),
        t_max_c: temps.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        bias,
        scale,
        s_bar: to_rows(&s_bar),
        temperatures_c: temps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_order_follows_the_data() {
        let x: Vec<f64> = (-3..=3).map(|k| f64::from(k) * 10.0).collect();
        let sigma = vec![1e-3; x.len()];
        // a line with noise-free points: order 1 (the quadratic brings nothing)
        let line: Vec<f64> = x.iter().map(|t| 0.5 + 0.02 * t).collect();
        let p = fit_poly(&x, &line, &sigma).unwrap();
        assert_eq!(p.order, 1);
        assert!((p.coeffs[1] - 0.02).abs() < 1e-12);
        // a clear quadratic: order 2, and the value is reproduced
        let quad: Vec<f64> = x.iter().map(|t| 0.5 + 0.02 * t + 1e-4 * t * t).collect();
        let p = fit_poly(&x, &quad, &sigma).unwrap();
        assert_eq!(p.order, 2);
        assert!((p.eval(15.0) - (0.5 + 0.3 + 0.0225)).abs() < 1e-9);
        // a constant within its noise: order 0
        let flat: Vec<f64> = x.iter().map(|t| 1.0 + 1e-4 * (t / 10.0).sin()).collect();
        assert_eq!(fit_poly(&x, &flat, &sigma).unwrap().order, 0);
        assert!(fit_poly(&x[..1], &flat[..1], &sigma[..1]).is_err());
    }
}
