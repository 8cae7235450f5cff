//! Serving the simulated devices on pseudo-terminals (`imurig-capture sim-devices`): one pty
//! per device line, raw mode (no CR/LF translation), the rig paced to real time on a
//! background thread. Point a rig configuration at the reported `/dev/pts/N` paths and the
//! real drivers talk to the simulator exactly as to hardware.
//!
//! [`serve_rig_on_ptys`] does that for a rig file: it simulates the rig the file describes
//! ([`SimRigConfig::from_rig_config`]) and gives back the whole file with every port
//! replaced by its pseudo-terminal ([`PtyServer::rig_toml`]), ready for
//! `RigDrivers::open`.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::os::fd::OwnedFd;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

use nix::fcntl::{FcntlArg, OFlag, fcntl};
use nix::pty::openpty;
use nix::sys::termios::{SetArg, cfmakeraw, tcgetattr, tcsetattr};
use nix::unistd::ttyname;

use super::clock::ClockMode;
use super::from_rig::sim_line_name;
use super::gimbal::rotation_from_rpy_deg;
use super::presets::ImuPreset;
use super::rig::{SimHandle, SimRig};
use super::rig_config::SimRigConfig;
use crate::{Error, Result};
use imurig_rig::{PortSpec, RigConfig};

/// Most bytes kept for a line whose reader is not reading (older bytes are dropped, as a
/// real serial line would lose them).
const MAX_PENDING: usize = 256 * 1024;

struct PtyLine {
    master: File,
    _slave: OwnedFd,
    pending: Vec<u8>,
}

/// Devices served on pseudo-terminals. Dropping it (or [`PtyServer::stop`]) stops the thread.
pub struct PtyServer {
    paths: Vec<(String, PathBuf)>,
    rig_toml: String,
    rig_file: Option<String>,
    handle: SimHandle,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for PtyServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PtyServer")
            .field("paths", &self.paths)
            .finish_non_exhaustive()
    }
}

fn nix_err(what: &str) -> impl Fn(nix::Error) -> Error + '_ {
    move |e| Error::Io {
        context: format!("pseudo-terminal: {what}"),
        source: std::io::Error::from(e),
    }
}

fn open_line() -> Result<(PtyLine, PathBuf)> {
    let pty = openpty(None, None).map_err(nix_err("openpty"))?;
    let mut t = tcgetattr(&pty.slave).map_err(nix_err("tcgetattr"))?;
    cfmakeraw(&mut t);
    tcsetattr(&pty.slave, SetArg::TCSANOW, &t).map_err(nix_err("tcsetattr"))?;
    let mut mt = tcgetattr(&pty.master).map_err(nix_err("tcgetattr master"))?;
    cfmakeraw(&mut mt);
    tcsetattr(&pty.master, SetArg::TCSANOW, &mt).map_err(nix_err("tcsetattr master"))?;
    let path = ttyname(&pty.slave).map_err(nix_err("ttyname"))?;
    fcntl(&pty.master, FcntlArg::F_SETFL(OFlag::O_NONBLOCK)).map_err(nix_err("O_NONBLOCK"))?;
    Ok((
        PtyLine {
            master: File::from(pty.master),
            _slave: pty.slave,
            pending: Vec::new(),
        },
        path,
    ))
}

fn preset_name(p: ImuPreset) -> &'static str {
    match p {
        ImuPreset::WaveTrack => "wavetrack",
        ImuPreset::Exls3 => "exls3",
        ImuPreset::GalaxyS4Mini => "galaxy-s4-mini",
    }
}

