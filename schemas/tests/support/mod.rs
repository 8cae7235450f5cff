//! Sample messages with fixed values, shared by the integration tests.
// Tests: a panic is a failure, and round trips must be bit-exact, so exact float
// comparison is the point.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]
#![allow(dead_code)]

use imurig_schemas::{
    Direction, EventKind, Header, Imu, InclinometerReading, JointState, MagneticField, PlanStep,
    Quaternion, SerialTraffic, SessionEvent, SessionRecord, Source, Temperature, Time, Vector3,
};

pub fn time() -> Time {
    Time {
        sec: 12,
        nanosec: 345_678_901,
    }
}

pub fn header() -> Header {
    Header {
        stamp: time(),
        frame_id: "imu0".into(),
    }
}

pub fn vector3() -> Vector3 {
    Vector3 {
        x: 1.5,
        y: -2.25,
        z: 9.80665,
    }
}

pub fn quaternion() -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }
}

pub fn imu() -> Imu {
    Imu::new(
        Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "imu0".into(),
        },
        [0.125, -0.5, 9.75],
        [0.001, 0.002, -0.003],
    )
}

pub fn magnetic_field() -> MagneticField {
    MagneticField {
        header: Header {
            stamp: time(),
            frame_id: "a".into(),
        },
        magnetic_field: Vector3 {
            x: 2.0e-5,
            y: -4.0e-6,
            z: 4.5e-5,
        },
        magnetic_field_covariance: [0.0; 9],
    }
}

pub fn temperature() -> Temperature {
    Temperature {
        header: Header {
            stamp: time(),
            frame_id: "imu1".into(),
        },
        temperature: 24.5,
        variance: 0.25,
    }
}

pub fn joint_state() -> JointState {
    JointState {
        header: Header {
            stamp: time(),
            frame_id: String::new(),
        },
        name: vec!["x".into(), "y".into(), "z".into()],
        position: vec![0.5, -1.0, 3.0],
        velocity: vec![0.0, 0.0, 4.363_323_129_985_824],
        effort: vec![],
    }
}

pub fn inclinometer_reading() -> InclinometerReading {
    InclinometerReading {
        header: Header {
            stamp: time(),
            frame_id: "fork".into(),
        },
        angle_x_rad: 0.01,
        angle_y_rad: -0.02,
        x_valid: true,
        y_valid: false,
        temperature_c: 21.0,
        raw_line: "X=+000.57 Y=-001.15".into(),
    }
}

pub fn session_event() -> SessionEvent {
    SessionEvent {
        stamp: Time { sec: 3, nanosec: 4 },
        kind: EventKind::PoseReached,
        step_index: 5,
        pose_name: "X+".into(),
        joint_names: vec!["x".into(), "y".into()],
        target_angles_rad: vec![1.5, 0.0],
        encoder_angles_rad: vec![1.25],
        inclinometer_angles_rad: vec![],
        spin_rate_radps: -2.0,
        sensor_id: "imu0".into(),
        accel_range_g: 4,
        gyro_range_dps: 500,
        message: "ok".into(),
    }
}

pub fn serial_traffic() -> SerialTraffic {
    SerialTraffic {
        stamp: Time { sec: 7, nanosec: 8 },
        device: "drive_z".into(),
        direction: Direction::Tx,
        data: b"2LR-122144\r".to_vec(),
    }
}

pub fn plan_step() -> PlanStep {
    PlanStep {
        index: 2,
        count: 11,
        kind: "spin".into(),
        name: "Z+ spin".into(),
        joint_names: vec!["x".into(), "y".into()],
        target_angles_rad: vec![0.0, 1.5],
        spin_rate_radps: 4.25,
        dwell_s: 10.0,
        accel_range_g: 0,
        gyro_range_dps: 250,
    }
}

pub fn session_record() -> SessionRecord {
    SessionRecord {
        session_id: "test-session".into(),
        start_time: "2026-12-13T14:00:00Z".into(),
        start_time_ns: 1_797_170_400_000_000_000,
        software: "imurig-schemas-tests".into(),
        software_version: "0.1.0".into(),
        plan: "six".into(),
        run_index: 0,
        source: Source::Sim,
    }
}

pub fn hex(bytes: &[u8]) -> String {
    use std::fmt::Write;
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

pub fn unhex(s: &str) -> Vec<u8> {
    let s: String = s.chars().filter(|c| !c.is_whitespace()).collect();
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}
