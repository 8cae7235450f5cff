//! The errors that windows of different fits share, as columns per source: a pose's pointing
//! (a rotation of the fixture, seen by every IMU on it, by its accelerometer and gyroscope
//! alike), the horizontal Earth rate (one world vector), the Z rate's relative error and the
//! base wobble (one value for every spin).
//!
//! [`crate::fit::window_noise::window_covariance`] carries these errors within one fit. Across
//! fits they make the fits' estimates of the rig geometry correlated: adding the fits'
//! information as if they were independent counts a pose's pointing once per IMU (on the
//! physical simulator the fused errors were then 1.5-1.7 of their stated size). The joint
//! estimate ([`crate::fit::geometry_fusion`]) takes that correlation into account from what
//! each fit records of these sources ([`crate::fit::rig_geometry::SharedError`]).
//!
//! Each source `k` is given as columns `U_k` over the fit's stacked window means (3 rows per
//! window), in units where the source is a standard normal vector: the error it adds to the
//! window means is `U_k u_k` with `u_k ~ N(0, I)`, the same `u_k` in every fit that sees it.
//! The columns are the ones the window covariance uses, turned into a frame all fits share:
//!
//! - [`SharedSource::Pose`], [`SharedSource::RunPose`]: a fixture rotation `delta` (fixture
//!   frame) tilts window `i`'s reference by `[r_i]x M delta` (`M` the sensor's nominal
//!   `sensor_from_fixture`): `U = S [r_i]x M sigma_p`. Within one fit `M M^T = I` gives back
//!   the window covariance's `S [r_i]x [r_j]x^T S^T sigma_p^2`. Windows without a known
//!   mounting give no columns.
//! - [`SharedSource::HomePointing`]: `S [J_i0 J_i1] sigma_p`, the geometry columns of the
//!   inclinometer offsets (the window covariance's own columns: the joint angles, not the
//!   sensor frame, carry it).
//! - [`SharedSource::EarthRate`]: `S [x_i y_i] sigma_e` (the sensor-frame directions of world
//!   x and y).
//! - [`SharedSource::ZRate`], [`SharedSource::Wobble`]: the spin windows' `S r_spin sigma_z`
//!   and `S J_wobble sigma_w`.

use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::fit::window_noise::{self, ErrorModel, WindowContext};

/// One error source windows of several fits share.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "source")]
pub enum SharedSource {
    /// The pointing of one pose that repeats in every run (the pose's id,
    /// [`WindowContext::pose`]).
    Pose {
        /// Pose id.
        pose: u32,
    },
    /// The pointing of one pose that one recording has on its own.
    RunPose {
        /// Pose id.
        pose: u32,
        /// Recording index ([`WindowContext::recording`]; its session is named by the
        /// estimate's `recordings`).
        recording: u32,
    },
    /// The home pose's pointing, an X and Y encoder zero error
    /// ([`crate::fit::window_noise`], "The home pose's pointing").
    HomePointing,
    /// The horizontal Earth rate (two world components).
    EarthRate,
    /// The Z rate's relative error.
    ZRate,
    /// The base wobble (two table-frame components).
    Wobble,
}

/// Number of standard-normal components of each source.
fn width(source: SharedSource) -> usize {
    match source {
        SharedSource::Pose { .. } | SharedSource::RunPose { .. } => 3,
        SharedSource::HomePointing | SharedSource::EarthRate | SharedSource::Wobble => 2,
        SharedSource::ZRate => 1,
    }
}

/// `m`'s columns in a 3 x 3 block, zeros after them.
fn pad<const C: usize>(m: &nalgebra::SMatrix<f64, 3, C>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| if j < C { m[(i, j)] } else { 0.0 })
}

