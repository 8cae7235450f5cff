//! `rig` method: weighted linear least squares of `raw = S * ref + b` (12 unknowns) from
//! per-window means and their rig references.
//!
//! **Weights.** Window k contributes its mean `m_k` with covariance
//! `V_k = cov_k / n_k + diag(floor^2) + S V_ref S^T`: the white-noise variance of the mean, a
//! configurable per-window floor, and optionally the reference's own uncertainty from
//! positioning error (`reference_angle_std_rad`, a random tilt of the reference direction,
//! mapped through the current estimate of `S`). On top of that the windows' errors are
//! correlated ([`crate::fit::window_noise`]): the slow bias processes (random walk and bias
//! instability, by window time; [`RigOptions::bias_drift`]), the quantization floor of
//! windows whose noise is below about half an LSB (from each window's
//! [`WindowContext::lsb`]), the pointing error the windows of one pose share
//! ([`WindowContext::pose`]), and the rig's geometry errors every window of the fit shares
//! ([`WindowContext::geometry`], [`RigOptions::geometry_std_rad`]; what the fit saw of them
//! is in the calibration's `rig_geometry`, [`crate::fit::rig_geometry`]). The stacked means
//! thus have one full covariance `V`.
//!
//! **Solution.** The stacked rows are whitened with the Cholesky factor of `V`, the columns
//! are equilibrated, and the system is solved by SVD. The condition number and the
//! weak singular directions tell which parameters the poses do not determine. The
//! chi-square of the whitened residuals, its degrees of freedom and p-value are reported
//! ([`Chi2`]); the per-window `chi2` of [`WindowResidual`] uses the window's own block.
//!
//! **Covariance (default: not scaled).** With weights `W = V^-1` the parameter covariance is
//! `(A^T W A)^-1`. This is the default because the weights are measured noise: when the noise
//! model is right, errors divided by these standard errors have spread 1 (checked over 200
//! seeds in the tests), whereas scaling by the reduced chi-square with the few degrees of
//! freedom of a six-position test (18 - 12 = 6) inflates the spread to about sqrt(6/4) = 1.22 and
//! makes the reported error itself noisy. The reduced chi-square is always reported; a value far
//! above 1 means the noise model misses something (positioning error, drift) and then
//! `scale_by_reduced_chi2 = true` gives the more honest, larger errors.
//!
//! **Systematic reference-frame term (`frame_std_rad`; 0 for sessions with the rig geometry
//! term, which carries the common rotation the geometry makes).** A small rotation `theta` of the
//! reference frame common to every window (the level the fork inclinometer set at home, the
//! spin axis against gravity) turns the true references into `R r` with `R = I + [theta]x`
//! for all windows at once, so the fit returns `S_est = S R = S (I + [theta]x)` and the same
//! `b`: no residual shows it and no amount of data averages it away. With
//! `theta ~ N(0, frame_std^2 I)` its covariance is `J J^T frame_std^2`, where column `k` of
//! the 12x3 `J` is `S K_k` row-major (with `K_k = [e_k]x`) and zero for `b`. It is added to
//! the statistical covariance (`covariance`, `S_std`, `b_std` are the total; the parts are in
//! `S_std_stat`/`S_std_sys`, `b_std_stat`/`b_std_sys`). For `S` near `I` every off-diagonal
//! entry of `S` gets a standard deviation of `frame_std`, the diagonal and `b` none (scale
//! errors are second order, `theta^2 / 2`).

