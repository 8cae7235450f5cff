//! imurig recorder and simulated rig.
//!
//! - [`sim`]: the simulated rig: physics with ground truth, and devices that speak the real
//!   byte protocols (see `docs/PROTOCOLS.md`).
//! - [`drivers`]: drivers for the real devices (Faulhaber drives, inclinometers, IMU streams)
//!   over any byte stream (serial port, TCP, pseudo-terminal, in-process pipe).
//! - [`config`]: the rig configuration (TOML).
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
pub mod config;
pub mod drivers;
pub mod error;
pub mod motion;
pub mod plan;
pub mod record;
pub mod rig_io;
pub mod sim;
pub mod write_cal;

pub use error::{Error, Result};
/// The byte formats and the `Transport` trait, from their own crate (`imurig-protocol`);
/// re-exported so that `imurig_capture::protocol::...` paths keep working.
pub use imurig_protocol as protocol;
