//! The `noise.json` file (`imurig.noise/1`, docs/NOISE.md) as serde types: what the `noise`
//! command writes, the simulator's truth embeds per range, and the fit reads.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::fit::{NoiseFit, Param};

/// The format tag.
pub const FORMAT: &str = "imurig.noise/1";

/// The only density convention imurig writes.
pub const TWO_SIDED: &str = "two-sided";

/// A parameter and its standard error, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParamJson {
    /// Value.
    pub value: f64,
    /// Standard error (0 for a truth; 0 when a file leaves it out).
    #[serde(default)]
    pub std: f64,
}

impl From<Param> for ParamJson {
    fn from(p: Param) -> Self {
        Self {
            value: p.value,
            std: p.std,
        }
    }
}

/// The noise of one axis; `None` (JSON `null`) for a term not resolved or not present.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct AxisNoise {
    /// White noise, u/sqrt(Hz), two-sided.
    #[serde(rename = "N")]
    pub n: Option<ParamJson>,
    /// Bias instability, u.
    #[serde(rename = "B")]
    pub b: Option<ParamJson>,
    /// Rate random walk, u*sqrt(Hz).
    #[serde(rename = "K")]
    pub k: Option<ParamJson>,
    /// Upper bound on `K` where the curve does not resolve it (`null` otherwise), u*sqrt(Hz).
    #[serde(rename = "K_upper", default)]
    pub k_upper: Option<f64>,
    /// Rate ramp, u/s.
    #[serde(rename = "R")]
    pub r: Option<ParamJson>,
    /// Quantization, u*s.
    #[serde(rename = "Q")]
    pub q: Option<ParamJson>,
    /// Bias correlation time, s.
    pub tau_c_s: Option<f64>,
}

impl From<&NoiseFit> for AxisNoise {
    fn from(f: &NoiseFit) -> Self {
        Self {
            n: f.n.map(Into::into),
            b: f.b.map(Into::into),
            k: f.k.map(Into::into),
            k_upper: f.k_upper,
            r: f.r.map(Into::into),
            q: f.q.map(Into::into),
            tau_c_s: f.tau_c_s,
        }
    }
}

/// One sensor, instrument and range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseEntry {
    /// Sensor id.
    pub sensor: String,
    /// `accel` or `gyro`.
    pub instrument: String,
    /// Full scale in the instrument's unit (g, deg/s).
    pub range: f64,
    /// Sample rate, Hz (0 when a file leaves it out).
    #[serde(default)]
    pub sample_rate_hz: f64,
    /// Length of the data used, s (0 when a file leaves it out).
    #[serde(default)]
    pub duration_s: f64,
    /// `x`, `y`, `z`.
    #[serde(default)]
    pub axes: BTreeMap<String, AxisNoise>,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseFile {
    /// [`FORMAT`].
    pub format: String,
    /// [`TWO_SIDED`] (empty when a file leaves it out).
    #[serde(default)]
    pub density_convention: String,
    /// `accel` -> `m/s^2`, `gyro` -> `rad/s`.
    #[serde(default)]
    pub units: BTreeMap<String, String>,
    /// `allan`, `datasheet` or `truth` (empty when a file leaves it out).
    #[serde(default)]
    pub source: String,
    /// The entries.
    #[serde(default)]
    pub entries: Vec<NoiseEntry>,
}

impl NoiseFile {
    /// An empty file of `source` with the format, convention and units filled in.
    pub fn new(source: &str) -> Self {
        Self {
            format: FORMAT.to_owned(),
            density_convention: TWO_SIDED.to_owned(),
            units: [("accel", "m/s^2"), ("gyro", "rad/s")]
                .into_iter()
                .map(|(a, b)| (a.to_owned(), b.to_owned()))
                .collect(),
            source: source.to_owned(),
            entries: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unresolved_terms_are_null_and_keys_follow_the_contract() {
        let mut f = NoiseFile::new("allan");
        let mut axes = BTreeMap::new();
        axes.insert(
            "x".to_owned(),
            AxisNoise {
                n: Some(ParamJson {
                    value: 1e-4,
                    std: 1e-6,
                }),
                ..AxisNoise::default()
            },
        );
        f.entries.push(NoiseEntry {
            sensor: "a".into(),
            instrument: "gyro".into(),
            range: 250.0,
            sample_rate_hz: 100.0,
            duration_s: 10.0,
            axes,
        });
        let v = serde_json::to_value(&f).unwrap_or_default();
        assert_eq!(v["format"], "imurig.noise/1");
        assert_eq!(v["density_convention"], "two-sided");
        let x = &v["entries"][0]["axes"]["x"];
        assert_eq!(x["N"]["value"], 1e-4);
        assert!(x["B"].is_null() && x["Q"].is_null() && x["tau_c_s"].is_null());
        assert!(x["K_upper"].is_null());
    }
}
