//! What a `rig` fit tells about the rig's own geometry errors `g` (the parameters of
//! [`crate::fit::window_noise::WindowContext::geometry`]): the fit carries them as a prior
//! covariance shared by every window, which is the same as estimating them with that prior
//! and marginalising them out; [`estimate`] gives that estimate back.
//!
//! With the stacked window means `y = A theta + F g + e` (`F` rows `S J_i`, `g ~ N(0,
//! Sigma)`, `e ~ N(0, V0)`) and `V = V0 + F Sigma F^T` the fit's covariance, the estimate is
//! `g_hat = Sigma F^T V^-1 (y - A theta_hat)` and its error covariance `Sigma - Sigma F^T P F
//! Sigma` with `P = V^-1 - V^-1 A (A^T V^-1 A)^-1 A^T V^-1` (the parameters `theta` are
//! estimated from the same data). A parameter the poses do not see keeps its prior.
//!
//! Fits of one rig (several IMUs, instruments, ranges, sessions) see the same `g`, but not
//! through independent errors: the IMUs of one session share every pose's pointing error,
//! the accelerometer and gyroscope of one IMU its poses. Adding their information would
//! count those shared errors once per fit (on the physical simulator the fused errors were
//! then 1.5-1.7 of their stated size). Each fit therefore records what those shared sources
//! do to its estimate ([`SharedError`]), and [`GeometryEstimate::fuse`] estimates `g` jointly
//! from all fits with their correlation ([`crate::fit::geometry_fusion`]). Where a fit
//! recorded none (calibrations of earlier versions) or the fits are too many, it falls back
//! to covariance intersection, `P^-1 = sum w_i P_i^-1`, `x = P sum w_i P_i^-1 x_i` with
//! weights `w_i` proportional to `1 / trace(P_i)` summing to 1 (the fast weights of Niehsen,
//! 2002): consistent whatever the correlation between the fits, at the price of being no
//! better than the best-informed fits together.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::fit::shared_errors::SharedSource;
use crate::fit::window_noise::GEOMETRY_PARAMS;
use nalgebra::{Matrix3, Vector3};

/// Names of the geometry parameters, in order.
pub const GEOMETRY_NAMES: [&str; GEOMETRY_PARAMS] = [
    "inclinometer_x",
    "inclinometer_y",
    "spin_axis_x",
    "spin_axis_y",
    "non_orthogonality_zx",
    "non_orthogonality_xy",
];

/// The rig geometry as one or more fits saw it, rad.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeometryEstimate {
    /// Parameter names ([`GEOMETRY_NAMES`]).
    pub parameters: Vec<String>,
    /// The estimate, rad (0 where the prior is 0).
    pub value_rad: [f64; GEOMETRY_PARAMS],
    /// Its standard error, rad (the prior's where no pose sees the parameter).
    pub std_rad: [f64; GEOMETRY_PARAMS],
    /// The prior 1-sigma the fit used, rad.
    pub prior_std_rad: [f64; GEOMETRY_PARAMS],
    /// Error covariance, rad^2, row-major.
    pub covariance: [[f64; GEOMETRY_PARAMS]; GEOMETRY_PARAMS],
    /// Number of fits combined (1 for one fit).
    #[serde(default = "one")]
    pub fits: usize,
    /// One fit's share of the errors other fits see too ([`SharedError`]), for the joint
    /// estimate across fits ([`crate::fit::geometry_fusion`]); empty for a fused estimate or
    /// a fit that recorded none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shared_errors: Vec<SharedError>,
    /// The sessions of the fit's recordings in index order (what
    /// [`SharedSource::RunPose`]'s `recording` names); empty: the indices are compared as
    /// they are.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub recordings: Vec<String>,
    /// True for an estimate combined from several fits jointly, with their shared errors
    /// ([`crate::fit::geometry_fusion`]); false for one fit's, or one combined by covariance
    /// intersection.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub joint: bool,
    /// The rig the fit's sessions were recorded on (their `imurig.rig` name; `None` when
    /// unknown or when the sessions name different rigs): estimates of different rigs are
    /// not combined.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rig: Option<String>,
}