use nalgebra::{DMatrix, DVector, Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::fit::calibration::param_name;
use crate::fit::chi2::Chi2;
use crate::fit::spin_tilt::{
    SpinAxisTilt, TILT_PARAMS, split_covariance, tilt_columns, tilt_offset,
};
use crate::fit::window_noise::{
    BiasDrift, ErrorModel, GEOMETRY_PARAMS, WindowContext, WindowInput, below_lsb, turn_average,
    window_covariance,
};
use crate::fit::{
    Calibration, CalibrationMeta, Method, Skipped, WindowMean, rank_check, skipped_of,
};
use crate::segment::WindowFlags;

/// One window for the rig fit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RigObservation {
    /// Window label.
    pub label: String,
    /// Mean raw reading.
    pub mean: Vector3<f64>,
    /// Covariance of the mean (covariance / n).
    pub cov_of_mean: Matrix3<f64>,
    /// Reference in the sensor frame: specific force (static) or rate vector (spin).
    pub reference: Vector3<f64>,
    /// Flags of the window; flagged windows are skipped.
    pub flags: WindowFlags,
    /// Time, pose, LSB and sample variance: what the window's errors share with others.
    pub context: WindowContext,
}

/// The angle a spin window turned at its reference rate, rad (0 for a static window): what
/// [`WindowContext::turn_rad`] holds.
pub fn turn_of(w: &WindowMean, reference: Vector3<f64>) -> f64 {
    if w.kind == crate::segment::WindowKind::Spin {
        reference.norm() * (w.span_ns.1 - w.span_ns.0) as f64 * 1e-9
    } else {
        0.0
    }
}

impl RigObservation {
    /// Accelerometer observation from a window and its reference specific force.
    pub fn accel(w: &WindowMean, reference: Vector3<f64>) -> Self {
        Self {
            label: w.label.clone(),
            mean: w.accel.mean(),
            cov_of_mean: w.accel.covariance_of_mean(),
            reference,
            flags: empty_flag(w),
            context: WindowContext {
                sample_var: w.accel.variance().into(),
                samples: w.accel.count(),
                ..WindowContext::default()
            },
        }
    }

    /// Gyroscope observation from a window and its reference rate vector (a spin window
    /// records the angle it turned, [`WindowContext::turn_rad`]).
    pub fn gyro(w: &WindowMean, reference: Vector3<f64>) -> Self {
        let turn_rad = turn_of(w, reference);
        Self {
            label: w.label.clone(),
            mean: w.gyro.mean(),
            cov_of_mean: w.gyro.covariance_of_mean(),
            reference,
            flags: empty_flag(w),
            context: WindowContext {
                sample_var: w.gyro.variance().into(),
                samples: w.gyro.count(),
                turn_rad,
                ..WindowContext::default()
            },
        }
    }
}

fn empty_flag(w: &WindowMean) -> WindowFlags {
    let mut f = w.flags;
    if w.accel.count() == 0 {
        f.short = true;
    }
    f
}

