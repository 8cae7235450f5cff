//! Calibrations given to the report (calibration JSONs of `imurig-analyze fit`), reduced as
//! they are read to what the report uses of them, so that the memory of a report over any
//! number of fit results is bounded by its number of groups, not of results.
//!
//! Per group (sensor, instrument, range) the first given calibration is kept whole: it is
//! the fleet table's calibration and `fits/<group>.json` when the group has no window means.
//! Every given calibration adds its `S`, `C`, `b` and session names to its group's
//! [`Repeatability`] (running statistics and a bounded sample for the plot), and, when it
//! estimated one, its spin-axis tilt and geometry to the rig's (running means per fit name),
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
    geometry: imurig_core::fit::geometry_fusion::GeometryFusion,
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
            && !self.geometry.add(g)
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
            estimate: self.geometry.result(),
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
