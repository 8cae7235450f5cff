//! The error model of the `rig` fit's window means beyond white noise: the slow bias
//! processes between windows, the quantization floor, and the pointing error one pose's
//! windows share. [`window_covariance`] builds the full `3n x 3n` covariance of the stacked
//! window means from them (see `docs/NOISE.md`, "How the fit uses noise").
//!
//! - **Bias drift.** The bias of an instrument wanders by a rate random walk `K`
//!   (u/sqrt(s)) and a bias instability `B` (a Gauss-Markov process of 1-sigma `B` and
//!   correlation time `tau`). The fitted `b` is the bias at the reference time of the
//!   recording (its first sample); the mean of window `i` at time `t_i` after it then errs by
//!   `w(t_i)`, with `Cov(w_i, w_j) = K^2 min(t_i, t_j) + B^2 exp(-|t_i - t_j| / tau)` per axis
//!   within one recording and 0 between recordings (the stationary Gauss-Markov form: a
//!   sensor that has been on for a while, whose instability is already a draw about its
//!   long-run mean at the first sample; the simulator starts it so). Without a known `tau` the instability is
//!   taken as constant over a recording (`exp(0) = 1`): a common offset, the conservative
//!   limit for `b`.
//! - **Quantization.** A reading is a whole number of LSB `D`. With white noise of standard
//!   deviation `sigma` well above `D` the rounding errors average out (and their `D^2 / 12`
//!   is in the sample variance); with `sigma` below about `D / 2` the window mean itself is
//!   off by a deterministic amount up to `D / 2`. For a true value at a random place in the
//!   LSB grid that error has variance `sum_m D^2 / (2 pi^2 m^2) exp(-4 pi^2 m^2 sigma^2 / D^2)`
//!   (the Fourier series of the rounding error under Gaussian dither), which is `D^2 / 12`
//!   (uniform within +/-`D`/2) for a window that reads constant counts and vanishes for
//!   `sigma > D / 2`. The dither `sigma^2` ([`dither_variance`]) is the noise model's white
//!   variance ([`WindowContext::white_var`]); only samples that spread over more than two
//!   adjacent counts also tell it (Sheppard: sample variance minus `D^2 / 12`). Samples
//!   within two counts do not: a true value near a count boundary flips the reading under
//!   any noise, however small, and Sheppard's estimate would take the flips for wide noise
//!   and drop the floor (on the 10-bit `WaveTrack` at 2000 deg/s, whose white noise is
//!   0.06 LSB, that made spin windows at a boundary the fit's most trusted ones).
//!   **Shared rounding.** The rounding error is a sawtooth of the true reading, so two
//!   windows whose true readings differ by `delta` on an axis share it: their covariance is
//!   the sawtooth's autocorrelation at lag `delta` ([`rounding_covariance`]; equal readings:
//!   the same error, half an LSB apart: correlation -1/2), damped by the dither and by the
//!   uncertainty of `delta`. `delta = S (r_i - r_j)` is predicted from the previous pass's
//!   `S` and tilt, its variance from that pass's covariance of `S` (before the first pass,
//!   `S` = identity known to [`PRIOR_S_REL_STD`]) plus what the shared errors below (pointing,
//!   rig geometry, Z rate, wobble, drift) add to the variance of the two true readings'
//!   difference: a geometry error moves two spin windows of different poses by different
//!   amounts, so their lag is uncertain by that much even where `S` is well known; windows
//!   whose readings differ by many
//!   LSB are therefore independent, while the static windows of a quantized gyroscope
//!   (which all read the bias count) and two spins that see the same sensor-frame rate
//!   (`Z+` at +100 deg/s and `Z-` at -100 deg/s) share their error. 98 % of it is shared
//!   ([`SHARED_ROUNDING`]: the 2 % independent part keeps the covariance positive
//!   definite). A window whose sample standard deviation is below one LSB on some axis is
//!   counted as `below_lsb`.
//! - **Pointing.** A pose's orientation error `delta` (1-sigma `sigma_p` per axis) tilts the
//!   reference `r` of every window of that pose to `r - [r]x delta`, so the window mean errs
//!   by `-S [r]x delta`: `Cov_ij = sigma_p^2 S [r_i]x [r_j]x^T S^T` for windows of the same
//!   pose (in one recording or across pooled recordings: the geometry that makes the error
//!   repeats), 0 between poses.
//! - **Rig geometry.** The rig's fixed geometry errors `g` (the loop inclinometer's zero
//!   offsets, the spin axis against gravity, the X/Y non-orthogonalities;
//!   [`GEOMETRY_PARAMS`] of them, each with a prior 1-sigma from the rig file) move the
//!   reference of window `i` by `J_i g` ([`WindowContext::geometry`], computed from the
//!   window's joint angles by the replay). One rig, one `g`: every window of a fit shares it,
//!   in one recording and across pooled recordings, so `Cov_ij = S J_i diag(sigma_g^2) J_j^T
//!   S^T` for every pair. What the poses can see of `g` the weighted fit takes out (as if `g`
//!   were fitted with its prior); what they cannot (a rotation common to every reference) goes
//!   into `S`'s covariance.
//! - **The home pose's pointing.** Homing sets the X and Y encoder zeros where the loop
//!   inclinometer reads level at the first home, so the home pose's own pointing error (the
//!   gearheads' backlash lag, 1-sigma `sigma_p` like any pose's) moves the joint angles of
//!   every later pose alike: an encoder zero error, which moves window `i`'s reference like
//!   the inclinometer offsets do (`J_i` columns 0 and 1). `Cov_ij = sigma_p^2 S J_i[0,1]
//!   J_j[0,1]^T S^T` for every pair of windows with geometry columns, in every recording (the
//!   same moves every run). The data cannot tell it from the inclinometer offsets, whose
//!   estimate ([`crate::fit::rig_geometry`]) carries it as an error.