/// Options of the rig fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigOptions {
    /// Standard deviation floor per axis added to every window mean (bias instability), raw units.
    pub mean_std_floor: [f64; 3],
    /// Magnitude of a world-fixed rate the references leave out (the horizontal Earth rate,
    /// rad/s; its heading is unknown). Windows that know the sensor-frame directions of world
    /// x and y ([`WindowContext::earth_horizontal`]: static gyroscope windows) share it as
    /// one world vector with `magnitude / sqrt 2` per component; the others carry it as a
    /// per-axis floor, times [`crate::fit::window_noise::turn_average`] of the turn on spin
    /// windows, which see it turn with them (default 0).
    #[serde(default)]
    pub world_rate_floor: f64,
    /// Standard deviation of the reference direction (rad), e.g. positioning error; 0 = exact.
    /// Shared by the windows of one pose (by [`WindowContext::pose`]) in every recording.
    pub reference_angle_std_rad: f64,
    /// The part of a pose's pointing error each recording has on its own (rad): shared by
    /// the pose's windows in one recording, independent between recordings (default 0).
    #[serde(default)]
    pub run_angle_std_rad: f64,
    /// Scale the covariance by the reduced chi-square (see the module docs; default false).
    pub scale_by_reduced_chi2: bool,
    /// Largest accepted condition number of the equilibrated, whitened design matrix.
    pub max_condition: f64,
    /// Standard deviation per axis of a rotation of the reference frame common to every
    /// window (rad); propagated into the covariance as a systematic term (see the module
    /// docs). 0 = none.
    #[serde(default)]
    pub frame_std_rad: f64,
    /// Slow bias processes between windows (random walk, instability), by window time.
    #[serde(default)]
    pub bias_drift: BiasDrift,
    /// Add the quantization floor of each window with a known LSB (default true).
    #[serde(default = "yes")]
    pub quantization: bool,
    /// Estimate the spin-axis tilt jointly with `S` and `b` from the windows that carry
    /// [`WindowContext::spin_tilt`] ([`crate::fit::spin_tilt`]; default false).
    #[serde(default)]
    pub estimate_spin_tilt: bool,
    /// The spin-axis budget, rad per axis: added to the common-frame term
    /// (`sqrt(frame_std^2 + spin_axis_std^2)`) when the tilt is not estimated, and the
    /// largest tilt standard error an estimate may have (at least [`MAX_TILT_STD_RAD`]);
    /// a less certain estimate is dropped for the budget.
    #[serde(default)]
    pub spin_axis_std_rad: f64,
    /// Prior 1-sigma of the rig's geometry errors, rad, in the order of
    /// [`WindowContext::geometry`]: shared by every window of the fit
    /// ([`crate::fit::window_noise`], "Rig geometry"). All 0 = none.
    #[serde(default)]
    pub geometry_std_rad: [f64; GEOMETRY_PARAMS],
    /// Relative 1-sigma of the Z rate (the rig's counts per degree on Z) that every spin
    /// window's reference shares ([`WindowContext::spin_rate_reference`]); 0 = the rate is
    /// taken as exact.
    #[serde(default)]
    pub spin_rate_rel_std: f64,
    /// 1-sigma of each table-frame component of the base wobble at 250 deg/s, rad, shared by
    /// every spin window ([`WindowContext::wobble`]); 0 = none.
    #[serde(default)]
    pub wobble_std_rad: f64,
}

/// A tilt estimate less certain than this (rad, 0.057 deg) is dropped for the budget (the
/// poses do not determine it, e.g. spins at one face only).
pub const MAX_TILT_STD_RAD: f64 = 1e-3;

fn yes() -> bool {
    true
}

impl Default for RigOptions {
    fn default() -> Self {
        Self {
            mean_std_floor: [0.0; 3],
            world_rate_floor: 0.0,
            reference_angle_std_rad: 0.0,
            run_angle_std_rad: 0.0,
            scale_by_reduced_chi2: false,
            max_condition: 1e6,
            frame_std_rad: 0.0,
            bias_drift: BiasDrift::default(),
            quantization: true,
            estimate_spin_tilt: false,
            spin_axis_std_rad: 0.0,
            geometry_std_rad: [0.0; GEOMETRY_PARAMS],
            spin_rate_rel_std: 0.0,
            wobble_std_rad: 0.0,
        }
    }
}

/// The 12x12 covariance of `(S row-major, b)` from a common reference-frame rotation with
/// standard deviation `frame_std_rad` per axis: `S_est = S (I + [theta]x)`, so
/// `d vec(S) = J theta` with column `k` of `J` = `vec(S [e_k]x)`; `b` is unaffected.
pub fn frame_covariance(s: &Matrix3<f64>, frame_std_rad: f64) -> SMatrix<f64, 12, 12> {
    let mut j = SMatrix::<f64, 12, 3>::zeros();
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = 1.0;
        let d = s * e.cross_matrix();
        for r in 0..3 {
            for c in 0..3 {
                j[(3 * r + c, k)] = d[(r, c)];
            }
        }
    }
    j * j.transpose() * frame_std_rad.powi(2)
}

/// Residual of one window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindowResidual {
    /// Window label.
    pub label: String,
    /// Mean minus model, raw units.
    pub residual: [f64; 3],
    /// Whitened squared residual (chi-square contribution, 3 components).
    pub chi2: f64,
}

