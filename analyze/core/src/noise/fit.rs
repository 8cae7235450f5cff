//! The IEEE 952 noise terms fitted to an Allan curve.
//!
//! Model (Allan variance of a rate signal, `u` its unit):
//!
//! ```text
//! sigma^2(tau) = 3 Q^2 / tau^2 + N^2 / tau + (2 ln 2 / pi) B^2 + K^2 tau / 3 + R^2 tau^2 / 2
//! ```
//!
//! linear in the five coefficients `c = (3Q^2, N^2, 0.4413 B^2, K^2/3, R^2/2)`. The fit is a
//! weighted least squares of the measured `sigma^2(tau_i)` with weights
//! `edf_i / (2 model_i^2)` (the variance of a chi-square estimate with `edf_i` degrees of
//! freedom is `2 sigma^4 / edf`), iterated: the model of the previous pass sets the weights.
//! The noise type of each edf ([`super::edf`]) comes from the measured local slope of the
//! curve (below -1.5 white PM, to -0.5 white FM, to +0.5 flicker FM, above random-walk FM),
//! the edf capped at the white-FM value (a slope misread at the noisy long-tau end must not
//! claim the white-PM edf of about n/2). Coefficients are kept non-negative by dropping the most negative term
//! and refitting (active set). A term is reported only when it is resolved: its coefficient
//! is at least twice its standard error and it makes at least a quarter of the model variance
//! at one of the measured taus; otherwise it is dropped from the model, the rest refitted,
//! and the term is `None` (`null` in `noise.json`).
//!
//! Uncertainty: the coefficient covariance `(A^T W A)^-1`, scaled by the reduced chi-square
//! when that exceeds 1 (a curve the five terms do not describe, e.g. a Gauss-Markov bump,
//! widens the errors instead of hiding), propagated to each parameter
//! (`std(p) = p std(c) / (2 c)`). Octave estimates share samples, so they are not quite
//! independent; the standard errors are somewhat optimistic for that reason.
//!
//! A first-order Gauss-Markov bias (what simple simulators and many filters model) has no
//! flat region: its Allan curve is a bump that the flicker term cannot follow. So a second
//! model replaces the flicker term by a Gauss-Markov term `s^2 g(tau; tau_c)` (the exact
//! Allan variance of [`super::gauss_markov`], linear in `s^2`), with `tau_c` on a grid of 8
//! values per decade between the shortest tau and the one whose peak (`1.89 tau_c`) lies three
//! octaves below the longest tau (a bump not seen to fall over the well-determined part of the
//! curve cannot be told from a random walk: the last octaves have only a few degrees of
//! freedom). The bump model
//! wins when its chi-square is lower by more than 4 (it has one parameter more); when the bump wins, `B` is stated for it as
//! [`bias_instability_of_gauss_markov`] (`0.9298 s`, the read-off rule applied to the
//! bump's peak) and `tau_c` is the grid value (good to a factor `10^(1/16)`).
//!
//! With the flicker model, `tau_c` is still reported where the curve shows a significant
//! local maximum (a point whose lower confidence bound lies above the upper bound of a point
//! on either side): a Gauss-Markov Allan deviation peaks at `tau = 1.89 tau_c`, so
//! `tau_c = tau_peak / 1.89`, good to the octave spacing (a factor `sqrt 2`).

use nalgebra::{DMatrix, DVector};

use super::allan::AllanPoint;
use super::edf::{NoiseType, adev_interval, edf};
use super::gauss_markov::{
    PEAK_TAU_OVER_TAU_C, bias_instability_of_gauss_markov, gauss_markov_avar,
};
use crate::error::{Error, Result};

/// Confidence level of the reported Allan deviation intervals (one sigma).
pub const CI_LEVEL: f64 = 0.683;

/// `2 ln 2 / pi`, the flicker-noise Allan variance per `B^2`.
pub const FLICKER_FACTOR: f64 = 2.0 * std::f64::consts::LN_2 / std::f64::consts::PI;

