//! Equivalent degrees of freedom of an overlapping Allan variance and its chi-square
//! confidence interval.
//!
//! The edf are the simple closed forms of Howe, Allan and Barnes (1981), as NIST SP 1065
//! tabulates them and `allantools.edf_simple` implements them, for the power-law noise type
//! `alpha` that dominates at that cluster size (`n` phase points, cluster `m`):
//!
//! | noise | alpha | Allan slope of sigma^2 | edf |
//! |---|---|---|---|
//! | white PM (quantization `Q`) | 2 | -2 | (n+1)(n-2m) / (2(n-m)) |
//! | white FM (white noise `N`) | 0 | -1 | (3(n-1)/(2m) - 2(n-2)/n) 4m^2/(4m^2+5) |
//! | flicker FM (bias instability `B`) | -1 | 0 | 2(n-2)/(2.3n-4.9) (m=1), 5n^2/(4m(n+3m)) |
//! | random walk FM (`K`, and `R`) | -2 | +1 | (n-2)/(m(n-3)^2) ((n-1)^2 - 3m(n-1) + 4m^2) |
//!
//! `n s^2 / sigma^2` is then taken as chi-square with `edf` degrees of freedom; the interval
//! bounds use the Wilson-Hilferty approximation of the chi-square quantiles (good to about
//! 1 % of the bound for edf >= 2, and still positive for edf >= 1 at the one-sigma level the
//! outputs use).

/// Power-law noise type of the frequency (rate) signal, by its `alpha` (PSD ~ f^alpha).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseType {
    /// White phase (angle) noise, alpha = 2: quantization `Q`.
    WhitePm,
    /// White frequency (rate) noise, alpha = 0: `N`.
    WhiteFm,
    /// Flicker frequency noise, alpha = -1: `B`.
    FlickerFm,
    /// Random-walk frequency noise, alpha = -2: `K` (and the ramp `R`).
    RandomWalkFm,
}

/// Equivalent degrees of freedom of the overlapping Allan variance at cluster size `m` from
/// `n_phase` phase points (samples + 1), at least 1.
pub fn edf(n_phase: f64, m: f64, noise: NoiseType) -> f64 {
    let (n, m) = (n_phase, m);
    let v = match noise {
        NoiseType::WhitePm => (n + 1.0) * (n - 2.0 * m) / (2.0 * (n - m)),
        NoiseType::WhiteFm => {
            (3.0 * (n - 1.0) / (2.0 * m) - 2.0 * (n - 2.0) / n) * (4.0 * m * m)
                / (4.0 * m * m + 5.0)
        }
        NoiseType::FlickerFm => {
            if m < 1.5 {
                2.0 * (n - 2.0) / (2.3 * n - 4.9)
            } else {
                5.0 * n * n / (4.0 * m * (n + 3.0 * m))
            }
        }
        NoiseType::RandomWalkFm => {
            (n - 2.0) / (m * (n - 3.0).powi(2))
                * ((n - 1.0).powi(2) - 3.0 * m * (n - 1.0) + 4.0 * m * m)
        }
    };
    if v.is_finite() { v.max(1.0) } else { 1.0 }
}

/// Standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Chi-square quantile with `nu` degrees of freedom at probability `p` (Wilson-Hilferty).
pub fn chi2_quantile(p: f64, nu: f64) -> f64 {
    let z = normal_quantile(p);
    let a = 2.0 / (9.0 * nu);
    let c = 1.0 - a + z * a.sqrt();
    nu * c.max(1e-3).powi(3)
}

/// Two-sided confidence interval `(lo, hi)` of an Allan *deviation* `adev` with `edf`
/// degrees of freedom at confidence `level` (e.g. 0.683).
pub fn adev_interval(adev: f64, edf: f64, level: f64) -> (f64, f64) {
    let a = 0.5 * (1.0 - level);
    let var = adev * adev;
    let lo = var * edf / chi2_quantile(1.0 - a, edf);
    let hi = var * edf / chi2_quantile(a, edf);
    (lo.sqrt(), hi.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_match_tables() {
        assert!((normal_quantile(0.975) - 1.959_964).abs() < 1e-5);
        assert!((normal_quantile(0.1587) + 1.000_1).abs() < 1e-3);
        // chi-square table: nu = 10: 0.05 -> 3.940, 0.95 -> 18.307
        assert!((chi2_quantile(0.05, 10.0) - 3.940).abs() < 0.03);
        assert!((chi2_quantile(0.95, 10.0) - 18.307).abs() < 0.05);
    }

    #[test]
    fn edf_white_fm_is_about_n_over_m() {
        // many samples, small m: about 3n/(2m) * 4m^2/(4m^2+5)
        let e = edf(100_001.0, 10.0, NoiseType::WhiteFm);
        assert!((e - 1.5e4 * 400.0 / 405.0).abs() < 50.0, "{e}");
        let (lo, hi) = adev_interval(1.0, 1e4, 0.683);
        assert!(lo < 1.0 && hi > 1.0 && (hi - lo - 2.0 / (2e4f64).sqrt()).abs() < 1e-3);
    }
}
