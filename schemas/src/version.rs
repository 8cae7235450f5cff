//! The session-format version.

use std::fmt;

/// A session-format version `major.minor`. Minor versions only add (topics, fields at the end of
/// our own messages, metadata keys, event kinds); a reader accepts any minor of its major.
/// Anything else is a new major version, which older readers refuse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FormatVersion {
    /// Incremented on breaking changes.
    pub major: u32,
    /// Incremented on additive changes.
    pub minor: u32,
}

/// The version this crate writes: 2.0.
///
/// - 2.0: ROS 2-valid topic names (sensor ids and device names as [`crate::topics::ros_token`]
///   with the original in the channel metadata), `offered_qos_profiles` channel metadata, and
///   log times in Unix epoch nanoseconds (`start_time_ns` of `imurig.session` + session time).
/// - 1.1 added the optional geometry keys of `imurig.rig`; 1.0 files read the same, with those
///   keys missing.
///
/// This crate reads every 1.x and 2.x file: a 1.x file's topics hold the names as they are
/// and its log times count from the session start (`start_time_ns` = 0).
pub const FORMAT_VERSION: FormatVersion = FormatVersion { major: 2, minor: 0 };

/// The oldest major version this crate reads.
pub const OLDEST_READABLE_MAJOR: u32 = 1;

impl FormatVersion {
    /// Parses `major.minor`.
    pub fn parse(s: &str) -> Option<Self> {
        let (major, minor) = s.trim().split_once('.')?;
        Some(Self {
            major: major.parse().ok()?,
            minor: minor.parse().ok()?,
        })
    }

    /// Whether this crate can read `self`: majors [`OLDEST_READABLE_MAJOR`] to
    /// [`FORMAT_VERSION`]'s.
    pub fn is_readable(self) -> bool {
        (OLDEST_READABLE_MAJOR..=FORMAT_VERSION.major).contains(&self.major)
    }

    /// Whether topics carry ROS 2 tokens and log times count from the Unix epoch (2.0 on).
    pub fn has_epoch_times(self) -> bool {
        self.major >= 2
    }
}

impl fmt::Display for FormatVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.major, self.minor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_display() {
        assert_eq!(FormatVersion::parse("2.0"), Some(FORMAT_VERSION));
        assert_eq!(FORMAT_VERSION.to_string(), "2.0");
        assert!(FormatVersion::parse("1.0").unwrap().is_readable());
        assert!(FormatVersion::parse("1.1").unwrap().is_readable());
        assert!(FormatVersion::parse("2.0").unwrap().is_readable());
        assert!(!FormatVersion::parse("0.9").unwrap().is_readable());
        assert_eq!(
            FormatVersion::parse("2.13"),
            Some(FormatVersion {
                major: 2,
                minor: 13
            })
        );
        assert_eq!(FormatVersion::parse("1"), None);
        assert_eq!(FormatVersion::parse("a.b"), None);
        assert!(!FormatVersion::parse("3.0").unwrap().is_readable());
        assert!(FormatVersion::parse("1.7").unwrap().is_readable());
    }
}
