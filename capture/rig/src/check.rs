//! What a rig file's checks found wrong: one variant per check, with the field it names and
//! the values it saw ([`Problem`]; an IMU's own checks are [`ImuProblem`]). The messages
//! name the field as the file spells it (`axes.x.gear_ratio`, `imus[2].id`).

use imurig_schemas::topics::NameError;

/// A check of a rig file that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Problem {
    /// `name` is empty.
    #[error("name: expected a rig name, got an empty string")]
    EmptyName,
    /// `site.gravity_mps2` outside [9.7, 9.9].
    #[error("site.gravity_mps2: expected local gravity in [9.7, 9.9] m/s^2, got {got}")]
    Gravity {
        /// The value, m/s^2.
        got: f64,
    },
    /// `site.latitude_deg` outside [-90, 90].
    #[error("site.latitude_deg: expected [-90, 90], got {got}")]
    Latitude {
        /// The value, degrees.
        got: f64,
    },
    /// A line's `baud` or `timeout_ms` is 0.
    #[error("lines.{line}.{field}: expected > 0, got 0")]
    LineZero {
        /// Line name.
        line: String,
        /// `baud` or `timeout_ms`.
        field: &'static str,
    },
    /// `chain.order` is not x, y, z each once.
    #[error("chain.order: expected the axes x, y, z each once (outer to inner), got {got:?}")]
    ChainOrder {
        /// The order given.
        got: Vec<String>,
    },
    /// Two axes on one node of one line.
    #[error("axes.{axis}.node: node {node} is already used on line `{line}`")]
    NodeTwice {
        /// Axis name.
        axis: &'static str,
        /// Drive node.
        node: u8,
        /// Line name.
        line: String,
    },
    /// An axis on a line that `[lines]` does not define.
    #[error("axes.{axis}.line: line `{line}` is not defined in [lines] (have: {})", have.join(", "))]
    UnknownLine {
        /// Axis name.
        axis: &'static str,
        /// The line named.
        line: String,
        /// The lines defined.
        have: Vec<String>,
    },
    /// A value that must be a finite number >= 0 (`field`: its full name).
    #[error("{field}: expected a finite number >= 0, got {got}")]
    Negative {
        /// The field, e.g. `axes.z.counts_per_degree_std`.
        field: String,
        /// The value.
        got: f64,
    },
    /// A value that must be a positive number (`field`: its full name).
    #[error("{field}: expected a positive number, got {got}")]
    NotPositive {
        /// The field, e.g. `axes.x.gear_ratio`.
        field: String,
        /// The value.
        got: f64,
    },
    /// An axis `direction` other than 1 or -1.
    #[error("axes.{axis}.direction: expected 1 or -1, got {got}")]
    Direction {
        /// Axis name.
        axis: &'static str,
        /// The value.
        got: i8,
    },
    /// A zero offset that is not finite.
    #[error("axes.{axis}.zero_offset_deg: expected a finite number")]
    ZeroOffset {
        /// Axis name.
        axis: &'static str,
    },
    /// A drive acceleration, deceleration or speed outside 1..30000.
    #[error("axes.{axis}.{field}: expected 1..30000, got {got}")]
    DriveSetting {
        /// Axis name.
        axis: &'static str,
        /// `ac`, `dec` or `sp`.
        field: &'static str,
        /// The value.
        got: u32,
    },
    /// Limits on Z, which turns without limit.
    #[error("axes.z.min_deg: the Z axis turns without limit; remove min_deg/max_deg")]
    ZLimits,
    /// A Z rate limit above what the drive's `sp` allows.
    #[error(
        "axes.z.max_rate_dps: {got} deg/s exceeds what sp = {sp} rpm allows ({allowed:.1} deg/s)"
    )]
    ZRate {
        /// `max_rate_dps`, deg/s.
        got: f64,
        /// The drive's `sp`, rpm.
        sp: u32,
        /// The rate `sp` allows, deg/s.
        allowed: f64,
    },
    /// Limits that are not `min < max`.
    #[error("axes.{axis}.min_deg/max_deg: expected min < max, got [{lo}, {hi}]")]
    LimitsOrder {
        /// Axis name.
        axis: &'static str,
        /// Lower limit, degrees.
        lo: f64,
        /// Upper limit, degrees.
        hi: f64,
    },
    /// Limits that exclude the home pose.
    #[error(
        "axes.{axis}.min_deg/max_deg: the home pose 0 deg must lie inside the limits, got [{lo}, {hi}]"
    )]
    HomeOutside {
        /// Axis name.
        axis: &'static str,
        /// Lower limit, degrees.
        lo: f64,
        /// Upper limit, degrees.
        hi: f64,
    },
    /// A motion time that is negative or not finite.
    #[error("motion.{field}: expected a number >= 0, got {got}")]
    MotionTime {
        /// The field.
        field: &'static str,
        /// The value, s.
        got: f64,
    },
    /// An inclinometer mounted on something that is not the base or an axis.
    #[error("inclinometers.{name}.mounted_on: expected `base`, `x`, `y` or `z`, got `{got}`")]
    MountedOn {
        /// Inclinometer name.
        name: String,
        /// The value.
        got: String,
    },
    /// An inclinometer axis that is not a signed axis name (`reason`: the mounting check's).
    #[error("inclinometers.{name}.{field}: {reason}")]
    InclinometerAxis {
        /// Inclinometer name.
        name: String,
        /// `x_axis` or `y_axis`.
        field: &'static str,
        /// What the mounting check says.
        reason: String,
    },
    /// Inclinometer axes that are not perpendicular.
    #[error("inclinometers.{name}.y_axis: `{y}` is not perpendicular to x_axis `{x}`")]
    NotPerpendicular {
        /// Inclinometer name.
        name: String,
        /// `y_axis`.
        y: String,
        /// `x_axis`.
        x: String,
    },
    /// An inclinometer parser name the drivers do not have.
    #[error("inclinometers.{name}.parser: expected `default`, `fallback` or `auto`, got `{got}`")]
    Parser {
        /// Inclinometer name.
        name: String,
        /// The value.
        got: String,
    },
    /// An inclinometer range outside (0, 90].
    #[error("inclinometers.{name}.range_deg: expected (0, 90], got {got}")]
    InclinometerRange {
        /// Inclinometer name.
        name: String,
        /// The value, degrees.
        got: f64,
    },
    /// More than one inclinometer closes the loop.
    #[error("inclinometers: at most one may have closes_loop = true")]
    TwoLoops,
    /// A device name that cannot be a topic name.
    #[error("device name: {0}")]
    DeviceName(#[source] NameError),
    /// A device name used twice.
    #[error(
        "device name `{name}` is used twice (lines, inclinometers and IMU ids share one namespace)"
    )]
    DeviceTwice {
        /// The name.
        name: String,
    },
    /// One port for two devices.
    #[error("device `{device}`: port `{port}` is already used by another device")]
    PortTwice {
        /// The second device on the port.
        device: String,
        /// The port.
        port: String,
    },
    /// An IMU id that cannot be a topic name.
    #[error("imus[{index}].id: {source}")]
    ImuId {
        /// Index in `[[imus]]`.
        index: usize,
        /// The topic-name rule it breaks.
        #[source]
        source: NameError,
    },
    /// An IMU that fails one of its own checks.
    #[error("imus[{index}] (id `{id}`): {problem}")]
    Imu {
        /// Index in `[[imus]]`.
        index: usize,
        /// Its id.
        id: String,
        /// The check.
        #[source]
        problem: ImuProblem,
    },
    /// An IMU id used twice.
    #[error("imus[{index}].id: `{id}` is used twice")]
    ImuTwice {
        /// Index of the second use.
        index: usize,
        /// The id.
        id: String,
    },
    /// A geometry budget value that is negative or not finite.
    #[error("geometry.{field}: expected a finite number of degrees >= 0, got {got}")]
    Geometry {
        /// The field.
        field: &'static str,
        /// The value, degrees.
        got: f64,
    },
    /// A `[chamber]` section that cannot set a chamber.
    #[error(transparent)]
    Chamber(#[from] crate::chamber::ChamberProblem),
}

