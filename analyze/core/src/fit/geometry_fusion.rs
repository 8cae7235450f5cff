//! The rig geometry combined from several fits of one rig (IMUs, instruments, ranges, runs):
//! jointly, with the errors they share taken into account ([`joint`]), or, where the fits do
//! not record those errors, by covariance intersection ([`GeometryFusion`]).
//!
//! Each fit's estimate ([`GeometryEstimate`], prior `Sigma`, covariance `P`) is written as a
//! measurement of the geometry `g`: `z_i = P_i^-1 g_hat_i = I_i g + n_i`, with
//! `I_i = P_i^-1 - Sigma_i^-1` the information its data add and `n_i` its noise, whose
//! covariance is `I_i` itself. Fits of one rig are not independent: the IMUs of a session see
//! every pose's pointing error, the accelerometer and gyroscope of an IMU its poses, the
//! gyroscopes the Earth rate, the Z rate and the wobble. Each fit records what every such
//! source does to its `n_i` ([`crate::fit::rig_geometry::SharedError`]: `n_i` is
//! `sum_k Q_ik u_k` plus its own part), so the noise of two fits has covariance
//! `sum_k Q_ik Q_jk^T`. Stacked over the fits, `z = H g + n` with `Cov(n) = W` (blocks `I_i`
//! on the diagonal, the shared sources off it), and the estimate is the generalised least
//! squares with the prior:
//!
//! `P^-1 = Sigma^-1 + H^T W^+ H`, `g_hat = P H^T W^+ z`
//!
//! (`W^+` the pseudo-inverse: a parameter no fit sees has no information in any block). For
//! independent fits this is the sum of their information; for two copies of one fit it is
//! that fit. Every fit must carry its shared errors (fits of older versions do not): the
//! report then falls back to covariance intersection ([`GeometryFusion::intersection`]), as
//! it does beyond [`MAX_JOINT_FITS`] fits.
//!
//! **Why nalgebra.** `W` is dense and `6 m` square for `m` fits (a session of the simulated
//! rig has 14 fits: `W` is 84 x 84). Its symmetric eigendecomposition takes about 1 ms for 14
//! fits, 0.17 s for 100 and 5 s for 300, the cap (`cargo bench -p imurig-core --bench fit --
//! geometry_joint`); a sparse solver would not help (every fit shares every pose with the
//! other IMUs of its sessions).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use crate::fit::rig_geometry::{GeometryEstimate, active_information, inverse_on};
use crate::fit::shared_errors::SharedSource;
use crate::fit::window_noise::GEOMETRY_PARAMS;

/// The most fits [`joint`] combines (`W` is `6 m` square).
pub const MAX_JOINT_FITS: usize = 300;

/// Eigenvalues of `W` below this fraction of its largest are taken as 0 (directions no fit
/// informs).
const RELATIVE_EIGEN_FLOOR: f64 = 1e-11;

type Mat6 = SMatrix<f64, GEOMETRY_PARAMS, GEOMETRY_PARAMS>;
type Vec6 = SVector<f64, GEOMETRY_PARAMS>;

/// A shared source as two fits compare it: a recording by its session's name when the fit
/// names its recordings.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
enum Key {
    Pose(u32),
    RunPose(u32, String),
    Other(SharedSource),
}

fn key_of(e: &GeometryEstimate, source: SharedSource) -> Key {
    match source {
        SharedSource::Pose { pose } => Key::Pose(pose),
        SharedSource::RunPose { pose, recording } => {
            let name = e
                .recordings
                .get(recording as usize)
                .cloned()
                .unwrap_or_else(|| format!("#{recording}"));
            Key::RunPose(pose, name)
        }
        other => Key::Other(other),
    }
}

/// One fit as [`joint`] uses it.
struct Measurement {
    info: Mat6,
    z: Vec6,
    shared: BTreeMap<Key, DMatrix<f64>>,
}

fn measurement(e: &GeometryEstimate) -> Option<Measurement> {
    let (active, p_inv) = active_information(e)?;
    let prior_inv = Mat6::from_diagonal(&Vec6::from_fn(|i, _| {
        if active[i] {
            e.prior_std_rad[i].powi(-2)
        } else {
            0.0
        }
    }));
    let info = p_inv - prior_inv;
    let info = (info + info.transpose()) * 0.5;
    let z = p_inv * Vec6::from(e.value_rad);
    let mut shared = BTreeMap::new();
    for s in &e.shared_errors {
        let cols = s.projection.len();
        let q = DMatrix::from_fn(GEOMETRY_PARAMS, cols, |i, c| s.projection[c][i]);
        shared.insert(key_of(e, s.source), q);
    }
    Some(Measurement { info, z, shared })
}

