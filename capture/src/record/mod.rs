//! The recorder: drives the rig through an expanded plan and logs every stream and every
//! step into one MCAP session (`imurig-capture record`).
//!
//! - [`record()`] opens the drivers (real ports, or the in-process simulator), writes the
//!   session metadata and attachments ([`session`]), starts the streams ([`streams`]), runs
//!   the steps ([`engine`], [`positioning`]) and ends with a safe stop and a summary
//!   ([`summary`], with the analyzer's quick fit, [`quick_fit`]).
//! - Time: one [`imurig_protocol::clock::ClockHandle`], the clock of the lines: the host
//!   clock ([`imurig_protocol::clock::WallClock`]) on hardware, the simulator's virtual
//!   clock (the [`SimHandle`]) with `record --sim`. The engine takes its log times from it
//!   and lets its ticks pass on it ([`imurig_protocol::clock::Clock::sleep`]: a host sleep,
//!   or in fast mode a step of virtual time). On the fast simulator one thread advances the
//!   virtual clock in ticks and reads every stream after each tick with zero-timeout reads (the
//!   simulator's ports, whose drivers measure deadlines on the virtual clock: a zero-timeout
//!   read takes what is ready and lets no time pass), so the file is the same for the same
//!   seed. On hardware (and on
//!   `sim-devices` pseudo-terminals) each IMU has a reader thread that stamps samples on
//!   arrival and feeds a channel ([`imu_reader`]); the loop, the one writer of the file,
//!   sleeps between ticks, drains the channels and reads the inclinometers with a short
//!   timeout. The message kinds are the same in both modes.
//! - Safety ([`safety`]): limits are checked before anything is sent (plan expansion and
//!   the axis drivers); on any error, lost device, timeout or stop signal (SIGINT, SIGTERM,
//!   SIGHUP, SIGQUIT) the recorder writes a `FAULT` event with the reason, spins Z down,
//!   stops X and Y, disables the drives, reads back from each drive that it is at rest and
//!   disabled, closes the file and reports the fault and every drive it could not confirm
//!   ([`RecordOutcome::unconfirmed`]). Z spins as bounded moves, so it also comes to rest
//!   when the recorder is killed outright.
//! - [`calibrate`]: the rig self-calibration of counts per degree (`calibrate-rig`).
//!
//! ```no_run
//! use imurig_capture::config::RigConfig;
//! use imurig_capture::plan::Plan;
//! use imurig_capture::record::{RecordOptions, RigSource, record};
//! use imurig_capture::sim::SimHandle;
//! # fn main() -> imurig_capture::Result<()> {
//! let rig = RigConfig::load("capture/examples/rigs/sim.toml")?;
//! let plan = Plan::resolve("six-position")?;
//! let sim = SimHandle::from_rig(&rig, 7)?;
//! let out = record(&rig, &plan, RigSource::Sim { handle: sim, realtime: false },
//!                  &RecordOptions::new("session.mcap", "six-position"))?;
//! println!("{}", out.summary.render());
//! # Ok(()) }
//! ```

pub mod calibrate;
pub mod engine;
pub mod imu_reader;
pub mod positioning;
pub mod progress;
pub mod quick_fit;
pub mod safety;
pub mod session;
pub mod streams;
pub mod summary;

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use imurig_schemas::{EventKind, Source, WriterOptions};

use imurig_protocol::clock::{ClockHandle, WallClock};

use crate::config::{PortSpec, RigConfig};
use crate::drivers::Transport;
use crate::error::{Error, Result};
use crate::plan::{Plan, expand, step_times_s};
use crate::rig_io::{DriveStop, RigDrivers, sim_line_name};
use crate::sim::{ClockMode, SimHandle};

use engine::{Axes, Engine};
use safety::StopRequest;
use session::{SessionInfo, create_session};
use streams::{ImuStream, InclStream, Streams, serial_tap};
use summary::{ImuSummary, Summary};

/// Where the devices are.
pub enum RigSource {
    /// The in-process simulated rig.
    Sim {
        /// The simulator (built from the rig file).
        handle: SimHandle,
        /// Pace it to the wall clock (`--realtime`).
        realtime: bool,
    },
    /// Real ports (serial paths, `tcp://`, or `sim-devices` pseudo-terminals).
    Hardware,
}

