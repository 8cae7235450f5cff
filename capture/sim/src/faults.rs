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
    /// IMUs whose first calibration-register write arrives with one bit flipped (a bit
    /// error in transit that still parses; the read-back must catch it).
    pub cal_write_corruptions: Vec<String>,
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

/// Longest fault delay accepted, ms (one minute: beyond it a reply is simply lost).
pub const MAX_REPLY_DELAY_MS: f64 = 60_000.0;

/// The drive and inclinometer lines of the simulator (the IMU lines are named by their ids).
pub const RIG_LINES: [&str; 4] = ["xy", "z", "incl_fork", "incl_base"];

fn invalid(field: &str, message: impl std::fmt::Display) -> crate::Error {
    crate::Error::Config(format!("faults.{field}: {message}"))
}

fn probability(field: &str, v: f64) -> crate::Result<()> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("expected a probability in [0, 1], got {v}"),
        ))
    }
}

fn time_s(field: &str, v: f64) -> crate::Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("expected a time >= 0 s, got {v}")))
    }
}

impl SimFaults {
    /// Checks every knob, naming the field (`faults.<knob>`): probabilities in `[0, 1]`, times
    /// and delays finite and `>= 0` (delays at most [`MAX_REPLY_DELAY_MS`]), axes `x`, `y`,
    /// `z`, lines among [`RIG_LINES`] and `imus`, IMUs among `imus`. Unknown knob names are
    /// refused when parsing (`deny_unknown_fields`).
    pub fn validate(&self, imus: &[&str]) -> crate::Result<()> {
        probability("drop_byte_rate", self.drop_byte_rate)?;
        probability("garble_byte_rate", self.garble_byte_rate)?;
        let d = self.reply_delay_ms;
        if !(d.is_finite() && (0.0..=MAX_REPLY_DELAY_MS).contains(&d)) {
            return Err(invalid(
                "reply_delay_ms",
                format!("expected 0 to {MAX_REPLY_DELAY_MS} ms, got {d}"),
            ));
        }
        let line_ok = |l: &str| RIG_LINES.contains(&l) || imus.contains(&l);
        let lines = || {
            format!(
                "{} or an IMU id ({})",
                RIG_LINES.join(", "),
                imus.join(", ")
            )
        };
        for (i, l) in self.byte_fault_lines.iter().enumerate() {
            if !line_ok(l) {
                return Err(invalid(
                    &format!("byte_fault_lines[{i}]"),
                    format!("expected {}, got {l:?}", lines()),
                ));
            }
        }
        for (i, f) in self.stalls.iter().enumerate() {
            if !["x", "y", "z"].contains(&f.axis.as_str()) {
                return Err(invalid(
                    &format!("stalls[{i}].axis"),
                    format!("expected x, y or z, got {:?}", f.axis),
                ));
            }
            time_s(&format!("stalls[{i}].at_s"), f.at_s)?;
        }
        for (i, f) in self.disconnects.iter().enumerate() {
            if !line_ok(&f.line) {
                return Err(invalid(
                    &format!("disconnects[{i}].line"),
                    format!("expected {}, got {:?}", lines(), f.line),
                ));
            }
            time_s(&format!("disconnects[{i}].at_s"), f.at_s)?;
        }
        for (name, list) in [
            ("stream_stops", &self.stream_stops),
            ("saturations", &self.saturations),
        ] {
            for (i, f) in list.iter().enumerate() {
                if !imus.contains(&f.imu.as_str()) {
                    return Err(invalid(
                        &format!("{name}[{i}].imu"),
                        format!("expected an IMU id ({}), got {:?}", imus.join(", "), f.imu),
                    ));
                }
                time_s(&format!("{name}[{i}].at_s"), f.at_s)?;
            }
        }
        for (i, id) in self.cal_write_corruptions.iter().enumerate() {
            if !imus.contains(&id.as_str()) {
                return Err(invalid(
                    &format!("cal_write_corruptions[{i}]"),
                    format!("expected an IMU id ({}), got {id:?}", imus.join(", ")),
                ));
            }
        }
        Ok(())
    }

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
        f.validate(&["imu0"]).unwrap();
    }

    #[test]
    fn out_of_range_knobs_are_refused_naming_the_field() {
        let imus = ["imu0"];
        for (text, field) in [
            ("drop_byte_rate = 1.5", "faults.drop_byte_rate"),
            ("garble_byte_rate = -0.1", "faults.garble_byte_rate"),
            ("drop_byte_rate = nan", "faults.drop_byte_rate"),
            ("reply_delay_ms = inf", "faults.reply_delay_ms"),
            ("reply_delay_ms = -1.0", "faults.reply_delay_ms"),
            (
                "byte_fault_lines = [\"nope\"]",
                "faults.byte_fault_lines[0]",
            ),
            (
                "stalls = [{axis = \"w\", at_s = 1.0}]",
                "faults.stalls[0].axis",
            ),
            (
                "stalls = [{axis = \"x\", at_s = -1.0}]",
                "faults.stalls[0].at_s",
            ),
            (
                "disconnects = [{line = \"q\", at_s = 1.0}]",
                "faults.disconnects[0].line",
            ),
            (
                "stream_stops = [{imu = \"imu9\", at_s = 1.0}]",
                "faults.stream_stops[0].imu",
            ),
            (
                "saturations = [{imu = \"imu0\", at_s = nan}]",
                "faults.saturations[0].at_s",
            ),
        ] {
            let f: SimFaults = toml::from_str(text).unwrap();
            let e = f.validate(&imus).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{field}: expected")), "{text}: {e}");
        }
        let e = toml::from_str::<SimFaults>("drop_bytes_rate = 0.1").unwrap_err();
        assert!(e.to_string().contains("drop_bytes_rate"), "{e}");
    }
}