/// The joint estimate of the fits' geometry (module docs); `None` for none, more than
/// [`MAX_JOINT_FITS`], a fit without its shared errors, or a covariance that cannot be
/// inverted. `prior_std_rad` is the largest of the fits' priors.
pub fn joint(all: &[&GeometryEstimate]) -> Option<GeometryEstimate> {
    if all.is_empty() || all.len() > MAX_JOINT_FITS {
        return None;
    }
    if all.iter().any(|e| e.shared_errors.is_empty()) {
        return None;
    }
    let ms: Vec<Measurement> = all.iter().map(|e| measurement(e)).collect::<Option<_>>()?;
    let m = ms.len();
    let n = GEOMETRY_PARAMS * m;
    let mut w = DMatrix::<f64>::zeros(n, n);
    let mut h = DMatrix::<f64>::zeros(n, GEOMETRY_PARAMS);
    let mut z = DVector::<f64>::zeros(n);
    for (i, mi) in ms.iter().enumerate() {
        let r = GEOMETRY_PARAMS * i;
        w.view_mut((r, r), (GEOMETRY_PARAMS, GEOMETRY_PARAMS))
            .copy_from(&mi.info);
        h.view_mut((r, 0), (GEOMETRY_PARAMS, GEOMETRY_PARAMS))
            .copy_from(&mi.info);
        z.rows_mut(r, GEOMETRY_PARAMS).copy_from(&mi.z);
        for (j, mj) in ms.iter().enumerate().skip(i + 1) {
            let mut block = DMatrix::<f64>::zeros(GEOMETRY_PARAMS, GEOMETRY_PARAMS);
            for (k, qi) in &mi.shared {
                if let Some(qj) = mj.shared.get(k)
                    && qj.ncols() == qi.ncols()
                {
                    block += qi * qj.transpose();
                }
            }
            let c = GEOMETRY_PARAMS * j;
            w.view_mut((r, c), (GEOMETRY_PARAMS, GEOMETRY_PARAMS))
                .copy_from(&block);
            w.view_mut((c, r), (GEOMETRY_PARAMS, GEOMETRY_PARAMS))
                .copy_from(&block.transpose());
        }
    }
    let eig = nalgebra::SymmetricEigen::new(w);
    let largest = eig.eigenvalues.iter().copied().fold(0.0_f64, f64::max);
    if !(largest > 0.0 && largest.is_finite()) {
        return None;
    }
    let inv = eig.eigenvalues.map(|l| {
        if l > RELATIVE_EIGEN_FLOOR * largest {
            1.0 / l
        } else {
            0.0
        }
    });
    // W^+ H and W^+ z through the eigenvectors
    let vt_h = eig.eigenvectors.transpose() * &h;
    let vt_z = eig.eigenvectors.transpose() * &z;
    let scaled_h = DMatrix::from_fn(n, GEOMETRY_PARAMS, |r, c| vt_h[(r, c)] * inv[r]);
    let info = vt_h.transpose() * &scaled_h;
    let rhs = scaled_h.transpose() * vt_z;
    let prior: [f64; GEOMETRY_PARAMS] = std::array::from_fn(|i| {
        all.iter()
            .map(|e| e.prior_std_rad[i])
            .fold(0.0_f64, f64::max)
    });
    let active = prior.map(|p| p > 0.0);
    let post = Mat6::from_fn(|i, j| {
        info[(i, j)]
            + if i == j && active[i] {
                prior[i].powi(-2)
            } else {
                0.0
            }
    });
    // 0 rows for the inactive parameters: their value is 0 as well
    let cov = inverse_on(&post, active)?;
    let value = cov * Vec6::from_fn(|i, _| rhs[i]);
    let cov = (cov + cov.transpose()) * 0.5;
    let fits = all.iter().map(|e| e.fits).sum();
    let mut e = GeometryEstimate::from_parts(&value, &cov, prior, fits);
    e.joint = true;
    Some(e)
}

impl GeometryEstimate {
    /// Combines estimates of one rig from several fits (see [`crate::fit::rig_geometry`] and this module's docs); `None` for
    /// none, or when one cannot be inverted.
    pub fn fuse(all: &[&GeometryEstimate]) -> Option<GeometryEstimate> {
        let mut fusion = GeometryFusion::default();
        for e in all {
            if !fusion.add(e) {
                return None;
            }
        }
        fusion.result()
    }
}

