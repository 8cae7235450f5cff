//! The one reader of `imurig.noise/1` files (`docs/NOISE.md`; the `noise` command writes
//! them): the same serde model the writer uses ([`imurig_core::noise::json`]), checked once,
//! for the two consumers: the `rig` fit's bias drift (`--noise FILE`, B, K and `tau_c`) and
//! the VIO exports (Kalibr, `OpenVINS`: N and K).
//!
//! Unknown keys are ignored, as the format asks; keys a hand-written file leaves out take
//! their defaults (no `std`: 0; no `density_convention`: unstated, which the fit accepts and
//! the exports, whose `N` depends on it, refuse).

use std::path::{Path, PathBuf};

use imurig_core::noise::json::{self, AxisNoise, NoiseEntry, ParamJson};

use crate::error::{Error, Result, SourceError};

/// The format tag this reader accepts.
pub const FORMAT: &str = json::FORMAT;

/// Axis names in file order.
const AXES: [&str; 3] = ["x", "y", "z"];

/// A read and checked noise file.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its contents.
    pub file: json::NoiseFile,
}

/// The two values a VIO configuration needs for one instrument: the largest axis of each
/// (a conservative single number for the three axes), and the rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstrumentNoise {
    /// max over axes of `N`.
    pub noise_density: f64,
    /// max over axes of `K`, or of its upper bound `K_upper` on an axis that does not
    /// resolve `K` (then [`Self::random_walk_is_bound`]).
    pub random_walk: f64,
    /// True when some axis gave only the upper bound `K_upper`.
    pub random_walk_is_bound: bool,
    /// The entry's sample rate, Hz.
    pub sample_rate_hz: f64,
}

/// `accel` / `gyro` (and the long names) to the canonical name.
fn canonical_instrument(s: &str) -> Option<&'static str> {
    match s {
        "accel" | "accelerometer" => Some("accel"),
        "gyro" | "gyroscope" => Some("gyro"),
        _ => None,
    }
}

fn finite_non_negative(v: &AxisNoise) -> bool {
    let p = |x: Option<ParamJson>| x.is_none_or(|p| p.value.is_finite() && p.value >= 0.0);
    p(v.n)
        && p(v.b)
        && p(v.k)
        && p(v.r)
        && p(v.q)
        && v.k_upper.is_none_or(|k| k.is_finite() && k >= 0.0)
}