/// Result of [`fit_rig`].
#[derive(Debug, Clone, PartialEq)]
pub struct RigFit {
    /// The calibration (`residual_rms` in raw units over all window components).
    pub calibration: Calibration,
    /// Per-window residuals of the used windows.
    pub residuals: Vec<WindowResidual>,
    /// Windows left out.
    pub skipped: Vec<Skipped>,
    /// Chi-square / (3 windows - 12); `None` with zero degrees of freedom.
    pub reduced_chi2: Option<f64>,
    /// Degrees of freedom.
    pub dof: usize,
    /// Chi-square, degrees of freedom and p-value; `None` with zero degrees of freedom.
    pub chi2: Option<Chi2>,
    /// Used windows whose sample standard deviation is below one LSB on some axis (their
    /// means carry the quantization floor, see [`crate::fit::window_noise`]).
    pub below_lsb: usize,
    /// Condition number of the equilibrated whitened design.
    pub condition: f64,
    /// The spin-axis tilt when it was estimated ([`RigOptions::estimate_spin_tilt`]).
    pub spin_tilt: Option<SpinAxisTilt>,
}

fn design_rows(r: &Vector3<f64>) -> SMatrix<f64, 3, 12> {
    let mut a = SMatrix::<f64, 3, 12>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            a[(i, 3 * i + j)] = r[j];
        }
        a[(i, 9 + i)] = 1.0;
    }
    a
}

/// Least squares of `a x = y` by SVD with unit-norm columns; returns `x` and `(a^T a)^-1`.
fn solve_equilibrated(a: &DMatrix<f64>, y: &DVector<f64>) -> Option<(DVector<f64>, DMatrix<f64>)> {
    let n = a.ncols();
    let mut d = DVector::<f64>::zeros(n);
    let mut scaled = a.clone();
    for j in 0..n {
        let norm = a.column(j).norm();
        d[j] = 1.0 / norm;
        scaled.column_mut(j).scale_mut(1.0 / norm);
    }
    let svd = nalgebra::SVD::new(scaled, true, true);
    let (Some(u), Some(vt)) = (&svd.u, &svd.v_t) else {
        return None;
    };
    let sv = &svd.singular_values;
    let uty = u.transpose() * y;
    let mut z = DVector::<f64>::zeros(n);
    let mut cov_scaled = DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        z[k] = uty[k] / sv[k];
        let v = vt.row(k).transpose();
        cov_scaled += &v * v.transpose() / (sv[k] * sv[k]);
    }
    let theta = (vt.transpose() * z).component_mul(&d);
    let dm = DMatrix::from_diagonal(&d);
    Some((theta, &dm * cov_scaled * &dm))
}

fn is_finite(o: &RigObservation) -> bool {
    o.mean
        .iter()
        .chain(o.reference.iter())
        .chain(o.cov_of_mean.iter())
        .all(|v| v.is_finite())
}

/// Whitened design and means, the Cholesky factor of the full window covariance, and each
/// window's own-block whitener (for its chi-square).
type Whitened = (DMatrix<f64>, DVector<f64>, DMatrix<f64>, Vec<Matrix3<f64>>);