use nalgebra::{DMatrix, Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

pub use crate::fit::rounding::{dither_variance, quantization_variance, rounding_covariance};

/// The shared part of the rounding errors of two different windows: 98 % of
/// [`rounding_covariance`]; the 2 % independent part keeps the covariance of windows with the
/// same true reading (the same pose and rate in two runs, or two poses that see the same
/// sensor-frame rate) positive definite when they read constant counts.
pub const SHARED_ROUNDING: f64 = 0.98;

/// Where and when a window was recorded: what its errors share with other windows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WindowContext {
    /// Index of the recording (session); drift is independent between recordings.
    pub recording: u32,
    /// Middle of the window after the recording's reference time (its first sample), s.
    pub time_s: f64,
    /// Pose the window was recorded at; windows of one pose share its pointing error, in one
    /// recording and across recordings (the pipeline identifies a pose by its commanded
    /// angles). `None`: the window's pointing error is its own.
    pub pose: Option<u32>,
    /// One LSB in raw units per axis (0 = unknown: no quantization floor).
    pub lsb: f64,
    /// Per-sample variance of the raw readings per axis (raw units squared).
    pub sample_var: [f64; 3],
    /// Per-sample variance of the sensor's white noise per axis from the noise model
    /// (datasheet or noise file: `N^2` times the sample rate), raw units squared; 0 =
    /// unknown. The dither the quantization floor assumes when the samples cannot tell it
    /// ([`quantization_variance`]).
    #[serde(default)]
    pub white_var: [f64; 3],
    /// Samples in the window (0 = unknown); the largest sample variance two adjacent counts
    /// can give is `d^2 / 4 * n / (n - 1)`.
    #[serde(default)]
    pub samples: u64,
    /// Spin windows: the angle turned about the spin axis during the window, rad (0 for a
    /// static window). A vector fixed in the world (the horizontal Earth rate) turns with it
    /// in the sensor frame and averages down ([`turn_average`]).
    #[serde(default)]
    pub turn_rad: f64,
    /// Spin windows of the gyroscope: the reference's derivative by a tilt of the spin axis
    /// (two columns, rad/s per rad, sensor frame; [`crate::fit::spin_tilt`]). `None`: the
    /// window does not see the spin axis.
    #[serde(default)]
    pub spin_tilt: Option<[[f64; 3]; 2]>,
    /// The reference's derivative by the rig's geometry errors ([`GEOMETRY_PARAMS`] columns,
    /// reference units per rad, sensor frame; the parameters' order is the replay's:
    /// inclinometer offset x, y; spin-axis tilt x, y; non-orthogonality of X, of Y). `None`:
    /// the window's reference does not come from the rig's geometry.
    #[serde(default)]
    pub geometry: Option<[[f64; 3]; GEOMETRY_PARAMS]>,
    /// Spin windows of the gyroscope: the part of the reference the Z rate sets (rate times
    /// the spin axis, sensor frame, rad/s; the Earth rate is not in it). A relative error of
    /// the rig's Z counts per degree scales it in every spin window alike. `None`: static.
    #[serde(default)]
    pub spin_rate_reference: Option<[f64; 3]>,
    /// Spin windows of the gyroscope: the reference's derivative by the base wobble's two
    /// table-frame components at 250 deg/s (rad/s per rad, sensor frame), shared by every
    /// spin window. `None`: static.
    #[serde(default)]
    pub wobble: Option<[[f64; 3]; 2]>,
    /// Static windows of the gyroscope: the sensor-frame directions of world x and y (unit
    /// vectors). The reference leaves out the horizontal Earth rate (the heading is unknown):
    /// one world vector for the rig, seen by every such window through these directions.
    /// `None`: the window carries the per-window floor instead (spin windows, which see it
    /// turn).
    #[serde(default)]
    pub earth_horizontal: Option<[[f64; 3]; 2]>,
    /// The sensor's nominal mounting on the fixture, `sensor_from_fixture` (row-major): how
    /// a pose's pointing error, a rotation of the fixture every IMU on it shares, turns this
    /// window's reference ([`crate::fit::shared_errors`]). `None`: unknown (the pointing is
    /// then shared within the fit only).
    #[serde(default)]
    pub sensor_from_fixture: Option<[[f64; 3]; 3]>,
}

