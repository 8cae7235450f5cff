//! # imurig-pipeline: sessions in, calibrations out
//!
//! One job: run the analyzer over files. It replays MCAP sessions into windows and their
//! statistics, fits every sensor, instrument and range with the numeric core
//! (`imurig-core`), writes the calibrations and per-window tables, exports a calibration in
//! other tools' formats, and imports other tools' text logs as sessions. No plots and no
//! command-line parsing: the report (`imurig-report`) and the CLI (`imurig-analyze`) sit on
//! top.
//!
//! - [`replay`]: one pass over each session file: events, references, samples into windows.
//! - [`pipeline`]: [`fit_sessions`] (replay and fit, pooled over sessions), [`quick_fit`]
//!   (the recorder's check after a run), [`FitReport`].
//! - [`output`]: calibration JSONs, `<sensor>_windows.csv`, `summary.json`, the stdout table.
//! - [`export`]: one calibration for ROS, a C header, PX4, `ArduPilot` or canonical JSON.
//! - [`import`]: delimited text logs to a session.
//! - [`mag`]: magnetometer windows of sessions, rig-referenced and ellipsoid fits, JSON.
//! - [`thermal`]: bias(T) and scale(T) from sessions at several temperatures.
//! - [`fleet`]: manifests, shards of them per array task, resumable per-session results.
//! - [`verify`]: a calibration against an independent fit of a verification run.
//! - [`noise`]: Allan deviation and IEEE 952 noise terms of long static windows
//!   (`noise.json`).
//! - [`error`]: the crate's [`Error`] (wraps [`imurig_core::Error`]).
//!
//! ## Example: export a calibration for ROS
//! ```
//! use imurig_core::fit::{CalibrationMeta, Instrument};
//! use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
//! use imurig_core::segment::WindowFlags;
//! use imurig_pipeline::export::{ExportFormat, export};
//! use nalgebra::{Matrix3, Vector3};
//!
//! let g = 9.80665;
//! let obs: Vec<RigObservation> = [(0, g), (0, -g), (1, g), (1, -g), (2, g), (2, -g)]
//!     .iter()
//!     .enumerate()
//!     .map(|(k, &(axis, v))| RigObservation {
//!         label: format!("pose{k}"),
//!         mean: Vector3::ith(axis, v) + Vector3::repeat(1e-4 * (k as f64 - 2.5)),
//!         cov_of_mean: Matrix3::identity() * 1e-8,
//!         reference: Vector3::ith(axis, v),
//!         flags: WindowFlags::default(),
//!         context: imurig_core::fit::window_noise::WindowContext::default(),
//!     })
//!     .collect();
//! let meta = CalibrationMeta::new("imu0", Instrument::Accelerometer, "2g");
//! let cal = fit_rig(&meta, &obs, &RigOptions::default()).unwrap().calibration;
//! let out = export(&cal, ExportFormat::Ros, 0).unwrap();
//! assert!(out.text.contains("SM"));
//! ```

pub mod error;
pub mod export;
pub mod fleet;
pub mod import;
pub mod mag;
pub mod noise;
pub mod noise_file;
pub mod output;
pub mod pipeline;
pub mod replay;
pub mod shared;
pub mod thermal;
pub mod verify;

pub use error::{Error, Result};
pub use pipeline::{FitOptions, FitReport, fit_sessions, quick_fit};
