//! The delimited-text IMU line format: which field of a line is what ([`Column`]) and the
//! unit of each group ([`TextFormat`]).
//!
//! A column map names each field of a line (`t,ax,ay,az,gx,gy,gz`; `_` skips a field;
//! optional `seq`, `mx,my,mz`, `temp`); units are time `s|ms|us|ns`, accelerometer
//! `mps2|g|counts:<LSB per g>`, gyroscope `radps|dps|counts:<LSB per deg/s>`, magnetometer
//! `t|ut|nt|gauss|mgauss` (the spellings are [`imurig_units`]'). The rig file describes a
//! stream with it (the rig crate builds a [`TextFormat`] from a `[imus.csv]` table), and the
//! drivers read lines with it.

pub use imurig_units::{AccelUnit, GyroUnit, MagUnit, TimeUnit};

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
}
