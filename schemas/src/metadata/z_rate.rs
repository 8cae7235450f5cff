//! The `imurig.z_rate` record: the Z ratio a session measured in its plan's `[z_rate]` step.

use super::{MetadataMap, keys, names, parse, put};
use crate::error::{Error, Result};

/// `imurig.z_rate`: the Z ratio the session measured ([`names::Z_RATE`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ZRateRecord {
    /// [`keys::z_rate::COUNTS_PER_DEGREE`].
    pub counts_per_degree: f64,
    /// [`keys::z_rate::STD_PPM`].
    pub std_ppm: f64,
    /// [`keys::z_rate::CONFIGURED`].
    pub configured: f64,
    /// [`keys::z_rate::IMUS`].
    pub imus: Vec<String>,
}

impl ZRateRecord {
    /// As a metadata map.
    pub fn to_map(&self) -> MetadataMap {
        use keys::z_rate as k;
        let mut m = MetadataMap::new();
        put(&mut m, k::COUNTS_PER_DEGREE, self.counts_per_degree);
        put(&mut m, k::STD_PPM, self.std_ppm);
        put(&mut m, k::CONFIGURED, self.configured);
        put(&mut m, k::IMUS, self.imus.join(","));
        m
    }

    /// From a metadata map: counts per degree finite and > 0, the standard error finite and
    /// >= 0.
    pub fn from_map(m: &MetadataMap) -> Result<Self> {
        use keys::z_rate as k;
        let r = names::Z_RATE;
        let checked = |key: &str, ok: fn(f64) -> bool, want: &str| -> Result<f64> {
            let v: f64 = parse(m, r, key)?;
            if ok(v) {
                Ok(v)
            } else {
                Err(Error::Metadata {
                    path: None,
                    record: r.to_owned(),
                    key: key.to_owned(),
                    message: format!("expected {want}, got {v}"),
                })
            }
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        Ok(Self {
            counts_per_degree: checked(k::COUNTS_PER_DEGREE, positive, "a finite number > 0")?,
            std_ppm: checked(
                k::STD_PPM,
                |v| v.is_finite() && v >= 0.0,
                "a finite number >= 0",
            )?,
            configured: checked(k::CONFIGURED, positive, "a finite number > 0")?,
            imus: m
                .get(k::IMUS)
                .map(|v| {
                    v.split(',')
                        .filter(|s| !s.is_empty())
                        .map(str::to_owned)
                        .collect()
                })
                .unwrap_or_default(),
        })
    }
}