/// Names of the terms in model order.
pub const TERMS: [&str; 5] = ["Q", "N", "B", "K", "R"];

/// A fitted parameter and its standard error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Value, SI.
    pub value: f64,
    /// Standard error, SI.
    pub std: f64,
}

/// One Allan curve point with its edf and confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurvePoint {
    /// The measured point.
    pub point: AllanPoint,
    /// Equivalent degrees of freedom.
    pub edf: f64,
    /// Noise type assumed for the edf (from the measured local slope).
    pub noise: NoiseType,
    /// Lower bound of the [`CI_LEVEL`] interval of the deviation.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Fitted model deviation at this tau.
    pub model: f64,
}

/// The fitted noise terms of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseFit {
    /// Quantization, u*s.
    pub q: Option<Param>,
    /// White noise, u/sqrt(Hz) (two-sided).
    pub n: Option<Param>,
    /// Bias instability, u.
    pub b: Option<Param>,
    /// Rate random walk, u*sqrt(Hz).
    pub k: Option<Param>,
    /// When `k` is not resolved: an upper bound on it from the curve ([`k_upper_bound`]),
    /// u*sqrt(Hz); `None` when `k` is resolved.
    pub k_upper: Option<f64>,
    /// Rate ramp, u/s.
    pub r: Option<Param>,
    /// Bias correlation time, s, where the curve shows one.
    pub tau_c_s: Option<f64>,
    /// True when `b` and `tau_c_s` come from a fitted Gauss-Markov bump (instead of the
    /// flicker term).
    pub bump: bool,
    /// Reduced chi-square of the final fit.
    pub reduced_chi2: f64,
    /// The curve with edf, intervals and the model.
    pub points: Vec<CurvePoint>,
}

impl NoiseFit {
    /// The parameters in model order `Q, N, B, K, R`.
    pub fn params(&self) -> [Option<Param>; 5] {
        [self.q, self.n, self.b, self.k, self.r]
    }
}

/// Chi-square the bump model must gain over the flicker model to be preferred (it has one
/// parameter more, `tau_c`).
const BUMP_CHI2_GAIN: f64 = 4.0;

/// Number of model terms: the five IEEE 952 terms and a Gauss-Markov bump.
const NT: usize = 6;

/// Index of the Gauss-Markov term.
const GM: usize = 5;

/// The model's terms at one correlation time `tau_c` of the Gauss-Markov term.
#[derive(Debug, Clone, Copy)]
struct Basis {
    tau_c: f64,
}

impl Basis {
    fn at(self, j: usize, tau: f64) -> f64 {
        if j == GM {
            gauss_markov_avar(1.0, self.tau_c, tau)
        } else {
            tau.powi(j as i32 - 2)
        }
    }

    fn model(self, coef: &[f64; NT], tau: f64) -> f64 {
        (0..NT).map(|j| coef[j] * self.at(j, tau)).sum()
    }
}

/// `c_j -> parameter`: the inverse of the model's coefficient of each term.
fn coefficient_scale(j: usize) -> f64 {
    [3.0, 1.0, FLICKER_FACTOR, 1.0 / 3.0, 0.5, 1.0][j]
}

#[derive(Debug, Clone)]
struct Solve {
    coef: [f64; NT],
    cov: [[f64; NT]; NT],
    chi2: f64,
}