/// Settings of one recording.
// Independent on/off switches of the command line, not a state machine.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Session file to write.
    pub out: PathBuf,
    /// Plan name or path, as given (metadata).
    pub plan_label: String,
    /// Log serial traffic on `/serial/<device>`.
    pub log_serial: bool,
    /// Write the simulator's ground truth as `imurig.truth`.
    pub write_truth: bool,
    /// Encoder poll rate for `/rig/joints`, Hz.
    pub joint_rate_hz: f64,
    /// Show the progress bar (only when stderr is a terminal).
    pub progress: bool,
    /// Run the analyzer's quick fit at the end.
    pub quick_fit: bool,
    /// Fraction of samples an IMU may lose before the run counts as "data lost".
    pub lost_threshold: f64,
    /// Session start time override (Unix seconds), for reproducible files.
    pub start_unix_s: Option<u64>,
    /// Calibrations to write into the sensors (and apply on board) before the run: a
    /// verification run records calibrated streams. Recorded as metadata
    /// `imurig.onboard_calibration`.
    pub write_cal: Vec<crate::write_cal::BankWrite>,
    /// Stop requests to obey; `None`: the process-wide signal handlers
    /// ([`safety::install_signal_handlers`]), cleared at the start of the run.
    pub stop: Option<Arc<StopRequest>>,
}

impl RecordOptions {
    /// Defaults for writing `out` with plan `plan_label`.
    pub fn new(out: impl Into<PathBuf>, plan_label: &str) -> Self {
        Self {
            out: out.into(),
            plan_label: plan_label.to_string(),
            log_serial: false,
            write_truth: true,
            joint_rate_hz: 50.0,
            progress: true,
            quick_fit: true,
            lost_threshold: 0.001,
            start_unix_s: None,
            write_cal: Vec::new(),
            stop: None,
        }
    }
}

/// What a recording produced.
#[derive(Debug, Clone)]
pub struct RecordOutcome {
    /// The session file (complete and readable, also after a fault).
    pub path: PathBuf,
    /// The fault that ended the run early, if any.
    pub fault: Option<String>,
    /// Data lost beyond the threshold (exit code 3), one line per IMU.
    pub data_lost: Vec<String>,
    /// The summary.
    pub summary: Summary,
    /// What each drive read back after the safe stop (Z, X, Y).
    pub drives: Vec<DriveStop>,
}

impl RecordOutcome {
    /// Drives that did not confirm rest and disable: the rig may still be moving.
    pub fn unconfirmed(&self) -> Vec<&DriveStop> {
        self.drives.iter().filter(|d| !d.confirmed()).collect()
    }
}

/// Safe-stop the drives on an early exit (before the session file exists) and log every
/// drive that did not confirm.
fn stop_early(drivers: &RigDrivers, stop: &StopRequest) {
    let report = drivers.safe_stop_report(Duration::from_secs(30), &|| stop.urgent());
    for d in report.unconfirmed() {
        tracing::error!("safe stop: {d}");
    }
}

struct Opened {
    drivers: RigDrivers,
    clock: ClockHandle,
    serial: Option<streams::SerialBuffer>,
    poll_timeout: Duration,
}

fn open_rig(rig: &RigConfig, source: &RigSource, log_serial: bool) -> Result<Opened> {
    let clock = match source {
        RigSource::Sim { handle, realtime } => {
            if *realtime {
                handle
                    .lock()?
                    .set_clock_mode(ClockMode::Paced { speed: 1.0 });
            }
            Arc::new(handle.clone()) as ClockHandle
        }
        RigSource::Hardware => WallClock::handle(),
    };
    let serial = log_serial.then(|| Arc::new(Mutex::new(Vec::new())));
    let tap = serial
        .as_ref()
        .map(|b| serial_tap(clock.clone(), b.clone()));
    // Every simulated line is a plain `SimPort`: its driver's deadlines are on the virtual
    // clock (the port's clock), as on hardware they are on the host clock.
    let (drivers, poll_timeout) = match source {
        RigSource::Sim { handle, realtime } => {
            let mut opener =
                |device: &str, _port: &PortSpec, _baud: u32| -> Result<Box<dyn Transport>> {
                    Ok(Box::new(handle.port(&sim_line_name(rig, device))?))
                };
            let d = RigDrivers::open_with(rig, tap.as_ref(), &mut opener)?;
            // In fast mode the recorder's ticks make time pass: a stream poll takes what is
            // ready now (a zero-timeout read, which does not advance the virtual clock).
            let t = if *realtime {
                Duration::from_millis(2)
            } else {
                Duration::ZERO
            };
            (d, t)
        }
        RigSource::Hardware => (
            RigDrivers::open(rig, tap.as_ref())?,
            Duration::from_millis(2),
        ),
    };
    Ok(Opened {
        drivers,
        clock,
        serial,
        poll_timeout,
    })
}

