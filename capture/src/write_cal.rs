//! Write-back: calibrations (the analyzer's fit JSON files) into the sensors' own memory.
//!
//! The procedure, the same for every device that offers
//! [`CalibrationMemory`](crate::drivers::imu::CalibrationMemory): check each file against
//! the rig (sensor id known, range offered, units those of the instrument, finite values),
//! then per sensor write every bank, read every bank back and compare the bit patterns
//! exactly (the device's number format is `f32`; the comparison is against the values
//! rounded to it), and only when all match store them and switch the on-board correction on.
//! A mismatch stores nothing on that sensor and is an error naming the register.
//! Devices that cannot store a calibration are refused with what to do instead.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::config::RigConfig;
use crate::drivers::imu::{CalibrationMemory, ImuSource, Instrument};
use crate::error::{Error, Result};
use crate::protocol::calreg::{self, BANK_LEN};

/// What a fit file holds that write-back needs (other keys are ignored).
#[derive(Debug, Clone, Deserialize)]
struct FitFile {
    sensor_id: String,
    instrument: String,
    range: String,
    units: String,
    #[serde(rename = "C")]
    c: [[f64; 3]; 3],
    b: [f64; 3],
}

/// One bank to write: a sensor's calibration for one instrument and range.
#[derive(Debug, Clone, PartialEq)]
pub struct BankWrite {
    /// The fit file it came from.
    pub source: PathBuf,
    /// Sensor id.
    pub sensor: String,
    /// Instrument.
    pub instrument: Instrument,
    /// Range, g or deg/s.
    pub range: u16,
    /// Register values as the device stores them (`C` row-major, then `b` in SI).
    pub values: [f32; BANK_LEN as usize],
}

impl BankWrite {
    /// `2g` / `250dps`.
    pub fn range_label(&self) -> String {
        match self.instrument {
            Instrument::Accel => format!("{}g", self.range),
            Instrument::Gyro => format!("{}dps", self.range),
        }
    }
}

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::Config {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads a fit file and checks it against `rig`.
pub fn load_fit(path: &Path, rig: &RigConfig) -> Result<BankWrite> {
    let text = std::fs::read_to_string(path).map_err(|e| bad(path, e.to_string()))?;
    let f: FitFile = serde_json::from_str(&text)
        .map_err(|e| bad(path, format!("not a calibration result (fit JSON): {e}")))?;
    let (instrument, unit, suffix) = match f.instrument.as_str() {
        "accelerometer" => (Instrument::Accel, "m/s^2", "g"),
        "gyroscope" => (Instrument::Gyro, "rad/s", "dps"),
        other => {
            return Err(bad(
                path,
                format!("instrument {other:?} cannot be written back (accelerometer or gyroscope)"),
            ));
        }
    };
    if f.units != unit {
        return Err(bad(
            path,
            format!(
                "{} values are in {:?}; write-back needs {unit}",
                f.instrument, f.units
            ),
        ));
    }
    let range: u16 = f
        .range
        .strip_suffix(suffix)
        .and_then(|r| r.parse().ok())
        .ok_or_else(|| {
            bad(
                path,
                format!(
                    "range {:?}: expected a number followed by {suffix}",
                    f.range
                ),
            )
        })?;
    let spec = rig.imu(&f.sensor_id).ok_or_else(|| {
        let known: Vec<&str> = rig.imu_specs.iter().map(|s| s.id.as_str()).collect();
        bad(
            path,
            format!(
                "sensor {:?} is not in rig {} (its IMUs: {})",
                f.sensor_id,
                rig.name,
                known.join(", ")
            ),
        )
    })?;
    let offered = match instrument {
        Instrument::Accel => &spec.accel_ranges_g,
        Instrument::Gyro => &spec.gyro_ranges_dps,
    };
    if !offered.contains(&range) {
        return Err(bad(
            path,
            format!(
                "sensor {} offers no {} range {} (it offers {offered:?})",
                f.sensor_id, f.instrument, f.range
            ),
        ));
    }
    if !f.c.iter().flatten().chain(&f.b).all(|v| v.is_finite()) {
        return Err(bad(path, "C or b holds a value that is not finite"));
    }
    if let Some(i) = (0..3).find(|&i| f.c[i][i] <= 0.0) {
        return Err(bad(
            path,
            format!(
                "C[{i}][{i}] = {} is not positive: a flipped or dead axis must not be written",
                f.c[i][i]
            ),
        ));
    }
    let values = calreg::bank_values(&f.c, &f.b);
    if values.iter().any(|v| !v.is_finite()) {
        return Err(bad(path, "C or b does not fit the device's f32 registers"));
    }
    Ok(BankWrite {
        source: path.to_path_buf(),
        sensor: f.sensor_id,
        instrument,
        range,
        values,
    })
}

/// Loads every file; two files for the same sensor, instrument and range are refused.
pub fn load_fits(paths: &[PathBuf], rig: &RigConfig) -> Result<Vec<BankWrite>> {
    let mut seen: BTreeMap<(String, Instrument, u16), PathBuf> = BTreeMap::new();
    let mut out = Vec::new();
    for p in paths {
        let w = load_fit(p, rig)?;
        let key = (w.sensor.clone(), w.instrument, w.range);
        if let Some(first) = seen.insert(key, p.clone()) {
            return Err(bad(
                p,
                format!(
                    "{} {} {} is also in {}: give one calibration per bank",
                    w.sensor,
                    w.instrument,
                    w.range_label(),
                    first.display()
                ),
            ));
        }
        out.push(w);
    }
    Ok(out)
}

/// The commands a write would send, one line each (for `--dry-run`).
pub fn render_dry_run(writes: &[BankWrite]) -> String {
    let mut s = String::new();
    for w in writes {
        let _ = writeln!(
            s,
            "{} {} {} (from {}):",
            w.sensor,
            w.instrument,
            w.range_label(),
            w.source.display()
        );
        for (reg, v) in (0u8..).zip(&w.values) {
            let name = if reg < 9 {
                format!("C[{}][{}]", reg / 3, reg % 3)
            } else {
                format!("b[{}]", reg - 9)
            };
            let cmd = calreg::write_command(w.instrument, w.range, reg, *v);
            let _ = writeln!(s, "  {cmd:<22} {name:<8} = {v:e}");
        }
    }
    let sensors: std::collections::BTreeSet<&str> =
        writes.iter().map(|w| w.sensor.as_str()).collect();
    let _ = writeln!(
        s,
        "then per sensor: read every register back (CR), compare, store (CS), apply (CE1); \
         {} bank(s) on {} sensor(s)",
        writes.len(),
        sensors.len()
    );
    s
}

/// What was written on one sensor.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorWritten {
    /// Sensor id.
    pub sensor: String,
    /// Banks written, verified, stored and applied (`2g`, `250dps`, ...).
    pub banks: Vec<String>,
}

