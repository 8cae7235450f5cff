//! Fault knobs of the simulator: byte loss and corruption, reply delays, stalled motors,
//! disconnected devices, stopped IMU streams and saturated sensors. All serde, all
//! deterministic for a seed.

use serde::{Deserialize, Serialize};

/// Faults to inject. Line names: `xy`, `z`, `incl_fork`, `incl_base`, and the IMU ids.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimFaults {
    /// Probability that a device-to-host byte is dropped.
    pub drop_byte_rate: f64,
    /// Probability that a device-to-host byte is replaced by a random byte.
    pub garble_byte_rate: f64,
    /// Lines the drop/garble rates apply to; empty = all lines.
    pub byte_fault_lines: Vec<String>,
    /// Extra delay added to every reply of the drives and inclinometers, ms.
    pub reply_delay_ms: f64,
    /// Motors that stall (stop moving, GST bit4, no `p`).
    pub stalls: Vec<StallFault>,
    /// Devices that disconnect.
    pub disconnects: Vec<DisconnectFault>,
    /// IMU streams that stop sending frames (the device still answers commands).
    pub stream_stops: Vec<TimedFault>,
    /// IMUs whose accelerometer and gyroscope saturate (read full scale).
    pub saturations: Vec<TimedFault>,
}

/// A motor stall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StallFault {
    /// Axis: `x`, `y` or `z`.
    pub axis: String,
    /// Virtual time from which the motor is stalled, s.
    pub at_s: f64,
}

/// A device that stops answering (`eof = false`) or whose line closes (`eof = true`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisconnectFault {
    /// Line name.
    pub line: String,
    /// Virtual time of the disconnect, s.
    pub at_s: f64,
    /// Reads return end-of-file instead of timing out.
    #[serde(default)]
    pub eof: bool,
}

/// A fault on one IMU from a given time on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimedFault {
    /// IMU id.
    pub imu: String,
    /// Virtual time from which the fault holds, s.
    pub at_s: f64,
}

impl SimFaults {
    /// Whether byte faults apply to `line`.
    pub fn byte_faults_on(&self, line: &str) -> bool {
        (self.drop_byte_rate > 0.0 || self.garble_byte_rate > 0.0)
            && (self.byte_fault_lines.is_empty() || self.byte_fault_lines.iter().any(|l| l == line))
    }

    /// Time from which `axis` is stalled, if ever.
    pub fn stall_time(&self, axis: &str) -> Option<f64> {
        self.stalls
            .iter()
            .filter(|s| s.axis == axis)
            .map(|s| s.at_s)
            .reduce(f64::min)
    }

    /// Disconnect of `line`, if any (earliest).
    pub fn disconnect(&self, line: &str) -> Option<&DisconnectFault> {
        self.disconnects
            .iter()
            .filter(|d| d.line == line)
            .min_by(|a, b| a.at_s.total_cmp(&b.at_s))
    }

    /// Time from which the stream of `imu` stops, if ever.
    pub fn stream_stop_time(&self, imu: &str) -> Option<f64> {
        self.stream_stops
            .iter()
            .filter(|s| s.imu == imu)
            .map(|s| s.at_s)
            .reduce(f64::min)
    }

    /// Time from which `imu` saturates, if ever.
    pub fn saturation_time(&self, imu: &str) -> Option<f64> {
        self.saturations
            .iter()
            .filter(|s| s.imu == imu)
            .map(|s| s.at_s)
            .reduce(f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookups_pick_the_matching_entries() {
        let f: SimFaults = toml::from_str(
            "drop_byte_rate = 0.1\nbyte_fault_lines = [\"xy\"]\n\
             stalls = [{axis = \"x\", at_s = 3.0}, {axis = \"x\", at_s = 1.0}]\n\
             disconnects = [{line = \"z\", at_s = 2.0, eof = true}]\n",
        )
        .unwrap();
        assert!(f.byte_faults_on("xy"));
        assert!(!f.byte_faults_on("z"));
        assert_eq!(f.stall_time("x"), Some(1.0));
        assert_eq!(f.stall_time("y"), None);
        assert!(f.disconnect("z").is_some_and(|d| d.eof));
    }
}
