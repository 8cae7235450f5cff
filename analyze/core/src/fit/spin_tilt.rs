//! The spin-axis tilt as a nuisance parameter of the `rig` gyroscope fit.
//!
//! The gyro references of spin windows assume the nominal spin axis (world z for the
//! Z-outer chain). The real axis is tilted from it by a small world-fixed vector `t` (base
//! tilt plus the Z axis's non-orthogonality, seen against the gravity-levelled poses), the
//! same for every pose, IMU and run on one rig. A spin at rate `w` from a pose with
//! `sensor_from_world` `R` then turns about `R (a + t)`, so its reference errs by
//! `J t` with `J = w R [e_1 e_2]` (`e_1`, `e_2` the world directions perpendicular to the
//! nominal axis `a`; [`crate::fit::window_noise::WindowContext::spin_tilt`] carries `J`).
//! That error is proportional to the rate and its direction in the sensor frame changes with
//! the pose, so `S` cannot absorb it: left out, it shows as the same rate-proportional
//! residual pattern in every IMU; budgeted as a random frame rotation it is not what it is.
//!
//! The fit estimates `t` jointly with `S` and `b`: the model is `raw = S (r + J t) + b`,
//! linearised as `S r + S_est J t + b` with `S_est` the previous pass's `S` (three passes;
//! the neglected term `(S - S_est) J t` is second order). The covariance of `S` and `b` is
//! the marginal of the joint covariance, so the uncertainty of `t` is in `S_std` and `b_std`.

use nalgebra::{DMatrix, Matrix3, SMatrix};
use serde::{Deserialize, Serialize};

/// Parameters added to the 12 of `S` and `b` when the tilt is estimated.
pub const TILT_PARAMS: usize = 2;

/// The fitted tilt of the spin axis, rad, in the world directions `e_1`, `e_2`
/// (see the module docs; for the Z-outer chain `e_1` = world x, the direction of the
/// fork's x axis at Z = 0, and `e_2` = world y).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpinAxisTilt {
    /// Tilt towards `e_1` and `e_2`, rad.
    pub tilt_rad: [f64; 2],
    /// Their standard errors, rad.
    pub std_rad: [f64; 2],
    /// Correlation of the two.
    pub correlation: f64,
}

impl SpinAxisTilt {
    /// From the estimate and its 2x2 covariance.
    pub fn new(t: [f64; 2], cov: &SMatrix<f64, 2, 2>) -> Self {
        let s = [cov[(0, 0)].max(0.0).sqrt(), cov[(1, 1)].max(0.0).sqrt()];
        let correlation = if s[0] > 0.0 && s[1] > 0.0 {
            cov[(0, 1)] / (s[0] * s[1])
        } else {
            0.0
        };
        Self {
            tilt_rad: t,
            std_rad: s,
            correlation,
        }
    }

    /// Total tilt, rad.
    pub fn magnitude_rad(&self) -> f64 {
        self.tilt_rad[0].hypot(self.tilt_rad[1])
    }
}

/// The design columns of the tilt for one window: `S_est J` (3 x 2), zero without `J`.
pub fn tilt_columns(s_est: &Matrix3<f64>, j: Option<&[[f64; 3]; 2]>) -> SMatrix<f64, 3, 2> {
    let Some(j) = j else {
        return SMatrix::zeros();
    };
    let jm = SMatrix::<f64, 3, 2>::from_fn(|r, c| j[c][r]);
    s_est * jm
}

/// The reference moved by the tilt `t`: `J t` (zero without `J`).
pub fn tilt_offset(j: Option<&[[f64; 3]; 2]>, t: &[f64; 2]) -> nalgebra::Vector3<f64> {
    let Some(j) = j else {
        return nalgebra::Vector3::zeros();
    };
    nalgebra::Vector3::from_fn(|r, _| j[0][r] * t[0] + j[1][r] * t[1])
}

/// The 12x12 marginal (`S`, `b`) and the tilt's 2x2 block of a 14x14 covariance laid out as
/// `(S row-major, b, t)`.
pub fn split_covariance(cov: &DMatrix<f64>) -> (SMatrix<f64, 12, 12>, SMatrix<f64, 2, 2>) {
    let mut c12 = SMatrix::<f64, 12, 12>::zeros();
    c12.copy_from(&cov.view((0, 0), (12, 12)));
    let mut c2 = SMatrix::<f64, 2, 2>::zeros();
    if cov.nrows() >= 12 + TILT_PARAMS {
        c2.copy_from(&cov.view((12, 12), (2, 2)));
    }
    (c12, c2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_and_offset_agree() {
        let j = [[1.0, 2.0, 3.0], [0.5, -1.0, 0.0]];
        let s = Matrix3::identity() * 2.0;
        let c = tilt_columns(&s, Some(&j));
        let t = [1e-3, -2e-3];
        let off = tilt_offset(Some(&j), &t);
        let via_cols = c * nalgebra::Vector2::new(t[0], t[1]);
        assert!((via_cols - off * 2.0).norm() < 1e-15);
        assert_eq!(tilt_columns(&s, None), SMatrix::<f64, 3, 2>::zeros());
        let cov = SMatrix::<f64, 2, 2>::new(4e-8, 1e-8, 1e-8, 1e-8);
        let st = SpinAxisTilt::new(t, &cov);
        assert!((st.std_rad[0] - 2e-4).abs() < 1e-12 && (st.correlation - 0.5).abs() < 1e-12);
    }
}
