//! Generic delimited-text IMU lines: column map and unit scales.
//!
//! A [`TextFormat`] (the line format itself, in `imurig_protocol::text`, re-exported here)
//! names each field of a line (`t,ax,ay,az,gx,gy,gz`; `_` skips a field; optional `seq`,
//! `mx,my,mz`, `temp`) and the unit of each group; [`parse_line`] reads one line with it.
//! The full list of unit spellings, shared with the analyzer's importer, is
//! [`imurig_schemas::units::TextUnit`]; the unit types are the importer's too.
//! Lines that do not parse (headers, banners) are rejected with a reason
//! ([`LineRejected`]); the stream counts and skips them.

pub use imurig_protocol::text::{AccelUnit, Column, GyroUnit, MagUnit, TextFormat, TimeUnit};

use super::ImuReading;

/// Why a text IMU line was not a reading.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LineRejected {
    /// Fewer fields than the column map names.
    #[error("expected {expected} fields, got {got}")]
    TooFewFields {
        /// Columns in the map.
        expected: usize,
        /// Fields on the line.
        got: usize,
    },
    /// A field that is not a finite number (a header, a banner).
    #[error("field `{field}` is not a number")]
    NotANumber {
        /// The field as read.
        field: String,
    },
    /// A negative device time.
    #[error("negative time `{field}`")]
    NegativeTime {
        /// The field as read.
        field: String,
    },
    /// A sequence number outside `u32`.
    #[error("sequence `{field}` outside u32")]
    SequenceRange {
        /// The field as read.
        field: String,
    },
}

/// Parse one line of `format` into a reading; `sequence` is used when there is no `seq`
/// column.
pub fn parse_line(
    format: &TextFormat,
    line: &str,
    sequence: u32,
) -> Result<ImuReading, LineRejected> {
    let fields: Vec<&str> = match format.delimiter {
        Some(d) => line.trim().split(d).map(str::trim).collect(),
        None => line
            .split([',', ';', '\t', ' '])
            .filter(|s| !s.is_empty())
            .collect(),
    };
    if fields.len() < format.columns.len() {
        return Err(LineRejected::TooFewFields {
            expected: format.columns.len(),
            got: fields.len(),
        });
    }
    let mut r = ImuReading {
        device_time_ns: None,
        sequence,
        accel_mps2: [0.0; 3],
        gyro_radps: [0.0; 3],
        mag_t: None,
        temperature_c: None,
        accel_range_g: format.accel_range_g,
        gyro_range_dps: format.gyro_range_dps,
        accel_saturated: false,
        gyro_saturated: false,
    };
    let mut mag = [0.0; 3];
    let mut has_mag = false;
    for (col, text) in format.columns.iter().zip(&fields) {
        if *col == Column::Skip {
            continue;
        }
        let v: f64 = text
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| LineRejected::NotANumber {
                field: (*text).to_string(),
            })?;
        match *col {
            Column::Time => {
                if v < 0.0 {
                    return Err(LineRejected::NegativeTime {
                        field: (*text).to_string(),
                    });
                }
                r.device_time_ns = Some((v * format.time.ns_per_unit() as f64).round() as u64);
            }
            Column::Sequence => {
                r.sequence = u32::try_from(v as i64).map_err(|_| LineRejected::SequenceRange {
                    field: (*text).to_string(),
                })?;
            }
            Column::Accel(i) => r.accel_mps2[i] = format.accel.to_mps2(v),
            Column::Gyro(i) => r.gyro_radps[i] = format.gyro.to_radps(v),
            Column::Mag(i) => {
                mag[i] = format.mag.to_tesla(v);
                has_mag = true;
            }
            Column::Temperature => r.temperature_c = Some(v),
            Column::Skip => {}
        }
    }
    if has_mag {
        r.mag_t = Some(mag);
    }
    let near = |x: f64, full: f64| full > 0.0 && x.abs() >= 0.999 * full;
    let a_full = f64::from(format.accel_range_g) * imurig_schemas::units::STANDARD_GRAVITY_MPS2;
    let g_full = f64::from(format.gyro_range_dps) * imurig_schemas::units::DEG_TO_RAD;
    r.accel_saturated = r.accel_mps2.iter().any(|&a| near(a, a_full));
    r.gyro_saturated = r.gyro_radps.iter().any(|&w| near(w, g_full));
    Ok(r)
}
