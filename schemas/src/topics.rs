//! Topic names (see `docs/CONTRACTS.md`). Every topic string is built here and nowhere else.
//!
//! Since format 2.0 every topic is a valid ROS 2 name: a sensor id or device name becomes a
//! topic token by [`ros_token`] (`exls3-a` -> `exls3_a`), and the writer keeps the original
//! name in the channel's metadata ([`CHANNEL_NAME_KEY`]), from which [`parse_channel`] maps it
//! back. 1.x files, whose topics hold the names as they are, parse the same way.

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

/// Channel metadata key holding the sensor id or device name a topic token was made from
/// (format 2.0; e.g. `exls3-a` for `/imu/exls3_a`).
pub const CHANNEL_NAME_KEY: &str = "imurig.name";

/// The ROS 2 topic token of a sensor id or device name: `-` becomes `_`, runs of `_` become
/// one, leading and trailing `_` go, and a token that would start with a digit (or be empty)
/// gets the prefix `id_` (an empty one is `id`). The result holds only `A-Z a-z 0-9 _`, never `__`, never starts
/// with a digit or `_` and never ends with `_` (the ROS 2 topic name rules). Different names
/// can share a token (`a-b`, `a_b`); the writer refuses a second name on the same topic.
pub fn ros_token(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 3);
    for c in name.chars() {
        let c = if c.is_ascii_alphanumeric() { c } else { '_' };
        if c == '_' && (out.is_empty() || out.ends_with('_')) {
            continue;
        }
        out.push(c);
    }
    while out.ends_with('_') {
        out.pop();
    }
    if out.is_empty() {
        out.push_str("id");
    } else if out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "id_");
    }
    out
}

/// Whether `topic` follows the ROS 2 topic name rules for a fully qualified name: starts with
/// `/`, tokens of `A-Z a-z 0-9 _` separated by single `/`, no token starting with a digit, no
/// `__`, no trailing `/` or `_`.
pub fn is_ros2_topic(topic: &str) -> bool {
    let Some(rest) = topic.strip_prefix('/') else {
        return false;
    };
    !rest.is_empty()
        && !rest.contains("__")
        && rest.split('/').all(|t| {
            !t.is_empty()
                && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !t.starts_with(|c: char| c.is_ascii_digit())
                && !t.ends_with('_')
        })
}

/// `/imu/<token>`: `sensor_msgs/msg/Imu`.
pub fn imu(sensor_id: &str) -> String {
    format!("{IMU_PREFIX}{}", ros_token(sensor_id))
}

/// `/imu/<token>/mag`: `sensor_msgs/msg/MagneticField`.
pub fn imu_mag(sensor_id: &str) -> String {
    format!("{IMU_PREFIX}{}/mag", ros_token(sensor_id))
}

/// `/imu/<token>/temperature`: `sensor_msgs/msg/Temperature`.
pub fn imu_temperature(sensor_id: &str) -> String {
    format!("{IMU_PREFIX}{}/temperature", ros_token(sensor_id))
}

/// `/rig/inclinometer/<token>`: `imurig_msgs/msg/InclinometerReading`.
pub fn inclinometer(name: &str) -> String {
    format!("{INCLINOMETER_PREFIX}{}", ros_token(name))
}

/// `/serial/<token>`: `imurig_msgs/msg/SerialTraffic`.
pub fn serial(device: &str) -> String {
    format!("{SERIAL_PREFIX}{}", ros_token(device))
}

/// The name a topic's token stands for, for the channel metadata: `Some(name)` when the
/// topic carries one (IMU, inclinometer and serial topics).
pub fn name_of_builder(kind: TopicKind<'_>) -> Option<&str> {
    match kind {
        TopicKind::Imu(n)
        | TopicKind::ImuMag(n)
        | TopicKind::ImuTemperature(n)
        | TopicKind::Inclinometer(n)
        | TopicKind::Serial(n) => Some(n),
        TopicKind::RigJoints | TopicKind::SessionEvents | TopicKind::SessionPlan => None,
    }
}

/// Parses a channel's topic and puts back the original name kept in its metadata
/// ([`CHANNEL_NAME_KEY`]): `/imu/exls3_a` with `imurig.name = exls3-a` is
/// `Imu("exls3-a")`. Without the key (1.x files) this is [`parse`]. A kept name that is not
/// a safe name, or whose token is not the topic's, is ignored (the topic's token is used).
pub fn parse_channel<'a>(topic: &'a str, original: Option<&'a str>) -> Option<TopicKind<'a>> {
    let kind = parse(topic)?;
    let Some(orig) = original.filter(|o| check_name(o).is_ok()) else {
        return Some(kind);
    };
    let Some(token) = name_of_builder(kind) else {
        return Some(kind);
    };
    if ros_token(orig) != token {
        return Some(kind);
    }
    Some(match kind {
        TopicKind::Imu(_) => TopicKind::Imu(orig),
        TopicKind::ImuMag(_) => TopicKind::ImuMag(orig),
        TopicKind::ImuTemperature(_) => TopicKind::ImuTemperature(orig),
        TopicKind::Inclinometer(_) => TopicKind::Inclinometer(orig),
        TopicKind::Serial(_) => TopicKind::Serial(orig),
        other => other,
    })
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
    fn ros_tokens_are_valid_ros2_names() {
        for (name, token) in [
            ("imu0", "imu0"),
            ("exls3-a", "exls3_a"),
            ("a--b", "a_b"),
            ("a_-_b", "a_b"),
            ("-x-", "x"),
            ("0imu", "id_0imu"),
            ("---", "id"),
            ("Drive_Z", "Drive_Z"),
        ] {
            assert_eq!(ros_token(name), token, "{name}");
        }
        for name in [
            "imu0", "exls3-a", "a--b", "-x-", "0imu", "Drive_Z", "x-", "---",
        ] {
            for t in [
                imu(name),
                imu_mag(name),
                imu_temperature(name),
                inclinometer(name),
                serial(name),
            ] {
                assert!(is_ros2_topic(&t), "{t}");
            }
        }
        for t in [RIG_JOINTS, SESSION_EVENTS, SESSION_PLAN] {
            assert!(is_ros2_topic(t), "{t}");
        }
        for bad in [
            "/imu/exls3-a",
            "imu",
            "/imu/",
            "/a//b",
            "/a__b",
            "/0a",
            "/a_",
        ] {
            assert!(!is_ros2_topic(bad), "{bad}");
        }
    }

    #[test]
    fn channel_names_map_back() {
        let t = imu("exls3-a");
        assert_eq!(t, "/imu/exls3_a");
        assert_eq!(
            parse_channel(&t, Some("exls3-a")),
            Some(TopicKind::Imu("exls3-a"))
        );
        assert_eq!(parse_channel(&t, None), Some(TopicKind::Imu("exls3_a")));
        // 1.x topics hold the name itself.
        assert_eq!(
            parse_channel("/imu/exls3-a", None),
            Some(TopicKind::Imu("exls3-a"))
        );
        // A kept name that does not make the topic's token is ignored.
        assert_eq!(
            parse_channel(&t, Some("other")),
            Some(TopicKind::Imu("exls3_a"))
        );
        assert_eq!(
            parse_channel(&serial("drive-z"), Some("drive-z")),
            Some(TopicKind::Serial("drive-z"))
        );
        assert_eq!(
            parse_channel(RIG_JOINTS, Some("x")),
            Some(TopicKind::RigJoints)
        );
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
