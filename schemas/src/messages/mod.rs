//! Message types: the ROS 2 standard ones we use and our own `imurig_msgs`.
//!
//! Field names of the standard ROS types are the ROS names, so a struct maps one to one onto
//! its definition; their units are the ROS units (SI; see each field). Our own types carry the
//! unit in the field name.

mod imu_view;
mod imurig;
mod sensor;
mod std_types;

pub use imu_view::{ImuSample, decode_imu_sample, decode_imu_sample_full};
pub use imurig::{
    Direction, EventKind, InclinometerReading, PlanStep, SerialTraffic, SessionEvent,
};
pub use sensor::{Imu, JointState, MagneticField, Temperature};
pub use std_types::{Header, Quaternion, Time, Vector3};

use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;

/// A message type with a ROS 2 name, a `ros2msg` schema and a CDR encoding.
pub trait Message: Sized {
    /// The ROS 2 type name used as the MCAP schema name, e.g. `sensor_msgs/msg/Imu`.
    const TYPE_NAME: &'static str;
    /// The `ros2msg` schema text with all dependencies appended.
    const SCHEMA_TEXT: &'static str;

    /// Appends the fields (not the encapsulation header) to `w`.
    fn encode(&self, w: &mut CdrWriter);

    /// Reads the fields (the encapsulation header already checked by [`CdrReader::new`]).
    fn decode(r: &mut CdrReader<'_>) -> Result<Self>;

    /// The full CDR payload, encapsulation header included.
    fn to_cdr(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        self.encode(&mut w);
        w.into_bytes()
    }

    /// Decodes a full CDR payload and checks that nothing but padding is left over.
    fn from_cdr(bytes: &[u8]) -> Result<Self> {
        let mut r = CdrReader::new(bytes, Self::TYPE_NAME)?;
        let msg = Self::decode(&mut r)?;
        r.finish()?;
        Ok(msg)
    }
}
