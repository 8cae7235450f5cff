//! The imurig recorder (this crate's one job): drives a rig, real or simulated, through a
//! calibration plan and logs the session.
//!
//! - [`sim`]: the simulated rig (the crate `imurig-sim`): physics with ground truth, and
//!   devices that speak the real byte protocols (see `docs/PROTOCOLS.md`).
//! - [`drivers`]: drivers for the real devices (Faulhaber drives, inclinometers, IMU streams)
//!   over any byte stream (serial port, TCP, pseudo-terminal, in-process pipe).
//! - [`config`]: the rig configuration (TOML; the crate `imurig-rig`).
//! - [`rig_io`]: a rig configuration mapped onto opened drivers (real ports or the
//!   simulator's lines), and the safe stop of all of them.
//! - [`motion`]: motion-profile maths (trapezoid move time) below the drivers and the plan.
//! - [`plan`]: calibration plans (built-in and TOML) and their duration estimate.
//! - [`record`]: the recorder (execution engine, session logging, safety, summary).
//! - [`write_cal`]: write-back of fitted calibrations into sensors that store them (check,
//!   write, read back, compare, store, apply on board).
//! - [`cli`]: the `imurig-capture` command line.
//! - [`protocol`]: byte formats shared by the simulated devices and the drivers (one IRF1
//!   codec for both sides) and the `Transport` trait; the crate `imurig-protocol`.

pub mod cli;
pub mod drivers;
pub mod error;
pub mod motion;
pub mod plan;
pub mod record;
pub mod rig_io;
pub mod write_cal;

pub use error::{CalibrateError, Error, Result};
/// The byte formats and the `Transport` trait, from their own crate (`imurig-protocol`);
/// re-exported so that `imurig_capture::protocol::...` paths keep working.
pub use imurig_protocol as protocol;
/// The rig configuration, from its own crate (`imurig-rig`); re-exported so that
/// `imurig_capture::config::...` paths keep working.
pub use imurig_rig as config;
/// The simulated rig, from its own crate (`imurig-sim`); re-exported so that
/// `imurig_capture::sim::...` paths keep working.
pub use imurig_sim as sim;
