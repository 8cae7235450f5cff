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

/// Beyond this many standard errors a measured Z ratio and the rig file's disagree (the
/// recorder's summary and the report warn).
pub const Z_RATE_DISAGREE_SIGMA: f64 = 3.0;

impl ZRateRecord {
    /// How far the measured ratio is from the rig file's (`configured`): in ppm of the file's,
    /// and in standard errors of both together (the measurement's `std_ppm` and the file's
    /// relative standard error `file_rel_std`, 0 when it states none).
    pub fn offset_from_file(&self, file_rel_std: f64) -> (f64, f64) {
        let ppm = (self.counts_per_degree / self.configured - 1.0) * 1e6;
        let sigma_ppm = self.std_ppm.hypot(file_rel_std.max(0.0) * 1e6);
        (ppm, ppm / sigma_ppm.max(f64::MIN_POSITIVE))
    }

    /// True when the measured ratio and the rig file's disagree by more than
    /// [`Z_RATE_DISAGREE_SIGMA`] standard errors ([`Self::offset_from_file`]).
    pub fn disagrees_with_file(&self, file_rel_std: f64) -> bool {
        self.offset_from_file(file_rel_std).1.abs() > Z_RATE_DISAGREE_SIGMA
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(cpd: f64, std_ppm: f64) -> ZRateRecord {
        ZRateRecord {
            counts_per_degree: cpd,
            std_ppm,
            configured: 100.0,
            imus: vec!["a".into()],
        }
    }

    #[test]
    fn the_offset_from_the_file_counts_both_standard_errors() {
        // 100 ppm off, 10 ppm standard error, the file states none: 10 sigma.
        let (ppm, z) = record(100.01, 10.0).offset_from_file(0.0);
        assert!(
            (ppm - 100.0).abs() < 1e-6 && (z - 10.0).abs() < 1e-6,
            "{ppm} {z}"
        );
        assert!(record(100.01, 10.0).disagrees_with_file(0.0));
        // The file states 50 ppm: sqrt(10^2 + 50^2) = 51 ppm, under 2 sigma.
        assert!(!record(100.01, 10.0).disagrees_with_file(50e-6));
        // 20 ppm off at 10 ppm: 2 sigma.
        assert!(!record(100.002, 10.0).disagrees_with_file(0.0));
    }
}
