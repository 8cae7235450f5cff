//! Our own messages, `imurig_msgs/msg/*`, defined by `schemas/msg/*.msg`.

use super::{Header, Message, Time};
use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;
use crate::schema_text;

/// `imurig_msgs/msg/InclinometerReading`: one reading of a two-axis inclinometer.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct InclinometerReading {
    /// Device clock if it has one, else host receive time; frame = inclinometer name.
    pub header: Header,
    /// Roll about the device x axis, rad; NaN when `x_valid` is false.
    pub angle_x_rad: f64,
    /// Pitch about the device y axis, rad; NaN when `y_valid` is false.
    pub angle_y_rad: f64,
    /// False when the x axis is outside the measuring range.
    pub x_valid: bool,
    /// False when the y axis is outside the measuring range.
    pub y_valid: bool,
    /// Device temperature, deg C; NaN when none.
    pub temperature_c: f64,
    /// The line as received, without terminator.
    pub raw_line: String,
}

impl Message for InclinometerReading {
    const TYPE_NAME: &'static str = "imurig_msgs/msg/InclinometerReading";
    const SCHEMA_TEXT: &'static str = schema_text::INCLINOMETER_READING;

    fn encode(&self, w: &mut CdrWriter) {
        self.header.write(w);
        w.f64(self.angle_x_rad);
        w.f64(self.angle_y_rad);
        w.bool(self.x_valid);
        w.bool(self.y_valid);
        w.f64(self.temperature_c);
        w.string(&self.raw_line);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            header: Header::read(r)?,
            angle_x_rad: r.f64()?,
            angle_y_rad: r.f64()?,
            x_valid: r.bool()?,
            y_valid: r.bool()?,
            temperature_c: r.f64()?,
            raw_line: r.string()?.to_owned(),
        })
    }
}

/// The `kind` of a [`SessionEvent`] (the `KIND_*` constants of `SessionEvent.msg`).
///
/// Unknown values decode to [`EventKind::Other`]: a later minor format version may add kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum EventKind {
    /// `KIND_SESSION_BEGIN = 0`.
    SessionBegin,
    /// `KIND_POSE_REACHED = 1`.
    PoseReached,
    /// `KIND_STATIC_BEGIN = 2`.
    StaticBegin,
    /// `KIND_STATIC_END = 3`.
    StaticEnd,
    /// `KIND_SPIN_BEGIN = 4`.
    SpinBegin,
    /// `KIND_SPIN_END = 5`.
    SpinEnd,
    /// `KIND_RANGE_CHANGE = 6`.
    RangeChange,
    /// `KIND_FAULT = 7`.
    Fault,
    /// `KIND_NOTE = 8`.
    Note,
    /// `KIND_SESSION_END = 9`.
    SessionEnd,
    /// A value this version does not know.
    Other(u8),
}

impl EventKind {
    /// The wire value.
    pub fn to_u8(self) -> u8 {
        match self {
            Self::SessionBegin => 0,
            Self::PoseReached => 1,
            Self::StaticBegin => 2,
            Self::StaticEnd => 3,
            Self::SpinBegin => 4,
            Self::SpinEnd => 5,
            Self::RangeChange => 6,
            Self::Fault => 7,
            Self::Note => 8,
            Self::SessionEnd => 9,
            Self::Other(v) => v,
        }
    }

    /// From the wire value.
    pub fn from_u8(v: u8) -> Self {
        match v {
            0 => Self::SessionBegin,
            1 => Self::PoseReached,
            2 => Self::StaticBegin,
            3 => Self::StaticEnd,
            4 => Self::SpinBegin,
            5 => Self::SpinEnd,
            6 => Self::RangeChange,
            7 => Self::Fault,
            8 => Self::Note,
            9 => Self::SessionEnd,
            v => Self::Other(v),
        }
    }
}

/// `imurig_msgs/msg/SessionEvent`: one step the recorder took.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionEvent {
    /// Host time of the event (same clock as MCAP log time).
    pub stamp: Time,
    /// What happened.
    pub kind: EventKind,
    /// Index of the plan step this event belongs to.
    pub step_index: u32,
    /// Pose name, or empty.
    pub pose_name: String,
    /// Gimbal joint names in chain order.
    pub joint_names: Vec<String>,
    /// Commanded angles, rad.
    pub target_angles_rad: Vec<f64>,
    /// Achieved angles from the encoders, rad.
    pub encoder_angles_rad: Vec<f64>,
    /// Fork inclinometer (x, y), rad; NaN where it cannot read.
    pub inclinometer_angles_rad: Vec<f64>,
    /// Commanded Z rate, rad/s, signed; 0 for static steps.
    pub spin_rate_radps: f64,
    /// For range changes: the sensor ("" = every IMU).
    pub sensor_id: String,
    /// New accelerometer range, g (0 = unchanged).
    pub accel_range_g: u16,
    /// New gyroscope range, deg/s (0 = unchanged).
    pub gyro_range_dps: u16,
    /// Free text.
    pub message: String,
}

impl SessionEvent {
    /// An event of `kind` at `stamp_ns` with every other field empty or zero.
    pub fn new(stamp_ns: i64, kind: EventKind, step_index: u32) -> Self {
        Self {
            stamp: Time::from_ns(stamp_ns),
            kind,
            step_index,
            pose_name: String::new(),
            joint_names: Vec::new(),
            target_angles_rad: Vec::new(),
            encoder_angles_rad: Vec::new(),
            inclinometer_angles_rad: Vec::new(),
            spin_rate_radps: 0.0,
            sensor_id: String::new(),
            accel_range_g: 0,
            gyro_range_dps: 0,
            message: String::new(),
        }
    }
}