/// Record `plan` on `rig`. Errors before the session file exists (a plan outside the limits,
/// a device that cannot be opened) are returned as errors; a fault during the run is
/// reported in [`RecordOutcome::fault`] with the file closed and readable.
// Long: the whole run (open, session, engine, safe stop, summary) in the order it happens.
// The simulator handle is moved in: the recording owns the rig it drives.
#[allow(clippy::too_many_lines, clippy::needless_pass_by_value)]
pub fn record(
    rig: &RigConfig,
    plan: &Plan,
    source: RigSource,
    opts: &RecordOptions,
) -> Result<RecordOutcome> {
    let wall = Instant::now();
    // Every target is checked against the limits here, before anything is opened.
    let steps = expand(plan, rig)?;
    let times = step_times_s(&steps, rig);
    let stop = if let Some(s) = &opts.stop {
        Arc::clone(s)
    } else {
        let s = safety::install_signal_handlers();
        s.clear();
        s
    };
    let horizon = rig.motion.spin_horizon_s;
    if !horizon.is_finite() || horizon < 0.5 {
        return Err(Error::SpinHorizon { horizon_s: horizon });
    }
    let chamber = engine::chamber::ChamberControl::for_steps(rig, &source, &steps)?;
    let truth = match (&source, opts.write_truth) {
        (RigSource::Sim { handle, .. }, true) => Some(handle.truth()?.to_json()?),
        _ => None,
    };
    let src_kind = match source {
        RigSource::Sim { .. } => Source::Sim,
        RigSource::Hardware => Source::Rig,
    };
    let fast = matches!(
        source,
        RigSource::Sim {
            realtime: false,
            ..
        }
    );
    let mut o = open_rig(rig, &source, opts.log_serial)?;
    if let Err(e) = o.drivers.init_axes() {
        stop_early(&o.drivers, &stop);
        return Err(e);
    }
    let written = if opts.write_cal.is_empty() {
        Vec::new()
    } else {
        match crate::write_cal::write_all(&mut o.drivers.imus, &opts.write_cal) {
            Ok(w) => w,
            Err(e) => {
                stop_early(&o.drivers, &stop);
                return Err(e);
            }
        }
    };
    let mut serials = BTreeMap::new();
    let mut imus = Vec::new();
    for spec in &rig.imu_specs {
        let Some(mut src) = o.drivers.imus.remove(&spec.id) else {
            continue;
        };
        if spec.serial.is_none()
            && let Ok(Some((_model, serial))) = src.identify()
        {
            serials.insert(spec.id.clone(), serial);
        }
        let reader = if matches!(source, RigSource::Hardware) {
            imu_reader::ImuReader::threaded(&spec.id, src, o.clock.clone())?
        } else {
            imu_reader::ImuReader::inline(&spec.id, src)
        };
        imus.push(ImuStream::new(spec.id.clone(), reader));
    }
    let info = match opts.start_unix_s {
        Some(t) => SessionInfo::at(rig, &opts.plan_label, src_kind, t),
        None => SessionInfo::now(rig, &opts.plan_label, src_kind),
    };
    let writer = create_session(
        &opts.out,
        rig,
        plan,
        &info,
        &serials,
        truth.as_deref(),
        WriterOptions {
            sync_chunks: !fast,
            ..WriterOptions::default()
        },
    );
    let writer = writer.and_then(|mut w| {
        if !written.is_empty() {
            let m = written
                .iter()
                .map(|s| (s.sensor.clone(), s.banks.join(",")))
                .collect();
            w.write_metadata(imurig_schemas::metadata::names::ONBOARD_CALIBRATION, &m)?;
        }
        Ok(w)
    });
    let writer = match writer {
        Ok(w) => w,
        Err(e) => {
            stop_early(&o.drivers, &stop);
            return Err(e);
        }
    };
    let mut inclinometers = Vec::new();
    for (name, dev) in std::mem::take(&mut o.drivers.inclinometers) {
        inclinometers.push(InclStream {
            name,
            device: dev,
            readings: 0,
        });
    }
    let streams = Streams {
        imus,
        inclinometers,
        poll_timeout: o.poll_timeout,
        loop_name: rig.loop_inclinometer().map(|(n, _)| n.to_string()),
        loop_readings: VecDeque::new(),
        base_static: (0.0, 0.0, 0),
        base_spin_max_deg: 0.0,
        serial: o.serial.clone(),
        spinning: false,
        gyro_tap: None,
    };
    let axes = Axes {
        x: o.drivers.x.clone(),
        y: o.drivers.y.clone(),
        z: o.drivers.z.clone(),
    };
    let mut e = Engine::new(
        rig,
        axes,
        streams,
        writer,
        o.clock.clone(),
        stop,
        opts.joint_rate_hz,
    );
    e.step_count = steps.len() as u32;
    e.chamber = chamber;
    e.progress = Some(progress::Progress::new(&times, opts.progress));
    let t0 = e.now();
    let mut steps_run = 0;
    let run = (|| -> Result<()> {
        start_streams(&mut e, rig)?;
        let label = opts.plan_label.clone();
        let n = steps.len();
        e.event(EventKind::SessionBegin, |ev| {
            ev.message = format!("plan {label}, {n} steps");
        })?;
        e.service()?;
        for (i, step) in steps.iter().enumerate() {
            e.begin_step(i, step)?;
            e.run_step(step, i == 0)?;
            steps_run = i + 1;
        }
        Ok(())
    })();
    if let Some(p) = &e.progress {
        p.finish();
    }
    let fault = run.err().map(|err| err.to_string());
    let ended = engine::shut_down(&mut e, &o.drivers, fault.as_deref());
    let stop_errors = ended.errors;
    let session_s = e.now().saturating_sub(t0) as f64 * 1e-9;
    let mut summary = build_summary(&mut e, rig, opts, session_s);
    summary.steps_run = steps_run;
    summary.steps_planned = steps.len();
    summary.wall_s = wall.elapsed().as_secs_f64();
    let mut fault = fault;
    if !stop_errors.is_empty() {
        let all = stop_errors.join("; ");
        summary
            .warnings
            .push(format!("safe stop met errors: {all}"));
        if fault.is_none() {
            fault = Some(format!("safe stop at the end met errors: {all}"));
        }
    }
    let unconfirmed: Vec<String> = ended.stop.unconfirmed().map(ToString::to_string).collect();
    if !unconfirmed.is_empty() {
        let all = unconfirmed.join("; ");
        summary.warnings.push(format!("safe stop: {all}"));
        if fault.is_none() {
            fault = Some(format!("safe stop at the end could not confirm: {all}"));
        }
    }
    let Engine { writer, .. } = e;
    if let Err(err) = writer.finish() {
        let msg = format!("closing the session file: {err}");
        fault = Some(fault.map_or(msg.clone(), |f| format!("{f}; {msg}")));
    }
    if opts.quick_fit && fault.is_none() {
        let (fits, problems) = quick_fit::quick_fit_lines(&opts.out);
        summary.fits = fits;
        summary.fit_problems = problems;
    }
    summary.fault.clone_from(&fault);
    summary.derive_warnings(5.0 * rig.motion.tolerance_deg, opts.lost_threshold);
    let data_lost = summary.data_lost(opts.lost_threshold);
    Ok(RecordOutcome {
        path: opts.out.clone(),
        fault,
        data_lost,
        summary,
        drives: ended.stop.drives,
    })
}

