//! The rig configuration: the model of a TOML rig file and its validation (this crate's one job).
//!
//! One file describes one rig: where each device is connected (`[lines.*]` for drive lines,
//! `[inclinometers.*]`, `[[imus]]`), the three axes (node, encoder and gear, counts per
//! degree, direction, zero offset, limits, motion profile), the gimbal chain, positioning
//! and timing settings (`[motion]`), and the site (local gravity, latitude). The documented
//! examples are `capture/examples/rigs/thesis.toml` (the Bologna rig) and
//! `capture/examples/rigs/sim.toml` (the simulated rig).
//!
//! Parsing is strict (`deny_unknown_fields`: a misspelt key is an error, not a silent
//! default), and [`RigConfig::from_toml_str`] validates everything that would otherwise
//! fail in the middle of a run; every message names the file and the field.
//!
//! Device names (used in errors and in the `/serial/<device>` log): a drive line is named by
//! its `[lines.<name>]` key, an inclinometer by its key, an IMU by its `id`.

mod axes;
pub mod chamber;
pub mod check;
mod devices;
pub mod error;
pub mod geometry;
pub mod mounting;
mod port;
mod validate;

pub use validate::text_format;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use axes::{Axes, AxisConfig, ChainConfig, LineConfig, MotionConfig};
pub use chamber::ChamberConfig;
pub use check::{ImuProblem, Problem};
pub use devices::{
    CsvConfig, INCLINOMETER_PARSERS, ImuConfig, ImuPreset, ImuProtocol, ImuSpec,
    InclinometerConfig, PRESETS, preset,
};
pub use error::{Error, Result};
pub use geometry::{GeometryBudgetDeg, GeometryConfig};
pub use port::PortSpec;

/// Site constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteConfig {
    /// Local gravity, m/s^2.
    pub gravity_mps2: f64,
    /// Latitude, degrees (north positive).
    pub latitude_deg: f64,
    /// Free text: where and how gravity was obtained.
    #[serde(default)]
    pub note: String,
}

/// A whole rig file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigConfig {
    /// Rig name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Site constants.
    pub site: SiteConfig,
    /// Drive lines by device name.
    pub lines: BTreeMap<String, LineConfig>,
    /// The gimbal chain.
    #[serde(default)]
    pub chain: ChainConfig,
    /// The three axes.
    pub axes: Axes,
    /// Positioning and timing.
    #[serde(default)]
    pub motion: MotionConfig,
    /// Inclinometers by name (`fork`, `base`).
    #[serde(default)]
    pub inclinometers: BTreeMap<String, InclinometerConfig>,
    /// IMUs on the fixture, as written.
    #[serde(default)]
    pub imus: Vec<ImuConfig>,
    /// The rig's stated geometry uncertainty (written into the session).
    #[serde(default)]
    pub geometry: GeometryConfig,
    /// The temperature chamber, when the rig stands in one (a plan's temperature steps).
    #[serde(default)]
    pub chamber: Option<ChamberConfig>,
    /// Simulator settings (only for `sim` ports), passed to the simulator unparsed.
    #[serde(default)]
    pub sim: Option<toml::Table>,
    /// IMUs resolved against their presets (filled by validation).
    #[serde(skip)]
    pub imu_specs: Vec<ImuSpec>,
    /// The file this came from (empty for in-memory text).
    #[serde(skip)]
    pub source_path: PathBuf,
    /// The file's text (recorded as metadata and attachment).
    #[serde(skip)]
    pub source_text: String,
}

impl RigConfig {
    /// Read, parse and validate a rig file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parse and validate rig-file text; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let mut cfg: Self = toml::from_str(text).map_err(|source| Error::Parse {
            path: path.to_path_buf(),
            source,
        })?;
        cfg.source_path = path.to_path_buf();
        cfg.source_text = text.to_string();
        validate::validate(&mut cfg)
            .and_then(|()| cfg.geometry.validate())
            .map_err(|problem| Error::Invalid {
                path: path.to_path_buf(),
                problem,
            })?;
        Ok(cfg)
    }

    /// The resolved IMU with id `id`.
    pub fn imu(&self, id: &str) -> Option<&ImuSpec> {
        self.imu_specs.iter().find(|s| s.id == id)
    }

    /// Software limits `(min, max)` of a position axis, degrees (defaults applied).
    pub fn limits_deg(&self, axis: &str) -> Option<(f64, f64)> {
        let (dmin, dmax) = match axis {
            "x" => (-90.0, 90.0),
            "y" => (-90.0, 180.0),
            _ => return None,
        };
        let a = self.axes.get(axis)?;
        Some((a.min_deg.unwrap_or(dmin), a.max_deg.unwrap_or(dmax)))
    }

    /// Every device name: lines, inclinometers, IMUs.
    pub fn device_names(&self) -> Vec<String> {
        self.lines
            .keys()
            .chain(self.inclinometers.keys())
            .cloned()
            .chain(self.imus.iter().map(|i| i.id.clone()))
            .collect()
    }

    /// True when every device is provided by the simulator.
    pub fn is_simulated(&self) -> bool {
        self.lines.values().all(|l| l.port == PortSpec::Sim)
            && self.inclinometers.values().all(|i| i.port == PortSpec::Sim)
            && self.imus.iter().all(|i| i.port == PortSpec::Sim)
    }

    /// The inclinometer that closes the positioning loop, if any.
    pub fn loop_inclinometer(&self) -> Option<(&str, &InclinometerConfig)> {
        self.inclinometers
            .iter()
            .find(|(_, c)| c.closes_loop)
            .map(|(n, c)| (n.as_str(), c))
    }
}