/// The columns of every shared source the windows see (`windows`: each window's reference and
/// context, in the fit's stacked order; `s` the fitted `S`), sorted by source. Sources whose
/// 1-sigma in `model` is 0 give none. None at all when a window of a pose has no known
/// mounting while the model has a pointing error: the pointing, the largest shared error,
/// could not be compared with other fits (their fusion then falls back to covariance
/// intersection).
pub fn shared_columns(
    windows: &[(&Vector3<f64>, &WindowContext)],
    model: &ErrorModel<'_>,
    s: &Matrix3<f64>,
) -> Vec<(SharedSource, DMatrix<f64>)> {
    let pointing = model.pointing_std_rad > 0.0 || model.run_pointing_std_rad > 0.0;
    if pointing
        && windows
            .iter()
            .any(|(_, c)| c.pose.is_some() && c.sensor_from_fixture.is_none())
    {
        return Vec::new();
    }
    let n = windows.len();
    let home = window_noise::home_factors(windows, model, s);
    let earth = window_noise::earth_factors(windows, model, s);
    let spin = window_noise::spin_factors(windows, model, s);
    let mut out: std::collections::BTreeMap<SharedSource, DMatrix<f64>> =
        std::collections::BTreeMap::new();
    let mut put = |source: SharedSource, k: usize, block: Matrix3<f64>, cols: usize| {
        let m = out
            .entry(source)
            .or_insert_with(|| DMatrix::zeros(3 * n, width(source)));
        m.view_mut((3 * k, 0), (3, cols))
            .copy_from(&block.columns(0, cols));
    };
    for (k, (r, ctx)) in windows.iter().enumerate() {
        if let (Some(p), Some(m)) = (ctx.pose, ctx.sensor_from_fixture) {
            let m = Matrix3::from_fn(|i, j| m[i][j]);
            let rot = s * r.cross_matrix() * m;
            if model.pointing_std_rad > 0.0 {
                put(
                    SharedSource::Pose { pose: p },
                    k,
                    rot * model.pointing_std_rad,
                    3,
                );
            }
            if model.run_pointing_std_rad > 0.0 {
                let source = SharedSource::RunPose {
                    pose: p,
                    recording: ctx.recording,
                };
                put(source, k, rot * model.run_pointing_std_rad, 3);
            }
        }
        if let Some(h) = home[k] {
            put(SharedSource::HomePointing, k, pad(&h), 2);
        }
        if let Some(e) = earth[k] {
            put(SharedSource::EarthRate, k, pad(&e), 2);
        }
        // the spin factors' columns: the Z rate's, then the wobble's two
        if let Some(f) = spin[k] {
            if ctx.spin_rate_reference.is_some() && model.spin_rate_rel_std > 0.0 {
                put(SharedSource::ZRate, k, f, 1);
            }
            if ctx.wobble.is_some() && model.wobble_std_rad > 0.0 {
                put(
                    SharedSource::Wobble,
                    k,
                    pad(&f.fixed_columns::<2>(1).into_owned()),
                    2,
                );
            }
        }
    }
    out.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::window_noise::{BiasDrift, WindowInput, window_covariance};

    const GEOMETRY_PRIOR: [f64; crate::fit::window_noise::GEOMETRY_PARAMS] =
        [5e-4, 4e-4, 1e-3, 9e-4, 5e-4, 6e-4];

    /// The columns of one fit give back the window covariance's shared terms (pointing,
    /// the home pose's, Earth rate, Z rate, wobble) for a sensor mounted at an angle on the
    /// fixture.
    #[test]
    fn the_columns_of_one_fit_are_its_window_covariance() {
        let drift = BiasDrift::default();
        let mount = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner();
        let m: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| mount[(i, j)]));
        let s = Matrix3::new(1.01, 0.002, -0.001, 0.0, 0.99, 0.003, 0.001, 0.0, 1.02);
        let refs = [
            Vector3::new(0.1, 0.2, 9.7),
            Vector3::new(-9.8, 0.1, 0.3),
            Vector3::new(0.2, 0.3, 1.5),
            Vector3::new(1.0, -0.4, 0.2),
        ];
        let ctx = |k: usize| WindowContext {
            recording: (k % 2) as u32,
            pose: Some((k / 2) as u32),
            sensor_from_fixture: Some(m),
            earth_horizontal: (k == 0).then_some([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),
            spin_rate_reference: (k >= 2).then_some([0.1, 0.2, 1.4]),
            geometry: Some(std::array::from_fn(|c| {
                [0.3 + c as f64, -0.2 * k as f64, 9.0 - c as f64]
            })),
            wobble: (k >= 2).then_some([[0.01, 0.0, 0.002], [0.0, 0.02, 0.001]]),
            ..Default::default()
        };
        let ctxs: Vec<WindowContext> = (0..4).map(ctx).collect();
        let zero = Matrix3::zeros();
        let model = ErrorModel {
            drift: &drift,
            quantization: false,
            pointing_std_rad: 1e-4,
            run_pointing_std_rad: 2e-4,
            s: Some(&s),
            s_cov: None,
            tilt: [0.0; 2],
            geometry_std_rad: GEOMETRY_PRIOR,
            spin_rate_rel_std: 3e-4,
            wobble_std_rad: 5e-5,
            earth_horizontal_std: 5e-5,
            systematic: true,
        };
        let inputs: Vec<WindowInput<'_>> = refs
            .iter()
            .zip(&ctxs)
            .map(|(r, c)| WindowInput {
                mean: r,
                own: &zero,
                reference: r,
                ctx: c,
            })
            .collect();
        let mut v = window_covariance(&inputs, &model);
        // less the geometry term itself, which the fits estimate (not a shared error)
        for (i, ci) in ctxs.iter().enumerate() {
            for (j, cj) in ctxs.iter().enumerate() {
                let g = |c: &WindowContext| {
                    let j = c.geometry.unwrap();
                    s * nalgebra::SMatrix::<f64, 3, 6>::from_fn(|r, k| j[k][r] * GEOMETRY_PRIOR[k])
                };
                let block = g(ci) * g(cj).transpose();
                let mut view = v.view_mut((3 * i, 3 * j), (3, 3));
                view -= block;
            }
        }
        let windows: Vec<_> = refs.iter().zip(&ctxs).collect();
        let cols = shared_columns(&windows, &model, &s);
        let mut u = DMatrix::<f64>::zeros(12, 12);
        for (_, c) in &cols {
            u += c * c.transpose();
        }
        let scale = v.abs().max();
        assert!((&u - &v).abs().max() < 1e-9 * scale, "{u} vs {v}");
        assert!(
            cols.iter()
                .any(|(k, _)| matches!(k, SharedSource::RunPose { .. }))
        );
        assert!(cols.iter().any(|(k, _)| *k == SharedSource::HomePointing));
    }
}
