//! # imurig-core: the numeric core of the imurig analyzer
//!
//! One job: turn IMU samples into calibrations `raw = S * ref + b` (with `C = S^-1`) and honest
//! uncertainties. No files, no threads, no plots: the session replay and outputs
//! (`imurig-pipeline`), the report (`imurig-report`) and the command line (`imurig-analyze`)
//! sit on top of this API. `serde` is a dependency because [`Calibration`] is the calibration
//! JSON other tools read (docs/CONTRACTS.md) and the fit options and window types are read from
//! and written to the pipeline's files.
//!
//! - [`stats`]: Welford accumulators per window (mergeable) and flag counters.
//! - [`segment`]: the [`Window`] type, a streaming static/spin segmenter from signals alone
//!   (Tedaldi 2014 moving variance), margin trimming of marker windows, motion flags, and the
//!   comparison of marker and signal windows.
//! - [`noise`]: overlapping Allan deviation of static recordings and the IEEE 952 noise
//!   terms fitted to it.
//! - [`fit`]: `rig` (weighted linear least squares with 12x12 covariance), `gravity-norm`
//!   (Tedaldi 2014, rig-free) and `ferraris` (six faces plus three turns), all returning a
//!   [`Calibration`] or an [`Error`] that says what the data cannot determine.
//! - [`mag`]: magnetometer hard and soft iron, rig-referenced (field direction estimated)
//!   and rig-free (ellipsoid), with covariance.
//! - [`thermal`]: bias and scale as polynomials of temperature from calibrations at several
//!   temperatures, order chosen by the data.
//!
//! ## Example: a rig fit on synthetic six-position window means
//! ```
//! use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
//! use imurig_core::fit::{CalibrationMeta, Instrument};
//! use imurig_core::segment::WindowFlags;
//! use nalgebra::{Matrix3, Vector3};
//!
//! let s = Matrix3::new(1.02, 0.01, -0.02, 0.005, 0.98, 0.01, 0.0, 0.015, 1.01);
//! let b = Vector3::new(0.2, -0.1, 0.05);
//! let g = 9.80665;
//! let poses = [(0, g), (0, -g), (1, g), (1, -g), (2, g), (2, -g)];
//! let obs: Vec<RigObservation> = poses
//!     .iter()
//!     .enumerate()
//!     .map(|(k, &(axis, v))| {
//!         let reference = Vector3::ith(axis, v);
//!         // A tiny deterministic "noise" so the fit has something to explain.
//!         let mean = s * reference + b + Vector3::repeat(1e-4 * (k as f64 - 2.5));
//!         RigObservation {
//!             label: format!("pose{k}"),
//!             mean,
//!             cov_of_mean: Matrix3::identity() * 1e-8,
//!             reference,
//!             flags: WindowFlags::default(),
//!             context: imurig_core::fit::window_noise::WindowContext::default(),
//!         }
//!     })
//!     .collect();
//! let meta = CalibrationMeta::new("imu0", Instrument::Accelerometer, "2g");
//! let fit = fit_rig(&meta, &obs, &RigOptions::default()).unwrap();
//! let cal = &fit.calibration;
//! assert!((cal.s_matrix() - s).abs().max() < 1e-3);
//! assert!((cal.b_vector() - b).abs().max() < 1e-3);
//! // Correct a raw reading back to the reference.
//! let raw = s * Vector3::new(0.0, 0.0, g) + b;
//! let out = cal.apply([raw[0], raw[1], raw[2]]);
//! assert!((out[2] - g).abs() < 1e-2);
//! ```

pub mod error;
pub mod fit;
pub mod mag;
pub mod noise;
pub mod sample;
pub mod segment;
pub mod stats;
pub mod thermal;

pub use error::{Error, Result};
pub use fit::{Calibration, CalibrationMeta, Instrument, Method, WindowMean};
pub use sample::{ClipLimits, Sample};
pub use segment::{Window, WindowBinner, WindowFlags, WindowKind};
pub use stats::{Welford3, WindowStats};