/// Stacks the design rows and means and whitens them with the Cholesky factor `L` of the full
/// window covariance; returns them with `L` and each window's own-block `L_k^-1`.
fn whiten(
    used: &[&RigObservation],
    floor: &Matrix3<f64>,
    prev: Option<&Previous>,
    (opts, systematic): (&RigOptions, bool),
    extra: usize,
) -> Result<Whitened> {
    let s_est = prev.map(|p| &p.s);
    let rows = 3 * used.len();
    let mut a = DMatrix::<f64>::zeros(rows, 12 + extra);
    let s_lin = s_est.copied().unwrap_or_else(Matrix3::identity);
    let mut y = DVector::<f64>::zeros(rows);
    let own: Vec<Matrix3<f64>> = used
        .iter()
        .map(|o| {
            // a window that sees the horizontal Earth rate through known directions shares it
            // (ErrorModel::earth_horizontal_std); the others carry it as their own floor
            let w = if o.context.earth_horizontal.is_some() {
                0.0
            } else {
                opts.world_rate_floor * turn_average(o.context.turn_rad)
            };
            o.cov_of_mean + floor + Matrix3::identity() * (w * w)
        })
        .collect();
    let inputs: Vec<WindowInput<'_>> = used
        .iter()
        .zip(&own)
        .map(|(o, own)| WindowInput {
            mean: &o.mean,
            own,
            reference: &o.reference,
            ctx: &o.context,
        })
        .collect();
    let v = window_covariance(&inputs, &error_model(opts, prev, systematic));
    let mut whiteners = Vec::with_capacity(used.len());
    for (k, o) in used.iter().enumerate() {
        let block: Matrix3<f64> = v.fixed_view::<3, 3>(3 * k, 3 * k).into_owned();
        let not_pd = || Error::NonPositiveCovariance {
            window: o.label.clone(),
        };
        let chol = nalgebra::Cholesky::new((block + block.transpose()) * 0.5).ok_or_else(not_pd)?;
        whiteners.push(chol.l().try_inverse().ok_or_else(not_pd)?);
        a.view_mut((3 * k, 0), (3, 12))
            .copy_from(&design_rows(&o.reference));
        if extra == TILT_PARAMS {
            a.view_mut((3 * k, 12), (3, TILT_PARAMS))
                .copy_from(&tilt_columns(&s_lin, o.context.spin_tilt.as_ref()));
        }
        y.rows_mut(3 * k, 3).copy_from(&o.mean);
    }
    let correlated = || Error::NonPositiveCovariance {
        window: "the correlated windows (drift, quantization or shared pointing)".to_owned(),
    };
    let chol = nalgebra::Cholesky::new((&v + v.transpose()) * 0.5).ok_or_else(correlated)?;
    let l = chol.l();
    let aw = l.solve_lower_triangular(&a).ok_or_else(correlated)?;
    let yw = l.solve_lower_triangular(&y).ok_or_else(correlated)?;
    Ok((aw, yw, l, whiteners))
}

/// The error model of the window covariance at the previous pass `prev` (none before the
/// first), with or without the systematic terms.
fn error_model<'a>(
    opts: &'a RigOptions,
    prev: Option<&'a Previous>,
    systematic: bool,
) -> ErrorModel<'a> {
    ErrorModel {
        drift: &opts.bias_drift,
        quantization: opts.quantization,
        pointing_std_rad: opts.reference_angle_std_rad,
        run_pointing_std_rad: opts.run_angle_std_rad,
        s: prev.map(|p| &p.s),
        s_cov: prev.map(|p| &p.cov),
        tilt: prev.map_or([0.0; 2], |p| p.tilt),
        geometry_std_rad: opts.geometry_std_rad,
        spin_rate_rel_std: opts.spin_rate_rel_std,
        wobble_std_rad: opts.wobble_std_rad,
        earth_horizontal_std: opts.world_rate_floor / std::f64::consts::SQRT_2,
        systematic,
    }
}

/// The clean observations, and the flagged ones as [`Skipped`] entries.
fn split_usable(obs: &[RigObservation]) -> (Vec<&RigObservation>, Vec<Skipped>) {
    let mut skipped = Vec::new();
    let mut used = Vec::new();
    for o in obs {
        if o.flags.is_clean() {
            used.push(o);
        } else {
            skipped.push(skipped_of(&o.label, &o.flags, false));
        }
    }
    (used, skipped)
}

