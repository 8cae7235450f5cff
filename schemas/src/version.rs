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

/// The version this crate writes: 1.1 (1.1 added the optional geometry keys of `imurig.rig`;
/// 1.0 files read the same, with those keys missing).
pub const FORMAT_VERSION: FormatVersion = FormatVersion { major: 1, minor: 1 };

impl FormatVersion {
    /// Parses `major.minor`.
    pub fn parse(s: &str) -> Option<Self> {
        let (major, minor) = s.trim().split_once('.')?;
        Some(Self {
            major: major.parse().ok()?,
            minor: minor.parse().ok()?,
        })
    }

    /// Whether a reader of this crate's major version can read `self`.
    pub fn is_readable(self) -> bool {
        self.major == FORMAT_VERSION.major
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
        assert_eq!(FormatVersion::parse("1.1"), Some(FORMAT_VERSION));
        assert_eq!(FORMAT_VERSION.to_string(), "1.1");
        assert!(FormatVersion::parse("1.0").unwrap().is_readable());
        assert_eq!(
            FormatVersion::parse("2.13"),
            Some(FormatVersion {
                major: 2,
                minor: 13
            })
        );
        assert_eq!(FormatVersion::parse("1"), None);
        assert_eq!(FormatVersion::parse("a.b"), None);
        assert!(!FormatVersion::parse("2.0").unwrap().is_readable());
        assert!(FormatVersion::parse("1.7").unwrap().is_readable());
    }
}