/// Weighted least squares over the `active` terms, non-negative by elimination.
fn solve(
    basis: Basis,
    taus: &[f64],
    var: &[f64],
    w: &[f64],
    active: &mut Vec<usize>,
) -> Option<Solve> {
    loop {
        if active.is_empty() {
            return None;
        }
        let k = active.len();
        // columns scaled to unit weighted norm: tau^-2 .. tau^2 spans many decades
        let scale: Vec<f64> = active
            .iter()
            .map(|&j| {
                let s: f64 = taus
                    .iter()
                    .zip(w)
                    .map(|(&t, &wi)| wi * basis.at(j, t).powi(2))
                    .sum();
                s.sqrt().max(f64::MIN_POSITIVE)
            })
            .collect();
        let a = DMatrix::from_fn(taus.len(), k, |i, c| {
            w[i].sqrt() * basis.at(active[c], taus[i]) / scale[c]
        });
        let b = DVector::from_fn(taus.len(), |i, _| w[i].sqrt() * var[i]);
        let inv = (a.transpose() * &a).try_inverse()?;
        let x = &inv * (a.transpose() * &b);
        if let Some(c) = (0..k)
            .filter(|&c| x[c] < 0.0)
            .min_by(|&p, &q| x[p].total_cmp(&x[q]))
        {
            active.remove(c);
            continue;
        }
        let mut coef = [0.0; NT];
        let mut cov = [[0.0; NT]; NT];
        for (c, &j) in active.iter().enumerate() {
            coef[j] = x[c] / scale[c];
            for (d, &l) in active.iter().enumerate() {
                cov[j][l] = inv[(c, d)] / (scale[c] * scale[d]);
            }
        }
        let r = &a * &x - &b;
        return Some(Solve {
            coef,
            cov,
            chi2: r.norm_squared(),
        });
    }
}

/// The measured curve the fits share.
struct Data {
    pts: Vec<AllanPoint>,
    taus: Vec<f64>,
    var: Vec<f64>,
}

/// One converged model: the solution, its terms, the noise types and the model variance.
#[derive(Debug, Clone)]
struct Fitted {
    basis: Basis,
    sol: Solve,
    active: Vec<usize>,
    noise: Vec<NoiseType>,
    dof: f64,
}

impl Fitted {
    fn inflate(&self) -> f64 {
        (self.sol.chi2 / self.dof).max(1.0)
    }
}

/// Iterated weighted fit over the `allowed` terms (weights and edf from the previous model),
/// dropping unresolved terms until every remaining one is resolved (or the rounds run out:
/// then the last fit is returned as it is).
fn fit_terms(data: &Data, basis: Basis, mut allowed: Vec<usize>) -> Option<Fitted> {
    let n_phase = |p: &AllanPoint| p.n_samples as f64 + 1.0;
    let noise = measured_noise_types(data);
    let mut model = data.var.clone();
    let mut last = None;
    for _round in 0..NT {
        let mut sol = None;
        for _iter in 0..6 {
            let w: Vec<f64> = data
                .pts
                .iter()
                .zip(&noise)
                .zip(&model)
                .map(|((p, &t), &mv)| capped_edf(n_phase(p), p.m as f64, t) / (2.0 * mv * mv))
                .collect();
            if !w.iter().all(|x| x.is_finite() && *x > 0.0) {
                break;
            }
            let mut active = allowed.clone();
            let Some(s) = solve(basis, &data.taus, &data.var, &w, &mut active) else {
                break;
            };
            if !s.coef.iter().all(|c| c.is_finite()) {
                break;
            }
            for (i, &t) in data.taus.iter().enumerate() {
                let mv = basis.model(&s.coef, t);
                model[i] = if mv > 0.0 { mv } else { data.var[i] };
            }
            sol = Some((s, active));
        }
        let Some((sol, active)) = sol else {
            return last;
        };
        let dof = (data.pts.len() as f64 - active.len() as f64).max(1.0);
        let fitted = Fitted {
            basis,
            sol,
            active,
            noise: noise.clone(),
            dof,
        };
        let inflate = fitted.inflate();
        let s = &fitted.sol;
        let unresolved: Vec<usize> = fitted
            .active
            .iter()
            .copied()
            .filter(|&j| {
                let c = s.coef[j];
                let sd = (s.cov[j][j] * inflate).max(0.0).sqrt();
                let share = data
                    .taus
                    .iter()
                    .map(|&t| c * basis.at(j, t) / basis.model(&s.coef, t))
                    .fold(0.0, f64::max);
                !(c > 2.0 * sd && share >= 0.25)
            })
            .collect();
        if unresolved.is_empty() {
            return Some(fitted);
        }
        allowed.retain(|j| !unresolved.contains(j));
        if allowed.is_empty() {
            return None;
        }
        last = Some(fitted);
    }
    last
}

