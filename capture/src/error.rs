//! The one error type of the capture library.
//!
//! Variants are grouped by area; each message says what was expected and what was got.

use std::path::PathBuf;

/// Result alias for the capture library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while simulating, driving or recording the rig.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file or device failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A configuration or plan file could not be parsed or is inconsistent.
    #[error("{path}: {message}")]
    Config {
        /// The file concerned.
        path: PathBuf,
        /// Expected versus got.
        message: String,
    },
    /// A device answered something other than the protocol allows.
    #[error("device {device}: {message}")]
    Protocol {
        /// Device name from the rig configuration.
        device: String,
        /// Expected versus got.
        message: String,
    },
    /// A device did not answer in time.
    #[error("device {device}: no answer to {what} within {timeout_ms} ms")]
    Timeout {
        /// Device name from the rig configuration.
        device: String,
        /// The request that went unanswered.
        what: String,
        /// The timeout that expired.
        timeout_ms: u64,
    },
    /// A requested motion is outside the software limits; nothing was sent.
    #[error(
        "axis {axis}: target {target_deg:.3} deg outside the limits [{min_deg}, {max_deg}] deg"
    )]
    Limit {
        /// Axis name.
        axis: String,
        /// Requested target, degrees.
        target_deg: f64,
        /// Lower limit, degrees.
        min_deg: f64,
        /// Upper limit, degrees.
        max_deg: f64,
    },
    /// An invalid argument or state (the message says which; the areas that have typed
    /// variants below use those).
    #[error("{0}")]
    Invalid(String),
    /// A text IMU stream was asked to change ranges, which it cannot do remotely.
    #[error(
        "{device}: a text IMU stream cannot change ranges remotely (asked accel {accel_g:?} g, gyro {gyro_dps:?} dps)"
    )]
    FixedRanges {
        /// Device name.
        device: String,
        /// Accelerometer range asked for, g.
        accel_g: Option<u16>,
        /// Gyroscope range asked for, deg/s.
        gyro_dps: Option<u16>,
    },
    /// A Faulhaber command that is empty or contains whitespace (escaped); nothing was sent.
    #[error("Faulhaber command must be non-empty without whitespace, got `{command}`")]
    BadCommand {
        /// The command as given, control bytes escaped.
        command: String,
    },
    /// A relative move (`LR`) whose argument is not a decimal integer (escaped).
    #[error("`{text}`: LR takes a decimal integer")]
    NotAnInteger {
        /// The command text, control bytes escaped.
        text: String,
    },
    /// Drive limits that do not straddle 0 counts (`LL` tells lower from upper by the sign).
    #[error(
        "drive limits must straddle 0 counts (LL takes the sign to tell lower from upper), got [{lo}, {hi}]"
    )]
    DriveLimits {
        /// Lower limit, counts.
        lo: i64,
        /// Upper limit, counts.
        hi: i64,
    },
    /// A position target beyond the drive's `i32` counts; nothing was sent.
    #[error("target {counts} counts outside the drive's i32 range")]
    TargetRange {
        /// The target, counts.
        counts: i64,
    },
    /// A velocity beyond `i32` rpm; nothing was sent.
    #[error("velocity {rpm} rpm outside the i32 range")]
    VelocityRange {
        /// The velocity, rpm.
        rpm: i64,
    },
    /// A wait for the arrival notification of a node that has no move started.
    #[error("{device}: wait for arrival of node {node} without a started move")]
    NoMoveStarted {
        /// Line name.
        device: String,
        /// Drive node.
        node: u8,
    },
    /// A thread panicked while holding a lock (`what`: whose).
    #[error("{what} lock poisoned")]
    LockPoisoned {
        /// The lock, e.g. `axis x: line`, `imu s4: reader`.
        what: String,
    },
    /// An IMU's reader thread ended without reporting a failure.
    #[error("imu {imu}: reader thread ended")]
    ReaderEnded {
        /// IMU id.
        imu: String,
    },
    /// A device whose port is `sim` opened without the simulator.
    #[error("device {device}: port `sim` is provided by the simulator (run with --sim)")]
    SimPortWithoutSim {
        /// Device name.
        device: String,
    },
    /// An axis name that the rig file does not have.
    #[error("no axis named `{name}`")]
    UnknownAxis {
        /// The name asked for.
        name: String,
    },
    /// An axis on a drive line the rig configuration does not define (an unvalidated
    /// configuration).
    #[error("axis {axis}: no line `{line}`")]
    UnknownLine {
        /// Axis name.
        axis: String,
        /// The line it names.
        line: String,
    },
    /// An inclinometer parser name the drivers do not have (an unvalidated configuration).
    #[error("inclinometer {device}: parser `{parser}`")]
    UnknownParser {
        /// Inclinometer name.
        device: String,
        /// The parser name.
        parser: String,
    },
    /// A `csv` IMU without its `[imus.csv]` table (an unvalidated configuration).
    #[error("imu {imu}: protocol csv without a csv table")]
    NoCsvTable {
        /// IMU id.
        imu: String,
    },

    /// The temperature chamber could not be set, or its step cannot tell when it settled.
    #[error("chamber{}: {message}", set_c.map(|c| format!(" (set point {c} deg C)")).unwrap_or_default())]
    Chamber {
        /// The set point concerned, deg C (`None`: before any).
        set_c: Option<f64>,
        /// What went wrong.
        message: String,
    },
    /// The operator interrupted the run (Ctrl-C).
    #[error("interrupted by the operator ({0})")]
    Interrupted(String),
    /// A rig file could not be read, parsed or accepted (`imurig-rig`).
    #[error(transparent)]
    Rig(#[from] imurig_rig::Error),
    /// The simulator refused a configuration or failed (`imurig-sim`).
    #[error(transparent)]
    Sim(#[from] imurig_sim::Error),
    /// Writing the session failed.
    #[error(transparent)]
    Session(#[from] imurig_schemas::Error),
    /// The analyzer failed on sessions this crate recorded (`demo`).
    #[error("analysis: {0}")]
    Analyze(#[from] imurig_pipeline::Error),
    /// The report on sessions this crate recorded failed (`imurig-demo`). Boxed so that the
    /// recorder does not link the report crate (and plotters); the source is kept.
    #[error("analysis: {source}")]
    Report {
        /// The report's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}
