//! Allocation-free decoding of `sensor_msgs/msg/Imu` for the analyzer's hot path.

use super::{Imu, Message, Time};
use crate::cdr::CdrReader;
use crate::error::Result;

/// The fields of an IMU message the analyzer needs, borrowed from the payload.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample<'a> {
    /// `header.stamp`: the device clock.
    pub stamp: Time,
    /// `header.frame_id`: the sensor id.
    pub frame_id: &'a str,
    /// `linear_acceleration`, m/s^2.
    pub accel_mps2: [f64; 3],
    /// `angular_velocity`, rad/s.
    pub gyro_radps: [f64; 3],
}

impl ImuSample<'_> {
    /// The device stamp in nanoseconds.
    pub fn stamp_ns(&self) -> i64 {
        self.stamp.as_ns()
    }
}

/// Decodes the stamp, frame id, acceleration and rate of a CDR `sensor_msgs/msg/Imu` payload
/// without allocating. The whole message is validated as [`Imu::from_cdr`] would.
pub fn decode_imu_sample(bytes: &[u8]) -> Result<ImuSample<'_>> {
    let mut r = CdrReader::new(bytes, Imu::TYPE_NAME)?;
    let stamp = Time::read(&mut r)?;
    let frame_id = r.string()?;
    r.skip_f64(4 + 9)?; // orientation, orientation_covariance
    let gyro_radps = r.f64_array::<3>()?;
    r.skip_f64(9)?;
    let accel_mps2 = r.f64_array::<3>()?;
    r.skip_f64(9)?;
    r.finish()?;
    Ok(ImuSample {
        stamp,
        frame_id,
        accel_mps2,
        gyro_radps,
    })
}