fn toml_snippet(cfg: &SimRigConfig, seed: u64, paths: &[(String, PathBuf)]) -> String {
    let p = |name: &str| {
        paths
            .iter()
            .find(|(n, _)| n == name)
            .map_or_else(String::new, |(_, p)| p.display().to_string())
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Simulated devices (imurig sim-devices, seed {seed}); merge into the rig file."
    );
    let _ = writeln!(
        s,
        "# Line `xy` carries node {} = Y and node {} = X; Z is node {}.",
        cfg.y.node, cfg.x.node, cfg.z.node
    );
    for line in ["xy", "z"] {
        let _ = writeln!(s, "[lines.{line}]\nport = \"{}\"\n", p(line));
    }
    for (name, on) in [("fork", "y"), ("base", "base")] {
        let _ = writeln!(
            s,
            "[inclinometers.{name}]\nport = \"{}\"\nmounted_on = \"{on}\"\nrange_deg = {:?}\n",
            p(&format!("incl_{name}")),
            cfg.inclinometer.range_deg
        );
    }
    for imu in &cfg.imus {
        let spec = imu.spec();
        let m = imu.mounting_matrix.unwrap_or_else(|| {
            let r = rotation_from_rpy_deg(imu.mounting_rpy_deg);
            let m = r.matrix();
            // tidy: the axis maps of the presets are exact up to rounding
            [0, 1, 2].map(|i| [0, 1, 2].map(|j| (m[(i, j)] * 1e12).round() / 1e12 + 0.0))
        });
        let _ = writeln!(
            s,
            "[[imus]]\nid = \"{}\"\nmodel = \"{}\"\nserial = \"{}\"\nport = \"{}\"\n\
             protocol = \"{}\"\nsample_rate_hz = {:?}\naccel_ranges_g = {:?}\n\
             gyro_ranges_dps = {:?}\nadc_bits = {}\nmounting_matrix = {:?}",
            imu.id,
            preset_name(imu.preset),
            imu.serial,
            p(&imu.id),
            if imu.csv.is_some() { "csv" } else { "irf1" },
            imu.sample_rate_hz.unwrap_or(spec.sample_rate_hz),
            spec.accel_ranges_g,
            spec.gyro_ranges_dps,
            spec.adc_bits,
            m,
        );
        if let Some(r) = imu.accel_range_g {
            let _ = writeln!(s, "accel_range_g = {r}");
        }
        if let Some(r) = imu.gyro_range_dps {
            let _ = writeln!(s, "gyro_range_dps = {r}");
        }
        if let Some(csv) = &imu.csv
            && let Ok(t) = toml::to_string(csv)
        {
            let _ = writeln!(s, "[imus.csv]\n{t}");
        }
        s.push('\n');
    }
    s
}

/// Open one pseudo-terminal per device line of a rig built from `config` and `seed`, and
/// run the devices in real time on a background thread until the server is stopped.
pub fn serve_on_ptys(config: SimRigConfig, seed: u64) -> Result<PtyServer> {
    let mut rig = SimRig::new(config, seed)?;
    rig.set_clock_mode(ClockMode::Paced { speed: 1.0 });
    let names = rig.line_names();
    let mut lines = Vec::with_capacity(names.len());
    let mut paths = Vec::with_capacity(names.len());
    for name in &names {
        let (line, path) = open_line()?;
        lines.push(line);
        paths.push((name.clone(), path));
    }
    let rig_toml = toml_snippet(rig.config(), seed, &paths);
    let handle = rig.into_shared();
    let stop = Arc::new(AtomicBool::new(false));
    let thread = {
        let handle = handle.clone();
        let stop = Arc::clone(&stop);
        std::thread::Builder::new()
            .name("imurig-sim-pty".into())
            .spawn(move || serve_loop(&handle, &mut lines, &stop))
            .map_err(|e| Error::Io {
                context: "starting the pty thread".into(),
                source: e,
            })?
    };
    Ok(PtyServer {
        paths,
        rig_toml,
        rig_file: None,
        handle,
        stop,
        thread: Some(thread),
    })
}