/// The edf of `noise`, at most the white-FM edf: a slope misread at the noisy end of the curve
/// must not claim the large white-PM edf (about n/2 at every m) for a point of a few terms.
fn capped_edf(n_phase: f64, m: f64, noise: NoiseType) -> f64 {
    edf(n_phase, m, noise).min(edf(n_phase, m, NoiseType::WhiteFm))
}

/// The noise type at each tau from the measured local slope of `sigma^2` (neighbours on
/// either side, log-log): below -1.5 white PM, to -0.5 white FM, to +0.5 flicker FM, above
/// random-walk FM. Read from the data, not from the model, so that the edf cannot feed a
/// wrong model back into the weights.
fn measured_noise_types(data: &Data) -> Vec<NoiseType> {
    let n = data.taus.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let mu = if a == b {
                -1.0
            } else {
                (data.var[b] / data.var[a]).ln() / (data.taus[b] / data.taus[a]).ln()
            };
            match mu {
                m if m < -1.5 => NoiseType::WhitePm,
                m if m < -0.5 => NoiseType::WhiteFm,
                m if m < 0.5 => NoiseType::FlickerFm,
                _ => NoiseType::RandomWalkFm,
            }
        })
        .collect()
}

/// Fits the noise terms to an Allan curve (points with a positive, finite deviation).
pub fn fit_noise(curve: &[AllanPoint]) -> Result<NoiseFit> {
    let pts: Vec<AllanPoint> = curve
        .iter()
        .copied()
        .filter(|p| p.adev.is_finite() && p.adev > 0.0 && p.tau_s > 0.0)
        .collect();
    if pts.len() < 3 {
        return Err(Error::TooFewObservations {
            what: "Allan noise fit (taus with a positive deviation)".into(),
            expected: 3,
            got: pts.len(),
        });
    }
    let data = Data {
        taus: pts.iter().map(|p| p.tau_s).collect(),
        var: pts.iter().map(|p| p.adev * p.adev).collect(),
        pts,
    };
    let standard = fit_terms(&data, Basis { tau_c: 1.0 }, vec![0, 1, 2, 3, 4]);
    // the Gauss-Markov alternative: flicker replaced by a bump, tau_c on a grid of 8 per
    // decade from the shortest tau to the one whose peak lies three octaves below the longest
    let (t0, t1) = (
        data.taus[0],
        data.taus[data.taus.len() - 1] / (8.0 * PEAK_TAU_OVER_TAU_C),
    );
    let steps = ((t1 / t0).log10() * 8.0).ceil().max(0.0) as i32;
    let bump = (0..=steps)
        .map(|i| t0 * 10f64.powf(f64::from(i) / 8.0))
        .filter_map(|tau_c| fit_terms(&data, Basis { tau_c }, vec![0, 1, 3, 4, GM]))
        .filter(|f| f.active.contains(&GM))
        .min_by(|a, b| a.sol.chi2.total_cmp(&b.sol.chi2));
    let chosen = match (standard, bump) {
        (Some(s), Some(b)) => Some(if b.sol.chi2 + BUMP_CHI2_GAIN < s.sol.chi2 {
            b
        } else {
            s
        }),
        (s, b) => s.or(b),
    };
    let Some(f) = chosen else {
        return Err(Error::Undetermined {
            what: "Allan noise fit".into(),
            undetermined: TERMS.iter().map(|t| (*t).to_string()).collect(),
            condition: f64::INFINITY,
            max_condition: 0.0,
        });
    };
    Ok(report(&data, &f))
}

