//! `ros2msg` schema text for every message type, dependencies appended.
//!
//! The layout is the one rosbag2 writes and `mcap-ros2-support` / Foxglove parse: the main
//! definition, then for each dependency a line of 80 `=`, a line `MSG: pkg/Type` and that
//! type's definition. The standard ROS 2 definitions are reproduced verbatim with their
//! comments trimmed; our own types come from the committed `schemas/msg/*.msg` files.

/// The dependency separator line (80 `=`), with its newline.
macro_rules! sep {
    () => {
        "================================================================================\n"
    };
}

macro_rules! time_msg {
    () => {
        "int32 sec\nuint32 nanosec\n"
    };
}

macro_rules! header_msg {
    () => {
        "builtin_interfaces/Time stamp\nstring frame_id\n"
    };
}

macro_rules! vector3_msg {
    () => {
        "float64 x\nfloat64 y\nfloat64 z\n"
    };
}

macro_rules! quaternion_msg {
    () => {
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    };
}

macro_rules! dep {
    ($name:literal, $text:expr) => {
        concat!(sep!(), "MSG: ", $name, "\n", $text)
    };
}

macro_rules! header_deps {
    () => {
        concat!(
            dep!("std_msgs/Header", header_msg!()),
            dep!("builtin_interfaces/Time", time_msg!())
        )
    };
}

/// `builtin_interfaces/msg/Time`.
pub const TIME: &str = time_msg!();

/// `std_msgs/msg/Header`.
pub const HEADER: &str = concat!(header_msg!(), dep!("builtin_interfaces/Time", time_msg!()));

/// `geometry_msgs/msg/Vector3`.
pub const VECTOR3: &str = vector3_msg!();

/// `geometry_msgs/msg/Quaternion`.
pub const QUATERNION: &str = quaternion_msg!();

/// `sensor_msgs/msg/Imu`.
pub const IMU: &str = concat!(
    "std_msgs/Header header\n",
    "geometry_msgs/Quaternion orientation\n",
    "float64[9] orientation_covariance\n",
    "geometry_msgs/Vector3 angular_velocity\n",
    "float64[9] angular_velocity_covariance\n",
    "geometry_msgs/Vector3 linear_acceleration\n",
    "float64[9] linear_acceleration_covariance\n",
    header_deps!(),
    dep!("geometry_msgs/Quaternion", quaternion_msg!()),
    dep!("geometry_msgs/Vector3", vector3_msg!()),
);

/// `sensor_msgs/msg/MagneticField`.
pub const MAGNETIC_FIELD: &str = concat!(
    "std_msgs/Header header\n",
    "geometry_msgs/Vector3 magnetic_field\n",
    "float64[9] magnetic_field_covariance\n",
    header_deps!(),
    dep!("geometry_msgs/Vector3", vector3_msg!()),
);

/// `sensor_msgs/msg/Temperature`.
pub const TEMPERATURE: &str = concat!(
    "std_msgs/Header header\n",
    "float64 temperature\n",
    "float64 variance\n",
    header_deps!(),
);

/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str = concat!(
    "std_msgs/Header header\n",
    "string[] name\n",
    "float64[] position\n",
    "float64[] velocity\n",
    "float64[] effort\n",
    header_deps!(),
);

/// `imurig_msgs/msg/InclinometerReading`.
pub const INCLINOMETER_READING: &str = concat!(
    include_str!("../msg/InclinometerReading.msg"),
    header_deps!()
);

/// `imurig_msgs/msg/SessionEvent`.
pub const SESSION_EVENT: &str = concat!(
    include_str!("../msg/SessionEvent.msg"),
    dep!("builtin_interfaces/Time", time_msg!())
);

/// `imurig_msgs/msg/SerialTraffic`.
pub const SERIAL_TRAFFIC: &str = concat!(
    include_str!("../msg/SerialTraffic.msg"),
    dep!("builtin_interfaces/Time", time_msg!())
);

/// `imurig_msgs/msg/PlanStep` (no dependencies).
pub const PLAN_STEP: &str = include_str!("../msg/PlanStep.msg");

#[cfg(test)]
mod tests {
    use super::*;

    /// Every `pkg/Type` named in a definition is appended exactly once.
    fn check_deps(text: &str) {
        let sections: Vec<&str> = text.split(sep!()).collect();
        let mut appended = std::collections::BTreeSet::new();
        for s in &sections[1..] {
            let first = s.lines().next().unwrap();
            let name = first.strip_prefix("MSG: ").unwrap();
            assert!(appended.insert(name.to_owned()), "{name} appended twice");
        }
        for s in &sections {
            for line in s.lines() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') || line.starts_with("MSG: ") {
                    continue;
                }
                let ty = line.split_whitespace().next().unwrap();
                let ty = ty.split('[').next().unwrap();
                if ty.contains('/') {
                    assert!(
                        appended.contains(ty),
                        "{ty} used but not appended in:\n{text}"
                    );
                }
            }
        }
    }

    #[test]
    fn every_dependency_is_appended() {
        for t in [
            HEADER,
            IMU,
            MAGNETIC_FIELD,
            TEMPERATURE,
            JOINT_STATE,
            INCLINOMETER_READING,
            SESSION_EVENT,
            SERIAL_TRAFFIC,
            PLAN_STEP,
        ] {
            check_deps(t);
        }
    }

    #[test]
    fn separator_is_80_equals() {
        assert_eq!(sep!().trim_end().len(), 80);
        assert!(sep!().trim_end().bytes().all(|b| b == b'='));
    }
}