/// What one error source other fits see too does to a fit's geometry estimate: with the
/// fit's geometry information written as `P^-1 g_hat = I g + n` (`P` the estimate's
/// covariance, `I = P^-1 - Sigma^-1` what the data add to the prior `Sigma`), the source's
/// share of the noise `n` is `projection u` for the source's standard-normal components `u`
/// ([`crate::fit::shared_errors`]). Two fits that see the same source have noise covariance
/// `projection_1 projection_2^T`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SharedError {
    /// The source.
    #[serde(flatten)]
    pub source: SharedSource,
    /// One column per component of the source: its effect on each geometry parameter's
    /// information-weighted estimate, rad^-1.
    pub projection: Vec<[f64; GEOMETRY_PARAMS]>,
}

fn one() -> usize {
    1
}

type Mat6 = SMatrix<f64, GEOMETRY_PARAMS, GEOMETRY_PARAMS>;

impl GeometryEstimate {
    pub(crate) fn from_parts(
        value: &SVector<f64, GEOMETRY_PARAMS>,
        cov: &Mat6,
        prior: [f64; 6],
        fits: usize,
    ) -> Self {
        Self {
            parameters: GEOMETRY_NAMES.iter().map(|s| (*s).to_owned()).collect(),
            value_rad: std::array::from_fn(|i| value[i]),
            std_rad: std::array::from_fn(|i| cov[(i, i)].max(0.0).sqrt()),
            prior_std_rad: prior,
            covariance: std::array::from_fn(|i| std::array::from_fn(|j| cov[(i, j)])),
            fits,
            shared_errors: Vec::new(),
            recordings: Vec::new(),
            joint: false,
            rig: None,
        }
    }
}

/// The estimate of the active geometry parameters from a solved fit: `aw` the whitened
/// design, `fw` the whitened geometry columns (`L^-1 F`, one column per parameter, unscaled),
/// `rw` the whitened residuals, `prior` the prior 1-sigma per parameter, `shared` the
/// whitened columns (`L^-1 U`) of the error sources other fits see too
/// ([`crate::fit::shared_errors`]), recorded as the estimate's [`SharedError`]s. `None`
/// without any parameter with a prior.
pub fn estimate(
    aw: &DMatrix<f64>,
    fw: &DMatrix<f64>,
    rw: &DVector<f64>,
    prior: [f64; GEOMETRY_PARAMS],
    shared: &[(SharedSource, DMatrix<f64>)],
) -> Option<GeometryEstimate> {
    if prior.iter().all(|v| *v <= 0.0) || fw.ncols() != GEOMETRY_PARAMS {
        return None;
    }
    let sigma = Mat6::from_diagonal(&SVector::from(prior.map(|v| v.max(0.0).powi(2))));
    // M F_w: the geometry columns less what the fitted parameters can take of them.
    let q = aw.clone().qr().q();
    let mfw = fw - &q * (q.transpose() * fw);
    let ft_r = fw.transpose() * rw;
    let ft_m_f = fw.transpose() * &mfw;
    let ft_r = SVector::<f64, GEOMETRY_PARAMS>::from_fn(|i, _| ft_r[i]);
    let ft_m_f = Mat6::from_fn(|i, j| ft_m_f[(i, j)]);
    let value = sigma * ft_r;
    let cov = sigma - sigma * ft_m_f * sigma;
    let cov = (cov + cov.transpose()) * 0.5;
    let mut e = GeometryEstimate::from_parts(&value, &cov, prior, 1);
    if !shared.is_empty() {
        // F^T P0 U = P^-1 Sigma F_w^T M U_w (P0 the projector without the geometry term)
        let (active, p_inv) = active_information(&e)?;
        let gain = p_inv * sigma;
        e.shared_errors = shared
            .iter()
            .map(|(source, uw)| {
                let mu = uw - &q * (q.transpose() * uw);
                let pu = fw.transpose() * mu;
                let projection = (0..pu.ncols())
                    .map(|c| {
                        let col = SVector::<f64, GEOMETRY_PARAMS>::from_fn(|i, _| pu[(i, c)]);
                        let g = gain * col;
                        std::array::from_fn(|i| if active[i] { g[i] } else { 0.0 })
                    })
                    .collect();
                SharedError {
                    source: *source,
                    projection,
                }
            })
            .collect();
    }
    Some(e)
}

