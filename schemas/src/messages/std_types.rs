//! `builtin_interfaces/Time`, `std_msgs/Header`, `geometry_msgs/Vector3` and `Quaternion`.

use super::Message;
use crate::cdr::{CdrReader, CdrWriter};
use crate::error::Result;
use crate::schema_text;

const NS_PER_S: i64 = 1_000_000_000;

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds (`0 <= nanosec < 1e9`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds added to `sec`, in `[0, 1e9)`.
    pub nanosec: u32,
}

impl Time {
    /// From nanoseconds; saturates outside the `i32` seconds range.
    pub fn from_ns(ns: i64) -> Self {
        let sec = ns.div_euclid(NS_PER_S);
        let nanosec = ns.rem_euclid(NS_PER_S) as u32;
        match i32::try_from(sec) {
            Ok(sec) => Self { sec, nanosec },
            Err(_) if sec < 0 => Self {
                sec: i32::MIN,
                nanosec: 0,
            },
            Err(_) => Self {
                sec: i32::MAX,
                nanosec: 999_999_999,
            },
        }
    }

    /// To nanoseconds.
    pub fn as_ns(self) -> i64 {
        i64::from(self.sec) * NS_PER_S + i64::from(self.nanosec)
    }

    pub(crate) fn write(self, w: &mut CdrWriter) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }

    pub(crate) fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            sec: r.i32()?,
            nanosec: r.u32()?,
        })
    }
}

impl Message for Time {
    const TYPE_NAME: &'static str = "builtin_interfaces/msg/Time";
    const SCHEMA_TEXT: &'static str = schema_text::TIME;
    fn encode(&self, w: &mut CdrWriter) {
        self.write(w);
    }
    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Self::read(r)
    }
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Header {
    /// Device clock where the device has one (see the topic's documentation).
    pub stamp: Time,
    /// Frame / device name (e.g. the sensor id).
    pub frame_id: String,
}

impl Header {
    /// A header from a stamp in nanoseconds and a frame id.
    pub fn new(stamp_ns: i64, frame_id: impl Into<String>) -> Self {
        Self {
            stamp: Time::from_ns(stamp_ns),
            frame_id: frame_id.into(),
        }
    }

    pub(crate) fn write(&self, w: &mut CdrWriter) {
        self.stamp.write(w);
        w.string(&self.frame_id);
    }

    pub(crate) fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self {
            stamp: Time::read(r)?,
            frame_id: r.string()?.to_owned(),
        })
    }
}

impl Message for Header {
    const TYPE_NAME: &'static str = "std_msgs/msg/Header";
    const SCHEMA_TEXT: &'static str = schema_text::HEADER;
    fn encode(&self, w: &mut CdrWriter) {
        self.write(w);
    }
    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Self::read(r)
    }
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vector3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

impl Vector3 {
    /// From an array `[x, y, z]`.
    pub fn from_array(v: [f64; 3]) -> Self {
        Self {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }

    /// As an array `[x, y, z]`.
    pub fn to_array(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    pub(crate) fn write(self, w: &mut CdrWriter) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
    }

    pub(crate) fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        Ok(Self::from_array(r.f64_array::<3>()?))
    }
}

impl Message for Vector3 {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/Vector3";
    const SCHEMA_TEXT: &'static str = schema_text::VECTOR3;
    fn encode(&self, w: &mut CdrWriter) {
        self.write(w);
    }
    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Self::read(r)
    }
}

/// `geometry_msgs/msg/Quaternion` (ROS default: identity, `w = 1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quaternion {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
    /// w (scalar) component.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

impl Quaternion {
    pub(crate) fn write(self, w: &mut CdrWriter) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
        w.f64(self.w);
    }

    pub(crate) fn read(r: &mut CdrReader<'_>) -> Result<Self> {
        let [x, y, z, w] = r.f64_array::<4>()?;
        Ok(Self { x, y, z, w })
    }
}

impl Message for Quaternion {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/Quaternion";
    const SCHEMA_TEXT: &'static str = schema_text::QUATERNION;
    fn encode(&self, w: &mut CdrWriter) {
        self.write(w);
    }
    fn decode(r: &mut CdrReader<'_>) -> Result<Self> {
        Self::read(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_from_ns_handles_negative_and_saturates() {
        assert_eq!(
            Time::from_ns(-1),
            Time {
                sec: -1,
                nanosec: 999_999_999
            }
        );
        assert_eq!(Time::from_ns(1_500_000_000).as_ns(), 1_500_000_000);
        assert_eq!(Time::from_ns(i64::MAX).sec, i32::MAX);
        assert_eq!(Time::from_ns(i64::MIN).sec, i32::MIN);
    }
}
