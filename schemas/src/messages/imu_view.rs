//! Allocation-free decoding of `sensor_msgs/msg/Imu` for the analyzer's hot path.
//!
//! [`decode_imu_sample`] first tries a fixed-layout path: after the encapsulation header an
//! Imu payload is `stamp` (8 bytes), the `frame_id` string (4-byte length counting the NUL,
//! the bytes, the NUL), padding to a multiple of 8, then 37 `float64` (orientation 4,
//! orientation covariance 9, angular velocity 3 and its covariance 9, linear acceleration 3
//! and its covariance 9). One length check fixes every offset. Anything else (an empty
//! length-0 string, a payload of another size, a missing NUL, a bad header) goes to
//! [`decode_imu_sample_full`], the field-by-field decoder, which gives the same result or the
//! detailed error. `schemas/tests/imu_fast_path.rs` checks both agree.

use super::{Imu, Message, Time};
use crate::cdr::{CdrReader, ENCAPSULATION_CDR_LE};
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
/// without allocating. The whole message is validated as [`Imu::from_cdr`] would: the
/// fixed-layout path (see the module documentation) accepts exactly the payloads the full
/// decoder accepts with a non-empty length field, and everything else is decoded by
/// [`decode_imu_sample_full`].
pub fn decode_imu_sample(bytes: &[u8]) -> Result<ImuSample<'_>> {
    match fixed_layout(bytes) {
        Some(s) => Ok(s),
        None => decode_imu_sample_full(bytes),
    }
}

/// Bytes of the `float64` block after the frame id: 37 values.
const F64_BLOCK: usize = 37 * 8;
/// Offsets in the `float64` block.
const GYRO_AT: usize = 13 * 8;
const ACCEL_AT: usize = 25 * 8;

fn f64_at(block: &[u8; F64_BLOCK], at: usize) -> f64 {
    let mut b = [0u8; 8];
    b.copy_from_slice(&block[at..at + 8]);
    f64::from_le_bytes(b)
}

fn vec3_at(block: &[u8; F64_BLOCK], at: usize) -> [f64; 3] {
    [
        f64_at(block, at),
        f64_at(block, at + 8),
        f64_at(block, at + 16),
    ]
}

/// The fixed-layout decode; `None` when the payload is not the plain layout (the caller then
/// runs the full decoder).
fn fixed_layout(bytes: &[u8]) -> Option<ImuSample<'_>> {
    let head: &[u8; 16] = bytes.get(..16)?.try_into().ok()?;
    if head[..2] != ENCAPSULATION_CDR_LE[..2] {
        return None;
    }
    let word = |at: usize| [head[at], head[at + 1], head[at + 2], head[at + 3]];
    let sec = i32::from_le_bytes(word(4));
    let nanosec = u32::from_le_bytes(word(8));
    let len = u32::from_le_bytes(word(12)) as usize;
    if len == 0 {
        return None;
    }
    // The string ends at 16 + len; the block starts at the next multiple of 8 counted from
    // the end of the encapsulation header.
    let string_end = 16usize.checked_add(len)?;
    let block_at = 4 + (string_end - 4).next_multiple_of(8);
    let trailing = bytes.len().checked_sub(block_at + F64_BLOCK)?;
    if trailing > 3 {
        return None;
    }
    let (&nul, name) = bytes.get(16..string_end)?.split_last()?;
    if nul != 0 {
        return None;
    }
    let frame_id = std::str::from_utf8(name).ok()?;
    let block: &[u8; F64_BLOCK] = bytes.get(block_at..block_at + F64_BLOCK)?.try_into().ok()?;
    Some(ImuSample {
        stamp: Time { sec, nanosec },
        frame_id,
        accel_mps2: vec3_at(block, ACCEL_AT),
        gyro_radps: vec3_at(block, GYRO_AT),
    })
}

/// The field-by-field decode of [`decode_imu_sample`] (bounds-checked reads in field order);
/// public so tests and benchmarks can compare the two paths.
pub fn decode_imu_sample_full(bytes: &[u8]) -> Result<ImuSample<'_>> {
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