fn report(data: &Data, f: &Fitted) -> NoiseFit {
    let inflate = f.inflate();
    let s = &f.sol;
    let mut params = [None; NT];
    for &j in &f.active {
        let c = s.coef[j];
        if c <= 0.0 {
            continue;
        }
        let sd_c = (s.cov[j][j] * inflate).max(0.0).sqrt();
        let value = (c / coefficient_scale(j)).sqrt();
        params[j] = Some(Param {
            value,
            std: value * sd_c / (2.0 * c),
        });
    }
    // a Gauss-Markov term is stated as its B (gauss_markov module) and its tau_c
    let gm = params[GM].map(|p| Param {
        value: bias_instability_of_gauss_markov(p.value),
        std: bias_instability_of_gauss_markov(p.std),
    });
    let points: Vec<CurvePoint> = data
        .pts
        .iter()
        .zip(&f.noise)
        .map(|(p, &t)| {
            let e = capped_edf(p.n_samples as f64 + 1.0, p.m as f64, t);
            let (lo, hi) = adev_interval(p.adev, e, CI_LEVEL);
            CurvePoint {
                point: *p,
                edf: e,
                noise: t,
                lo,
                hi,
                model: f.basis.model(&s.coef, p.tau_s).max(0.0).sqrt(),
            }
        })
        .collect();
    let tau_c_s = if gm.is_some() {
        Some(f.basis.tau_c)
    } else {
        correlation_time(&points)
    };
    NoiseFit {
        q: params[0],
        n: params[1],
        b: gm.or(params[2]),
        k: params[3],
        k_upper: if params[3].is_none() {
            k_upper_bound(&data.pts)
        } else {
            None
        },
        r: params[4],
        tau_c_s,
        bump: gm.is_some(),
        reduced_chi2: s.chi2 / f.dof,
        points,
    }
}

/// Confidence level of the two-sided interval whose upper end bounds `K` in
/// [`k_upper_bound`]: 0.90 two-sided, a 95 % one-sided bound at each tau.
pub const K_UPPER_LEVEL: f64 = 0.90;

/// An upper bound on the rate random walk `K` from a curve that does not resolve it: every
/// term of the model is non-negative, so `sigma^2(tau) >= K^2 tau / 3` at every tau, and
/// `K <= sigma_hi(tau) sqrt(3 / tau)` with `sigma_hi` the upper end of the deviation's
/// [`K_UPPER_LEVEL`] interval (edf capped as in the fit). The smallest over the taus is
/// returned (set by the longest taus; the minimum over several bounds is somewhat
/// optimistic, so the bound is a little below 95 %). `None` for an empty curve.
pub fn k_upper_bound(curve: &[AllanPoint]) -> Option<f64> {
    let types = measured_noise_types(&Data {
        taus: curve.iter().map(|p| p.tau_s).collect(),
        var: curve.iter().map(|p| p.adev * p.adev).collect(),
        pts: curve.to_vec(),
    });
    curve
        .iter()
        .zip(types)
        .map(|(p, t)| {
            let e = capped_edf(p.n_samples as f64 + 1.0, p.m as f64, t);
            let (_, hi) = adev_interval(p.adev, e, K_UPPER_LEVEL);
            hi * (3.0 / p.tau_s).sqrt()
        })
        .filter(|k| k.is_finite() && *k > 0.0)
        .reduce(f64::min)
}

/// `tau_peak / 1.89` of the first significant local maximum of the curve, if any.
fn correlation_time(points: &[CurvePoint]) -> Option<f64> {
    for i in 1..points.len().saturating_sub(1) {
        let p = &points[i];
        let is_max =
            points[i - 1].point.adev < p.point.adev && points[i + 1].point.adev < p.point.adev;
        let below = |q: &CurvePoint| q.hi < p.lo;
        if is_max && points[..i].iter().any(below) && points[i + 1..].iter().any(below) {
            return Some(p.point.tau_s / PEAK_TAU_OVER_TAU_C);
        }
    }
    None
}
