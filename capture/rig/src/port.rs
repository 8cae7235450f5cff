//! Where a device is connected: a serial path, a TCP address, or the simulator.

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A device endpoint, written in the rig file as a string:
/// `/dev/ttyUSB0` (serial port or pseudo-terminal), `tcp://host:port`, or `sim`
/// (the simulator supplies the transport).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PortSpec {
    /// A serial device path.
    Serial(String),
    /// A TCP address `host:port`.
    Tcp(String),
    /// Provided by the simulator.
    Sim,
}

impl PortSpec {
    /// Parse the rig-file form.
    pub fn parse(s: &str) -> Result<Self, String> {
        let s = s.trim();
        if s.is_empty() {
            return Err(
                "expected a serial path, `tcp://host:port` or `sim`, got an empty string".into(),
            );
        }
        if s == "sim" {
            return Ok(Self::Sim);
        }
        if let Some(addr) = s.strip_prefix("tcp://") {
            let ok = addr
                .rsplit_once(':')
                .is_some_and(|(h, p)| !h.is_empty() && p.parse::<u16>().is_ok_and(|p| p > 0));
            if !ok {
                return Err(format!(
                    "expected `tcp://host:port` with a port 1..65535, got `{s}`"
                ));
            }
            return Ok(Self::Tcp(addr.to_string()));
        }
        if s.contains("://") {
            return Err(format!(
                "unknown scheme in `{s}`: expected a serial path, `tcp://host:port` or `sim`"
            ));
        }
        Ok(Self::Serial(s.to_string()))
    }
}

impl fmt::Display for PortSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Serial(p) => write!(f, "{p}"),
            Self::Tcp(a) => write!(f, "tcp://{a}"),
            Self::Sim => write!(f, "sim"),
        }
    }
}

impl<'de> Deserialize<'de> for PortSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Self::parse(&s).map_err(serde::de::Error::custom)
    }
}

impl Serialize for PortSpec {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}
