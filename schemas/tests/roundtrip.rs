//! Encode then decode every message type; property tests for the variable-length ones.
// Tests: a panic is a failure, and round trips must be bit-exact, so exact float
// comparison is the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod support;

use imurig_schemas::{
    Direction, EventKind, Header, Imu, JointState, Message, PlanStep, SerialTraffic, SessionEvent,
    Time, decode_imu_sample,
};
use proptest::prelude::*;

fn round_trip<M: Message + PartialEq + std::fmt::Debug>(m: &M) {
    let bytes = m.to_cdr();
    assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
    assert_eq!(&M::from_cdr(&bytes).unwrap(), m, "{}", M::TYPE_NAME);
    // Every strict prefix is rejected rather than decoded into something else.
    for cut in 0..bytes.len().saturating_sub(3) {
        assert!(
            M::from_cdr(&bytes[..cut]).is_err(),
            "{} decoded from {cut} of {} bytes",
            M::TYPE_NAME,
            bytes.len()
        );
    }
}

#[test]
fn every_type_round_trips() {
    round_trip(&support::time());
    round_trip(&support::header());
    round_trip(&support::vector3());
    round_trip(&support::quaternion());
    round_trip(&support::imu());
    round_trip(&support::magnetic_field());
    round_trip(&support::temperature());
    round_trip(&support::joint_state());
    round_trip(&support::inclinometer_reading());
    round_trip(&support::session_event());
    round_trip(&support::serial_traffic());
    round_trip(&support::plan_step());
}

#[test]
fn unknown_enum_values_survive() {
    let mut e = support::session_event();
    e.kind = EventKind::Other(200);
    round_trip(&e);
    let mut s = support::serial_traffic();
    s.direction = Direction::Other(9);
    round_trip(&s);
}

#[test]
fn trailing_garbage_is_rejected() {
    let mut bytes = support::plan_step().to_cdr();
    bytes.extend_from_slice(&[0; 8]);
    let e = PlanStep::from_cdr(&bytes).unwrap_err().to_string();
    assert!(
        e.contains("imurig_msgs/msg/PlanStep") && e.contains("8 more bytes"),
        "{e}"
    );
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6f64..1e6,
        Just(0.0),
        Just(f64::MAX),
        Just(f64::MIN_POSITIVE)
    ]
}

proptest! {
    #[test]
    fn imu_round_trips(sec in any::<i32>(), ns in 0u32..1_000_000_000, id in "[a-z0-9_]{0,12}",
                       a in prop::array::uniform3(finite()), g in prop::array::uniform3(finite())) {
        let m = Imu::new(Header { stamp: Time { sec, nanosec: ns }, frame_id: id.clone() }, a, g);
        let bytes = m.to_cdr();
        prop_assert_eq!(Imu::from_cdr(&bytes).unwrap(), m);
        let s = decode_imu_sample(&bytes).unwrap();
        prop_assert_eq!(s.accel_mps2, a);
        prop_assert_eq!(s.gyro_radps, g);
        prop_assert_eq!(s.frame_id, id.as_str());
        prop_assert_eq!(s.stamp, Time { sec, nanosec: ns });
    }

    #[test]
    fn joint_state_round_trips(names in prop::collection::vec("[a-z]{0,5}", 0..5),
                               pos in prop::collection::vec(finite(), 0..5),
                               vel in prop::collection::vec(finite(), 0..3)) {
        let m = JointState { header: Header::new(5, "rig"), name: names, position: pos, velocity: vel, effort: vec![] };
        prop_assert_eq!(JointState::from_cdr(&m.to_cdr()).unwrap(), m);
    }

    #[test]
    fn session_event_round_trips(kind in any::<u8>(), pose in "\\PC{0,8}", msg in "\\PC{0,20}",
                                 t in prop::collection::vec(finite(), 0..4), rate in finite(),
                                 a in any::<u16>(), g in any::<u16>()) {
        let mut e = SessionEvent::new(1, EventKind::from_u8(kind), 3);
        e.pose_name = pose;
        e.message = msg;
        e.target_angles_rad = t.clone();
        e.encoder_angles_rad = t;
        e.spin_rate_radps = rate;
        e.accel_range_g = a;
        e.gyro_range_dps = g;
        prop_assert_eq!(SessionEvent::from_cdr(&e.to_cdr()).unwrap(), e);
    }

    #[test]
    fn serial_traffic_round_trips(data in prop::collection::vec(any::<u8>(), 0..64)) {
        let m = SerialTraffic { stamp: Time::from_ns(9), device: "d".into(), direction: Direction::Rx, data };
        prop_assert_eq!(SerialTraffic::from_cdr(&m.to_cdr()).unwrap(), m);
    }

    #[test]
    fn decoding_random_bytes_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..200)) {
        let mut b = vec![0, 1, 0, 0];
        b.extend(bytes);
        let _ = Imu::from_cdr(&b);
        let _ = decode_imu_sample(&b);
        let _ = SessionEvent::from_cdr(&b);
        let _ = PlanStep::from_cdr(&b);
        let _ = JointState::from_cdr(&b);
    }
}
