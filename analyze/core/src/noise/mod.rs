//! Sensor noise in IEEE 952 terms: the overlapping Allan deviation of a long static
//! recording, its confidence intervals, and the noise parameters fitted to it.
//!
//! - [`allan`]: streaming overlapping Allan variance at octave cluster sizes, memory
//!   independent of the recording length (fully overlapping up to `m_exact` samples,
//!   pre-averaged beyond).
//! - [`edf`]: equivalent degrees of freedom per noise type and chi-square intervals.
//! - [`fit`]: `Q, N, B, K, R` by iterated weighted least squares of the standard terms, with
//!   standard errors, `None` for a term the curve does not resolve, and the bias correlation
//!   time where a Gauss-Markov bump shows.
//! - [`gauss_markov`]: the Allan variance of a Gauss-Markov bias and the `B` imurig states for
//!   one (used by the simulator's truth).
//! - [`json`]: the `noise.json` contract (`imurig.noise/1`) as serde types.
//!
//! Units are the caller's (SI from a session: m/s^2, rad/s); `N` is the two-sided density
//! (docs/NOISE.md): white samples of standard deviation `sigma` at rate `f` give
//! `N = sigma / sqrt(f)`.
//!
//! ```
//! use imurig_core::noise::{allan::oadev, fit::fit_noise};
//! // a deterministic zero-mean sequence stands in for white noise here
//! let y: Vec<f64> = (0..20_000u64).map(|i| ((i * 7919 % 1013) as f64 / 1013.0) - 0.5).collect();
//! let curve = oadev(&y, 100.0, 4096).unwrap();
//! assert!((curve[0].tau_s - 0.01).abs() < 1e-12);
//! let fit = fit_noise(&curve).unwrap();
//! assert!(fit.points.iter().all(|p| p.lo <= p.point.adev && p.point.adev <= p.hi));
//! ```

pub mod allan;
pub mod edf;
pub mod fit;
pub mod gauss_markov;
pub mod json;

#[cfg(test)]
mod tests;
