//! Opening every driver of a rig configuration.
//!
//! [`RigDrivers::open`] opens real ports (serial paths, `tcp://`); a `sim` port is refused
//! there. [`RigDrivers::open_with`] takes an opener callback instead, so the simulator (or a
//! test) supplies the transport for each device by name. An optional tap copies all traffic
//! to the `SerialTraffic` log.

use std::collections::BTreeMap;
use std::time::Duration;

use super::faulhaber::{
    Axis, AxisParams, DriveSetup, FaulhaberLine, LineOptions, SharedLine, shared,
};
use super::imu::{ImuSource, Irf1Imu, TextImu};
use super::inclinometer::{Inclinometer, parser_by_name};
use super::transport::{SerialTransport, TapFn, TappedTransport, TcpTransport, Transport};
use crate::config::{ImuProtocol, PortSpec, RigConfig};
use crate::error::{Error, Result};

/// Open a real endpoint. `sim` is refused: the simulator must supply it.
pub fn open_port(device: &str, port: &PortSpec, baud: u32) -> Result<Box<dyn Transport>> {
    match port {
        PortSpec::Serial(path) => Ok(Box::new(SerialTransport::open(path, baud)?)),
        PortSpec::Tcp(addr) => Ok(Box::new(TcpTransport::connect(
            addr,
            Duration::from_secs(5),
        )?)),
        PortSpec::Sim => Err(Error::Invalid(format!(
            "device {device}: port `sim` is provided by the simulator (run with --sim)"
        ))),
    }
}

/// Supplies the transport for a device: `(device name, port, baud)`.
pub type Opener<'a> = dyn FnMut(&str, &PortSpec, u32) -> Result<Box<dyn Transport>> + 'a;

/// The [`AxisParams`] of axis `name` from the configuration.
pub fn axis_params(config: &RigConfig, name: &str) -> Result<AxisParams> {
    let a = config
        .axes
        .get(name)
        .ok_or_else(|| Error::Invalid(format!("no axis named `{name}`")))?;
    let limits_deg = config.limits_deg(name);
    Ok(AxisParams {
        name: name.to_string(),
        node: a.node,
        counts_per_degree: a.counts_per_degree(),
        counts_per_rev: a.counts_per_rev,
        direction: f64::from(a.direction),
        zero_offset_deg: a.zero_offset_deg,
        limits_deg,
        max_rate_dps: a.max_rate_dps.unwrap_or_else(|| a.sp_rate_dps()),
        setup: DriveSetup {
            continuous: a.continuous,
            ac: a.ac,
            dec: a.dec,
            sp: a.sp,
            limits_counts: None,
        },
        drive_limit_margin_deg: 1.0,
    })
}

/// Every driver of a rig, opened.
pub struct RigDrivers {
    /// Drive lines by name.
    pub lines: BTreeMap<String, SharedLine>,
    /// Axis X (position).
    pub x: Axis,
    /// Axis Y (position).
    pub y: Axis,
    /// Axis Z (velocity).
    pub z: Axis,
    /// Inclinometers by name.
    pub inclinometers: BTreeMap<String, Inclinometer>,
    /// IMU sources by sensor id.
    pub imus: BTreeMap<String, Box<dyn ImuSource>>,
}

impl RigDrivers {
    /// Open real ports for every device.
    pub fn open(config: &RigConfig, tap: Option<&TapFn>) -> Result<Self> {
        Self::open_with(config, tap, &mut open_port)
    }

