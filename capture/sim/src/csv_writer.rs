//! The text-IMU line format on the simulator side: samples written as delimited text lines
//! in the column map and units of a [`CsvConfig`]. Its own module so that the rig
//! configuration can check a CSV map without importing the IMU device.

use std::fmt::Write as _;

use imurig_protocol::irf1::ImuFrame;
use imurig_rig::CsvConfig;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Field {
    Time,
    Seq,
    Accel(usize),
    Gyro(usize),
    Mag(usize),
    Temp,
    Skip,
}

/// Writes samples as delimited text lines in the column map and units of a
/// [`CsvConfig`] (the same keys the text-IMU driver reads).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvWriter {
    fields: Vec<Field>,
    delimiter: String,
    time_per_us: f64,
    accel_per_mps2: f64,
    gyro_per_radps: f64,
    mag_per_t: f64,
}

fn counts_unit(unit: &str) -> Option<f64> {
    unit.strip_prefix("counts:")?.trim().parse().ok()
}

impl CsvWriter {
    /// A writer for `cfg`; an error names the unsupported column or unit.
    pub fn new(cfg: &CsvConfig) -> Result<Self, String> {
        let fields = cfg
            .columns
            .split(',')
            .map(|c| match c.trim() {
                "t" | "time" => Ok(Field::Time),
                "seq" => Ok(Field::Seq),
                "ax" => Ok(Field::Accel(0)),
                "ay" => Ok(Field::Accel(1)),
                "az" => Ok(Field::Accel(2)),
                "gx" => Ok(Field::Gyro(0)),
                "gy" => Ok(Field::Gyro(1)),
                "gz" => Ok(Field::Gyro(2)),
                "mx" => Ok(Field::Mag(0)),
                "my" => Ok(Field::Mag(1)),
                "mz" => Ok(Field::Mag(2)),
                "temp" => Ok(Field::Temp),
                "_" => Ok(Field::Skip),
                other => Err(format!("unknown column `{other}`")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let time_per_us = match cfg.time_unit.as_str() {
            "s" => 1e-6,
            "ms" => 1e-3,
            "us" => 1.0,
            "ns" => 1e3,
            u => return Err(format!("time_unit `{u}`")),
        };
        let g0 = imurig_protocol::irf1::STANDARD_GRAVITY_MPS2;
        let accel_per_mps2 = match cfg.accel_unit.as_str() {
            "mps2" => 1.0,
            "g" => 1.0 / g0,
            u => counts_unit(u)
                .map(|lsb| lsb / g0)
                .ok_or(format!("accel_unit `{u}`"))?,
        };
        let gyro_per_radps = match cfg.gyro_unit.as_str() {
            "radps" => 1.0,
            "dps" => 180.0 / std::f64::consts::PI,
            u => counts_unit(u)
                .map(|lsb| lsb * 180.0 / std::f64::consts::PI)
                .ok_or(format!("gyro_unit `{u}`"))?,
        };
        let mag_per_t = match cfg.mag_unit.as_str() {
            "t" => 1.0,
            "ut" => 1e6,
            "nt" => 1e9,
            "gauss" => 1e4,
            u => return Err(format!("mag_unit `{u}`")),
        };
        Ok(Self {
            fields,
            delimiter: cfg.delimiter.clone().unwrap_or_else(|| ",".into()),
            time_per_us,
            accel_per_mps2,
            gyro_per_radps,
            mag_per_t,
        })
    }

    /// Append the line for `frame` (nominal conversion; magnetometer at `mag_t_per_count`,
    /// 0 when absent) to `out`, ending in `\r\n`.
    pub fn write_line(&self, frame: &ImuFrame, mag_t_per_count: f64, out: &mut String) {
        let a = frame.accel_mps2();
        let g = frame.gyro_radps();
        let has_mag = frame.flags & imurig_protocol::irf1::FLAG_MAG != 0;
        for (i, f) in self.fields.iter().enumerate() {
            if i > 0 {
                out.push_str(&self.delimiter);
            }
            let _ = match *f {
                Field::Time => write!(out, "{:.3}", frame.device_time_us as f64 * self.time_per_us),
                Field::Seq => write!(out, "{}", frame.seq),
                Field::Accel(k) => write!(out, "{:.6}", a[k] * self.accel_per_mps2),
                Field::Gyro(k) => write!(out, "{:.7}", g[k] * self.gyro_per_radps),
                Field::Mag(k) => {
                    let t = if has_mag {
                        f64::from(frame.mag[k]) * mag_t_per_count
                    } else {
                        0.0
                    };
                    write!(out, "{:.4}", t * self.mag_per_t)
                }
                Field::Temp => write!(out, "{:.2}", f64::from(frame.temperature_centi_c) / 100.0),
                Field::Skip => write!(out, "0"),
            };
        }
        out.push_str("\r\n");
    }
}
