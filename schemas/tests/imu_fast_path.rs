//! The fixed-layout path of `decode_imu_sample` against the field-by-field decoder
//! (`decode_imu_sample_full`): same result or both an error, on every frame-id length that
//! moves the padding, on edited payloads and on arbitrary bytes.
// Tests: a panic is a failure; bit-exact floats are the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use imurig_schemas::{Header, Imu, Message, decode_imu_sample, decode_imu_sample_full};
use proptest::prelude::*;

fn payload(frame_id: &str, seed: f64) -> Vec<u8> {
    let mut m = Imu::new(
        Header::new(1_700_000_000_123_456_789, frame_id),
        [seed, -2.5 * seed, 9.81],
        [0.1, -seed, 1e-9],
    );
    m.orientation_covariance[4] = seed;
    m.angular_velocity_covariance[8] = 7.0;
    m.linear_acceleration_covariance[0] = -3.0;
    m.to_cdr()
}

/// Both decoders agree: equal samples (floats compared bit for bit) or both fail.
fn agree(bytes: &[u8]) -> Result<bool, String> {
    match (decode_imu_sample(bytes), decode_imu_sample_full(bytes)) {
        (Ok(a), Ok(b)) => {
            let bits = |v: [f64; 3]| v.map(f64::to_bits);
            if a.stamp == b.stamp
                && a.frame_id == b.frame_id
                && bits(a.accel_mps2) == bits(b.accel_mps2)
                && bits(a.gyro_radps) == bits(b.gyro_radps)
            {
                Ok(true)
            } else {
                Err(format!("fast {a:?} vs full {b:?}"))
            }
        }
        (Err(a), Err(b)) => {
            if a.to_string() == b.to_string() {
                Ok(false)
            } else {
                Err(format!("different errors: {a} vs {b}"))
            }
        }
        (a, b) => Err(format!("fast {a:?} vs full {b:?}")),
    }
}

#[test]
fn every_frame_id_length_decodes_as_the_full_decoder() {
    for len in 0..=40 {
        let id: String = "abcdefghijklmnopqrstuvwxyz0123456789_-XY"
            .chars()
            .take(len)
            .collect();
        let bytes = payload(&id, len as f64 + 0.25);
        assert_eq!(agree(&bytes), Ok(true), "frame id of {len} bytes");
        let s = decode_imu_sample(&bytes).unwrap();
        assert_eq!(s.frame_id, id);
        assert_eq!(
            s.accel_mps2,
            [len as f64 + 0.25, -2.5 * (len as f64 + 0.25), 9.81]
        );
        assert_eq!(s.gyro_radps, [0.1, -(len as f64 + 0.25), 1e-9]);
        assert_eq!(s.stamp_ns(), 1_700_000_000_123_456_789);
        // Up to 3 trailing bytes are accepted, a fourth is not; a byte short is an error.
        for extra in 1..=4 {
            let mut longer = bytes.clone();
            longer.resize(bytes.len() + extra, 0);
            assert_eq!(agree(&longer), Ok(extra <= 3), "{len} + {extra} bytes");
        }
        assert_eq!(
            agree(&bytes[..bytes.len() - 1]),
            Ok(false),
            "{len}: cut by one"
        );
    }
}

#[test]
fn unusual_payloads_fall_back_to_the_full_decoder() {
    let bytes = payload("imu0", 1.0);
    // A length-0 string (the empty string without its NUL): only the full decoder reads it.
    // "imu0" ends at 21, its float block starts at 28; after a length-0 string it is at 20.
    let mut empty = bytes[..16].to_vec();
    empty[12..16].copy_from_slice(&0u32.to_le_bytes());
    empty.extend_from_slice(&[0; 4]);
    empty.extend_from_slice(&bytes[28..]);
    assert_eq!(agree(&empty), Ok(true));
    let s = decode_imu_sample(&empty).unwrap();
    assert_eq!((s.frame_id, s.accel_mps2), ("", [1.0, -2.5, 9.81]));
    // No NUL at the end of the string, a non-UTF-8 name, a big-endian header, a length that
    // runs past the end: errors, the same as the full decoder's.
    let mut no_nul = bytes.clone();
    no_nul[16 + 4] = b'x';
    assert_eq!(agree(&no_nul), Ok(false));
    let mut not_utf8 = bytes.clone();
    not_utf8[16] = 0xff;
    assert_eq!(agree(&not_utf8), Ok(false));
    let mut big_endian = bytes.clone();
    big_endian[1] = 0;
    assert_eq!(agree(&big_endian), Ok(false));
    let mut long = bytes.clone();
    long[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    assert_eq!(agree(&long), Ok(false));
    for cut in 0..bytes.len() {
        assert_eq!(agree(&bytes[..cut]), Ok(false), "cut at {cut}");
    }
}

proptest! {
    #[test]
    fn the_fast_path_matches_the_full_decoder(
        id in "[A-Za-z0-9_-]{0,64}",
        seed in any::<f64>(),
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..4),
        trail in 0usize..6,
    ) {
        let mut bytes = payload(&id, seed);
        bytes.resize(bytes.len() + trail, 0);
        for (at, v) in edits {
            let n = bytes.len();
            bytes[at % n] = v;
        }
        prop_assert!(agree(&bytes).is_ok(), "{:?}", agree(&bytes));
    }

    #[test]
    fn arbitrary_bytes_agree(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        prop_assert!(agree(&bytes).is_ok(), "{:?}", agree(&bytes));
    }
}
