//! A small Levenberg-Marquardt solver (Marquardt's diagonal scaling) on nalgebra, and the
//! covariance of the solution from the Jacobian.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::fit::rank_check;

/// Solution of a least-squares problem.
pub(crate) struct LmSolution {
    pub p: DVector<f64>,
    pub residuals: DVector<f64>,
    pub jacobian: DMatrix<f64>,
    pub iterations: usize,
}

/// Minimises |f(p)|^2 from `p0`; `jac` returns the Jacobian of `f`.
pub(crate) fn levenberg_marquardt(
    what: &str,
    f: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    jac: &dyn Fn(&DVector<f64>) -> DMatrix<f64>,
    p0: DVector<f64>,
    max_iterations: usize,
) -> Result<LmSolution> {
    let mut p = p0;
    let mut r = f(&p);
    let mut cost = r.norm_squared();
    if !cost.is_finite() {
        return Err(Error::invalid(
            what,
            "a finite cost at the initial guess",
            cost,
        ));
    }
    let mut lambda = 1e-3;
    let mut j = jac(&p);
    for it in 0..max_iterations {
        let jt = j.transpose();
        let jtj = &jt * &j;
        let g = &jt * &r;
        let mut improved = false;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for k in 0..a.ncols() {
                a[(k, k)] += lambda * jtj[(k, k)].max(1e-300);
            }
            let Some(ch) = nalgebra::Cholesky::new(a) else {
                lambda *= 10.0;
                continue;
            };
            let step = ch.solve(&(-&g));
            let trial = &p + &step;
            let rt = f(&trial);
            let ct = rt.norm_squared();
            if ct.is_finite() && ct < cost {
                let rel = (cost - ct) / cost.max(1e-300);
                let small_step = step.norm() <= 1e-12 * (p.norm() + 1e-12);
                p = trial;
                r = rt;
                cost = ct;
                lambda = (lambda / 3.0).max(1e-12);
                improved = true;
                j = jac(&p);
                if rel < 1e-14 || small_step {
                    return Ok(LmSolution {
                        p,
                        residuals: r,
                        jacobian: j,
                        iterations: it + 1,
                    });
                }
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            // No decrease possible: at a minimum to machine precision.
            return Ok(LmSolution {
                p,
                residuals: r,
                jacobian: j,
                iterations: it + 1,
            });
        }
    }
    Err(Error::NoConvergence {
        what: what.to_owned(),
        max_iterations,
        cost,
    })
}

/// Central-difference Jacobian with per-parameter steps.
pub(crate) fn numeric_jacobian(
    f: &dyn Fn(&DVector<f64>) -> DVector<f64>,
    p: &DVector<f64>,
    steps: &[f64],
) -> DMatrix<f64> {
    let m = f(p).len();
    let mut jm = DMatrix::<f64>::zeros(m, p.len());
    for k in 0..p.len() {
        let h = steps[k];
        let mut pp = p.clone();
        pp[k] += h;
        let fp = f(&pp);
        pp[k] -= 2.0 * h;
        let fm = f(&pp);
        jm.set_column(k, &((fp - fm) / (2.0 * h)));
    }
    jm
}

/// `sigma^2 (J^T J)^-1` with `sigma^2` = residual sum of squares / (m - n); fails with the
/// names of weakly determined parameters when `J` is rank-deficient or ill-conditioned.
pub(crate) fn covariance(
    what: &str,
    sol: &LmSolution,
    names: &dyn Fn(usize) -> String,
    max_condition: f64,
) -> Result<(DMatrix<f64>, f64)> {
    let (m, n) = sol.jacobian.shape();
    if m <= n {
        return Err(Error::TooFewObservations {
            what: what.to_owned(),
            expected: n + 1,
            got: m,
        });
    }
    let check = rank_check(&sol.jacobian, max_condition);
    if !check.undetermined.is_empty() || check.condition.is_nan() || check.condition > max_condition
    {
        return Err(Error::Undetermined {
            what: what.to_owned(),
            undetermined: check.undetermined.into_iter().map(names).collect(),
            condition: check.condition,
            max_condition,
        });
    }
    let sigma2 = sol.residuals.norm_squared() / (m - n) as f64;
    let jtj = sol.jacobian.transpose() * &sol.jacobian;
    let inv = jtj.try_inverse().ok_or_else(|| Error::Singular {
        what: format!("{what}: J^T J"),
    })?;
    Ok((inv * sigma2, sigma2))
}
