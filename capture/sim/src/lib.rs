//! The simulated rig (this crate's one job): physics with ground truth, and devices that
//! speak the real byte protocols of `docs/PROTOCOLS.md`, deterministic for a seed. It is
//! what `imurig-capture record --sim`, `sim-devices`, the demo and the tests run against;
//! it depends on the rig file (`imurig-rig`) and the byte formats (`imurig-protocol`),
//! never on the recorder or its drivers.
//!
//! # Pieces
//! - [`SimRig`] owns the physics (gimbal chain, motors, inclinometers, IMU error models) on a
//!   virtual clock ([`SimClock`], ns) and the devices on their lines.
//!   [`SimRig::advance_to`] steps it; [`SimRig::truth`] gives the [`GroundTruth`]
//!   ([`GroundTruth::to_json`] for the `imurig.truth` metadata record).
//! - [`SimHandle`] shares a rig (`Arc<Mutex<SimRig>>`); [`SimHandle::port`] gives a
//!   [`SimPort`] (`Read + Write`, timeouts in virtual time) per device line. Line names:
//!   `xy` (drives node 1 = Y, node 2 = X), `z` (node 3), `incl_fork`, `incl_base`, and one per
//!   IMU id (defaults `wavetrack`, `exls3`, `s4mini`).
//! - [`serve_on_ptys`] serves the same devices on pseudo-terminals in real time
//!   (`imurig-capture sim-devices`); [`PtyServer::paths`] and
//!   [`PtyServer::rig_toml_snippet`] tell where; [`serve_rig_on_ptys`] serves the rig a rig
//!   file describes and gives the whole file back on the ptys ([`PtyServer::rig_toml`]).
//! - The "IRF1" frame encoder, [`decode_frame`], the resynchronising [`FrameDecoder`] and
//!   the CRC live in [`imurig_protocol::irf1`], shared with the drivers (re-exported here).
//! - [`SimRigConfig::from_rig_config`] / [`SimHandle::from_rig`] build the simulated rig
//!   that mirrors a rig file (same IMU ids, presets, ranges, mountings, site; `[sim]`
//!   overrides), so `RigDrivers::open_sim` works on it.
//! - [`SimFaults`] (in [`SimRigConfig::faults`]) injects byte loss/corruption, reply
//!   delays, motor stalls, disconnects (silent or EOF), stopped IMU streams, saturation.
//!
//! # Time
//! In fast mode (the default) nothing happens until someone advances the clock: a
//! [`SimPort`] read that has no data advances virtual time itself (so a driver waiting for
//! `p` just makes time pass, as fast as the host can compute), or the recorder calls
//! [`SimRig::advance_to`]. In paced mode ([`ClockMode::Paced`]) virtual time follows the
//! wall clock. Physics runs on a fixed grid (`physics_step_us`, 1 ms by default), so the
//! output does not depend on how the advance is chunked; each IMU sample is computed at its
//! own sample time within a step (the fork is rotated back from the step end at the step's
//! angular rate). Host receive times are the step ends.
//!
//! # Model
//! `raw_SI = S * true_SI + b + noise (+ slow bias processes)`, then
//! `counts = round(raw_SI * counts_per_SI)` clipped to the ADC range, with `S` and `b` drawn
//! per seed and per full-scale range (from [`SimRigConfig::truth_seed`] when set, so that
//! rigs built with different run seeds hold the same sensors with different noise). `true`
//! is the specific force `sensor_from_world * ((0, 0, g_local) + w x (w x r) + alpha x r)`
//! and the rate `sensor_from_world * (w_fork + earth_rate)`. [`SimRig::expected_raw`] gives the
//! noiseless expectation at a pose and the noise the model predicts, for tests and for
//! validating the analyzer.
//!
//! ```
//! use std::io::{Read, Write};
//! use imurig_sim::{SimHandle, SimRigConfig};
//! let sim = SimHandle::new(SimRigConfig::default(), 7).unwrap();
//! let mut xy = sim.port("xy").unwrap();
//! xy.write_all(b"1POS\r").unwrap();
//! let mut buf = [0u8; 16];
//! let n = xy.read(&mut buf).unwrap();
//! assert_eq!(&buf[..n], b"0\r\n");
//! let truth_json = sim.truth().unwrap().to_json().unwrap();
//! assert!(truth_json.contains("1357.2"));
//! ```

pub mod clock;
pub mod csv_writer;
pub mod device;
pub mod error;
pub mod faulhaber;
pub mod faults;
pub mod from_rig;
pub mod gimbal;
pub mod imu_device;
pub mod imu_model;
pub mod inclinometer;
pub mod magnetometer;
pub mod motor;
pub mod onboard_cal;
pub mod port;
pub mod presets;
pub mod pty;
pub mod rig;
pub mod rig_config;
pub mod thermal;
pub mod truth;

pub use clock::{ClockMode, SimClock};
pub use device::Device;
pub use error::{Error, Result};
pub use faults::SimFaults;
pub use from_rig::SimOverrides;
pub use imurig_protocol::irf1::{
    FrameDecoder, FrameError, ImuFrame, Irf1Frame, decode_frame, encode_frame,
};
pub use magnetometer::{MagErrorConfig, SiteField};
pub use port::SimPort;
pub use presets::{ImuPreset, ImuSpec};
pub use pty::{PtyServer, serve_on_ptys, serve_rig_on_ptys};
pub use rig::{ExpectedRaw, Pose, SimHandle, SimRig};
pub use rig_config::{AxisConfig, InclinometerConfig, SimImuConfig, SimRigConfig};
pub use thermal::{TemperatureProfile, ThermalConfig};
pub use truth::GroundTruth;
