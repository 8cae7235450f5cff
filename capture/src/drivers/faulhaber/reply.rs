//! Classification of the lines a Faulhaber drive sends, and the status bit field.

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
    /// Anything else: a query's value.
    Value(String),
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
        } else {
            Self::Value(t.to_string())
        }
    }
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
