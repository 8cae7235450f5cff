//! The temperature chamber the rig stands in (`[chamber]`): how the recorder sets it when a
//! plan steps through temperatures.
//!
//! ```toml
//! [chamber]
//! control = "command"                        # or "operator"
//! command = ["chamberctl", "set", "{set_c}"] # argv; {set_c} becomes the set point, deg C
//! ```
//!
//! `operator`: the recorder prints each set point and waits for the IMUs' temperatures to
//! settle (someone sets the chamber by hand). `command`: the recorder runs the program once
//! per set point and treats a non-zero exit as a fault. Either way the recorder then waits
//! until every IMU that reports a temperature has settled (the plan's `[temperature]`), so
//! the chamber's own controller needs no feedback path. With `record --sim` the simulated
//! chamber of `[sim.temperature]` is commanded instead.

use serde::{Deserialize, Serialize};

/// What the program's arguments contain in place of the set point.
pub const SET_POINT_PLACEHOLDER: &str = "{set_c}";

/// How the chamber is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "control", rename_all = "lowercase", deny_unknown_fields)]
pub enum ChamberConfig {
    /// A person sets the chamber when asked.
    Operator,
    /// A program sets it.
    Command {
        /// Program and arguments; [`SET_POINT_PLACEHOLDER`] is replaced by the set point.
        command: Vec<String>,
        /// Longest the program may take, s (default 60).
        #[serde(default = "default_command_timeout")]
        timeout_s: f64,
    },
}

fn default_command_timeout() -> f64 {
    60.0
}

/// A `[chamber]` section that cannot set a chamber.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ChamberProblem {
    /// No program given.
    #[error("chamber.command: expected a program and its arguments")]
    NoProgram,
    /// No argument carries the set point.
    #[error(
        "chamber.command: no argument holds {SET_POINT_PLACEHOLDER}, so the program would not learn the set point"
    )]
    NoSetPoint,
    /// A timeout that is not a positive number of seconds.
    #[error("chamber.timeout_s: expected > 0 s, got {got}")]
    Timeout {
        /// The value, s.
        got: f64,
    },
}

impl ChamberConfig {
    /// The first problem that keeps the section from setting a chamber.
    pub fn check(&self) -> Result<(), ChamberProblem> {
        match self {
            Self::Operator => Ok(()),
            Self::Command { command, timeout_s } => {
                if command.first().is_none_or(|p| p.trim().is_empty()) {
                    return Err(ChamberProblem::NoProgram);
                }
                if !command.iter().any(|a| a.contains(SET_POINT_PLACEHOLDER)) {
                    return Err(ChamberProblem::NoSetPoint);
                }
                if !(timeout_s.is_finite() && *timeout_s > 0.0) {
                    return Err(ChamberProblem::Timeout { got: *timeout_s });
                }
                Ok(())
            }
        }
    }

    /// The program's arguments for `set_c` (`Command` only).
    pub fn argv(&self, set_c: f64) -> Option<Vec<String>> {
        match self {
            Self::Operator => None,
            Self::Command { command, .. } => Some(
                command
                    .iter()
                    .map(|a| a.replace(SET_POINT_PLACEHOLDER, &format!("{set_c}")))
                    .collect(),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_both_controls_and_checks_the_command() {
        let op: ChamberConfig = toml::from_str("control = \"operator\"").unwrap();
        assert_eq!(op, ChamberConfig::Operator);
        assert!(op.check().is_ok());
        let c: ChamberConfig =
            toml::from_str("control = \"command\"\ncommand = [\"ctl\", \"--set={set_c}\"]")
                .unwrap();
        assert!(c.check().is_ok());
        assert_eq!(c.argv(35.5).unwrap(), ["ctl", "--set=35.5"]);
        let no_arg: ChamberConfig =
            toml::from_str("control = \"command\"\ncommand = [\"ctl\"]").unwrap();
        assert_eq!(no_arg.check(), Err(ChamberProblem::NoSetPoint));
        assert!(no_arg.check().unwrap_err().to_string().contains("{set_c}"));
        assert!(toml::from_str::<ChamberConfig>("control = \"oven\"").is_err());
    }
}
