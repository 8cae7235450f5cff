//! The report's Z-ratio part of the rig-geometry section: the Z counts per degree that the
//! sessions measured in their plan's `[z_rate]` step (the gyroscope fits carry them,
//! [`Calibration::z_rate`]), each against the rig file's it was recorded with, their
//! inverse-variance mean, and warnings where a session's ratio is more than
//! [`Z_RATE_DISAGREE_SIGMA`] standard errors (its own and the file's together) off the rig
//! file's (the recorder's summary warns the same, [`ZRateRecord::offset_from_file`]), or the
//! sessions disagree with each other.
//!
//! Bounded like the rest of the report: a session counts once however many gyroscope fits
//! carry it (one id kept per session), the table shows the alphabetically first
//! [`crate::bounded::NAMES`] sessions, the mean and the counts cover every session.

use std::collections::{BTreeMap, BTreeSet};

use imurig_core::fit::{Calibration, SessionZRate};
use imurig_schemas::{Z_RATE_DISAGREE_SIGMA, ZRateRecord};

use crate::bounded::{FirstNames, WeightedRunning};
use crate::html::Part;
use crate::table::Table;

/// The sessions' measured Z ratios, reduced as the calibrations are given.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ZRatePool {
    seen: BTreeSet<String>,
    /// The alphabetically first sessions, shown as table rows.
    rows: BTreeMap<String, SessionZRate>,
    /// Inverse-variance mean of the measured counts per degree over every session.
    mean: WeightedRunning,
    /// The rig files' counts per degree (distinct values, as bits).
    configured: BTreeSet<u64>,
    /// Sessions whose ratio disagrees with their rig file's.
    off_file: FirstNames,
    off_file_n: usize,
}

/// A session's measured ratio against its rig file's ([`ZRateRecord::offset_from_file`]):
/// ppm of the file's, and standard errors of both.
fn offset(z: &SessionZRate) -> (f64, f64) {
    ZRateRecord {
        counts_per_degree: z.counts_per_degree,
        std_ppm: z.std_ppm,
        configured: z.configured,
        imus: Vec::new(),
    }
    .offset_from_file(z.configured_std_ppm * 1e-6)
}

impl ZRatePool {
    /// Adds the sessions of one calibration (a session already added changes nothing).
    pub fn add(&mut self, cal: &Calibration) {
        for z in &cal.z_rate {
            if !self.seen.insert(z.session.clone()) {
                continue;
            }
            let std = z.counts_per_degree * z.std_ppm * 1e-6;
            if std > 0.0 && std.is_finite() {
                self.mean.push(z.counts_per_degree, std.powi(-2));
            }
            self.configured.insert(z.configured.to_bits());
            if offset(z).1.abs() > Z_RATE_DISAGREE_SIGMA {
                self.off_file.add(&z.session);
                self.off_file_n += 1;
            }
            self.rows.insert(z.session.clone(), z.clone());
            if self.rows.len() > crate::bounded::NAMES {
                self.rows.pop_last();
            }
        }
    }

    /// Sessions added.
    pub fn len(&self) -> usize {
        self.seen.len()
    }

    /// True before the first session.
    pub fn is_empty(&self) -> bool {
        self.seen.is_empty()
    }