fn start_streams(e: &mut Engine<'_>, rig: &RigConfig) -> Result<()> {
    for s in &mut e.streams.inclinometers {
        let hz = rig.inclinometers.get(&s.name).map_or(10, |c| c.stream_hz);
        s.device.start_streaming(hz)?;
    }
    for s in &mut e.streams.imus {
        s.source.with_source(|src| src.start())?;
    }
    Ok(())
}

fn build_summary(
    e: &mut Engine<'_>,
    rig: &RigConfig,
    opts: &RecordOptions,
    session_s: f64,
) -> Summary {
    let now = e.now();
    let imus = e
        .streams
        .imus
        .iter_mut()
        .map(|s| {
            let st = s.source.stats();
            let rate = rig.imu(&s.id).map_or(0.0, |i| i.sample_rate_hz);
            let gap_end = s.tally.last_ns.map_or(0, |t| now.saturating_sub(t));
            ImuSummary {
                id: s.id.clone(),
                samples: s.tally.samples,
                missing: st.missing_samples,
                bad_frames: st.bad_frames,
                saturated_in_spin: s.tally.saturated_in_spin,
                saturated_static: s.tally.saturated_static,
                longest_gap_s: s.tally.longest_gap_ns.max(gap_end) as f64 * 1e-9,
                expected: rate * session_s,
            }
        })
        .collect();
    let (bx, by, bn) = e.streams.base_static;
    Summary {
        path: opts.out.display().to_string(),
        plan: opts.plan_label.clone(),
        session_s,
        imus,
        poses: e.poses.clone(),
        base_mean_deg: (bn > 0).then(|| [bx / bn as f64, by / bn as f64]),
        base_spin_max_deg: (bn > 0).then_some(e.streams.base_spin_max_deg),
        notes: e.notes.clone(),
        warnings: e.warnings.clone(),
        ..Summary::default()
    }
}
