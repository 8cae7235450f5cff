//! Opening every driver of a rig configuration.
//!
//! This sits above the drivers, the configuration and the simulator (it maps the one onto
//! the others), so that the drivers themselves know neither the rig file nor the simulator.
//!
//! [`RigDrivers::open`] opens real ports (serial paths, `tcp://`); a `sim` port is refused
//! there. [`RigDrivers::open_with`] takes an opener callback instead, so the simulator (or a
//! test) supplies the transport for each device by name. An optional tap copies all traffic
//! to the `SerialTraffic` log.
//!
//! [`RigDrivers::safe_stop_report`] brings every drive to rest and disables it, and reports per
//! drive what the drive itself read back ([`StopReport`]): only a drive that answered 0 rpm
//! and a disabled status counts as stopped.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use crate::config::{ImuProtocol, PortSpec, RigConfig};
use crate::drivers::faulhaber::{
    Axis, AxisParams, DriveSetup, DriveStatus, FaulhaberLine, LineOptions, SharedLine, shared,
};
use crate::drivers::imu::{ImuSource, Irf1Imu, TextImu};
use crate::drivers::inclinometer::{Inclinometer, parser_by_name};
use crate::drivers::transport::{SerialTransport, TapFn, TappedTransport, TcpTransport, Transport};
use crate::error::{Error, Result};
pub use crate::sim::from_rig::sim_line_name;

/// Open a real endpoint. `sim` is refused: the simulator must supply it.
pub fn open_port(device: &str, port: &PortSpec, baud: u32) -> Result<Box<dyn Transport>> {
    match port {
        PortSpec::Serial(path) => Ok(Box::new(SerialTransport::open(path, baud)?)),
        PortSpec::Tcp(addr) => Ok(Box::new(TcpTransport::connect(
            addr,
            Duration::from_secs(5),
        )?)),
        PortSpec::Sim => Err(Error::SimPortWithoutSim {
            device: device.to_string(),
        }),
    }
}

/// Supplies the transport for a device: `(device name, port, baud)`.
pub type Opener<'a> = dyn FnMut(&str, &PortSpec, u32) -> Result<Box<dyn Transport>> + 'a;

