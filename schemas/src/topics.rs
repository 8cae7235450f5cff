//! Topic names (see `docs/CONTRACTS.md`). Every topic string is built here and nowhere else.

/// Prefix of the per-IMU topics.
pub const IMU_PREFIX: &str = "/imu/";
/// Gimbal encoders, `sensor_msgs/msg/JointState`.
pub const RIG_JOINTS: &str = "/rig/joints";
/// Prefix of the inclinometer topics.
pub const INCLINOMETER_PREFIX: &str = "/rig/inclinometer/";
/// Session events, `imurig_msgs/msg/SessionEvent`.
pub const SESSION_EVENTS: &str = "/session/events";
/// Plan steps, `imurig_msgs/msg/PlanStep`.
pub const SESSION_PLAN: &str = "/session/plan";
/// Prefix of the serial-traffic topics.
pub const SERIAL_PREFIX: &str = "/serial/";

/// `/imu/<sensor_id>`: `sensor_msgs/msg/Imu`.
pub fn imu(sensor_id: &str) -> String {
    format!("{IMU_PREFIX}{sensor_id}")
}

/// `/imu/<sensor_id>/mag`: `sensor_msgs/msg/MagneticField`.
pub fn imu_mag(sensor_id: &str) -> String {
    format!("{IMU_PREFIX}{sensor_id}/mag")
}

/// `/imu/<sensor_id>/temperature`: `sensor_msgs/msg/Temperature`.
pub fn imu_temperature(sensor_id: &str) -> String {
    format!("{IMU_PREFIX}{sensor_id}/temperature")
}

/// `/rig/inclinometer/<name>`: `imurig_msgs/msg/InclinometerReading`.
pub fn inclinometer(name: &str) -> String {
    format!("{INCLINOMETER_PREFIX}{name}")
}

/// `/serial/<device>`: `imurig_msgs/msg/SerialTraffic`.
pub fn serial(device: &str) -> String {
    format!("{SERIAL_PREFIX}{device}")
}

/// What a topic is, parsed from its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopicKind<'a> {
    /// `/imu/<id>`.
    Imu(&'a str),
    /// `/imu/<id>/mag`.
    ImuMag(&'a str),
    /// `/imu/<id>/temperature`.
    ImuTemperature(&'a str),
    /// `/rig/joints`.
    RigJoints,
    /// `/rig/inclinometer/<name>`.
    Inclinometer(&'a str),
    /// `/session/events`.
    SessionEvents,
    /// `/session/plan`.
    SessionPlan,
    /// `/serial/<device>`.
    Serial(&'a str),
}

/// Parses a topic name; `None` for topics outside the contract.
pub fn parse(topic: &str) -> Option<TopicKind<'_>> {
    if let Some(rest) = topic.strip_prefix(IMU_PREFIX) {
        if let Some(id) = rest.strip_suffix("/mag") {
            return valid(id).map(TopicKind::ImuMag);
        }
        if let Some(id) = rest.strip_suffix("/temperature") {
            return valid(id).map(TopicKind::ImuTemperature);
        }
        return valid(rest).map(TopicKind::Imu);
    }
    if let Some(name) = topic.strip_prefix(INCLINOMETER_PREFIX) {
        return valid(name).map(TopicKind::Inclinometer);
    }
    if let Some(dev) = topic.strip_prefix(SERIAL_PREFIX) {
        return valid(dev).map(TopicKind::Serial);
    }
    match topic {
        RIG_JOINTS => Some(TopicKind::RigJoints),
        SESSION_EVENTS => Some(TopicKind::SessionEvents),
        SESSION_PLAN => Some(TopicKind::SessionPlan),
        _ => None,
    }
}

fn valid(name: &str) -> Option<&str> {
    check_name(name).is_ok().then_some(name)
}

/// Longest sensor id or device name, bytes.
pub const MAX_NAME_LEN: usize = 64;

/// A sensor id or device name that is not safe in a topic (`/imu/<id>`) or a file name
/// (`<id>_windows.csv`, export files).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected 1 to {MAX_NAME_LEN} of the characters A-Z a-z 0-9 _ -, got {name:?} ({why})")]
pub struct NameError {
    /// The name as given (printed escaped: control characters cannot reach a terminal).
    pub name: String,
    /// What is wrong with it.
    pub why: &'static str,
}

/// Checks a sensor id or device name (an IMU id, a drive line, an inclinometer): 1 to
/// [`MAX_NAME_LEN`] ASCII letters, digits, `_` or `-`. Everything that puts a name into a topic
/// or a file name checks it here: no slash, newline, tab, control or non-ASCII character gets
/// through, and [`parse`] refuses topics whose name would fail.
pub fn check_name(name: &str) -> Result<(), NameError> {
    let why = if name.is_empty() {
        "empty"
    } else if name.len() > MAX_NAME_LEN {
        "too long"
    } else if let Some(c) = name
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-'))
    {
        match c {
            '/' => "a slash",
            c if c.is_whitespace() => "white space",
            c if c.is_control() => "a control character",
            _ => "a character outside the set",
        }
    } else {
        return Ok(());
    };
    Err(NameError {
        name: name.to_owned(),
        why,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builders_and_parser_agree() {
        assert_eq!(imu("imu0"), "/imu/imu0");
        assert_eq!(parse(&imu("imu0")), Some(TopicKind::Imu("imu0")));
        assert_eq!(parse(&imu_mag("a")), Some(TopicKind::ImuMag("a")));
        assert_eq!(
            parse(&imu_temperature("a")),
            Some(TopicKind::ImuTemperature("a"))
        );
        assert_eq!(
            parse(&inclinometer("fork")),
            Some(TopicKind::Inclinometer("fork"))
        );
        assert_eq!(
            parse(&serial("drive_z")),
            Some(TopicKind::Serial("drive_z"))
        );
        assert_eq!(parse(RIG_JOINTS), Some(TopicKind::RigJoints));
        assert_eq!(parse(SESSION_EVENTS), Some(TopicKind::SessionEvents));
        assert_eq!(parse(SESSION_PLAN), Some(TopicKind::SessionPlan));
        assert_eq!(parse("/imu/"), None);
        assert_eq!(parse("/imu/a/b"), None);
        assert_eq!(parse("/other"), None);
        assert_eq!(parse("/imu/a\nb"), None);
        assert_eq!(parse("/rig/inclinometer/a b"), None);
    }

    #[test]
    fn names_are_checked_against_the_safe_set() {
        for ok in ["imu0", "exls3-b", "Drive_Z", &"a".repeat(MAX_NAME_LEN)] {
            assert_eq!(check_name(ok), Ok(()), "{ok}");
        }
        for (bad, why) in [
            ("", "empty"),
            ("a/b", "a slash"),
            ("a\nb", "white space"),
            ("a\tb", "white space"),
            ("a\u{7}b", "a control character"),
            ("imu.0", "a character outside the set"),
            ("imü", "a character outside the set"),
        ] {
            let e = check_name(bad).unwrap_err();
            assert_eq!(e.why, why, "{bad:?}");
            assert!(!e.to_string().contains('\n'), "{e}");
        }
        let long = "a".repeat(MAX_NAME_LEN + 1);
        assert_eq!(check_name(&long).unwrap_err().why, "too long");
    }
}
