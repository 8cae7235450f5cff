//! Byte formats shared by the simulated devices and the drivers, and the byte-stream
//! abstraction ([`transport::Transport`]) both sides speak over.
//!
//! One implementation per wire format, so that the simulator (which writes the bytes) and
//! the drivers (which read them) cannot drift apart. `docs/PROTOCOLS.md` is the
//! specification; this module is its code.
//!
//! - [`irf1`]: the "IRF1" framed binary IMU sample (46 bytes): [`irf1::Irf1Frame`],
//!   [`irf1::encode_frame`], [`irf1::decode_frame`], the resynchronising stream decoder
//!   [`irf1::FrameDecoder`] (which also passes through the text answers sent between
//!   frames) and [`irf1::crc16_ccitt_false`].
//! - [`calreg`]: the calibration-register commands of the simulated IRF1 IMU (`CW`, `CR`,
//!   `CS`, `CE`), values as `f32` bit patterns so that a read-back compares exactly.
//! - [`text`]: the delimited-text IMU line format ([`text::TextFormat`]: column map and
//!   units), read by the drivers' text IMU and described by a rig file's `[imus.csv]`.
//! - [`clock`]: the clock a line and its driver measure deadlines on ([`clock::Clock`]; the
//!   host clock on hardware, the simulator's virtual clock on the simulator).
//! - [`transport`]: the [`transport::Transport`] trait (a byte stream with a bounded read
//!   wait), implemented by the drivers' real lines and by the simulator's ports.

pub mod calreg;
pub mod clock;
pub mod irf1;
pub mod text;
pub mod transport;