/// Number of rig geometry parameters a window's reference depends on
/// ([`WindowContext::geometry`]).
pub const GEOMETRY_PARAMS: usize = 6;

/// The slow bias processes of one instrument per axis, SI (`docs/NOISE.md`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct BiasDrift {
    /// Rate random walk `K` per axis, u/sqrt(s).
    pub random_walk: [f64; 3],
    /// Bias instability `B` per axis, u (1-sigma of the Gauss-Markov process).
    pub instability: [f64; 3],
    /// Correlation time of the instability, s; `None` (or not positive): constant over a
    /// recording.
    pub tau_s: Option<f64>,
}

impl BiasDrift {
    /// The larger of two per axis (pooled recordings that state different drifts: the
    /// conservative one); the correlation time the larger of both when both state one, else
    /// none (constant over a recording).
    #[must_use]
    pub fn largest(self, other: Self) -> Self {
        let max = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|i| a[i].max(b[i]));
        Self {
            random_walk: max(self.random_walk, other.random_walk),
            instability: max(self.instability, other.instability),
            tau_s: match (self.tau_s, other.tau_s) {
                (Some(x), Some(y)) => Some(x.max(y)),
                _ => None,
            },
        }
    }

    /// True when it adds nothing.
    pub fn is_zero(&self) -> bool {
        self.random_walk
            .iter()
            .chain(&self.instability)
            .all(|v| *v == 0.0)
    }

    /// Covariance per axis between the drift errors of two windows of one recording.
    fn cov(&self, axis: usize, t_i: f64, t_j: f64) -> f64 {
        let k = self.random_walk[axis];
        let b = self.instability[axis];
        let rw = k * k * t_i.min(t_j).max(0.0);
        let corr = match self.tau_s {
            Some(tau) if tau > 0.0 && tau.is_finite() => (-(t_i - t_j).abs() / tau).exp(),
            _ => 1.0,
        };
        rw + b * b * corr
    }
}

/// The largest magnitude of the mean of a unit vector perpendicular to the spin axis over a
/// turn of `turn_rad`: `|sin(theta / 2) / (theta / 2)|` at the worst phase is bounded by
/// `min(1, 2 / theta)` (1 for a static window).
pub fn turn_average(turn_rad: f64) -> f64 {
    let t = turn_rad.abs();
    if t.is_finite() && t > 2.0 {
        2.0 / t
    } else {
        1.0
    }
}

/// True when the window's sample standard deviation is below one LSB on some axis.
pub fn below_lsb(ctx: &WindowContext) -> bool {
    ctx.lsb > 0.0 && ctx.sample_var.iter().any(|v| v.sqrt() < ctx.lsb)
}