/// Fits `raw = S * ref + b` to the usable observations.
// Long on purpose: the passes (pointing needs the current S), the residuals and chi-square
// under the full covariance and the assembly of the result share their intermediates.
pub fn fit_rig(
    meta: &CalibrationMeta,
    obs: &[RigObservation],
    opts: &RigOptions,
) -> Result<RigFit> {
    let what = format!("rig fit of {} {:?}", meta.sensor_id, meta.instrument);
    let (used, skipped) = split_usable(obs);
    // 4 windows give 12 equations; fewer can never determine 12 unknowns.
    if used.len() < 4 {
        return Err(Error::TooFewObservations {
            what,
            expected: 4,
            got: used.len(),
        });
    }
    if let Some(o) = used.iter().find(|o| !is_finite(o)) {
        return Err(Error::invalid(
            "window",
            "finite mean, covariance and reference",
            &o.label,
        ));
    }
    let geometry = has_geometry(&used, opts);
    // With the rig geometry term the spin axis is in it, through the true kinematics: the
    // world-fixed tilt of `spin_tilt` would be a second, approximate model of it.
    let extra = if opts.estimate_spin_tilt
        && !geometry
        && used
            .iter()
            .filter(|o| o.context.spin_tilt.is_some())
            .count()
            >= 2
    {
        TILT_PARAMS
    } else {
        0
    };
    let (solved, extra) = solve_with_tilt_fallback(&what, &used, opts, extra)?;
    let (s, b, tilt) = (solved.s, solved.b, solved.tilt);
    let (residuals, stacked, sq) = window_residuals(&used, &solved.whiteners, &s, &b, &tilt);
    let chi2 = solved
        .l_full
        .solve_lower_triangular(&stacked)
        .map_or(f64::NAN, |w| w.norm_squared());
    let dof = (3 * used.len()).saturating_sub(12 + extra);
    let chi2 = Chi2::new(chi2, dof);
    let reduced_chi2 = chi2.map(|c| c.reduced);
    let below_lsb = used.iter().filter(|o| below_lsb(&o.context)).count();
    let (mut cov12, mut cov_tilt) = split_covariance(&solved.cov);
    if opts.scale_by_reduced_chi2
        && let Some(r) = reduced_chi2
    {
        cov_tilt *= r;
    }
    let spin_tilt = (extra == TILT_PARAMS).then(|| SpinAxisTilt::new(tilt, &cov_tilt));
    if opts.scale_by_reduced_chi2
        && let Some(r) = reduced_chi2
    {
        cov12 *= r;
    }
    let rms = (sq / (3 * used.len()) as f64).sqrt();
    // Without the tilt estimate the spin axis is budgeted as part of the common frame,
    // unless the rig geometry term carries it.
    let frame = if extra == TILT_PARAMS || geometry {
        opts.frame_std_rad.max(0.0)
    } else {
        opts.frame_std_rad
            .max(0.0)
            .hypot(opts.spin_axis_std_rad.max(0.0))
    };
    let sys = frame_covariance(&s, frame);
    let total = cov12 + sys;
    let mut calibration =
        Calibration::from_parts(meta, Method::Rig, &s, &b, &total, rms, used.len())?;
    if geometry || has_spin_terms(&used, opts) {
        let parts = (&cov12, &sys);
        set_budget_and_geometry(
            &mut calibration,
            (&used, opts, extra),
            &solved,
            &stacked,
            reduced_chi2,
            parts,
        )?;
    } else {
        calibration.set_budget(&cov12, &sys);
    }
    calibration.chi2 = chi2;
    calibration.scaled_by_chi2 = Some(opts.scale_by_reduced_chi2 && reduced_chi2.is_some());
    calibration.windows_below_lsb = Some(below_lsb);
    calibration.spin_axis_tilt = spin_tilt;
    Ok(RigFit {
        calibration,
        residuals,
        skipped,
        reduced_chi2,
        dof,
        chi2,
        below_lsb,
        condition: solved.condition,
        spin_tilt,
    })
}

/// Each window's residual (with its own-block chi-square), the stacked residuals and their
/// sum of squares.
fn window_residuals(
    used: &[&RigObservation],
    whiteners: &[Matrix3<f64>],
    s: &Matrix3<f64>,
    b: &Vector3<f64>,
    tilt: &[f64; 2],
) -> (Vec<WindowResidual>, DVector<f64>, f64) {
    let mut residuals = Vec::with_capacity(used.len());
    let mut stacked = DVector::<f64>::zeros(3 * used.len());
    let mut sq = 0.0;
    for (k, (o, l_inv)) in used.iter().zip(whiteners).enumerate() {
        let r_eff = o.reference + tilt_offset(o.context.spin_tilt.as_ref(), tilt);
        let r = o.mean - (s * r_eff + b);
        let c = (l_inv * r).norm_squared();
        stacked.rows_mut(3 * k, 3).copy_from(&r);
        sq += r.norm_squared();
        residuals.push(WindowResidual {
            label: o.label.clone(),
            residual: [r[0], r[1], r[2]],
            chi2: c,
        });
    }
    (residuals, stacked, sq)
}

