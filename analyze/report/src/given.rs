//! Calibrations given to the report (calibration JSONs of `imurig-analyze fit`), reduced as
//! they are read to what the report uses of them, so that the memory of a report over any
//! number of fit results is bounded by its number of groups, not of results.
//!
//! Per group (sensor, instrument, range) the first given calibration is kept whole: it is
//! the fleet table's calibration and `fits/<group>.json` when the group has no window means.
//! Every given calibration adds its `S`, `C`, `b` and session names to its group's
//! [`Repeatability`] (running statistics and a bounded sample for the plot), and, when it
//! estimated one, its spin-axis tilt and geometry to its rig's (running means per fit name;
//! the geometry per rig name, combined jointly up to a bounded number of fits),
//! and the Z ratios its sessions measured to the rig's ([`crate::z_rate`]).

use std::collections::BTreeMap;
use std::collections::btree_map::Entry;

use imurig_core::fit::Calibration;

use crate::group::{GroupKey, Repeatability};
use crate::rig_geometry::{FitTilt, GivenGeometry, TiltPool};

/// The given calibrations of one group.
#[derive(Debug, Clone, PartialEq)]
pub struct GivenGroup {
    /// The first one given, whole.
    pub first: Calibration,
    /// The repeatability over every one, in the order given.
    pub repeat: Repeatability,
}

/// Every given calibration, reduced (see the module docs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GivenCalibrations {
    groups: BTreeMap<GroupKey, GivenGroup>,
    tilts: TiltPool,
    /// The geometry per rig name (the estimates' `rig`).
    geometry: BTreeMap<Option<String>, imurig_core::fit::geometry_fusion::GeometryFusion>,
    /// Calibrations whose rig geometry could not be fused (a singular covariance).
    geometry_left_out: usize,
    /// The Z ratios the gyroscope fits' sessions measured.
    z_rate: crate::z_rate::ZRatePool,
}

impl GivenCalibrations {
    /// Adds one calibration (after those added before it).
    pub fn add(&mut self, cal: Calibration) {
        if let Some(t) = FitTilt::of(&cal) {
            self.tilts.add(&t);
        }
        self.z_rate.add(&cal);
        if let Some(g) = &cal.rig_geometry
            && !self.geometry.entry(g.rig.clone()).or_default().add(g)
        {
            self.geometry_left_out += 1;
        }
        match self.groups.entry(GroupKey::of(&cal)) {
            Entry::Vacant(e) => {
                let mut repeat = Repeatability::default();
                repeat.add(&cal);
                e.insert(GivenGroup { first: cal, repeat });
            }
            Entry::Occupied(mut e) => e.get_mut().repeat.add(&cal),
        }
    }

    /// True when no calibration was given.
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// The groups (for the analysis to take over without a copy) and what the calibrations
    /// say of the rig: the tilts, and the geometry fused over every calibration that carries
    /// it.
    pub fn into_parts(self) -> (BTreeMap<GroupKey, GivenGroup>, GivenGeometry) {
        let geometry = GivenGeometry {
            tilts: self.tilts,
            estimates: crate::rig_geometry::per_rig(&self.geometry),
            left_out: self.geometry_left_out,
            z_rate: self.z_rate,
        };
        (self.groups, geometry)
    }

    /// The groups with given calibrations, sorted.
    pub fn keys(&self) -> impl Iterator<Item = &GroupKey> {
        self.groups.keys()
    }
}

impl Extend<Calibration> for GivenCalibrations {
    fn extend<I: IntoIterator<Item = Calibration>>(&mut self, iter: I) {
        for c in iter {
            self.add(c);
        }
    }
}

impl FromIterator<Calibration> for GivenCalibrations {
    fn from_iter<I: IntoIterator<Item = Calibration>>(iter: I) -> Self {
        let mut g = Self::default();
        g.extend(iter);
        g
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig_geometry::section_checked;
    use imurig_core::fit::rig::RigOptions;
    use imurig_core::fit::rig_geometry::{GEOMETRY_NAMES, GeometryEstimate};

    /// Calibrations of two rigs (their sessions' `imurig.rig` names): each rig's geometry
    /// is combined from its own fits only and shown in its own part and table.
    #[test]
    fn two_rigs_are_not_combined() {
        let json = r#"{"sensor_id":"a","instrument":"accelerometer","range":"2g","method":"rig",
            "units":"m/s^2","convention":"raw = S * ref + b",
            "S":[[1,0,0],[0,1,0],[0,0,1]],"C":[[1,0,0],[0,1,0],[0,0,1]],"b":[0,0,0],
            "S_std":[[0,0,0],[0,0,0],[0,0,0]],"b_std":[0,0,0],"residual_rms":0,
            "windows_used":1,"sessions":[],"software_version":"t","covariance":[]}"#;
        let mrad = 1e-3_f64;
        let with = |rig: &str, v: f64| {
            let mut c: Calibration = serde_json::from_str(json).unwrap();
            let mut covariance = [[0.0; 6]; 6];
            for (i, row) in covariance.iter_mut().enumerate() {
                row[i] = (0.1 * mrad).powi(2);
            }
            c.rig_geometry = Some(GeometryEstimate {
                parameters: GEOMETRY_NAMES.iter().map(|n| (*n).to_owned()).collect(),
                value_rad: [v; 6],
                std_rad: [0.1 * mrad; 6],
                prior_std_rad: [mrad; 6],
                covariance,
                fits: 1,
                shared_errors: Vec::new(),
                recordings: Vec::new(),
                joint: false,
                rig: Some(rig.to_owned()),
            });
            c
        };
        let given: GivenCalibrations = [
            with("lab-a", 0.5 * mrad),
            with("lab-b", -0.5 * mrad),
            with("lab-a", 0.5 * mrad),
        ]
        .into_iter()
        .collect();
        let (_, g) = given.into_parts();
        assert_eq!(g.estimates.len(), 2);
        let (a, b) = (&g.estimates[0], &g.estimates[1]);
        assert_eq!((a.rig.as_deref(), a.fits), (Some("lab-a"), 2));
        assert_eq!((b.rig.as_deref(), b.fits), (Some("lab-b"), 1));
        // combined, the two rigs would meet in the middle
        assert!(
            (a.value_rad[0] - 0.5 * mrad).abs() < 1e-9,
            "{:?}",
            a.value_rad
        );
        assert!(
            (b.value_rad[0] + 0.5 * mrad).abs() < 1e-9,
            "{:?}",
            b.value_rad
        );
        let s = section_checked(&g, &RigOptions::default()).unwrap();
        let ids: Vec<&str> = s.parts.iter().map(|p| p.id.as_str()).collect();
        assert_eq!(
            ids,
            ["rig-geometry-errors-lab_a", "rig-geometry-errors-lab_b"]
        );
        assert_eq!(s.parts[1].tables[0].id, "rig_geometry_errors_lab_b");
        assert!(
            s.parts[0].title.contains("rig lab-a"),
            "{}",
            s.parts[0].title
        );
    }
}