/// The [`AxisParams`] of axis `name` from the configuration.
pub fn axis_params(config: &RigConfig, name: &str) -> Result<AxisParams> {
    let a = config.axes.get(name).ok_or_else(|| Error::UnknownAxis {
        name: name.to_string(),
    })?;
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
            let a = config.axes.get(name).ok_or_else(|| Error::UnknownAxis {
                name: name.to_string(),
            })?;
            let line = lines.get(&a.line).ok_or_else(|| Error::UnknownLine {
                axis: name.to_string(),
                line: a.line.clone(),
            })?;
            Ok(Axis::new(line.clone(), axis_params(config, name)?))
        };
        let (x, y, z) = (axis("x")?, axis("y")?, axis("z")?);
        let mut inclinometers = BTreeMap::new();
        for (name, c) in &config.inclinometers {
            let t = open(name, &c.port, c.baud)?;
            let parser = parser_by_name(&c.parser).ok_or_else(|| Error::UnknownParser {
                device: name.clone(),
                parser: c.parser.clone(),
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
                    let csv = s
                        .csv
                        .as_ref()
                        .ok_or_else(|| Error::NoCsvTable { imu: s.id.clone() })?;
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

    /// [`safe_stop_report`](Self::safe_stop_report) without a skip, as a list of errors:
    /// those met on the way, and one per drive that did not confirm rest and disable
    /// (empty = every drive read back at rest and disabled).
    pub fn safe_stop(&self, spin_down: Duration) -> Vec<Error> {
        let report = self.safe_stop_report(spin_down, &|| false);
        let mut errors = report.errors;
        for d in report.drives.iter().filter(|d| !d.confirmed()) {
            errors.push(Error::Protocol {
                device: d.drive.clone(),
                message: format!("safe stop not confirmed: {d}"),
            });
        }
        errors
    }

    /// Best-effort safe stop: `V0` on every axis (Z decelerates, X/Y stop where they are),
    /// wait until every reachable drive reports 0 rpm (at most `spin_down`; skipped as soon
    /// as `skip_wait()` holds), `DI` on every drive, then read back `GV` and `GST` of each.
    /// Never stops early; the report says which drives confirmed rest and disable.
    pub fn safe_stop_report(
        &self,
        spin_down: Duration,
        skip_wait: &dyn Fn() -> bool,
    ) -> StopReport {
        let axes = [&self.z, &self.x, &self.y];
        let mut errors = Vec::new();
        let mut reachable = [true; 3];
        for (i, axis) in axes.iter().enumerate() {
            if let Err(e) = axis.start_spin(0.0) {
                reachable[i] = false;
                errors.push(e);
            }
        }
        wait_for_rest(&axes, &mut reachable, spin_down, skip_wait, &mut errors);
        for axis in axes {
            if let Err(e) = axis.disable() {
                errors.push(e);
            }
        }
        let drives = axes.iter().map(|a| confirm_stop(a)).collect();
        StopReport { errors, drives }
    }
}

/// How often the safe stop polls the drives while they come to rest.
const REST_POLL: Duration = Duration::from_millis(20);

fn wait_for_rest(
    axes: &[&Axis; 3],
    reachable: &mut [bool; 3],
    spin_down: Duration,
    skip_wait: &dyn Fn() -> bool,
    errors: &mut Vec<Error>,
) {
    let deadline = Instant::now() + spin_down;
    loop {
        if skip_wait() {
            tracing::warn!("safe stop: second signal, not waiting for the drives to come to rest");
            return;
        }
        let mut moving = false;
        for (i, axis) in axes.iter().enumerate() {
            if !reachable[i] {
                continue;
            }
            match read_back(|| axis.velocity_rpm()) {
                Ok(0) => {}
                Ok(_) => moving = true,
                Err(e) => {
                    reachable[i] = false;
                    errors.push(e);
                }
            }
        }
        if !moving {
            return;
        }
        if Instant::now() >= deadline {
            errors.push(Error::Timeout {
                device: "rig".into(),
                what: "the drives coming to rest after V0".into(),
                timeout_ms: spin_down.as_millis() as u64,
            });
            return;
        }
        std::thread::sleep(REST_POLL);
    }
}

/// A read-only query, asked up to three times: a late answer to an earlier command (a
/// line that timed out once) must not make a drive count as unconfirmed.
fn read_back<T>(mut query: impl FnMut() -> Result<T>) -> Result<T> {
    let mut last = query();
    for _ in 0..2 {
        if last.is_ok() {
            break;
        }
        last = query();
    }
    last
}

/// Read back one drive after `DI`: at rest (`GV` = 0) and disabled (`GST` bit 0 clear).
fn confirm_stop(axis: &Axis) -> DriveStop {
    let rpm = read_back(|| axis.velocity_rpm());
    let status = read_back(|| axis.status());
    let problem = match (&rpm, &status) {
        (Err(e), _) | (_, Err(e)) => Some(format!("no answer to the read-back: {e}")),
        (Ok(v), Ok(st)) if *v != 0 => Some(format!(
            "still turning at {v} rpm ({})",
            if st.enabled() {
                "enabled"
            } else {
                "disabled, coasting"
            }
        )),
        (_, Ok(st)) if st.enabled() => Some(format!("still enabled (status {st})")),
        _ => None,
    };
    DriveStop {
        axis: axis.name().to_string(),
        drive: axis.describe_drive(),
        rpm: rpm.ok(),
        status: status.ok(),
        problem,
    }
}

/// What the safe stop read back from one drive.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveStop {
    /// Axis name (`x`, `y`, `z`).
    pub axis: String,
    /// Line and node (`drive_z node 3`).
    pub drive: String,
    /// `GV` after `DI`, motor rpm (`None`: no answer).
    pub rpm: Option<i64>,
    /// `GST` after `DI` (`None`: no answer).
    pub status: Option<DriveStatus>,
    /// Why the stop is not confirmed; `None` = at rest and disabled, read back.
    pub problem: Option<String>,
}

impl DriveStop {
    /// The drive answered 0 rpm and a disabled status.
    pub fn confirmed(&self) -> bool {
        self.problem.is_none()
    }
}

impl std::fmt::Display for DriveStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.problem, self.status) {
            (None, Some(st)) => write!(
                f,
                "axis {} ({}): at rest (0 rpm) and disabled (status {st}), read back",
                self.axis, self.drive
            ),
            (Some(p), _) => write!(
                f,
                "axis {} ({}): NOT confirmed at rest and disabled: {p}",
                self.axis, self.drive
            ),
            (None, None) => write!(f, "axis {} ({}): no status", self.axis, self.drive),
        }
    }
}

/// The outcome of [`RigDrivers::safe_stop_report`].
#[derive(Debug)]
pub struct StopReport {
    /// Errors met on the way (commands not answered, the wait timing out).
    pub errors: Vec<Error>,
    /// The read-back of every drive (Z, X, Y).
    pub drives: Vec<DriveStop>,
}

impl StopReport {
    /// Drives that did not confirm rest and disable.
    pub fn unconfirmed(&self) -> impl Iterator<Item = &DriveStop> {
        self.drives.iter().filter(|d| !d.confirmed())
    }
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
