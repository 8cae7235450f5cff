//! Drivers for the rig's devices over any byte stream.
//!
//! - [`transport`]: the [`Transport`] abstraction (serial port, TCP,
//!   Unix socket, any boxed stream) and a traffic tap for the `SerialTraffic` log.
//! - [`line_io`]: line splitting with deadlines, shared by the text protocols.
//! - [`faulhaber`]: Faulhaber motion controllers (several nodes per line), axes in degrees
//!   with software limits.
//! - [`inclinometer`]: two-axis inclinometers with pluggable line parsers.
//! - [`imu`]: IMU sample sources (IRF1 binary frames, delimited text).
//! - [`open`]: opening all drivers of a rig configuration.
//!
//! Every driver call is bounded in time: requests have a timeout and a bounded number of
//! retries (only for requests that are safe to repeat), and errors name the device and say
//! what was expected and what came. The byte protocols are those of `docs/PROTOCOLS.md`,
//! which the simulator in [`crate::sim`] speaks too.

pub mod faulhaber;
pub mod imu;
pub mod inclinometer;
pub mod line_io;
pub mod transport;

pub use transport::{Direction, TapFn, Transport};
