//! The one error type of the capture library.
//!
//! Variants are grouped by area; each message says what was expected and what was got.

use std::path::PathBuf;

/// Why the rig self-calibration (`calibrate-rig`, `calibrate-rig --z-rate`) refused or
/// failed: a variant per check, with its values.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibrateError {
    /// No inclinometer closes the loop.
    #[error("calibrate-rig needs an inclinometer with closes_loop = true")]
    NoLoopInclinometer,
    /// The loop inclinometer has no open driver.
    #[error("inclinometer {name} not opened")]
    InclinometerNotOpened {
        /// Inclinometer name.
        name: String,
    },
    /// The moves of an axis showed no angle change on the inclinometer.
    #[error("axis {axis}: the inclinometer saw no motion (expected angle changes, got none)")]
    NoMotion {
        /// Axis name.
        axis: String,
    },
    /// The fork inclinometer flags the axis it is read on as invalid.
    #[error("{procedure}: the fork inclinometer cannot read its {axis} axis (raw `{raw}`)")]
    InclinometerAxis {
        /// `calibrate-rig` or `calibrate-rig --z-rate`.
        procedure: &'static str,
        /// Inclinometer axis (`x`, `y`).
        axis: String,
        /// The raw line read.
        raw: String,
    },
    /// The rig file to update has no table for an axis.
    #[error("rig file: expected a `[axes.{axis}]` table to write counts_per_degree into")]
    NoAxisTable {
        /// Axis name.
        axis: String,
    },
    /// The updated rig file does not read back the value written.
    #[error("rig file: wrote counts_per_degree {wrote} for axis {axis}, read back {read:?}")]
    ReadBack {
        /// Axis name.
        axis: String,
        /// Value written.
        wrote: f64,
        /// Value read back, if any.
        read: Option<f64>,
    },
    /// `--z-rate` without an IMU.
    #[error("calibrate-rig --z-rate needs at least one IMU on the fixture")]
    NoImu,
    /// An IMU stopped streaming during `--z-rate`.
    #[error("calibrate-rig --z-rate: IMU {imu} stopped streaming")]
    ImuStopped {
        /// IMU id.
        imu: String,
    },
    /// An IMU without device time stamps (the gyro integral needs them).
    #[error("calibrate-rig --z-rate: IMU {imu} sends no device time")]
    NoDeviceTime {
        /// IMU id.
        imu: String,
    },
    /// An IMU track without samples.
    #[error("calibrate-rig --z-rate: IMU {imu}: no samples")]
    NoSamples {
        /// IMU id.
        imu: String,
    },
    /// A gap in an IMU's samples during a move.
    #[error("calibrate-rig --z-rate: IMU {imu}: samples lost during a move (gap of {gap_s:.3} s)")]
    SamplesLost {
        /// IMU id.
        imu: String,
        /// The longest gap, s.
        gap_s: f64,
    },
    /// An IMU without samples of one of the moves.
    #[error("calibrate-rig --z-rate: IMU {imu} missing in a move")]
    MissingInMove {
        /// IMU id.
        imu: String,
    },
    /// An IMU that saw no rotation in the X moves (no reference direction).
    #[error("calibrate-rig --z-rate: IMU {imu} saw no X rotation")]
    NoXRotation {
        /// IMU id.
        imu: String,
    },
    /// An IMU that saw a Z turn opposite to the counts commanded.
    #[error(
        "calibrate-rig --z-rate: IMU {imu} saw the Z turns the other way ({turn_deg:.1} deg for {counts} counts)"
    )]
    ZReversed {
        /// IMU id.
        imu: String,
        /// The turn it saw, degrees.
        turn_deg: f64,
        /// The counts commanded.
        counts: i64,
    },
}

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
    /// A plan that fails a check: `problem` names the field (`poses[2].x_deg`, ...) and
    /// says what was expected.
    #[error("plan {plan}: {problem}")]
    Plan {
        /// Plan name or file.
        plan: String,
        /// The failed check.
        problem: String,
    },
    /// A `long-static...` plan name that is neither `long-static` nor `long-static:SECONDS`.
    #[error(
        "plan {given}: expected `long-static` or `long-static:SECONDS` (e.g. long-static:1800)"
    )]
    PlanName {
        /// The name as given.
        given: String,
    },
    /// A plan that could not be written as TOML (the session's `plan.toml`).
    #[error("plan {plan}: cannot write TOML: {source}")]
    PlanToml {
        /// Plan name.
        plan: String,
        /// The serializer's error.
        #[source]
        source: toml::ser::Error,
    },
    /// A spin horizon too short for bounded spins.
    #[error("motion.spin_horizon_s = {horizon_s}: must be at least 0.5 s")]
    SpinHorizon {
        /// The configured horizon, s.
        horizon_s: f64,
    },
    /// `--realtime` without `--sim`.
    #[error("--realtime paces the simulator: it needs --sim")]
    RealtimeWithoutSim,
    /// Neither `--rig` nor `--sim`.
    #[error("--rig RIG.toml is required (or --sim for the built-in simulated rig)")]
    RigRequired,
    /// `calibrate-rig --write` without a rig file to update.
    #[error("--write needs --rig RIG.toml (the file to update)")]
    WriteWithoutRigFile,
    /// A rig file with `sim` ports used without `--sim`.
    #[error("rig {rig} has `sim` ports: add --sim to run on the simulator")]
    SimRigWithoutSim {
        /// Rig name.
        rig: String,
    },
    /// The command-line convention refused the output (`--out -` where stdout is not
    /// allowed); its write errors become [`Error::Io`].
    #[error(transparent)]
    Cli(imurig_cli::Error),
    /// A sensor whose protocol has no calibration memory (`write-cal`, `record --write-cal`).
    #[error(
        "sensor {sensor} cannot store a calibration (its protocol has no calibration memory); apply the fit in the analyzer instead (`imurig-analyze verify --fits`)"
    )]
    NoCalibrationMemory {
        /// Sensor id.
        sensor: String,
    },
    /// A calibration for a sensor whose driver is not open.
    #[error("sensor {sensor} has no open driver")]
    NoOpenDriver {
        /// Sensor id.
        sensor: String,
    },
    /// The rig self-calibration refused or failed.
    #[error(transparent)]
    Calibrate(#[from] CalibrateError),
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
    /// The analyzer failed on sessions this crate recorded (the quick fit; the demo's fits).
    #[error("analysis: {0}")]
    Analyze(#[from] imurig_pipeline::Error),
}
