//! Two-axis serial inclinometers.
//!
//! Protocol (see `docs/PROTOCOLS.md`): the device prints lines
//! `X=+01.23 Y=-00.12 T=+24.6\r\n` (degrees with two decimals, temperature in deg C); an axis
//! outside the measuring range reads `X=OVR`. Commands: `R` single read (one line back),
//! `S<hz>` streaming rate (`S0` stops; answered `OK`, which the driver skips rather than
//! waits for), `Z` zero (answered `OK`), anything
//! else `ERR`.
//!
//! Design: line parsing is pluggable ([`LineParser`]) because real inclinometers each print
//! their own format; [`DefaultParser`] reads the format above and [`FallbackParser`] accepts
//! CSV (`x,y[,t]`) and `key=value` pairs. [`AutoParser`] tries the default first, then the
//! fallback. Angles leave the driver in radians; an axis that cannot read is `NaN` with its
//! validity flag false (matching `imurig_msgs/msg/InclinometerReading`), and the raw line is
//! kept for the log.

mod device;
mod parser;

pub use device::Inclinometer;
pub use parser::{AutoParser, DefaultParser, FallbackParser, LineParser, parser_by_name};

/// One inclinometer reading.
#[derive(Debug, Clone, PartialEq)]
pub struct InclinometerReading {
    /// Rotation about the device x axis (roll), radians; NaN when `x_valid` is false.
    pub angle_x_rad: f64,
    /// Rotation about the device y axis (pitch), radians; NaN when `y_valid` is false.
    pub angle_y_rad: f64,
    /// False when x is out of range (`OVR`) or missing.
    pub x_valid: bool,
    /// False when y is out of range (`OVR`) or missing.
    pub y_valid: bool,
    /// Temperature, deg C, when the device sends one.
    pub temperature_c: Option<f64>,
    /// The line as received, without its line end.
    pub raw_line: String,
}
