//! Reading the `imurig.noise/1` file of `docs/NOISE.md` (written by the `noise` command) for
//! the exports that need noise values ([`super::kalibr`], [`super::openvins`]).
//!
//! Only what those exports use is read: per entry the sensor, instrument (`accel` | `gyro`),
//! range, sample rate and, per axis, `N` (white noise density, two-sided) and `K` (rate
//! random walk). Unknown keys are ignored, as the format asks.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use crate::error::{Error, Result};

/// The format tag this reader accepts.
pub const FORMAT: &str = "imurig.noise/1";

/// A parameter: `{"value": x, "std": s}`, or `null` when not resolved.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Param {
    /// Value, SI.
    pub value: f64,
    /// Its standard deviation.
    #[serde(default)]
    pub std: Option<f64>,
}

/// One axis of an entry.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
pub struct Axis {
    /// White noise density (two-sided), u/sqrt(Hz).
    #[serde(rename = "N", default)]
    pub n: Option<Param>,
    /// Rate random walk, u*sqrt(Hz).
    #[serde(rename = "K", default)]
    pub k: Option<Param>,
}

/// One sensor, instrument and range.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Entry {
    /// Sensor id.
    pub sensor: String,
    /// `accel` or `gyro`.
    pub instrument: String,
    /// Full scale in the instrument's unit (g, deg/s).
    pub range: f64,
    /// Output data rate, Hz.
    pub sample_rate_hz: f64,
    /// `x`, `y`, `z`.
    pub axes: BTreeMap<String, Axis>,
}

/// A noise file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct NoiseFile {
    /// [`FORMAT`].
    pub format: String,
    /// Must be `two-sided`.
    pub density_convention: String,
    /// The entries.
    pub entries: Vec<Entry>,
}

/// The two values a VIO configuration needs for one instrument: the largest axis of each
/// (a conservative single number for the three axes), and the rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstrumentNoise {
    /// max over axes of `N`.
    pub noise_density: f64,
    /// max over axes of `K`.
    pub random_walk: f64,
    /// The entry's sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl NoiseFile {
    /// Reads and checks a noise file.
    pub fn read(path: &Path) -> Result<Self> {
        let what = format!("noise file {}", path.display());
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::invalid(&what, "a readable file", e))?;
        let f: Self = serde_json::from_str(&text)
            .map_err(|e| Error::invalid(&what, "an imurig.noise/1 JSON (see docs/NOISE.md)", e))?;
        if f.format != FORMAT {
            return Err(Error::invalid(
                &what,
                &format!("format {FORMAT}"),
                &f.format,
            ));
        }
        if f.density_convention != "two-sided" {
            return Err(Error::invalid(
                &what,
                "density_convention two-sided",
                &f.density_convention,
            ));
        }
        Ok(f)
    }

    /// The noise of `sensor`'s `instrument` (`accel` | `gyro`). `range` picks among several
    /// ranges; with one entry it is not needed.
    pub fn instrument(
        &self,
        sensor: &str,
        instrument: &str,
        range: Option<f64>,
    ) -> Result<InstrumentNoise> {
        let what = format!("noise file: {sensor} {instrument}");
        let all: Vec<&Entry> = self
            .entries
            .iter()
            .filter(|e| e.sensor == sensor && e.instrument == instrument)
            .collect();
        let picked: Vec<&Entry> = match range {
            Some(r) if all.len() > 1 => all
                .iter()
                .copied()
                .filter(|e| (e.range - r).abs() < 1e-9)
                .collect(),
            _ => all.clone(),
        };
        let entry = match picked.as_slice() {
            [one] => *one,
            [] => {
                return Err(Error::invalid(
                    &what,
                    "an entry for this sensor and instrument",
                    "none",
                ));
            }
            many => {
                let ranges: Vec<String> = many.iter().map(|e| e.range.to_string()).collect();
                return Err(Error::invalid(
                    &what,
                    "one entry (the calibration's range picks its own instrument's)",
                    format!("ranges {}", ranges.join(", ")),
                ));
            }
        };
        let mut n = 0.0_f64;
        let mut k = 0.0_f64;
        for axis in ["x", "y", "z"] {
            let a = entry
                .axes
                .get(axis)
                .ok_or_else(|| Error::invalid(&what, "axes x, y and z", format!("no {axis}")))?;
            let get = |p: Option<Param>, key: &str| -> Result<f64> {
                match p {
                    Some(p) if p.value.is_finite() && p.value > 0.0 => Ok(p.value),
                    Some(p) => Err(Error::invalid(
                        &format!("{what}: axis {axis} {key}"),
                        "a finite value > 0",
                        p.value,
                    )),
                    None => Err(Error::invalid(
                        &format!("{what}: axis {axis} {key}"),
                        "a resolved value (record longer for K, the rate random walk)",
                        "null",
                    )),
                }
            };
            n = n.max(get(a.n, "N")?);
            k = k.max(get(a.k, "K")?);
        }
        Ok(InstrumentNoise {
            noise_density: n,
            random_walk: k,
            sample_rate_hz: entry.sample_rate_hz,
        })
    }
}