    /// The warnings (empty when every session agrees with its rig file and with the others).
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.off_file_n > 0 {
            let first = self
                .rows
                .values()
                .find(|z| offset(z).1.abs() > Z_RATE_DISAGREE_SIGMA);
            let example = first.map_or_else(String::new, |z| {
                let (ppm, sig) = offset(z);
                format!(
                    " ({}: {:.4} against the file's {:.4}, {ppm:+.0} ppm, {:.1} standard errors)",
                    z.session,
                    z.counts_per_degree,
                    z.configured,
                    sig.abs()
                )
            });
            out.push(format!(
                "{} session(s) measured a Z counts per degree more than {Z_RATE_DISAGREE_SIGMA} \
                 standard errors off the rig file's{example}: their spins used the measured \
                 value; `imurig-capture calibrate-rig --z-rate --write` puts it into the rig \
                 file ({})",
                self.off_file_n,
                self.off_file.describe()
            ));
        }
        let dof = self.seen.len().saturating_sub(1);
        let chi2 = self.mean.sum_sq();
        if self.configured.len() == 1
            && dof > 0
            && chi2 > dof as f64 + Z_RATE_DISAGREE_SIGMA * (2.0 * dof as f64).sqrt()
        {
            out.push(format!(
                "the sessions' measured Z ratios disagree with each other (chi-square {chi2:.1} \
                 for {dof} degrees of freedom): one rig has one gear ratio; check the \
                 [z_rate] steps' notes"
            ));
        }
        out
    }

    /// The part: one row per shown session and the mean over all; `None` without sessions.
    pub fn part(&self) -> Option<Part> {
        if self.is_empty() {
            return None;
        }
        let mut t = Table::new(
            "rig_z_rate",
            "Z counts per degree measured by the sessions",
            &[
                "session",
                "measured [counts/deg]",
                "rig file [counts/deg]",
                "measured - file [ppm]",
                "standard errors",
            ],
        )
        .with_note(format!(
            "Measured by each session's [z_rate] step (docs/RIG_SELF_CALIBRATION.md); +/- one \
             standard error in ppm. The rig file's own standard error counts with the \
             measurement's. Every gyroscope scale of a session inherits its ratio's error (in \
             S_std). {} session(s){}.",
            self.len(),
            if self.len() > self.rows.len() {
                format!(", the first {} shown", self.rows.len())
            } else {
                String::new()
            }
        ));
        for z in self.rows.values() {
            let (ppm, sig) = offset(z);
            t.push(vec![
                z.session.clone(),
                format!("{:.4} +/- {:.1} ppm", z.counts_per_degree, z.std_ppm),
                if z.configured_std_ppm > 0.0 {
                    format!("{:.4} +/- {:.1} ppm", z.configured, z.configured_std_ppm)
                } else {
                    format!("{:.4}", z.configured)
                },
                format!("{ppm:+.1}"),
                format!("{sig:+.1}"),
            ]);
        }
        if self.mean.weight() > 0.0 && self.len() > 1 {
            let m = self.mean.mean();
            let dof = self.len() - 1;
            t.push(vec![
                format!(
                    "mean of {} (chi-square {:.1} / {dof})",
                    self.len(),
                    self.mean.sum_sq()
                ),
                format!("{m:.4} +/- {:.1} ppm", self.mean.std_error() / m * 1e6),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
        Some(Part {
            id: "rig-z-rate".into(),
            title: "Z counts per degree".into(),
            tables: vec![t],
            ..Part::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gyro(zs: &[(&str, f64, f64)]) -> Calibration {
        let json = r#"{"sensor_id":"a","instrument":"gyroscope","range":"250dps","method":"rig",
            "units":"rad/s","convention":"raw = S * ref + b",
            "S":[[1,0,0],[0,1,0],[0,0,1]],"C":[[1,0,0],[0,1,0],[0,0,1]],"b":[0,0,0],
            "S_std":[[0,0,0],[0,0,0],[0,0,0]],"b_std":[0,0,0],"residual_rms":0,
            "windows_used":1,"sessions":[],"software_version":"t","covariance":[]}"#;
        let mut c: Calibration = serde_json::from_str(json).unwrap();
        c.z_rate = zs
            .iter()
            .map(|&(s, cpd, std)| SessionZRate {
                session: s.into(),
                counts_per_degree: cpd,
                std_ppm: std,
                configured: 100.0,
                configured_std_ppm: 0.0,
            })
            .collect();
        c
    }

    #[test]
    fn a_session_counts_once_and_a_ratio_off_the_file_is_a_warning() {
        let mut p = ZRatePool::default();
        // two IMUs' fits of session s1, 5 ppm off at 10 ppm: agrees
        p.add(&gyro(&[("s1", 100.0005, 10.0)]));
        p.add(&gyro(&[("s1", 100.0005, 10.0)]));
        assert_eq!(p.len(), 1);
        assert!(p.warnings().is_empty(), "{:?}", p.warnings());
        // s2 is 1.16 % off (the original rig's gear error) at 10 ppm
        p.add(&gyro(&[("s2", 101.16, 10.0)]));
        let w = p.warnings();
        assert!(
            w.iter()
                .any(|w| w.contains("1 session(s)") && w.contains("s2")),
            "{w:?}"
        );
        // ... and the two sessions disagree with each other
        assert!(
            w.iter().any(|w| w.contains("disagree with each other")),
            "{w:?}"
        );
        let part = p.part().expect("a part");
        let rows = &part.tables[0].rows;
        assert_eq!(rows.len(), 3, "two sessions and the mean");
        assert!(rows[1][3].contains("+11600.0"), "{:?}", rows[1]);
    }

    #[test]
    fn sessions_that_agree_give_no_warning() {
        let mut p = ZRatePool::default();
        for (k, ppm) in [-8.0, 3.0, 11.0, -2.0].iter().enumerate() {
            let name = format!("s{k}");
            p.add(&gyro(&[(&name, 100.0 * (1.0 + ppm * 1e-6), 10.0)]));
        }
        assert!(p.warnings().is_empty(), "{:?}", p.warnings());
        assert!(p.part().is_some());
        assert!(ZRatePool::default().part().is_none());
    }
}