/// The parameters an estimate has a prior for, and the inverse of its covariance on them
/// (0 rows and columns elsewhere); `None` when it cannot be inverted.
pub(crate) fn active_information(e: &GeometryEstimate) -> Option<([bool; GEOMETRY_PARAMS], Mat6)> {
    let active: [bool; GEOMETRY_PARAMS] = std::array::from_fn(|i| e.prior_std_rad[i] > 0.0);
    let cov = Mat6::from_fn(|i, j| e.covariance[i][j]);
    Some((active, inverse_on(&cov, active)?))
}

/// The inverse of `m`'s block on the `active` parameters, with 0 rows and columns elsewhere;
/// `None` when that block cannot be inverted.
pub(crate) fn inverse_on(m: &Mat6, active: [bool; GEOMETRY_PARAMS]) -> Option<Mat6> {
    // inactive parameters get a unit block, so the active ones invert alone
    let m = Mat6::from_fn(|i, j| {
        if active[i] && active[j] {
            m[(i, j)]
        } else if i == j {
            1.0
        } else {
            0.0
        }
    });
    let mut inv = m.try_inverse()?;
    for i in (0..GEOMETRY_PARAMS).filter(|&i| !active[i]) {
        for j in 0..GEOMETRY_PARAMS {
            inv[(i, j)] = 0.0;
            inv[(j, i)] = 0.0;
        }
    }
    Some(inv)
}

/// Each window's geometry columns ([`crate::fit::window_noise::WindowContext::geometry`]).
pub(crate) type Columns = Option<[[f64; 3]; GEOMETRY_PARAMS]>;

