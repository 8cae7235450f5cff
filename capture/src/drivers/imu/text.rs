//! Generic delimited-text IMU lines: column map and unit scales.
//!
//! A [`TextFormat`] names each field of a line (`t,ax,ay,az,gx,gy,gz`; `_` skips a field;
//! optional `seq`, `mx,my,mz`, `temp`) and the unit of each group:
//! time `s|ms|us|ns`; accelerometer `mps2|g|counts:<LSB per g>`; gyroscope
//! `radps|dps|counts:<LSB per deg/s>`; magnetometer `t|ut|nt|gauss|mgauss` (the full list of
//! spellings, shared with the analyzer's importer, is [`imurig_schemas::units::TextUnit`];
//! the unit types are the importer's too).
//! Lines that do not parse (headers, banners) are rejected with a reason; the stream counts
//! and skips them.

pub use imurig_schemas::units::{AccelUnit, GyroUnit, MagUnit, TimeUnit};

use super::ImuReading;

/// One field of a text line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// Device time.
    Time,
    /// Device sequence number.
    Sequence,
    /// Accelerometer axis 0..3.
    Accel(usize),
    /// Gyroscope axis 0..3.
    Gyro(usize),
    /// Magnetometer axis 0..3.
    Mag(usize),
    /// Temperature, deg C.
    Temperature,
    /// Ignored field.
    Skip,
}

impl Column {
    fn parse(name: &str) -> Option<Self> {
        Some(match name.trim() {
            "t" | "time" => Self::Time,
            "seq" => Self::Sequence,
            "ax" => Self::Accel(0),
            "ay" => Self::Accel(1),
            "az" => Self::Accel(2),
            "gx" => Self::Gyro(0),
            "gy" => Self::Gyro(1),
            "gz" => Self::Gyro(2),
            "mx" => Self::Mag(0),
            "my" => Self::Mag(1),
            "mz" => Self::Mag(2),
            "temp" => Self::Temperature,
            "_" => Self::Skip,
            _ => return None,
        })
    }
}

/// How to read one text line.
#[derive(Debug, Clone, PartialEq)]
pub struct TextFormat {
    /// Field delimiter; `None` splits on commas, semicolons, tabs and spaces.
    pub delimiter: Option<char>,
    /// Field meanings, in order.
    pub columns: Vec<Column>,
    /// Time unit.
    pub time: TimeUnit,
    /// Accelerometer unit.
    pub accel: AccelUnit,
    /// Gyroscope unit.
    pub gyro: GyroUnit,
    /// Magnetometer unit.
    pub mag: MagUnit,
    /// Accelerometer range reported with each sample, g (0 = unknown; saturation is then
    /// not detected).
    pub accel_range_g: u16,
    /// Gyroscope range, deg/s (0 = unknown).
    pub gyro_range_dps: u16,
}

impl TextFormat {
    /// Parse a column map such as `t,ax,ay,az,gx,gy,gz` (commas or spaces between names).
    /// Accelerometer and gyroscope axes must each appear exactly once; the magnetometer
    /// either completely or not at all.
    pub fn parse_columns(map: &str) -> Result<Vec<Column>, String> {
        let mut cols = Vec::new();
        for name in map.split([',', ' ']).filter(|s| !s.trim().is_empty()) {
            let c = Column::parse(name).ok_or_else(|| {
                format!(
                    "unknown column `{name}` (expected t, seq, ax, ay, az, gx, gy, gz, mx, my, mz, temp or _)"
                )
            })?;
            if c != Column::Skip && cols.contains(&c) {
                return Err(format!("column `{name}` appears twice"));
            }
            cols.push(c);
        }
        for (group, make) in [
            ("a", Column::Accel as fn(usize) -> Column),
            ("g", Column::Gyro as fn(usize) -> Column),
        ] {
            for i in 0..3 {
                if !cols.contains(&make(i)) {
                    return Err(format!(
                        "column map `{map}` lacks `{group}{}`",
                        ["x", "y", "z"][i]
                    ));
                }
            }
        }
        let mags = (0..3).filter(|&i| cols.contains(&Column::Mag(i))).count();
        if mags != 0 && mags != 3 {
            return Err(format!(
                "column map `{map}` has {mags} of mx, my, mz; expected 0 or 3"
            ));
        }
        Ok(cols)
    }

    /// Parse one line into a reading; `sequence` is used when there is no `seq` column.
    pub fn parse_line(&self, line: &str, sequence: u32) -> Result<ImuReading, String> {
        let fields: Vec<&str> = match self.delimiter {
            Some(d) => line.trim().split(d).map(str::trim).collect(),
            None => line
                .split([',', ';', '\t', ' '])
                .filter(|s| !s.is_empty())
                .collect(),
        };
        if fields.len() < self.columns.len() {
            return Err(format!(
                "expected {} fields, got {}",
                self.columns.len(),
                fields.len()
            ));
        }
        let mut r = ImuReading {
            device_time_ns: None,
            sequence,
            accel_mps2: [0.0; 3],
            gyro_radps: [0.0; 3],
            mag_t: None,
            temperature_c: None,
            accel_range_g: self.accel_range_g,
            gyro_range_dps: self.gyro_range_dps,
            accel_saturated: false,
            gyro_saturated: false,
        };
        let mut mag = [0.0; 3];
        let mut has_mag = false;
        for (col, text) in self.columns.iter().zip(&fields) {
            if *col == Column::Skip {
                continue;
            }
            let v: f64 = text
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| format!("field `{text}` is not a number"))?;
            match *col {
                Column::Time => {
                    if v < 0.0 {
                        return Err(format!("negative time `{text}`"));
                    }
                    r.device_time_ns = Some((v * self.time.ns_per_unit() as f64).round() as u64);
                }
                Column::Sequence => {
                    r.sequence = u32::try_from(v as i64)
                        .map_err(|_| format!("sequence `{text}` outside u32"))?;
                }
                Column::Accel(i) => r.accel_mps2[i] = self.accel.to_mps2(v),
                Column::Gyro(i) => r.gyro_radps[i] = self.gyro.to_radps(v),
                Column::Mag(i) => {
                    mag[i] = self.mag.to_tesla(v);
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
        let a_full = f64::from(self.accel_range_g) * imurig_schemas::units::STANDARD_GRAVITY_MPS2;
        let g_full = f64::from(self.gyro_range_dps) * imurig_schemas::units::DEG_TO_RAD;
        r.accel_saturated = r.accel_mps2.iter().any(|&a| near(a, a_full));
        r.gyro_saturated = r.gyro_radps.iter().any(|&w| near(w, g_full));
        Ok(r)
    }
}
