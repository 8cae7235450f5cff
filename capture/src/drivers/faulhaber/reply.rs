//! Classification of the lines a Faulhaber drive sends, and the status bit field.
//!
//! Classification is strict, so that a line damaged on the wire is recognised as such: a
//! value is printable ASCII only ([`Reply::Garbled`] otherwise: control bytes, bytes that
//! were not ASCII), and an integer answer is an optional `-` and 1 to 10 digits within the
//! drive's i32 range ([`parse_int`]). The protocol has no checksum, so a digit lost or
//! garbled into another digit still reads as a number; the line guards positions against
//! that separately (see `line.rs`).

/// One received line, classified.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reply {
    /// `OK`: the command was executed (answer mode 2).
    Ok,
    /// `p`: a positioning move armed with `NP` arrived.
    PositionReached,
    /// `v`: the velocity armed with `NV` was reached.
    VelocityReached,
    /// One of the protocol's error lines (text as received).
    Error(String),
    /// Printable text that is none of the above: a query's value.
    Value(String),
    /// A line with control or non-ASCII bytes: damaged on the wire (text as received).
    Garbled(String),
    /// An empty line (ignored).
    Empty,
}

/// The error lines of the protocol.
pub const ERROR_LINES: [&str; 5] = [
    "Unknown command",
    "Invalid parameter",
    "Overflow",
    "Limit",
    "Disabled",
];

impl Reply {
    /// Classify one line (without its line end).
    pub fn classify(line: &str) -> Self {
        let t = line.trim();
        if t.is_empty() {
            Self::Empty
        } else if t == "OK" {
            Self::Ok
        } else if t == "p" {
            Self::PositionReached
        } else if t == "v" {
            Self::VelocityReached
        } else if ERROR_LINES.iter().any(|e| e.eq_ignore_ascii_case(t)) {
            Self::Error(t.to_string())
        } else if !t.bytes().all(|b| (0x20..0x7f).contains(&b)) {
            Self::Garbled(line.to_string())
        } else {
            Self::Value(t.to_string())
        }
    }
}

/// A drive's integer answer, strictly: optional `-`, 1 to 10 ASCII digits, within i32.
pub fn parse_int(text: &str) -> Option<i64> {
    let digits = text.strip_prefix('-').unwrap_or(text);
    if digits.is_empty() || digits.len() > 10 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    text.parse::<i64>()
        .ok()
        .filter(|v| i32::try_from(*v).is_ok())
}

/// The `GST` status bit field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DriveStatus(pub u32);

impl DriveStatus {
    /// Bit 0: power stage enabled.
    pub fn enabled(self) -> bool {
        self.0 & 1 != 0
    }
    /// Bit 1: moving.
    pub fn moving(self) -> bool {
        self.0 & 2 != 0
    }
    /// Bit 2: target reached.
    pub fn target_reached(self) -> bool {
        self.0 & 4 != 0
    }
    /// Bit 3: a position limit was hit.
    pub fn limit_hit(self) -> bool {
        self.0 & 8 != 0
    }
    /// Bit 4: stalled.
    pub fn stalled(self) -> bool {
        self.0 & 16 != 0
    }
}

impl std::fmt::Display for DriveStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut names = Vec::new();
        for (bit, name) in [
            (self.enabled(), "enabled"),
            (self.moving(), "moving"),
            (self.target_reached(), "target-reached"),
            (self.limit_hit(), "limit-hit"),
            (self.stalled(), "stalled"),
        ] {
            if bit {
                names.push(name);
            }
        }
        write!(f, "{} ({})", self.0, names.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damaged_lines_are_garbled_and_integers_are_strict() {
        assert_eq!(Reply::classify("OK"), Reply::Ok);
        assert_eq!(Reply::classify("p"), Reply::PositionReached);
        assert_eq!(Reply::classify("0\r0"), Reply::Garbled("0\r0".into()));
        assert!(matches!(Reply::classify("12\u{fffd}4"), Reply::Garbled(_)));
        assert_eq!(Reply::classify("O"), Reply::Value("O".into()));
        assert_eq!(parse_int("-122144"), Some(-122_144));
        for bad in [
            "",
            "-",
            "+5",
            "1 2",
            "12a",
            "--1",
            "99999999999",
            "3000000000",
        ] {
            assert_eq!(parse_int(bad), None, "{bad:?}");
        }
    }
}