/// What [`window_covariance`] adds to the white noise of each window.
#[derive(Debug, Clone, Copy)]
pub struct ErrorModel<'a> {
    /// Slow bias processes.
    pub drift: &'a BiasDrift,
    /// Add the quantization floor.
    pub quantization: bool,
    /// Pointing error of a pose shared by its windows in every recording (the geometry
    /// and backlash that make it repeat), rad per axis (0 = none).
    pub pointing_std_rad: f64,
    /// Pointing error of a pose each recording has on its own (how the positioning loop
    /// and the homing came out that run): shared by the pose's windows in one recording,
    /// independent between recordings; rad per axis (0 = none).
    pub run_pointing_std_rad: f64,
    /// Current estimate of `S` (for the pointing term; `None` skips it).
    pub s: Option<&'a Matrix3<f64>>,
    /// Covariance of the current estimate of `(S row-major, b)`: how well the difference of
    /// two windows' true readings is known ([`rounding_covariance`]); `None` before the first
    /// solution (then `S` is taken as known to [`PRIOR_S_REL_STD`]).
    pub s_cov: Option<&'a SMatrix<f64, 12, 12>>,
    /// Current estimate of the spin-axis tilt (moves the spin windows' true readings).
    pub tilt: [f64; 2],
    /// Prior 1-sigma of each rig geometry parameter, rad ([`WindowContext::geometry`]); all 0
    /// = no geometry term.
    pub geometry_std_rad: [f64; GEOMETRY_PARAMS],
    /// Relative 1-sigma of the Z rate, shared by every spin window
    /// ([`WindowContext::spin_rate_reference`]); 0 = none.
    pub spin_rate_rel_std: f64,
    /// 1-sigma of each component of the base wobble at 250 deg/s, rad
    /// ([`WindowContext::wobble`]); 0 = none.
    pub wobble_std_rad: f64,
    /// 1-sigma of each world-horizontal component of the Earth rate, raw units (the heading
    /// is unknown: `Omega cos(latitude) / sqrt 2`), shared by every window with
    /// [`WindowContext::earth_horizontal`]; 0 = none.
    pub earth_horizontal_std: f64,
    /// Add the rig geometry, Z rate and wobble terms to the covariance. `false` leaves them
    /// out but keeps them in the uncertainty of two windows' lag for the shared rounding
    /// (the statistical part of the budget: the same rounding errors, without the
    /// systematic terms).
    pub systematic: bool,
}

/// Before the first solution the rounding errors of two windows are correlated as if `S`
/// were the identity known to 10 % per entry (the simulated and real sensors' `S` are within
/// a few per cent of it): windows whose references differ by many LSB are then independent,
/// windows with the same reference share their error.
pub const PRIOR_S_REL_STD: f64 = 0.1;

/// One window's inputs to [`window_covariance`].
#[derive(Debug, Clone, Copy)]
pub struct WindowInput<'a> {
    /// Mean raw reading.
    pub mean: &'a nalgebra::Vector3<f64>,
    /// White-noise covariance of the mean plus any per-window floors.
    pub own: &'a Matrix3<f64>,
    /// Reference.
    pub reference: &'a nalgebra::Vector3<f64>,
    /// Context.
    pub ctx: &'a WindowContext,
}