impl NoiseFile {
    /// Parses the JSON text of a noise file read from `path`: the format tag, the density
    /// convention when stated, each entry's instrument, every value finite and >= 0.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let mut file: json::NoiseFile =
            serde_json::from_str(text).map_err(|e| Error::NoiseFile {
                path: name.clone(),
                source: SourceError::new(e),
            })?;
        if file.format != FORMAT {
            return Err(Error::invalid(&name, "format imurig.noise/1", file.format));
        }
        if !file.density_convention.is_empty() && file.density_convention != json::TWO_SIDED {
            return Err(Error::invalid(
                &name,
                "density_convention two-sided",
                &file.density_convention,
            ));
        }
        for e in &mut file.entries {
            let Some(inst) = canonical_instrument(&e.instrument) else {
                return Err(Error::invalid(
                    &name,
                    "instrument accel or gyro",
                    &e.instrument,
                ));
            };
            inst.clone_into(&mut e.instrument);
            if !e.axes.values().all(finite_non_negative) {
                return Err(Error::invalid(
                    &name,
                    "noise values finite and >= 0",
                    format!("{} {} {}", e.sensor, e.instrument, e.range),
                ));
            }
        }
        Ok(Self {
            path: path.to_owned(),
            file,
        })
    }

    /// Reads and parses `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::NoiseFile {
            path: path.display().to_string(),
            source: SourceError::new(e),
        })?;
        Self::parse(&text, path)
    }

    /// Its `source` (`allan`, `datasheet`, `truth`), when stated.
    pub fn source(&self) -> Option<&str> {
        Some(self.file.source.as_str()).filter(|s| !s.is_empty())
    }

    /// The entries of `sensor`'s `instrument` (`accel` | `gyro`).
    fn entries_of(&self, sensor: &str, instrument: &str) -> Vec<&NoiseEntry> {
        self.file
            .entries
            .iter()
            .filter(|e| e.sensor == sensor && e.instrument == instrument)
            .collect()
    }

    /// The entry of `sensor`'s `instrument` at exactly `range`, if any (the fit's lookup:
    /// each fit is of one range).
    pub fn entry_at(&self, sensor: &str, instrument: &str, range: f64) -> Option<&NoiseEntry> {
        self.entries_of(sensor, instrument)
            .into_iter()
            .find(|e| (e.range - range).abs() < 1e-9)
    }

    /// The VIO noise of `sensor`'s `instrument` (`accel` | `gyro`). `range` picks among
    /// several ranges; with one entry it is not needed. Every axis must resolve `N` and `K`
    /// (or state `K_upper`); the convention must be stated two-sided.
    pub fn instrument(
        &self,
        sensor: &str,
        instrument: &str,
        range: Option<f64>,
    ) -> Result<InstrumentNoise> {
        let what = format!("noise file {}: {sensor} {instrument}", self.path.display());
        if self.file.density_convention != json::TWO_SIDED {
            return Err(Error::invalid(
                &what,
                "density_convention two-sided (the noise density depends on it)",
                "not stated",
            ));
        }
        let all = self.entries_of(sensor, instrument);
        let picked: Vec<&NoiseEntry> = match range {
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
        let mut out = InstrumentNoise {
            noise_density: 0.0,
            random_walk: 0.0,
            random_walk_is_bound: false,
            sample_rate_hz: entry.sample_rate_hz,
        };
        for axis in AXES {
            let a = entry
                .axes
                .get(axis)
                .ok_or_else(|| Error::invalid(&what, "axes x, y and z", format!("no {axis}")))?;
            let positive = |v: f64, key: &str| -> Result<f64> {
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(Error::invalid(
                        &format!("{what}: axis {axis} {key}"),
                        "a finite value > 0",
                        v,
                    ))
                }
            };
            let n = a.n.ok_or_else(|| {
                Error::invalid(
                    &format!("{what}: axis {axis} N"),
                    "a resolved value",
                    "null",
                )
            })?;
            out.noise_density = out.noise_density.max(positive(n.value, "N")?);
            let k = match (a.k, a.k_upper) {
                (Some(k), _) => positive(k.value, "K")?,
                (None, Some(upper)) => {
                    out.random_walk_is_bound = true;
                    positive(upper, "K_upper")?
                }
                (None, None) => {
                    return Err(Error::invalid(
                        &format!("{what}: axis {axis} K"),
                        "a resolved value or its bound K_upper (record longer for K, the rate random walk)",
                        "null",
                    ));
                }
            };
            out.random_walk = out.random_walk.max(k);
        }
        if !(out.sample_rate_hz.is_finite() && out.sample_rate_hz > 0.0) {
            return Err(Error::invalid(
                &what,
                "sample_rate_hz > 0",
                out.sample_rate_hz,
            ));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = r#"{
      "format": "imurig.noise/1", "density_convention": "two-sided", "future_key": 1,
      "entries": [
        {"sensor": "a", "instrument": "gyroscope", "range": 250.0, "sample_rate_hz": 100.0,
         "axes": {
           "x": {"N": {"value": 2e-4}, "K": null, "K_upper": 3e-6},
           "y": {"N": {"value": 1e-4, "std": 1e-6}, "K": {"value": 1e-6}},
           "z": {"N": {"value": 1e-4}, "K": {"value": 2e-6}, "extra": true}}}
      ]}"#;

    #[test]
    fn the_vio_values_are_the_largest_axis_and_a_bound_is_flagged() {
        let f = NoiseFile::parse(TEXT, Path::new("n.json")).unwrap();
        let g = f.instrument("a", "gyro", None).unwrap();
        assert!((g.noise_density - 2e-4).abs() < 1e-18);
        assert!((g.random_walk - 3e-6).abs() < 1e-18 && g.random_walk_is_bound);
        assert!(f.entry_at("a", "gyro", 250.0).is_some());
        assert!(f.entry_at("a", "gyro", 500.0).is_none());
        assert!(f.instrument("a", "accel", None).is_err());
    }

    #[test]
    fn refuses_other_formats_conventions_and_negative_values() {
        let p = Path::new("n.json");
        assert!(NoiseFile::parse(r#"{"format": "imurig.noise/2"}"#, p).is_err());
        let one = r#"{"format": "imurig.noise/1", "density_convention": "one-sided"}"#;
        assert!(NoiseFile::parse(one, p).is_err());
        assert!(NoiseFile::parse("not json", p).is_err());
        let neg = r#"{"format": "imurig.noise/1", "entries": [{"sensor": "a",
            "instrument": "accel", "range": 2, "axes": {"x": {"B": {"value": -1}}}}]}"#;
        assert!(NoiseFile::parse(neg, p).is_err());
        // no convention stated: the fit may read it, the VIO exports may not
        let unstated = TEXT.replace(r#""density_convention": "two-sided","#, "");
        let f = NoiseFile::parse(&unstated, p).unwrap();
        let err = f.instrument("a", "gyro", None).unwrap_err().to_string();
        assert!(err.contains("two-sided"), "{err}");
    }
}
