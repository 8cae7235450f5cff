//! Golden bytes: the CDR encoding of one fixed sample of every type, committed as hex.
//!
//! If the wire format changes, these tests fail. The Imu and `SessionEvent` bytes were checked by
//! hand against the CDR rules (alignment relative to the payload after the 4-byte header,
//! strings with a counted NUL, u32 sequence counts); see the comments below.
// Tests: a panic is a failure, and round trips must be bit-exact, so exact float
// comparison is the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod support;

use imurig_schemas::{
    Header, Imu, InclinometerReading, JointState, MagneticField, Message, PlanStep, Quaternion,
    SerialTraffic, SessionEvent, Temperature, Time, Vector3,
};
use support::unhex;

fn check<M: Message + PartialEq + std::fmt::Debug>(sample: &M, golden: &[&str]) {
    let golden = unhex(&golden.concat());
    let bytes = sample.to_cdr();
    assert_eq!(
        support::hex(&bytes),
        support::hex(&golden),
        "{} encoding drifted from the golden bytes",
        M::TYPE_NAME
    );
    assert_eq!(
        &M::from_cdr(&golden).unwrap(),
        sample,
        "{} golden bytes decode differently",
        M::TYPE_NAME
    );
}

/// `golden!(test: T = sample, NAME = [hex lines])`: the constant `NAME` holds the golden
/// bytes of `sample`, and `test` checks them with [`check`].
macro_rules! golden {
    ($test:ident: $ty:ty = $sample:expr, $hex:ident = [$($line:literal),* $(,)?]) => {
        const $hex: &[&str] = &[$($line),*];

        #[test]
        fn $test() {
            check::<$ty>(&$sample, $hex);
        }
    };
}

golden!(golden_time: Time = support::time(), TIME = ["000100000c00000035a49a14"]);

golden!(golden_header: Header = support::header(), HEADER = [
    "000100000c00000035a49a1405000000",
    "696d753000",
]);

golden!(golden_vector3: Vector3 = support::vector3(), VECTOR3 = [
    "00010000000000000000f83f00000000",
    "000002c005a3923a019d2340",
]);

golden!(golden_quaternion: Quaternion = support::quaternion(), QUATERNION = [
    "00010000000000000000000000000000",
    "00000000000000000000000000000000",
    "0000f03f",
]);

// header.stamp sec=1 nanosec=2 | frame_id len 5 "imu0\0" (payload offset 8..17) |
// 7 bytes padding to offset 24 | orientation x y z = 0, w = 1.0 | orientation_covariance
// [-1, 0 x 8] | angular_velocity (0.001, 0.002, -0.003) | 9 zeros | linear_acceleration
// (0.125, -0.5, 9.75) | 9 zeros. 4 + 24 + 4*8 + 9*8 + 2*(3*8 + 9*8) = 324 bytes.
golden!(golden_imu: Imu = support::imu(), IMU = [
    "00010000010000000200000005000000",
    "696d7530000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000f03f00000000",
    "0000f0bf000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000fca9f1d24d62503ffca9f1d2",
    "4d62603ffa7e6abc749368bf00000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000c03f00000000",
    "0000e0bf000000000080234000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000",
]);

golden!(golden_magnetic_field: MagneticField = support::magnetic_field(), MAGNETIC_FIELD = [
    "000100000c00000035a49a1402000000",
    "61000000f168e388b5f8f43e8dedb5a0",
    "f7c6d0be0fd6ff39cc97073f00000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000000000000000000000000000",
    "00000000",
]);

golden!(golden_temperature: Temperature = support::temperature(), TEMPERATURE = [
    "000100000c00000035a49a1405000000",
    "696d7531000000000000000000000000",
    "00803840000000000000d03f",
]);

golden!(golden_joint_state: JointState = support::joint_state(), JOINT_STATE = [
    "000100000c00000035a49a1401000000",
    "00000000030000000200000078000000",
    "0200000079000000020000007a000000",
    "03000000000000000000e03f00000000",
    "0000f0bf000000000000084003000000",
    "00000000000000000000000000000000",
    "000000008aad84fa0a74114000000000",
]);

golden!(
    golden_inclinometer_reading: InclinometerReading = support::inclinometer_reading(),
    INCLINOMETER_READING = [
        "000100000c00000035a49a1405000000",
        "666f726b00000000000000007b14ae47",
        "e17a843f7b14ae47e17a94bf01000000",
        "00000000000000000000354014000000",
        "583d2b3030302e353720593d2d303031",
        "2e313500",
    ]
);

// stamp 3 s 4 ns | kind 1 at offset 8, pad 3 | step_index 5 at 12 | pose_name len 3 "X+\0",
// pad 1 | joint_names count 2 at 24: "x\0" pad 2, "y\0" pad 2 | target count 2 at 44, pad 4,
// 1.5 and 0.0 at 48 | encoder count 1 at 64, pad 4, 1.25 at 72 | inclinometer count 0 at 80 |
// pad 4, spin -2.0 at 88 | sensor_id len 5 "imu0\0" at 96, pad 1 | accel 4 at 106 |
// gyro 500 at 108 | message len 3 "ok\0" at 112.
golden!(golden_session_event: SessionEvent = support::session_event(), SESSION_EVENT = [
    "00010000030000000400000001000000",
    "0500000003000000582b000002000000",
    "02000000780000000200000079000000",
    "02000000000000000000f83f00000000",
    "00000000010000000000000000000000",
    "0000f43f000000000000000000000000",
    "000000c005000000696d753000000400",
    "f4010000030000006f6b00",
]);

golden!(golden_serial_traffic: SerialTraffic = support::serial_traffic(), SERIAL_TRAFFIC = [
    "00010000070000000800000008000000",
    "64726976655f7a00000000000b000000",
    "324c522d3132323134340d",
]);

golden!(golden_plan_step: PlanStep = support::plan_step(), PLAN_STEP = [
    "00010000020000000b00000005000000",
    "7370696e00000000080000005a2b2073",
    "70696e00020000000200000078000000",
    "02000000790000000200000000000000",
    "00000000000000000000f83f00000000",
    "0000114000000000000024400000fa00",
]);

#[test]
fn imu_golden_has_the_hand_checked_layout() {
    let b = unhex(&IMU.concat());
    assert_eq!(b.len(), 324);
    assert_eq!(&b[..4], &[0, 1, 0, 0]);
    assert_eq!(&b[12..21], &[5, 0, 0, 0, b'i', b'm', b'u', b'0', 0]);
    assert!(
        b[21..28].iter().all(|&x| x == 0),
        "padding to 8-byte alignment"
    );
    // orientation.w = 1.0 at payload offset 48 (file offset 52)
    assert_eq!(
        f64::from_le_bytes(b[52..60].try_into().unwrap()).to_bits(),
        1.0f64.to_bits()
    );
}

#[test]
fn session_event_golden_has_the_hand_checked_layout() {
    let b = unhex(&SESSION_EVENT.concat());
    let p = &b[4..];
    assert_eq!(p[8], 1, "kind");
    assert_eq!(
        u32::from_le_bytes(p[12..16].try_into().unwrap()),
        5,
        "step_index"
    );
    assert_eq!(
        f64::from_le_bytes(p[88..96].try_into().unwrap()).to_bits(),
        (-2.0f64).to_bits()
    );
    assert_eq!(u16::from_le_bytes(p[108..110].try_into().unwrap()), 500);
    assert_eq!(&p[112..119], &[3, 0, 0, 0, b'o', b'k', 0]);
    assert_eq!(p.len(), 119);
}
