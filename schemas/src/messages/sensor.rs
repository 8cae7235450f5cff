//! `sensor_msgs`: `Imu`, `MagneticField`, `Temperature`, `JointState`.

use super::{Header, Message, Quaternion, Vector3};
use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;
use crate::schema_text;

/// `sensor_msgs/msg/Imu`. On `/imu/<sensor_id>`: SI units after the nominal device conversion,
/// `header.frame_id` = sensor id, `header.stamp` = device clock, and
/// `orientation_covariance[0] = -1` (no orientation estimate).
#[derive(Debug, Clone, PartialEq)]
pub struct Imu {
    /// Stamp (device clock) and frame (sensor id).
    pub header: Header,
    /// Orientation estimate; unused by imurig (identity).
    pub orientation: Quaternion,
    /// Row-major 3x3; `[0] = -1` means "no orientation".
    pub orientation_covariance: [f64; 9],
    /// Angular rate, rad/s, sensor frame.
    pub angular_velocity: Vector3,
    /// Row-major 3x3, (rad/s)^2; all zero = unknown.
    pub angular_velocity_covariance: [f64; 9],
    /// Specific force, m/s^2, sensor frame (reads +g up when at rest).
    pub linear_acceleration: Vector3,
    /// Row-major 3x3, (m/s^2)^2; all zero = unknown.
    pub linear_acceleration_covariance: [f64; 9],
}

impl Imu {
    /// An IMU sample as imurig writes it: no orientation, unknown covariances.
    pub fn new(header: Header, accel_mps2: [f64; 3], gyro_radps: [f64; 3]) -> Self {
        let mut orientation_covariance = [0.0; 9];
        orientation_covariance[0] = -1.0;
        Self {
            header,
            orientation: Quaternion::default(),
            orientation_covariance,
            angular_velocity: Vector3::from_array(gyro_radps),
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: Vector3::from_array(accel_mps2),
            linear_acceleration_covariance: [0.0; 9],
        }
    }
}

impl Message for Imu {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/Imu";
    const SCHEMA_TEXT: &'static str = schema_text::IMU;

    fn encode(&self, w: &mut CdrWriter) {
        self.header.write(w);
        self.orientation.write(w);
        w.f64_array(&self.orientation_covariance);
        self.angular_velocity.write(w);
        w.f64_array(&self.angular_velocity_covariance);
        self.linear_acceleration.write(w);
        w.f64_array(&self.linear_acceleration_covariance);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            orientation: Quaternion::read(r)?,
            orientation_covariance: r.f64_array()?,
            angular_velocity: Vector3::read(r)?,
            angular_velocity_covariance: r.f64_array()?,
            linear_acceleration: Vector3::read(r)?,
            linear_acceleration_covariance: r.f64_array()?,
        })
    }
}

/// `sensor_msgs/msg/MagneticField`, tesla, sensor frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MagneticField {
    /// Stamp (device clock) and frame (sensor id).
    pub header: Header,
    /// Field, tesla.
    pub magnetic_field: Vector3,
    /// Row-major 3x3, T^2; all zero = unknown.
    pub magnetic_field_covariance: [f64; 9],
}

impl Message for MagneticField {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/MagneticField";
    const SCHEMA_TEXT: &'static str = schema_text::MAGNETIC_FIELD;

    fn encode(&self, w: &mut CdrWriter) {
        self.header.write(w);
        self.magnetic_field.write(w);
        w.f64_array(&self.magnetic_field_covariance);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            magnetic_field: Vector3::read(r)?,
            magnetic_field_covariance: r.f64_array()?,
        })
    }
}

/// `sensor_msgs/msg/Temperature`, degrees Celsius (the ROS convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Temperature {
    /// Stamp (device clock) and frame (sensor id).
    pub header: Header,
    /// Temperature, deg C.
    pub temperature: f64,
    /// Variance, (deg C)^2; 0 = unknown.
    pub variance: f64,
}

impl Message for Temperature {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/Temperature";
    const SCHEMA_TEXT: &'static str = schema_text::TEMPERATURE;

    fn encode(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.f64(self.temperature);
        w.f64(self.variance);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            temperature: r.f64()?,
            variance: r.f64()?,
        })
    }
}

/// `sensor_msgs/msg/JointState`. On `/rig/joints`: names `x`, `y`, `z` (chain order from the
/// rig configuration), position rad, velocity rad/s, effort empty or N m.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct JointState {
    /// Stamp and frame.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, rad.
    pub position: Vec<f64>,
    /// Velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Efforts, N m (usually empty).
    pub effort: Vec<f64>,
}

impl Message for JointState {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/JointState";
    const SCHEMA_TEXT: &'static str = schema_text::JOINT_STATE;

    fn encode(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.string_seq(&self.name);
        w.f64_seq(&self.position);
        w.f64_seq(&self.velocity);
        w.f64_seq(&self.effort);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            name: r.string_seq()?,
            position: r.f64_seq()?,
            velocity: r.f64_seq()?,
            effort: r.f64_seq()?,
        })
    }
}