/// A check of one `[[imus]]` entry (resolved against its preset) that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImuProblem {
    /// Capitals in the id.
    #[error("id: expected lowercase letters, digits, `_` or `-`, got capitals")]
    Capitals,
    /// The preset table has no `generic` entry (a build without presets).
    #[error("no generic preset")]
    NoPreset,
    /// An empty range list (and no preset value).
    #[error("{field}: expected at least one range (no preset value)")]
    NoRanges {
        /// `accel_ranges_g` or `gyro_ranges_dps`.
        field: &'static str,
    },
    /// A range of 0.
    #[error("{field}: ranges must be > 0, got {got:?}")]
    ZeroRange {
        /// `accel_ranges_g` or `gyro_ranges_dps`.
        field: &'static str,
        /// The list.
        got: Vec<u16>,
    },
    /// The accelerometer range is not in the list.
    #[error("accel_range_g: {range} g is not one of accel_ranges_g {ranges:?}")]
    AccelRange {
        /// The range, g.
        range: u16,
        /// The list.
        ranges: Vec<u16>,
    },
    /// The gyroscope range is not in the list.
    #[error("gyro_range_dps: {range} deg/s is not one of gyro_ranges_dps {ranges:?}")]
    GyroRange {
        /// The range, deg/s.
        range: u16,
        /// The list.
        ranges: Vec<u16>,
    },
    /// An ADC width outside 8..24 bits.
    #[error("adc_bits: expected 8..24, got {got}")]
    AdcBits {
        /// The value.
        got: u8,
    },
    /// A value that must be a positive number.
    #[error("{field}: expected a positive number, got {got}")]
    NotPositive {
        /// The field.
        field: &'static str,
        /// The value.
        got: f64,
    },
    /// Both `mounting` and `mounting_matrix`.
    #[error("mounting / mounting_matrix: give one of them, not both")]
    MountingTwice,
    /// A mounting that is not an axis map or a rotation (`reason`: the mounting check's).
    #[error("{field}: {reason}")]
    Mounting {
        /// `mounting` or `mounting_matrix`.
        field: &'static str,
        /// What the mounting check says.
        reason: String,
    },
    /// Protocol `csv` without its `[imus.csv]` table.
    #[error("csv: protocol `csv` needs a [imus.csv] table with the column map")]
    NoCsvTable,
    /// A `[imus.csv]` table on an IMU that does not speak `csv`.
    #[error("csv: a [imus.csv] table is only for protocol `csv`")]
    CsvNotCsv,
    /// A `[imus.csv]` table that does not describe a line format (`reason`: which key and
    /// why, from [`crate::text_format`]).
    #[error("{reason}")]
    CsvTable {
        /// The key and what is wrong with it.
        reason: String,
    },
    /// A negative or non-finite radius.
    #[error("radius_m: expected >= 0, got {got}")]
    Radius {
        /// The value, m.
        got: f64,
    },
    /// Datasheet noise terms that are negative, not finite, or a non-positive `tau_s`.
    #[error("noise.{instrument}: N, B, K must be finite and >= 0, tau_s > 0, got {terms}")]
    Noise {
        /// `accel` or `gyro`.
        instrument: &'static str,
        /// The terms, as given (debug form).
        terms: String,
    },
}
