//! One row of text to one sample: field count, numbers, units, time stamps, sequence numbers
//! and the monotonic-time check.

use csv::StringRecord;

use super::columns::{Column, ColumnMap};
use super::units::{AccelUnit, GyroUnit, MagUnit, TimeUnit};

/// Where time stamps come from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Timing {
    /// A time column in this unit.
    Column(TimeUnit),
    /// A sample-index column at this rate (Hz): `t = index / rate`.
    Index(f64),
    /// The row number at this rate (Hz): `t = row / rate`.
    Rows(f64),
}

/// A converted row (SI units; time in ns on the file's own clock).
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    /// The time stamp from the file's clock (or index / rate), ns.
    pub stamp_ns: i64,
    /// MCAP sequence: the sample index if there is a column, else the data-row index.
    pub sequence: u32,
    /// m/s^2, NaN when the file has no accelerometer columns.
    pub accel_mps2: [f64; 3],
    /// rad/s, NaN when the file has no gyroscope columns.
    pub gyro_radps: [f64; 3],
    /// Tesla.
    pub mag_t: Option<[f64; 3]>,
    /// deg C.
    pub temp_c: Option<f64>,
    /// Trimmed label; empty = outside any window.
    pub label: Option<String>,
}

/// Why a row was refused: the 0-based field at fault (if one) and expected versus got.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowError {
    /// Field index.
    pub field: Option<usize>,
    /// Message.
    pub message: String,
}

/// Converts rows; keeps the previous time and index for the monotonic and gap checks.
#[derive(Debug, Clone)]
pub struct Converter {
    /// The layout.
    pub map: ColumnMap,
    /// Time source.
    pub timing: Timing,
    /// Units.
    pub accel: AccelUnit,
    /// Units.
    pub gyro: GyroUnit,
    /// Units.
    pub mag: MagUnit,
    last_ns: Option<i64>,
    last_index: Option<u64>,
    /// Missing samples seen in the index column.
    pub index_gaps: u64,
    /// Rows with the same stamp as the previous one.
    pub repeated: u64,
}

impl Converter {
    /// A converter for `map`.
    pub fn new(
        map: ColumnMap,
        timing: Timing,
        accel: AccelUnit,
        gyro: GyroUnit,
        mag: MagUnit,
    ) -> Self {
        Self {
            map,
            timing,
            accel,
            gyro,
            mag,
            last_ns: None,
            last_index: None,
            index_gaps: 0,
            repeated: 0,
        }
    }

    /// Converts `rec`, the data row with 0-based index `row`. On error nothing is updated,
    /// so a skipped row does not disturb the checks of the next one.
    // Long on purpose: the per-row hot path reads one field after another in the file's
    // column order and checks each as it goes; splitting it would hide that order and pass
    // the half-built row between helpers for every row of the file.
    #[allow(clippy::too_many_lines)]
    pub fn convert(&mut self, rec: &StringRecord, row: u64) -> Result<Parsed, RowError> {
        let expected = self.map.columns.len();
        if rec.len() != expected {
            return Err(RowError {
                field: None,
                message: format!(
                    "expected {expected} fields ({}), got {}",
                    self.map.names(),
                    rec.len()
                ),
            });
        }
        let field = |i: usize| rec.get(i).unwrap_or("");
        let num = |i: usize| -> Result<f64, RowError> {
            let s = field(i);
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(RowError {
                    field: Some(i),
                    message: format!("expected a finite number, got {s:?}"),
                }),
                Err(_) => Err(RowError {
                    field: Some(i),
                    message: format!("expected a number, got {s:?}"),
                }),
            }
        };
        // Every field in file order, so the first bad one is the one reported.
        let mut accel = [f64::NAN; 3];
        let mut gyro = [f64::NAN; 3];
        let mut mag = [f64::NAN; 3];
        let mut temp_c = None;
        let mut time_ns = None;
        let mut index = None;
        for (i, c) in self.map.columns.iter().enumerate() {
            match *c {
                Column::Accel(a) => accel[a as usize] = self.accel.to_mps2(num(i)?),
                Column::Gyro(a) => gyro[a as usize] = self.gyro.to_radps(num(i)?),
                Column::Mag(a) => mag[a as usize] = self.mag.to_tesla(num(i)?),
                Column::Temp => temp_c = Some(num(i)?),
                Column::Time => {
                    let Timing::Column(unit) = self.timing else {
                        continue;
                    };
                    let s = field(i);
                    time_ns = Some(unit.parse_ns(s).ok_or_else(|| RowError {
                        field: Some(i),
                        message: format!("expected a time in {unit}, got {s:?}"),
                    })?);
                }
                Column::Index => {
                    if !matches!(self.timing, Timing::Index(_)) {
                        continue;
                    }
                    let s = field(i);
                    index = Some(parse_index(s).ok_or_else(|| RowError {
                        field: Some(i),
                        message: format!("expected a non-negative whole sample index, got {s:?}"),
                    })?);
                }
                Column::Label | Column::Ignore => {}
            }
        }
        let label = self.map.label.map(|i| field(i).trim().to_owned());
        let mag_t = self.map.mag.map(|_| mag);

