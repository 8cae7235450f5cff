//! The simulated rig: physics with ground truth, and devices that speak the real byte
//! protocols of `docs/PROTOCOLS.md`, deterministic for a seed.
//!
//! - [`SimRig`] owns the physics (gimbal chain, motors, inclinometers, IMU error models) on a
//!   virtual clock ([`SimClock`]) and the devices on their lines. [`SimRig::advance_to`]
//!   steps it; [`SimRig::truth`] gives the [`GroundTruth`].
//! - [`SimHandle`] shares a rig; [`SimHandle::port`] gives a [`SimPort`] (`Read + Write`,
//!   timeouts in virtual time) per device line: `xy` (drives node 1 = Y, node 2 = X), `z`,
//!   `incl_fork`, `incl_base`, and one per IMU id.
//! - [`serve_on_ptys`] serves the same devices on pseudo-terminals in real time.
//! - [`imu_frame`] holds the "IRF1" frame encoder/decoder shared with the drivers.
//!
//! ```
//! use std::io::{Read, Write};
//! use imurig_capture::sim::{SimHandle, SimRigConfig};
//! let sim = SimHandle::new(SimRigConfig::default(), 7).unwrap();
//! let mut xy = sim.port("xy").unwrap();
//! xy.write_all(b"1POS\r").unwrap();
//! let mut buf = [0u8; 16];
//! let n = xy.read(&mut buf).unwrap();
//! assert_eq!(&buf[..n], b"0\r\n");
//! ```

pub mod clock;
pub mod faulhaber;
pub mod faults;
pub mod gimbal;
pub mod imu_device;
pub mod imu_frame;
pub mod imu_model;
pub mod inclinometer;
pub mod motor;
pub mod port;
pub mod presets;
pub mod pty;
pub mod rig;
pub mod rig_config;
pub mod truth;

pub use clock::{ClockMode, SimClock};
pub use faults::SimFaults;
pub use imu_frame::{FrameDecoder, FrameError, ImuFrame, decode_frame, encode_frame};
pub use port::{Device, SimPort};
pub use presets::{ImuPreset, ImuSpec};
pub use pty::{PtyServer, serve_on_ptys};
pub use rig::{ExpectedRaw, Pose, SimHandle, SimRig};
pub use rig_config::{AxisConfig, InclinometerConfig, SimImuConfig, SimRigConfig};
pub use truth::GroundTruth;