/// Serve the simulated rig that mirrors `rig` ([`SimRigConfig::from_rig_config`], so the
/// IMU ids, presets, ranges and `[sim]` overrides are the file's) on pseudo-terminals, like
/// [`serve_on_ptys`]. [`PtyServer::rig_toml`] is then the whole rig file with every port
/// replaced by its pseudo-terminal path.
pub fn serve_rig_on_ptys(rig: &RigConfig, seed: u64) -> Result<PtyServer> {
    let mut server = serve_on_ptys(SimRigConfig::from_rig_config(rig)?, seed)?;
    server.rig_file = Some(rig_file_on_ptys(rig, seed, &server.paths)?);
    Ok(server)
}

/// `rig` as TOML with every device's port set to its pty (line names as `sim_line_name`).
fn rig_file_on_ptys(rig: &RigConfig, seed: u64, paths: &[(String, PathBuf)]) -> Result<String> {
    let port = |device: &str| -> Result<PortSpec> {
        let line = sim_line_name(rig, device);
        paths
            .iter()
            .find(|(n, _)| *n == line)
            .map(|(_, p)| PortSpec::Serial(p.display().to_string()))
            .ok_or_else(|| Error::NoLineFor {
                device: device.to_string(),
                line: line.clone(),
            })
    };
    let mut out = rig.clone();
    for (name, l) in &mut out.lines {
        l.port = port(name)?;
    }
    for (name, c) in &mut out.inclinometers {
        c.port = port(name)?;
    }
    for imu in &mut out.imus {
        imu.port = port(&imu.id)?;
    }
    let body = toml::to_string(&out).map_err(Error::RigToml)?;
    let source = if rig.source_path.as_os_str().is_empty() {
        "<in-memory rig>".to_string()
    } else {
        rig.source_path.display().to_string()
    };
    Ok(format!(
        "# {source} with its ports on the pseudo-terminals of imurig sim-devices (seed {seed}).\n\
         # Comments of the original are not kept.\n\n{body}"
    ))
}

fn serve_loop(handle: &SimHandle, lines: &mut [PtyLine], stop: &AtomicBool) {
    let mut buf = [0u8; 4096];
    while !stop.load(Ordering::Relaxed) {
        let Ok(mut rig) = handle.lock() else { return };
        let target = rig.wall_target_ns();
        rig.advance_to(target);
        for (i, l) in lines.iter_mut().enumerate() {
            loop {
                match l.master.read(&mut buf) {
                    Ok(n) if n > 0 => rig.host_write(i, &buf[..n]),
                    _ => break,
                }
            }
            let mut out = rig.drain_host_bytes(i);
            l.pending.append(&mut out);
            if l.pending.len() > MAX_PENDING {
                let cut = l.pending.len() - MAX_PENDING;
                l.pending.drain(..cut);
            }
            while !l.pending.is_empty() {
                match l.master.write(&l.pending) {
                    Ok(n) if n > 0 => {
                        l.pending.drain(..n);
                    }
                    Err(e) if e.kind() == ErrorKind::Interrupted => {}
                    _ => break,
                }
            }
        }
        drop(rig);
        std::thread::sleep(Duration::from_millis(1));
    }
}

impl PtyServer {
    /// `(line name, /dev/pts/N)` per device line, in line order.
    pub fn paths(&self) -> &[(String, PathBuf)] {
        &self.paths
    }

    /// Path of the line called `name`.
    pub fn path(&self, name: &str) -> Option<&Path> {
        self.paths
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| p.as_path())
    }

    /// A rig-configuration TOML snippet pointing at the pseudo-terminals.
    pub fn rig_toml_snippet(&self) -> &str {
        &self.rig_toml
    }

    /// The whole rig file with its ports on the pseudo-terminals, when served with
    /// [`serve_rig_on_ptys`] (`None` for [`serve_on_ptys`]).
    pub fn rig_toml(&self) -> Option<&str> {
        self.rig_file.as_deref()
    }

    /// The shared rig (ground truth, virtual time).
    pub fn handle(&self) -> &SimHandle {
        &self.handle
    }

    /// Stop serving and wait for the thread.
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for PtyServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}