        let (stamp_ns, sequence) = match (self.timing, time_ns, index) {
            (Timing::Column(unit), Some(ns), _) => {
                if let Some(last) = self.last_ns
                    && ns < last
                {
                    let i = self.map.time.unwrap_or(0);
                    return Err(RowError {
                        field: Some(i),
                        message: format!(
                            "time goes backwards: {} {unit} after {} {unit}",
                            field(i),
                            fmt_time(last, unit)
                        ),
                    });
                }
                (ns, row as u32)
            }
            (Timing::Index(rate), _, Some(idx)) => {
                if let Some(last) = self.last_index
                    && idx <= last
                {
                    return Err(RowError {
                        field: self.map.index,
                        message: format!(
                            "sample index does not increase: {idx} after {last} (rows out of \
                             order? name this column `_` in --columns to use the row order \
                             with --rate)"
                        ),
                    });
                }
                (rate_ns(idx, rate), idx as u32)
            }
            (Timing::Rows(rate), _, _) => (rate_ns(row, rate), row as u32),
            _ => {
                return Err(RowError {
                    field: None,
                    message: "internal: the time source has no column".to_owned(),
                });
            }
        };
        if let Some(idx) = index
            && let Some(last) = self.last_index
        {
            self.index_gaps += idx - last - 1;
        }
        if self.last_ns == Some(stamp_ns) {
            self.repeated += 1;
        }
        self.last_ns = Some(stamp_ns);
        if index.is_some() {
            self.last_index = index;
        }
        Ok(Parsed {
            stamp_ns,
            sequence,
            accel_mps2: accel,
            gyro_radps: gyro,
            mag_t,
            temp_c,
            label,
        })
    }
}

/// `round(i * 1e9 / rate)`.
pub fn rate_ns(i: u64, rate_hz: f64) -> i64 {
    (i as f64 * 1e9 / rate_hz).round() as i64
}

fn parse_index(s: &str) -> Option<u64> {
    if let Ok(i) = s.parse::<u64>() {
        return Some(i);
    }
    let v: f64 = s.parse().ok()?;
    (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 1.8e19).then_some(v as u64)
}

fn fmt_time(ns: i64, unit: super::units::TimeUnit) -> String {
    let v = ns as f64 / unit.ns_per_unit() as f64;
    format!("{v}")
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the conversions are exact formulas
mod tests {
    use super::*;
    use crate::import::columns::parse_column_list;

    fn conv(cols: &str, timing: Timing) -> Converter {
        let map = ColumnMap::new(parse_column_list(cols).unwrap()).unwrap();
        Converter::new(
            map,
            timing,
            AccelUnit::G,
            GyroUnit::Dps,
            MagUnit::Microtesla,
        )
    }

    #[test]
    fn converts_and_checks_time() {
        let mut c = conv("t,ax,ay,az,gx,gy,gz", Timing::Column(TimeUnit::Ms));
        let r = StringRecord::from(vec!["10", "0", "0", "1", "180", "0", "0"]);
        let p = c.convert(&r, 0).unwrap();
        assert_eq!(p.stamp_ns, 10_000_000);
        assert_eq!(p.accel_mps2[2], crate::import::units::STANDARD_GRAVITY_MPS2);
        assert_eq!(p.gyro_radps[0], std::f64::consts::PI);
        let back = StringRecord::from(vec!["9", "0", "0", "1", "0", "0", "0"]);
        let e = c.convert(&back, 1).unwrap_err();
        assert_eq!(e.field, Some(0));
        assert!(e.message.contains("backwards"), "{}", e.message);
        let bad = StringRecord::from(vec!["11", "0", "x", "1", "0", "0", "0"]);
        let e = c.convert(&bad, 2).unwrap_err();
        assert_eq!(e.field, Some(2));
        assert_eq!(e.message, "expected a number, got \"x\"");
        let short = StringRecord::from(vec!["11", "0"]);
        assert!(
            c.convert(&short, 3)
                .unwrap_err()
                .message
                .contains("expected 7 fields")
        );
    }

    #[test]
    fn index_gaps_and_order() {
        let mut c = conv("n,ax,ay,az", Timing::Index(100.0));
        let row = |n: &str| StringRecord::from(vec![n, "0", "0", "1"]);
        assert_eq!(c.convert(&row("5"), 0).unwrap().sequence, 5);
        let p = c.convert(&row("8"), 1).unwrap();
        assert_eq!((p.sequence, p.stamp_ns), (8, 80_000_000));
        assert_eq!(c.index_gaps, 2);
        assert!(
            c.convert(&row("8"), 2)
                .unwrap_err()
                .message
                .contains("does not increase")
        );
        assert!(p.gyro_radps[0].is_nan());
    }
}