/// [`GeometryEstimate::fuse`] one estimate at a time: the estimates themselves for the joint
/// estimate, up to [`MAX_JOINT_FITS`] of them, and, in memory
/// independent of their number, the trace-weighted sums of the fits' information and
/// information-weighted estimates for covariance intersection.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GeometryFusion {
    prior: Option<[f64; GEOMETRY_PARAMS]>,
    info: Mat6,
    rhs: SVector<f64, GEOMETRY_PARAMS>,
    weight: f64,
    fits: usize,
    /// The estimates for the joint estimate (cleared when it is out of reach).
    joint: Vec<GeometryEstimate>,
    /// True once an estimate without shared errors, or one too many, was added.
    no_joint: bool,
}

impl GeometryFusion {
    /// Adds one estimate (its information on the parameters it has a prior for); false (and
    /// nothing added) when its covariance cannot be inverted.
    pub fn add(&mut self, e: &GeometryEstimate) -> bool {
        let Some((active_set, info)) = active_information(e) else {
            return false;
        };
        let active = |i: usize| active_set[i];
        let trace: f64 = (0..GEOMETRY_PARAMS)
            .filter(|&i| active(i))
            .map(|i| e.covariance[i][i])
            .sum();
        if !(trace > 0.0 && trace.is_finite()) {
            return false;
        }
        let w = 1.0 / trace;
        let v =
            SVector::<f64, GEOMETRY_PARAMS>::from_fn(
                |i, _| {
                    if active(i) { e.value_rad[i] } else { 0.0 }
                },
            );
        self.info += info * w;
        self.rhs += info * v * w;
        self.weight += w;
        self.fits += e.fits;
        if e.shared_errors.is_empty() || self.joint.len() >= MAX_JOINT_FITS {
            self.no_joint = true;
            self.joint = Vec::new();
        } else if !self.no_joint {
            self.joint.push(e.clone());
        }
        let prior = self.prior.get_or_insert([0.0; GEOMETRY_PARAMS]);
        for (p, q) in prior.iter_mut().zip(&e.prior_std_rad) {
            *p = p.max(*q);
        }
        true
    }

    /// The fused estimate: joint when every estimate carries its shared errors (and they are
    /// not too many), else by covariance intersection; `None` before any estimate was added.
    /// A parameter no fit has a prior for is 0 with 0 standard error; `prior_std_rad` is the
    /// largest of the fits'.
    pub fn result(&self) -> Option<GeometryEstimate> {
        if !self.no_joint && !self.joint.is_empty() {
            let all: Vec<&GeometryEstimate> = self.joint.iter().collect();
            if let Some(j) = joint(&all) {
                return Some(j);
            }
        }
        self.intersection()
    }