/// What a solved `rig` fit saw of the rig geometry ([`estimate`]): the geometry columns
/// `S J_i` of the used windows (`columns`, in window order), whitened like the design
/// (`design_w`, with `l_full` the Cholesky factor of the window covariance), against the
/// stacked residuals.
pub(crate) fn of_fit(
    columns: &[Columns],
    prior: [f64; GEOMETRY_PARAMS],
    s: &Matrix3<f64>,
    (design_w, l_full): (&DMatrix<f64>, &DMatrix<f64>),
    (residuals, shared): (&DVector<f64>, &[(SharedSource, DMatrix<f64>)]),
) -> Option<GeometryEstimate> {
    let mut f = DMatrix::<f64>::zeros(3 * columns.len(), GEOMETRY_PARAMS);
    for (k, cols) in columns.iter().enumerate() {
        if let Some(j) = cols {
            for (c, col) in j.iter().enumerate() {
                let sc = s * Vector3::from(*col);
                f.view_mut((3 * k, c), (3, 1)).copy_from(&sc);
            }
        }
    }
    let fw = l_full.solve_lower_triangular(&f)?;
    let rw = l_full.solve_lower_triangular(residuals)?;
    let shared_w: Vec<(SharedSource, DMatrix<f64>)> = shared
        .iter()
        .map(|(k, u)| Some((*k, l_full.solve_lower_triangular(u)?)))
        .collect::<Option<_>>()?;
    estimate(design_w, &fw, &rw, prior, &shared_w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// A linear model with 2 fitted parameters and the 6 geometry parameters, white noise:
    /// the estimate's errors over many draws have the spread its covariance states, and two
    /// fits of the same `g` fused by covariance intersection are consistent (conservative for
    /// independent fits) and at least as good as the worse of the two.
    /// The calibration JSON keeps what the joint estimate needs (the report reads fit's
    /// files back).
    #[test]
    fn shared_errors_survive_the_json() {
        let mut e = GeometryEstimate::from_parts(
            &SVector::from([1e-4, 0.0, -2e-4, 0.0, 0.0, 3e-5]),
            &(Mat6::identity() * 1e-8),
            [5e-4; 6],
            1,
        );
        e.recordings = vec!["run-1".into(), "run-2".into()];
        e.rig = Some("lab".into());
        e.shared_errors = [
            SharedSource::Pose { pose: 7 },
            SharedSource::RunPose {
                pose: 7,
                recording: 1,
            },
            SharedSource::HomePointing,
            SharedSource::ZRate,
        ]
        .into_iter()
        .map(|source| SharedError {
            source,
            projection: vec![[0.5, -1.0, 2.0, 0.0, 3.0, -4.0]],
        })
        .collect();
        let text = serde_json::to_string(&e).unwrap();
        assert!(
            text.contains(r#""source":"run_pose","pose":7,"recording":1"#),
            "{text}"
        );
        let back: GeometryEstimate = serde_json::from_str(&text).unwrap();
        assert_eq!(back, e);
    }

    #[test]
    fn estimate_is_honest_and_fuses_conservatively() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 40;
        let prior = [1e-3, 2e-3, 1e-3, 0.5e-3, 1e-3, 1e-3];
        let sigma_e = 1e-4;
        let design = |rng: &mut ChaCha8Rng| {
            let a = DMatrix::from_fn(n, 2, |_, _| StandardNormal.sample(rng));
            let f = DMatrix::from_fn(n, GEOMETRY_PARAMS, |r, c| {
                // parameter 5 is seen by no row: it must keep its prior
                if c == 5 {
                    0.0
                } else {
                    (r as f64 * 0.37 + c as f64).sin()
                }
            });
            (a, f)
        };
        let solve = |a: &DMatrix<f64>, f: &DMatrix<f64>, y: &DVector<f64>| {
            let sig =
                DMatrix::from_diagonal(&DVector::from_iterator(6, prior.iter().map(|v| v * v)));
            let v = DMatrix::identity(a.nrows(), a.nrows()) * sigma_e * sigma_e
                + f * sig * f.transpose();
            let l = v.cholesky().unwrap().l();
            let aw = l.solve_lower_triangular(a).unwrap();
            let yw = l.solve_lower_triangular(y).unwrap();
            let theta = (aw.transpose() * &aw).try_inverse().unwrap() * aw.transpose() * &yw;
            let rw = &yw - &aw * theta;
            let fw = l.solve_lower_triangular(f).unwrap();
            estimate(&aw, &fw, &rw, prior, &[]).unwrap()
        };
        let mut sq = [0.0; 6];
        let mut sq_one = [0.0; 6];
        let draws = 400;
        for _ in 0..draws {
            let g = DVector::from_fn(6, |i, _| {
                let z: f64 = StandardNormal.sample(&mut rng);
                z * prior[i]
            });
            let mut fits = Vec::new();
            for _ in 0..2 {
                let (a, f) = design(&mut rng);
                let e = DVector::from_fn(n, |_, _| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    z * sigma_e
                });
                let y = &a * DVector::from_vec(vec![0.3, -0.2]) + &f * &g + e;
                fits.push(solve(&a, &f, &y));
            }
            let fused = GeometryEstimate::fuse(&fits.iter().collect::<Vec<_>>()).unwrap();
            assert!((fused.std_rad[5] - prior[5]).abs() < 1e-12 * prior[5]);
            for i in 0..6 {
                let z = (fused.value_rad[i] - g[i]) / fused.std_rad[i];
                sq[i] += z * z;
                let z = (fits[0].value_rad[i] - g[i]) / fits[0].std_rad[i];
                sq_one[i] += z * z;
                assert!(fused.std_rad[i] <= fits[0].std_rad[i].max(fits[1].std_rad[i]) * 1.000_001);
            }
        }
        for i in 0..6 {
            let one = (sq_one[i] / f64::from(draws)).sqrt();
            assert!((0.85..1.15).contains(&one), "one fit, {i}: {one}");
            let fused = (sq[i] / f64::from(draws)).sqrt();
            assert!((0.5..1.1).contains(&fused), "fused, {i}: {fused}");
        }
    }
}