fn memory<'a>(sensor: &str, src: &'a mut dyn ImuSource) -> Result<&'a mut dyn CalibrationMemory> {
    src.calibration_memory()
        .ok_or_else(|| Error::NoCalibrationMemory {
            sensor: sensor.to_string(),
        })
}

/// Writes, reads back, compares, stores and enables; sensor by sensor.
pub fn write_all(
    imus: &mut BTreeMap<String, Box<dyn ImuSource>>,
    writes: &[BankWrite],
) -> Result<Vec<SensorWritten>> {
    let mut by_sensor: BTreeMap<&str, Vec<&BankWrite>> = BTreeMap::new();
    for w in writes {
        by_sensor.entry(w.sensor.as_str()).or_default().push(w);
    }
    let open = |imus: &mut BTreeMap<String, Box<dyn ImuSource>>, sensor: &str| -> Result<()> {
        let src = imus.get_mut(sensor).ok_or_else(|| Error::NoOpenDriver {
            sensor: sensor.to_string(),
        })?;
        memory(sensor, src.as_mut()).map(|_| ())
    };
    // Every sensor must be able to take its calibration before anything is written.
    for sensor in by_sensor.keys() {
        open(imus, sensor)?;
    }
    let mut done = Vec::new();
    for (sensor, banks) in by_sensor {
        let src = imus.get_mut(sensor).ok_or_else(|| Error::NoOpenDriver {
            sensor: sensor.to_string(),
        })?;
        let mem = memory(sensor, src.as_mut())?;
        for w in &banks {
            mem.write_bank(w.instrument, w.range, &w.values)?;
        }
        for w in &banks {
            let back = mem.read_bank(w.instrument, w.range)?;
            if let Some(reg) =
                (0..w.values.len()).find(|&i| back[i].to_bits() != w.values[i].to_bits())
            {
                return Err(Error::Protocol {
                    device: sensor.to_string(),
                    message: format!(
                        "read-back of {} {} register {reg} differs: wrote {:08X} ({:e}), read \
                         {:08X} ({:e}); nothing stored on this sensor, write again",
                        w.instrument,
                        w.range_label(),
                        w.values[reg].to_bits(),
                        w.values[reg],
                        back[reg].to_bits(),
                        back[reg]
                    ),
                });
            }
        }
        mem.store()?;
        mem.enable(true)?;
        done.push(SensorWritten {
            sensor: sensor.to_string(),
            banks: banks.iter().map(|w| w.range_label()).collect(),
        });
    }
    Ok(done)
}
