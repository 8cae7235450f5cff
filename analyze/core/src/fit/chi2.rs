//! The chi-square goodness of fit of a weighted least-squares calibration: reduced
//! chi-square, degrees of freedom and the p-value `P(X >= chi2)` for `X ~ chi2(dof)`.
//!
//! The p-value is the regularized upper incomplete gamma function `Q(dof/2, chi2/2)`,
//! computed by its power series for `x < a + 1` and by Lentz's continued fraction otherwise
//! (the classic pair of Numerical Recipes, section 6.2), with `ln Gamma` from the Lanczos
//! approximation (g = 7, 9 terms; relative error below 1e-15 on the positive reals). Written
//! here rather than taken from `statrs` so that the numeric core keeps its three
//! dependencies (`statrs` would add a second `nalgebra` and a dozen crates for one function);
//! the unit tests check it against chi-square tables and closed forms.

use serde::{Deserialize, Serialize};

/// Goodness of fit of one calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Chi2 {
    /// Chi-square of the whitened residuals.
    pub chi2: f64,
    /// Degrees of freedom (equations minus unknowns).
    pub dof: usize,
    /// `chi2 / dof`.
    pub reduced: f64,
    /// `P(X >= chi2)` for `X ~ chi2(dof)`: small values (below 1e-3, say) mean the error
    /// model misses something.
    pub p_value: f64,
}

impl Chi2 {
    /// The statistics of `chi2` with `dof` degrees of freedom; `None` when `dof` is 0 or
    /// `chi2` is not finite.
    pub fn new(chi2: f64, dof: usize) -> Option<Self> {
        if dof == 0 || !chi2.is_finite() || chi2 < 0.0 {
            return None;
        }
        Some(Self {
            chi2,
            dof,
            reduced: chi2 / dof as f64,
            p_value: chi2_survival(chi2, dof as f64),
        })
    }
}

/// `P(X >= x)` for `X ~ chi2(k)`.
pub fn chi2_survival(x: f64, k: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    gamma_q(0.5 * k, 0.5 * x)
}

/// Natural log of the gamma function for `z > 0` (Lanczos, g = 7, n = 9).
fn ln_gamma(z: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if z < 0.5 {
        // reflection: Gamma(z) Gamma(1 - z) = pi / sin(pi z)
        let pi = std::f64::consts::PI;
        return (pi / (pi * z).sin()).ln() - ln_gamma(1.0 - z);
    }
    let z = z - 1.0;
    let mut a = C[0];
    let t = z + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (z + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + a.ln()
}

/// Regularized upper incomplete gamma `Q(a, x) = Gamma(a, x) / Gamma(a)`, `a > 0`, `x >= 0`.
fn gamma_q(a: f64, x: f64) -> f64 {
    const EPS: f64 = 1e-15;
    const MAX_ITER: usize = 10_000;
    if x <= 0.0 {
        return 1.0;
    }
    let ln_pre = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // series for P(a, x)
        let mut ap = a;
        let mut del = 1.0 / a;
        let mut sum = del;
        for _ in 0..MAX_ITER {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * EPS {
                break;
            }
        }
        (1.0 - sum * ln_pre.exp()).clamp(0.0, 1.0)
    } else {
        // continued fraction for Q(a, x) (modified Lentz)
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..=MAX_ITER {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < EPS {
                break;
            }
        }
        (ln_pre.exp() * h).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_gamma_matches_factorials_and_half_integers() {
        for n in 1..20u32 {
            let f: f64 = (1..n).map(f64::from).product();
            assert!((ln_gamma(f64::from(n)) - f.ln()).abs() < 1e-12, "{n}");
        }
        let sqrt_pi = std::f64::consts::PI.sqrt();
        assert!((ln_gamma(0.5) - sqrt_pi.ln()).abs() < 1e-13);
        assert!((ln_gamma(1.5) - (0.5 * sqrt_pi).ln()).abs() < 1e-13);
    }

    #[test]
    fn survival_matches_closed_forms() {
        // k = 2: P(X >= x) = exp(-x/2); k = 1: erfc(sqrt(x/2)) at x = 1 is 0.3173105078629141.
        for x in [0.1, 1.0, 3.0, 10.0, 50.0] {
            let q = chi2_survival(x, 2.0);
            assert!((q - (-x / 2.0_f64).exp()).abs() < 1e-13, "{x}: {q}");
        }
        assert!((chi2_survival(1.0, 1.0) - 0.317_310_507_862_914_1).abs() < 1e-12);
        // k = 4: exp(-x/2) (1 + x/2)
        for x in [0.5, 2.0, 9.0, 40.0] {
            let want = (-x / 2.0_f64).exp() * (1.0 + x / 2.0);
            assert!((chi2_survival(x, 4.0) - want).abs() < 1e-13, "{x}");
        }
    }

    #[test]
    fn survival_matches_the_chi_square_table() {
        // (dof, critical value at upper-tail probability p, p) from standard tables
        let table = [
            (1.0, 3.841_458_820_694_124, 0.05),
            (3.0, 7.814_727_903_251_178, 0.05),
            (6.0, 12.591_587_243_743_977, 0.05),
            (10.0, 23.209_251_158_954_356, 0.01),
            (30.0, 43.772_971_825_742_19, 0.05),
            (100.0, 124.342_113_404_004_07, 0.05),
        ];
        for (k, x, p) in table {
            let q = chi2_survival(x, k);
            assert!(((q - p) / p).abs() < 1e-9, "dof {k}: {q} vs {p}");
        }
        assert!((chi2_survival(0.0, 3.0) - 1.0).abs() < 1e-15);
        assert!(chi2_survival(1e4, 3.0) < 1e-300);
    }

    #[test]
    fn new_refuses_zero_dof() {
        assert!(Chi2::new(1.0, 0).is_none());
        let c = Chi2::new(12.0, 6).unwrap();
        assert!((c.reduced - 2.0).abs() < 1e-15);
        assert!((c.p_value - chi2_survival(12.0, 6.0)).abs() < 1e-15);
    }
}