/// `S J_i diag(sigma_g)` per window (`None` without geometry columns or prior): the rig
/// geometry term of windows `i` and `j` is `F_i F_j^T`.
fn geometry_factors(
    windows: &[WindowInput<'_>],
    model: &ErrorModel<'_>,
    s_lin: &Matrix3<f64>,
) -> Vec<Option<SMatrix<f64, 3, GEOMETRY_PARAMS>>> {
    let none = model.geometry_std_rad.iter().all(|v| *v == 0.0);
    windows
        .iter()
        .map(|w| {
            let j = w.ctx.geometry?;
            if none {
                return None;
            }
            let cols = SMatrix::<f64, 3, GEOMETRY_PARAMS>::from_fn(|r, c| {
                j[c][r] * model.geometry_std_rad[c]
            });
            Some(s_lin * cols)
        })
        .collect()
}

/// `S [J_i0 J_i1] sigma_p` per window (`None` without geometry columns, geometry prior or
/// pointing error): the home pose's pointing term of windows `i` and `j` is `H_i H_j^T`.
pub(crate) fn home_factors(
    windows: &[(&Vector3<f64>, &WindowContext)],
    model: &ErrorModel<'_>,
    s_lin: &Matrix3<f64>,
) -> Vec<Option<SMatrix<f64, 3, 2>>> {
    let off = model.geometry_std_rad.iter().all(|v| *v == 0.0) || model.pointing_std_rad <= 0.0;
    windows
        .iter()
        .map(|(_, ctx)| {
            let j = ctx.geometry.filter(|_| !off)?;
            let cols = SMatrix::<f64, 3, 2>::from_fn(|r, c| j[c][r] * model.pointing_std_rad);
            Some(s_lin * cols)
        })
        .collect()
}

/// The spin windows' shared errors per window, `S [r_spin sigma_rate, J_wobble sigma_wobble]`
/// (`None` for a static window or when neither is stated): the Z rate's relative error and
/// the base wobble are one value for every spin window, the term of windows `i` and `j` is
/// `f_i f_j^T`.
pub(crate) fn spin_factors(
    windows: &[(&Vector3<f64>, &WindowContext)],
    model: &ErrorModel<'_>,
    s_lin: &Matrix3<f64>,
) -> Vec<Option<Matrix3<f64>>> {
    windows
        .iter()
        .map(|(_, ctx)| {
            let mut f = Matrix3::zeros();
            if let Some(r) = ctx.spin_rate_reference {
                f.set_column(0, &(Vector3::from(r) * model.spin_rate_rel_std));
            }
            if let Some(j) = ctx.wobble {
                for (c, col) in j.iter().enumerate() {
                    f.set_column(1 + c, &(Vector3::from(*col) * model.wobble_std_rad));
                }
            }
            (f != Matrix3::zeros()).then(|| s_lin * f)
        })
        .collect()
}

/// The pointing error two windows share: one pose, one geometry error, shared across its
/// windows and across runs, its run's own part only within the recording (`same_rec`)
/// (`S [r_i]x [r_j]x^T S^T` times the shared variance).
fn pointing_block(
    wi: &WindowInput<'_>,
    wj: &WindowInput<'_>,
    (same_window, same_rec): (bool, bool),
    model: &ErrorModel<'_>,
) -> Matrix3<f64> {
    let same_pose = same_window || (wi.ctx.pose.is_some() && wi.ctx.pose == wj.ctx.pose);
    let var = model.pointing_std_rad.powi(2)
        + if same_rec {
            model.run_pointing_std_rad.powi(2)
        } else {
            0.0
        };
    match model.s {
        Some(s) if same_pose && var > 0.0 => {
            let ci = wi.reference.cross_matrix();
            let cj = wj.reference.cross_matrix();
            s * ci * cj.transpose() * s.transpose() * var
        }
        _ => Matrix3::zeros(),
    }
}

/// Each window's quantization floor ([`quantization_variance`], 0 without the model's
/// quantization) and dither variance ([`dither_variance`]) per axis.
fn rounding_floors(
    windows: &[WindowInput<'_>],
    model: &ErrorModel<'_>,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let quant: Vec<[f64; 3]> = windows
        .iter()
        .map(|w| {
            std::array::from_fn(|a| {
                if model.quantization {
                    quantization_variance(
                        w.ctx.lsb,
                        w.ctx.sample_var[a],
                        w.ctx.white_var[a],
                        w.ctx.samples,
                    )
                } else {
                    0.0
                }
            })
        })
        .collect();
    let dither: Vec<[f64; 3]> = windows
        .iter()
        .map(|w| {
            std::array::from_fn(|a| {
                dither_variance(
                    w.ctx.lsb,
                    w.ctx.sample_var[a],
                    w.ctx.white_var[a],
                    w.ctx.samples,
                )
            })
        })
        .collect();
    (quant, dither)
}

/// `S [x_i y_i] sigma_e` per window that sees the horizontal Earth rate through its
/// directions of world x and y (`None` for the others): the term of windows `i` and `j` is
/// `E_i E_j^T`.
pub(crate) fn earth_factors(
    windows: &[(&Vector3<f64>, &WindowContext)],
    model: &ErrorModel<'_>,
    s_lin: &Matrix3<f64>,
) -> Vec<Option<SMatrix<f64, 3, 2>>> {
    windows
        .iter()
        .map(|(_, ctx)| {
            let c = ctx
                .earth_horizontal
                .filter(|_| model.earth_horizontal_std > 0.0)?;
            let cols = SMatrix::<f64, 3, 2>::from_fn(|r, k| c[k][r] * model.earth_horizontal_std);
            Some(s_lin * cols)
        })
        .collect()
}

/// The full covariance of the stacked window means (window-major, 3 rows each).
pub fn window_covariance(windows: &[WindowInput<'_>], model: &ErrorModel<'_>) -> DMatrix<f64> {
    let n = windows.len();
    let mut v = DMatrix::<f64>::zeros(3 * n, 3 * n);
    let (quant, dither) = rounding_floors(windows, model);
    let s_lin = model.s.copied().unwrap_or_else(Matrix3::identity);
    // the true readings' predicted differences (the tilt moves the spin windows')
    let truth: Vec<Vector3<f64>> = windows
        .iter()
        .map(|w| {
            let r = w.reference
                + crate::fit::spin_tilt::tilt_offset(w.ctx.spin_tilt.as_ref(), &model.tilt);
            s_lin * r
        })
        .collect();
    let geo = geometry_factors(windows, model, &s_lin);
    let refs: Vec<_> = windows.iter().map(|w| (w.reference, w.ctx)).collect();
    let spin = spin_factors(&refs, model, &s_lin);
    let home = home_factors(&refs, model, &s_lin);
    let earth = earth_factors(&refs, model, &s_lin);
    // what moves two windows' true readings together: the pointing and the drift, and the
    // systematic terms (rig geometry, Z rate, wobble), apart for the lag of their rounding
    let moved = |i: usize, j: usize, same_rec: bool| -> (Matrix3<f64>, Matrix3<f64>) {
        let (wi, wj) = (&windows[i], &windows[j]);
        let mut m = pointing_block(wi, wj, (i == j, same_rec), model);
        if let (Some(hi), Some(hj)) = (&home[i], &home[j]) {
            m += hi * hj.transpose();
        }
        if let (Some(ei), Some(ej)) = (&earth[i], &earth[j]) {
            m += ei * ej.transpose();
        }
        if same_rec && !model.drift.is_zero() {
            for a in 0..3 {
                m[(a, a)] += model.drift.cov(a, wi.ctx.time_s, wj.ctx.time_s);
            }
        }
        let mut sys = Matrix3::zeros();
        if let (Some(gi), Some(gj)) = (&geo[i], &geo[j]) {
            sys += gi * gj.transpose();
        }
        if let (Some(fi), Some(fj)) = (&spin[i], &spin[j]) {
            sys += fi * fj.transpose();
        }
        (m, sys)
    };
    let own_moved: Vec<Matrix3<f64>> = (0..n)
        .map(|i| {
            let (m, sys) = moved(i, i, true);
            m + sys
        })
        .collect();
    for i in 0..n {
        let wi = &windows[i];
        for j in i..n {
            let wj = &windows[j];
            let same_rec = wi.ctx.recording == wj.ctx.recording;
            let (base, sys) = moved(i, j, same_rec);
            let shared = base + sys;
            let mut block = if model.systematic { shared } else { base };
            if i == j {
                block += *wi.own;
            }
            for a in 0..3 {
                let (qi, qj) = (quant[i][a], quant[j][a]);
                let d = wi.ctx.lsb;
                if i == j {
                    block[(a, a)] += qi;
                } else if qi > 0.0 && qj > 0.0 && (wj.ctx.lsb - d).abs() <= 1e-9 * d {
                    let dr = wi.reference - wj.reference;
                    let delta = truth[i][a] - truth[j][a];
                    let s_part = match model.s_cov {
                        Some(c) => {
                            let row = c.fixed_view::<3, 3>(3 * a, 3 * a);
                            (dr.transpose() * row * dr)[(0, 0)].max(0.0)
                        }
                        None => (PRIOR_S_REL_STD * dr.norm()).powi(2),
                    };
                    // the shared errors move the two true readings apart as well
                    let moved_part =
                        own_moved[i][(a, a)] + own_moved[j][(a, a)] - 2.0 * shared[(a, a)];
                    let delta_var = s_part + moved_part.max(0.0);
                    let c = rounding_covariance(d, dither[i][a], dither[j][a], delta, delta_var);
                    block[(a, a)] += SHARED_ROUNDING * c.clamp(-(qi * qj).sqrt(), (qi * qj).sqrt());
                }
            }
            v.view_mut((3 * i, 3 * j), (3, 3)).copy_from(&block);
            if i != j {
                v.view_mut((3 * j, 3 * i), (3, 3))
                    .copy_from(&block.transpose());
            }
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// A model with every shared term off (the tests switch one on).
    fn bare_model<'a>(drift: &'a BiasDrift, s: &'a Matrix3<f64>) -> ErrorModel<'a> {
        ErrorModel {
            drift,
            quantization: false,
            pointing_std_rad: 0.0,
            run_pointing_std_rad: 0.0,
            s: Some(s),
            s_cov: None,
            tilt: [0.0; 2],
            geometry_std_rad: [0.0; GEOMETRY_PARAMS],
            spin_rate_rel_std: 0.0,
            wobble_std_rad: 0.0,
            earth_horizontal_std: 0.0,
            systematic: true,
        }
    }

    fn input<'a>(
        mean: &'a Vector3<f64>,
        own: &'a Matrix3<f64>,
        reference: &'a Vector3<f64>,
        ctx: &'a WindowContext,
    ) -> WindowInput<'a> {
        WindowInput {
            mean,
            own,
            reference,
            ctx,
        }
    }

    #[test]
    fn drift_covariance_is_random_walk_plus_instability() {
        let drift = BiasDrift {
            random_walk: [1e-3; 3],
            instability: [2e-3; 3],
            tau_s: Some(100.0),
        };
        assert!((drift.cov(0, 50.0, 200.0) - (1e-6 * 50.0 + 4e-6 * (-1.5f64).exp())).abs() < 1e-15);
        let no_tau = BiasDrift {
            tau_s: None,
            ..drift
        };
        assert!((no_tau.cov(1, 10.0, 500.0) - (1e-5 + 4e-6)).abs() < 1e-15);
    }

    #[test]
    fn windows_of_one_pose_share_the_pointing_error() {
        let s = Matrix3::identity();
        let (m, own) = (Vector3::zeros(), Matrix3::identity() * 1e-12);
        let (r1, r2) = (Vector3::new(0.0, 0.0, 1.0), Vector3::new(0.0, 0.0, -2.0));
        let ctx = WindowContext {
            pose: Some(4),
            ..WindowContext::default()
        };
        let other = WindowContext {
            pose: Some(5),
            ..WindowContext::default()
        };
        let drift = BiasDrift::default();
        let model = ErrorModel {
            pointing_std_rad: 1e-3,
            ..bare_model(&drift, &s)
        };
        let w = |r, c| input(&m, &own, r, c);
        let v = window_covariance(&[w(&r1, &ctx), w(&r2, &ctx), w(&r1, &other)], &model);
        // x axis: var 1e-6 |r|^2, cross -2e-6 (opposite rates), other pose independent
        assert!((v[(0, 0)] - 1e-6 - 1e-12).abs() < 1e-18);
        assert!((v[(0, 3)] + 2e-6).abs() < 1e-18);
        assert!(v[(0, 6)].abs() < 1e-30);
        assert!(nalgebra::Cholesky::new(v + DMatrix::identity(9, 9) * 1e-15).is_some());
        // The same pose in another recording shares the error too.
        let later = WindowContext {
            recording: 1,
            ..ctx
        };
        let v = window_covariance(&[w(&r1, &ctx), w(&r1, &later)], &model);
        assert!((v[(0, 3)] - 1e-6).abs() < 1e-18);
        // A run's own part: in the variance and within the recording, not across.
        let model = ErrorModel {
            pointing_std_rad: 1e-3,
            run_pointing_std_rad: 5e-4,
            ..bare_model(&drift, &s)
        };
        let v = window_covariance(&[w(&r1, &ctx), w(&r2, &ctx), w(&r1, &later)], &model);
        assert!((v[(0, 0)] - 1.25e-6 - 1e-12).abs() < 1e-18);
        assert!((v[(0, 3)] + 2.5e-6).abs() < 1e-18);
        assert!((v[(0, 6)] - 1e-6).abs() < 1e-18);
    }

    /// The Z rate's error is one number for every spin window: their covariance is
    /// `sigma^2 S r_i r_j^T S^T` across recordings and poses, and static windows share none.
    #[test]
    fn spin_rate_error_is_shared_by_every_spin_window() {
        let s = Matrix3::new(1.01, 0.002, 0.0, 0.0, 0.99, 0.001, 0.0, 0.0, 1.0);
        let own = Matrix3::identity() * 1e-8;
        let m = Vector3::zeros();
        let r1 = Vector3::new(0.0, 0.0, 3.0);
        let r2 = Vector3::new(-2.0, 0.0, 0.0);
        let r0 = Vector3::new(1e-5, 0.0, 4e-5);
        let spin = |r: &Vector3<f64>, rec: u32| WindowContext {
            recording: rec,
            spin_rate_reference: Some([r.x, r.y, r.z]),
            ..WindowContext::default()
        };
        let (c1, c2, c0) = (spin(&r1, 0), spin(&r2, 1), WindowContext::default());
        let drift = BiasDrift::default();
        let sigma = 2e-5;
        let model = ErrorModel {
            spin_rate_rel_std: sigma,
            ..bare_model(&drift, &s)
        };
        let w = |r, c| input(&m, &own, r, c);
        let v = window_covariance(&[w(&r1, &c1), w(&r2, &c2), w(&r0, &c0)], &model);
        let want12 = (s * r1) * (s * r2).transpose() * sigma * sigma;
        let got12 = v.fixed_view::<3, 3>(0, 3).into_owned();
        assert!((got12 - want12).norm() < 1e-18, "{got12} vs {want12}");
        let want11 = own + (s * r1) * (s * r1).transpose() * sigma * sigma;
        assert!((v.fixed_view::<3, 3>(0, 0).into_owned() - want11).norm() < 1e-18);
        assert!(v.fixed_view::<3, 6>(6, 0).norm() == 0.0);
        assert!((v.fixed_view::<3, 3>(6, 6).into_owned() - own).norm() == 0.0);
    }

    /// Two windows with the same predicted true reading share their rounding error, unless
    /// the rig's geometry moves their true readings apart by an unknown amount: then the
    /// lag between them is uncertain and the shared part goes (seed 1018 of the honesty
    /// bench: a 3-sigma inclinometer offset moved the 10-bit gyroscope's spin windows by up
    /// to 0.4 LSB, and the shared rounding taken at the predicted lag made them the fit's
    /// most trusted ones).
    #[test]
    fn geometry_that_moves_two_windows_apart_decorrelates_their_rounding() {
        let s = Matrix3::identity();
        let (m, own) = (Vector3::zeros(), Matrix3::identity() * 1e-12);
        let r = Vector3::new(0.0, 0.0, 5.0);
        let drift = BiasDrift::default();
        let model = ErrorModel {
            quantization: true,
            ..bare_model(&drift, &s)
        };
        let ctx = |sign: f64| WindowContext {
            lsb: 1.0,
            samples: 500,
            geometry: Some(std::array::from_fn(|c| {
                if c == 2 {
                    [sign * 5.0, 0.0, 0.0]
                } else {
                    [0.0; 3]
                }
            })),
            ..WindowContext::default()
        };
        let (a, b) = (ctx(1.0), ctx(-1.0));
        let w = |c| input(&m, &own, &r, c);
        // no geometry prior: constant counts at the same reading share 98 % of d^2 / 12
        let v = window_covariance(&[w(&a), w(&b)], &model);
        assert!(
            (v[(0, 3)] - SHARED_ROUNDING / 12.0).abs() < 1e-3,
            "{}",
            v[(0, 3)]
        );
        // a spin-axis tilt of 0.1 rad (sigma) moves them +-0.5 LSB: nothing of the rounding
        // is shared, only the geometry term itself (-0.25)
        let mut geo = ErrorModel {
            geometry_std_rad: [0.0; GEOMETRY_PARAMS],
            ..model
        };
        geo.geometry_std_rad[2] = 0.1;
        let v = window_covariance(&[w(&a), w(&b)], &geo);
        assert!((v[(0, 3)] + 0.25).abs() < 1e-6, "{}", v[(0, 3)]);
        // the variance keeps its floor
        assert!(
            (v[(0, 0)] - 0.25 - 1.0 / 12.0).abs() < 1e-6,
            "{}",
            v[(0, 0)]
        );
        // the statistical part: no geometry term, the same (unshared) rounding
        let stat = window_covariance(
            &[w(&a), w(&b)],
            &ErrorModel {
                systematic: false,
                ..geo
            },
        );
        assert!(stat[(0, 3)].abs() < 1e-6, "{}", stat[(0, 3)]);
        assert!((stat[(0, 0)] - 1.0 / 12.0).abs() < 1e-6, "{}", stat[(0, 0)]);
        // the same geometry for both (one pose, two runs): the lag is known, shared again
        let v = window_covariance(&[w(&a), w(&a)], &geo);
        assert!(
            (v[(0, 3)] - 0.25 - SHARED_ROUNDING / 12.0).abs() < 1e-3,
            "{}",
            v[(0, 3)]
        );
    }

    /// The horizontal Earth rate is one world vector: two static windows share it through
    /// their sensor-frame directions of world x and y, `sigma^2 S C_i C_j^T S^T`, in one
    /// recording and across recordings; a window without the directions shares none.
    #[test]
    fn the_horizontal_earth_rate_is_one_world_vector() {
        let s = Matrix3::new(1.01, 0.002, 0.0, 0.0, 0.99, 0.001, 0.0, 0.0, 1.0);
        let (m, own) = (Vector3::zeros(), Matrix3::identity() * 1e-12);
        let r = Vector3::new(0.0, 0.0, 5e-5);
        let up = WindowContext {
            earth_horizontal: Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
            ..WindowContext::default()
        };
        // turned 90 deg about the vertical, in another recording
        let turned = WindowContext {
            recording: 1,
            earth_horizontal: Some([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
            ..WindowContext::default()
        };
        let drift = BiasDrift::default();
        let sigma = 3e-5;
        let model = ErrorModel {
            earth_horizontal_std: sigma,
            ..bare_model(&drift, &s)
        };
        let w = |c| input(&m, &own, &r, c);
        let v = window_covariance(&[w(&up), w(&turned), w(&WindowContext::default())], &model);
        let c = |k: &WindowContext| {
            let e = k.earth_horizontal.unwrap();
            s * Matrix3::from_columns(&[Vector3::from(e[0]), Vector3::from(e[1]), Vector3::zeros()])
        };
        let want = c(&up) * c(&turned).transpose() * sigma * sigma;
        assert!((v.fixed_view::<3, 3>(0, 3).into_owned() - want).norm() < 1e-20);
        let want = c(&up) * c(&up).transpose() * sigma * sigma + own;
        assert!((v.fixed_view::<3, 3>(0, 0).into_owned() - want).norm() < 1e-20);
        assert!(v.fixed_view::<3, 6>(6, 0).norm() == 0.0);
    }
}