impl Message for SessionEvent {
    const TYPE_NAME: &'static str = "imurig_msgs/msg/SessionEvent";
    const SCHEMA_TEXT: &'static str = schema_text::SESSION_EVENT;

    fn encode(&self, w: &mut CdrWriter) {
        self.stamp.write(w);
        w.u8(self.kind.to_u8());
        w.u32(self.step_index);
        w.string(&self.pose_name);
        w.string_seq(&self.joint_names);
        w.f64_seq(&self.target_angles_rad);
        w.f64_seq(&self.encoder_angles_rad);
        w.f64_seq(&self.inclinometer_angles_rad);
        w.f64(self.spin_rate_radps);
        w.string(&self.sensor_id);
        w.u16(self.accel_range_g);
        w.u16(self.gyro_range_dps);
        w.string(&self.message);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            stamp: Time::read(r)?,
            kind: EventKind::from_u8(r.u8()?),
            step_index: r.u32()?,
            pose_name: r.string()?.to_owned(),
            joint_names: r.string_seq()?,
            target_angles_rad: r.f64_seq()?,
            encoder_angles_rad: r.f64_seq()?,
            inclinometer_angles_rad: r.f64_seq()?,
            spin_rate_radps: r.f64()?,
            sensor_id: r.string()?.to_owned(),
            accel_range_g: r.u16()?,
            gyro_range_dps: r.u16()?,
            message: r.string()?.to_owned(),
        })
    }
}

/// Direction of a [`SerialTraffic`] record (`DIRECTION_*` in `SerialTraffic.msg`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// `DIRECTION_TX = 0`: host to device.
    Tx,
    /// `DIRECTION_RX = 1`: device to host.
    Rx,
    /// A value this version does not know.
    Other(u8),
}

impl Direction {
    /// The wire value.
    pub fn to_u8(self) -> u8 {
        match self {
            Self::Tx => 0,
            Self::Rx => 1,
            Self::Other(v) => v,
        }
    }

    /// From the wire value.
    pub fn from_u8(v: u8) -> Self {
        match v {
            0 => Self::Tx,
            1 => Self::Rx,
            v => Self::Other(v),
        }
    }
}

/// `imurig_msgs/msg/SerialTraffic`: bytes exchanged with one device.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialTraffic {
    /// Host time the bytes were sent or received.
    pub stamp: Time,
    /// Device name in the rig configuration.
    pub device: String,
    /// Sent or received.
    pub direction: Direction,
    /// The bytes.
    pub data: Vec<u8>,
}

impl Message for SerialTraffic {
    const TYPE_NAME: &'static str = "imurig_msgs/msg/SerialTraffic";
    const SCHEMA_TEXT: &'static str = schema_text::SERIAL_TRAFFIC;

    fn encode(&self, w: &mut CdrWriter) {
        self.stamp.write(w);
        w.string(&self.device);
        w.u8(self.direction.to_u8());
        w.u8_seq(&self.data);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            stamp: Time::read(r)?,
            device: r.string()?.to_owned(),
            direction: Direction::from_u8(r.u8()?),
            data: r.u8_seq()?.to_vec(),
        })
    }
}

/// `imurig_msgs/msg/PlanStep`: one plan step, published when it starts.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlanStep {
    /// This step's index, 0-based.
    pub index: u32,
    /// Total steps in the plan.
    pub count: u32,
    /// `home`, `pose`, `static`, `spin` or `range`.
    pub kind: String,
    /// Pose name or short description.
    pub name: String,
    /// Joint names in chain order.
    pub joint_names: Vec<String>,
    /// Commanded angles, rad.
    pub target_angles_rad: Vec<f64>,
    /// Commanded Z rate, rad/s, signed; 0 when not a spin.
    pub spin_rate_radps: f64,
    /// Planned dwell, s.
    pub dwell_s: f64,
    /// Accelerometer range, g (0 = unchanged).
    pub accel_range_g: u16,
    /// Gyroscope range, deg/s (0 = unchanged).
    pub gyro_range_dps: u16,
}

impl Message for PlanStep {
    const TYPE_NAME: &'static str = "imurig_msgs/msg/PlanStep";
    const SCHEMA_TEXT: &'static str = schema_text::PLAN_STEP;

    fn encode(&self, w: &mut CdrWriter) {
        w.u32(self.index);
        w.u32(self.count);
        w.string(&self.kind);
        w.string(&self.name);
        w.string_seq(&self.joint_names);
        w.f64_seq(&self.target_angles_rad);
        w.f64(self.spin_rate_radps);
        w.f64(self.dwell_s);
        w.u16(self.accel_range_g);
        w.u16(self.gyro_range_dps);
    }

    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            index: r.u32()?,
            count: r.u32()?,
            kind: r.string()?.to_owned(),
            name: r.string()?.to_owned(),
            joint_names: r.string_seq()?,
            target_angles_rad: r.f64_seq()?,
            spin_rate_radps: r.f64()?,
            dwell_s: r.f64()?,
            accel_range_g: r.u16()?,
            gyro_range_dps: r.u16()?,
        })
    }
}