/// [`solve_passes`] with the tilt's `extra` parameters, falling back to none when the tilt
/// is undetermined or less certain than the budget allows ([`MAX_TILT_STD_RAD`]); returns
/// the solution and the parameters it used.
fn solve_with_tilt_fallback(
    what: &str,
    used: &[&RigObservation],
    opts: &RigOptions,
    extra: usize,
) -> Result<(Solved, usize)> {
    if extra == 0 {
        return solve_passes(what, used, opts, 0).map(|s| (s, 0));
    }
    let limit = opts.spin_axis_std_rad.max(MAX_TILT_STD_RAD);
    match solve_passes(what, used, opts, extra) {
        Ok(s) if s.cov[(12, 12)].max(s.cov[(13, 13)]).sqrt() <= limit => Ok((s, extra)),
        _ => solve_passes(what, used, opts, 0).map(|s| (s, 0)),
    }
}

/// For a fit with the rig geometry term or the Z rate's uncertainty: the budget's split
/// (statistical, systematic: the common frame `sys` and the share of `cov12` those terms
/// make) and, with the geometry term, what the fit saw of the rig.
fn set_budget_and_geometry(
    calibration: &mut Calibration,
    (used, opts, extra): (&[&RigObservation], &RigOptions, usize),
    fitted: &Solved,
    residuals: &DVector<f64>,
    reduced_chi2: Option<f64>,
    (cov12, sys): (&SMatrix<f64, 12, 12>, &SMatrix<f64, 12, 12>),
) -> Result<()> {
    let at = solved_parts(&fitted.s, &fitted.cov, fitted.tilt);
    let stat = statistical_part(used, opts, extra, &at, reduced_chi2)?;
    calibration.set_budget(&stat, &(sys + (cov12 - stat)));
    if !has_geometry(used, opts) {
        return Ok(());
    }
    let columns: Vec<_> = used.iter().map(|o| o.context.geometry).collect();
    let windows: Vec<_> = used.iter().map(|o| (&o.reference, &o.context)).collect();
    let shared = crate::fit::shared_errors::shared_columns(
        &windows,
        &error_model(opts, Some(&at), true),
        &fitted.s,
    );
    calibration.rig_geometry = crate::fit::rig_geometry::of_fit(
        &columns,
        opts.geometry_std_rad,
        &fitted.s,
        (&fitted.design_w, &fitted.l_full),
        (residuals, &shared),
    );
    Ok(())
}

fn solved_parts(s: &Matrix3<f64>, cov: &DMatrix<f64>, tilt: [f64; 2]) -> Previous {
    Previous {
        s: *s,
        cov: split_covariance(cov).0,
        tilt,
    }
}

/// With the rig geometry term in the weights (`RigOptions::geometry_std_rad` and windows that
/// carry its columns), the statistical part of the budget: the covariance of `(S, b)` of the
/// same solution (`at`) with that term left out, scaled like the total.
fn statistical_part(
    used: &[&RigObservation],
    opts: &RigOptions,
    extra: usize,
    at: &Previous,
    reduced_chi2: Option<f64>,
) -> Result<SMatrix<f64, 12, 12>> {
    let floor = Matrix3::from_diagonal(&Vector3::from(opts.mean_std_floor).map(|v| v * v));
    // the geometry, Z rate and wobble out of the covariance, still in the rounding's lag
    let (a, y, _, _) = whiten(used, &floor, Some(at), (opts, false), extra)?;
    let (_, c) = solve_equilibrated(&a, &y).ok_or_else(|| Error::Singular {
        what: "rig fit without the geometry term: SVD".to_owned(),
    })?;
    let mut stat = split_covariance(&c).0;
    if opts.scale_by_reduced_chi2
        && let Some(r) = reduced_chi2
    {
        stat *= r;
    }
    Ok(stat)
}