    /// Open every device through `opener` (the simulator, tests).
    pub fn open_with(
        config: &RigConfig,
        tap: Option<&TapFn>,
        opener: &mut Opener<'_>,
    ) -> Result<Self> {
        let mut open = |device: &str, port: &PortSpec, baud: u32| -> Result<Box<dyn Transport>> {
            let t = opener(device, port, baud)?;
            Ok(match tap {
                Some(tap) => Box::new(TappedTransport::new(t, device, tap.clone())),
                None => t,
            })
        };
        let mut lines = BTreeMap::new();
        for (name, l) in &config.lines {
            let t = open(name, &l.port, l.baud)?;
            let opts = LineOptions {
                reply_timeout: Duration::from_millis(l.timeout_ms),
                retries: l.retries,
                ..LineOptions::default()
            };
            lines.insert(
                name.clone(),
                shared(FaulhaberLine::new(t, name.clone(), opts)),
            );
        }
        let axis = |name: &str| -> Result<Axis> {
            let a = config
                .axes
                .get(name)
                .ok_or_else(|| Error::Invalid(format!("no axis `{name}`")))?;
            let line = lines
                .get(&a.line)
                .ok_or_else(|| Error::Invalid(format!("axis {name}: no line `{}`", a.line)))?;
            Ok(Axis::new(line.clone(), axis_params(config, name)?))
        };
        let (x, y, z) = (axis("x")?, axis("y")?, axis("z")?);
        let mut inclinometers = BTreeMap::new();
        for (name, c) in &config.inclinometers {
            let t = open(name, &c.port, c.baud)?;
            let parser = parser_by_name(&c.parser).ok_or_else(|| {
                Error::Invalid(format!("inclinometer {name}: parser `{}`", c.parser))
            })?;
            inclinometers.insert(
                name.clone(),
                Inclinometer::new(
                    t,
                    name.clone(),
                    parser,
                    Duration::from_millis(c.timeout_ms),
                    c.retries,
                ),
            );
        }
        let mut imus: BTreeMap<String, Box<dyn ImuSource>> = BTreeMap::new();
        for s in &config.imu_specs {
            let t = open(&s.id, &s.port, s.baud)?;
            let timeout = Duration::from_millis(s.timeout_ms);
            let src: Box<dyn ImuSource> = match s.protocol {
                ImuProtocol::Irf1 => Box::new(Irf1Imu::new(t, s.id.clone(), timeout, s.retries)),
                ImuProtocol::Csv => {
                    let csv = s.csv.as_ref().ok_or_else(|| {
                        Error::Invalid(format!("imu {}: protocol csv without a csv table", s.id))
                    })?;
                    let fmt = crate::config::text_format(csv, s.accel_range_g, s.gyro_range_dps)
                        .map_err(|m| Error::Config {
                            path: config.source_path.clone(),
                            message: format!("imu {}: {m}", s.id),
                        })?;
                    Box::new(TextImu::new(t, s.id.clone(), fmt))
                }
            };
            imus.insert(s.id.clone(), src);
        }
        Ok(Self {
            lines,
            x,
            y,
            z,
            inclinometers,
            imus,
        })
    }

    /// Initialise the three drives (answer mode, profile, limits, enable).
    pub fn init_axes(&self) -> Result<()> {
        self.x.init()?;
        self.y.init()?;
        self.z.init()
    }

    /// Best-effort safe stop: `V0` on every axis (Z decelerates, X/Y stop where they are),
    /// wait for Z to stop, then `DI` on every drive. Returns the errors met (empty = all
    /// went well); never stops early.
    pub fn safe_stop(&self, spin_down: Duration) -> Vec<Error> {
        let mut errors = Vec::new();
        for axis in [&self.z, &self.x, &self.y] {
            if let Err(e) = axis.start_spin(0.0) {
                errors.push(e);
            }
        }
        if let Err(e) = self.z.wait_rate(spin_down) {
            errors.push(e);
        }
        for axis in [&self.z, &self.x, &self.y] {
            if let Err(e) = axis.disable() {
                errors.push(e);
            }
        }
        errors
    }
}

/// The simulator line name serving `device` of `config`: the line carrying X/Y is `xy`,
/// the line carrying Z is `z`, inclinometer `n` is `incl_<n>`, an IMU is its id.
pub fn sim_line_name(config: &RigConfig, device: &str) -> String {
    if config.lines.contains_key(device) {
        if config.axes.z.line == device {
            return "z".into();
        }
        return "xy".into();
    }
    if config.inclinometers.contains_key(device) {
        return format!("incl_{device}");
    }
    device.to_string()
}

impl RigDrivers {
    /// Open every device on the simulator `sim` (its lines named as [`sim_line_name`]).
    /// Build `sim` from the same file with
    /// [`SimHandle::from_rig`](crate::sim::SimHandle::from_rig) so that its IMU lines carry
    /// the file's ids.
    pub fn open_sim(
        config: &RigConfig,
        sim: &crate::sim::SimHandle,
        tap: Option<&TapFn>,
    ) -> Result<Self> {
        let mut opener =
            |device: &str, _port: &PortSpec, _baud: u32| -> Result<Box<dyn Transport>> {
                Ok(Box::new(sim.port(&sim_line_name(config, device))?))
            };
        Self::open_with(config, tap, &mut opener)
    }
}