    /// The estimate by covariance intersection alone (module docs).
    pub fn intersection(&self) -> Option<GeometryEstimate> {
        let prior = self.prior?;
        if self.fits == 0 || self.weight <= 0.0 {
            return None;
        }
        let seen = prior.map(|p| p > 0.0);
        // 0 rows for the unseen parameters: their value is 0 as well
        let cov = inverse_on(&(self.info / self.weight), seen)?;
        let value = cov * self.rhs / self.weight;
        Some(GeometryEstimate::from_parts(&value, &cov, prior, self.fits))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::rig_geometry::estimate;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// Four fits of one `g`, each with its own fitted parameters and noise, sharing one error
    /// source (a pose's pointing, say) that is much larger than their own noise: the joint
    /// estimate's errors have the spread it states, and it is better informed than any one
    /// fit; adding the fits' information as if independent would be too narrow.
    #[test]
    fn fits_sharing_an_error_combine_honestly() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let rows = 30;
        let prior = [1e-3, 2e-3, 1e-3, 0.5e-3, 1e-3, 1e-3];
        let sigma_e = 1e-4;
        let draws = 300;
        let normal = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        let mut sq_joint = [0.0; 6];
        let mut sq_naive = [0.0; 6];
        for _ in 0..draws {
            let g = DVector::from_fn(6, |i, _| normal(&mut rng) * prior[i]);
            let u = DVector::from_fn(3, |_, _| normal(&mut rng));
            let mut fits = Vec::new();
            for f_index in 0..4 {
                let a = DMatrix::from_fn(rows, 2, |_, _| normal(&mut rng));
                let f = DMatrix::from_fn(rows, 6, |r, c| {
                    if c == 5 {
                        0.0
                    } else {
                        ((r * (c + 2) + f_index) as f64 * 0.37).sin()
                    }
                });
                // partly along the geometry's own columns: the shared error looks like
                // geometry in every fit
                let us = DMatrix::from_fn(rows, 3, |r, c| {
                    5e-4 * f[(r, c)] + 2e-4 * ((r + 3 * c + 7 * f_index) as f64 * 0.91).cos()
                });
                let e = DVector::from_fn(rows, |_, _| normal(&mut rng) * sigma_e);
                let y = &a * DVector::from_vec(vec![0.3, -0.2]) + &f * &g + &us * &u + e;
                let sig =
                    DMatrix::from_diagonal(&DVector::from_iterator(6, prior.iter().map(|v| v * v)));
                let v = DMatrix::identity(rows, rows) * sigma_e * sigma_e
                    + &us * us.transpose()
                    + &f * sig * f.transpose();
                let l = v.cholesky().unwrap().l();
                let aw = l.solve_lower_triangular(&a).unwrap();
                let yw = l.solve_lower_triangular(&y).unwrap();
                let theta = (aw.transpose() * &aw).try_inverse().unwrap() * aw.transpose() * &yw;
                let rw = &yw - &aw * theta;
                let fw = l.solve_lower_triangular(&f).unwrap();
                let uw = l.solve_lower_triangular(&us).unwrap();
                let shared = [(SharedSource::Pose { pose: 1 }, uw)];
                fits.push(estimate(&aw, &fw, &rw, prior, &shared).unwrap());
            }
            let refs: Vec<&GeometryEstimate> = fits.iter().collect();
            let j = joint(&refs).unwrap();
            assert!((j.std_rad[5] - prior[5]).abs() < 1e-9 * prior[5]);
            let naive: Vec<GeometryEstimate> = fits
                .iter()
                .map(|e| GeometryEstimate {
                    shared_errors: e
                        .shared_errors
                        .iter()
                        .map(|s| crate::fit::rig_geometry::SharedError {
                            source: SharedSource::ZRate,
                            projection: vec![[0.0; 6]; s.projection.len()],
                        })
                        .collect(),
                    ..e.clone()
                })
                .collect();
            let nj = joint(&naive.iter().collect::<Vec<_>>()).unwrap();
            for i in 0..5 {
                let best = fits.iter().map(|e| e.std_rad[i]).fold(f64::MAX, f64::min);
                assert!(j.std_rad[i] <= best * 1.000_001, "{i}");
                sq_joint[i] += ((j.value_rad[i] - g[i]) / j.std_rad[i]).powi(2);
                sq_naive[i] += ((nj.value_rad[i] - g[i]) / nj.std_rad[i]).powi(2);
            }
        }
        let rms = |s: f64| (s / f64::from(draws)).sqrt();
        for (i, sq) in sq_joint.iter().take(5).enumerate() {
            let joint = rms(*sq);
            assert!((0.85..1.15).contains(&joint), "joint, {i}: {joint}");
        }
        let naive = (0..5).map(|i| rms(sq_naive[i])).fold(0.0, f64::max);
        assert!(naive > 1.3, "the shared error should matter here: {naive}");
    }

    /// Two copies of one fit (the same data twice) give that fit back.
    #[test]
    fn the_same_fit_twice_is_that_fit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let rows = 20;
        let prior = [1e-3; 6];
        let a = DMatrix::from_fn(rows, 2, |_, _| StandardNormal.sample(&mut rng));
        let f = DMatrix::from_fn(rows, 6, |r, c| ((r * 3 + c) as f64 * 0.7).sin());
        let y = DVector::from_fn(rows, |_, _| {
            let v: f64 = StandardNormal.sample(&mut rng);
            v * 1e-4
        });
        let sig = DMatrix::from_diagonal(&DVector::from_iterator(6, prior.iter().map(|v| v * v)));
        let v = DMatrix::identity(rows, rows) * 1e-8 + &f * sig * f.transpose();
        let l = v.cholesky().unwrap().l();
        let aw = l.solve_lower_triangular(&a).unwrap();
        let yw = l.solve_lower_triangular(&y).unwrap();
        let theta = (aw.transpose() * &aw).try_inverse().unwrap() * aw.transpose() * &yw;
        let rw = &yw - &aw * theta;
        let fw = l.solve_lower_triangular(&f).unwrap();
        // the whole noise as one shared source: the same in both copies
        let uw = l
            .solve_lower_triangular(&(DMatrix::<f64>::identity(rows, rows) * 1e-4))
            .unwrap();
        let shared = [(SharedSource::EarthRate, uw)];
        let one = estimate(&aw, &fw, &rw, prior, &shared).unwrap();
        let j = joint(&[&one, &one]).unwrap();
        for i in 0..6 {
            assert!(
                (j.value_rad[i] - one.value_rad[i]).abs() < 1e-6 * one.std_rad[i],
                "{i}: {} vs {}",
                j.value_rad[i],
                one.value_rad[i]
            );
            assert!((j.std_rad[i] / one.std_rad[i] - 1.0).abs() < 1e-6, "{i}");
        }
    }
}