/// Whether the fit carries the rig geometry term: a prior and windows with its columns.
fn has_geometry(used: &[&RigObservation], opts: &RigOptions) -> bool {
    opts.geometry_std_rad.iter().any(|v| *v > 0.0)
        && used.iter().any(|o| o.context.geometry.is_some())
}

/// Whether the fit carries the Z rate's uncertainty or the base wobble: a stated one and spin
/// windows.
fn has_spin_terms(used: &[&RigObservation], opts: &RigOptions) -> bool {
    (opts.spin_rate_rel_std > 0.0 && used.iter().any(|o| o.context.spin_rate_reference.is_some()))
        || (opts.wobble_std_rad > 0.0 && used.iter().any(|o| o.context.wobble.is_some()))
}

/// What a pass hands the next: `S`, the covariance of `(S, b)` and the tilt.
struct Previous {
    s: Matrix3<f64>,
    cov: SMatrix<f64, 12, 12>,
    tilt: [f64; 2],
}

/// The result of [`solve_passes`].
struct Solved {
    s: Matrix3<f64>,
    b: Vector3<f64>,
    tilt: [f64; 2],
    cov: DMatrix<f64>,
    /// The whitened design of the last pass.
    design_w: DMatrix<f64>,
    l_full: DMatrix<f64>,
    whiteners: Vec<Matrix3<f64>>,
    condition: f64,
}

/// The weighted solution, repeated while a term depends on the current `S` (pointing: two
/// passes; the spin-axis tilt's linearisation and the rounding errors shared between windows,
/// which depend on the predicted true readings: three).
fn solve_passes(
    what: &str,
    used: &[&RigObservation],
    opts: &RigOptions,
    extra: usize,
) -> Result<Solved> {
    let floor = Matrix3::from_diagonal(&Vector3::from(opts.mean_std_floor).map(|s| s * s));
    let quantized = opts.quantization && used.iter().any(|o| o.context.lsb > 0.0);
    let passes = if extra > 0 || quantized {
        3
    } else if opts.reference_angle_std_rad > 0.0
        || opts.run_angle_std_rad > 0.0
        || opts.geometry_std_rad.iter().any(|v| *v > 0.0)
        || opts.spin_rate_rel_std > 0.0
        || opts.wobble_std_rad > 0.0
    {
        2
    } else {
        1
    };
    let mut prev: Option<Previous> = None;
    let mut last = None;
    for _ in 0..passes {
        let (a, y, l_full, whiteners) = whiten(used, &floor, prev.as_ref(), (opts, true), extra)?;
        let check = rank_check(&a, opts.max_condition);
        if !check.undetermined.is_empty()
            || check.condition.is_nan()
            || check.condition > opts.max_condition
        {
            return Err(Error::Undetermined {
                what: what.to_owned(),
                undetermined: check.undetermined.into_iter().map(param_name).collect(),
                condition: check.condition,
                max_condition: opts.max_condition,
            });
        }
        let (theta, cov) = solve_equilibrated(&a, &y).ok_or_else(|| Error::Singular {
            what: format!("{what}: SVD"),
        })?;
        let design_w = a;
        let s = Matrix3::new(
            theta[0], theta[1], theta[2], theta[3], theta[4], theta[5], theta[6], theta[7],
            theta[8],
        );
        let b = Vector3::new(theta[9], theta[10], theta[11]);
        let tilt = if extra == TILT_PARAMS {
            [theta[12], theta[13]]
        } else {
            [0.0; 2]
        };
        prev = Some(Previous {
            s,
            cov: split_covariance(&cov).0,
            tilt,
        });
        last = Some(Solved {
            s,
            b,
            tilt,
            cov,
            design_w,
            l_full,
            whiteners,
            condition: check.condition,
        });
    }
    last.ok_or_else(|| Error::Singular {
        what: what.to_owned(),
    })
}

#[cfg(test)]
#[path = "rig_tests.rs"]
mod tests;
