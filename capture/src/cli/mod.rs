//! The `imurig-capture` command line (clap derive): `record`, `plan`, `sim-devices`,
//! `calibrate-rig`, `write-cal` (the simulated-fleet demo is the separate `imurig-demo` binary). [`main_with`] parses the arguments, runs the command and maps the
//! outcome to the exit codes of `docs/CONTRACTS.md`: 0 ok, 1 failure (the rig stopped and
//! disabled, read back from every drive), 2 bad usage or bad input, 3 completed but some
//! data was lost (said which, on stderr), 4 the rig may still be moving (a drive did not
//! confirm rest and disable; stderr names it and says what to do).

mod calibrate_cmd;
mod plan_cmd;
mod record_cmd;
mod sim_devices;
mod write_cal_cmd;

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use imurig_cli::{Console, GlobalArgs};

use crate::config::RigConfig;
use crate::error::{Error, Result};

/// The built-in simulated rig (`capture/examples/rigs/sim.toml`), used by `--sim` without
/// `--rig`.
pub const SIM_RIG_TOML: &str = include_str!("../../examples/rigs/sim.toml");

use imurig_schemas::exit;

#[derive(Debug, Parser)]
#[command(
    name = "imurig-capture",
    version,
    about = "Drive a 3-gimbal IMU calibration rig (or its simulator) and record sessions",
    long_about = "Drive a 3-gimbal IMU calibration rig (or its built-in simulator) through a \
calibration plan and record every stream into one MCAP session file.\n\n\
Try it without hardware:\n  \
imurig-capture record --sim --plan eleven-position --out out/session.mcap\n\n\
Exit codes: 0 ok, 1 failure (device fault, I/O, signal; the rig stopped), 2 bad usage or \
input, 3 completed but some data was lost, 4 the rig may still be moving (a drive did not \
confirm the stop).",
    after_help = "Examples:\n  \
imurig-capture plan eleven-position --rig rig.toml      # steps and estimated duration\n  \
imurig-capture record --sim --plan six-position --out s.mcap\n  \
imurig-capture record --rig lab.toml --plan my-plan.toml --out run1.mcap --log-serial\n  \
imurig-capture sim-devices --rig capture/examples/rigs/sim.toml   # serve on ptys\n  \
imurig-capture calibrate-rig --rig lab.toml --write      # measure counts per degree\n  \
imurig-capture write-cal cal/exls3-a_*.json --rig lab.toml   # into the sensor's memory\n\n\
The simulated fleet -> HTML report demo is its own binary: imurig-demo --out out/demo"
)]
struct Cli {
    /// -q, -v, --color, --no-progress (docs/CLI.md).
    #[command(flatten)]
    global: GlobalArgs,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a plan on the rig (or the simulator) and record a session.
    #[command(after_help = "Examples:\n  \
imurig-capture record --sim --plan eleven-position --out out/session.mcap\n  \
imurig-capture record --sim --realtime --seed 3 --plan capture/examples/plans/custom.toml --out s.mcap\n  \
imurig-capture record --rig lab.toml --plan six-position --out run1.mcap --log-serial\n  \
imurig-capture record --sim --plan capture/examples/plans/z-rate.toml --out z.mcap\n\n\
With --sim and no --rig the built-in simulated rig (four IMUs) is used. A plan's [z_rate] \
table measures the Z rate table's counts per degree first (about 12 min) and commands \
every spin with it. The file stays \
readable whatever happens: on a fault or a signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT; a \
second one skips the wait for rest) the rig is stopped safely, a FAULT event is written \
and the file is closed. Z spins as bounded moves ([motion] spin_horizon_s ahead, 8 s by \
default), so it comes to rest by itself if the recorder is killed.")]
    Record(RecordArgs),
    /// Print a plan's steps and its estimated duration on a rig.
    #[command(after_help = "Examples:\n  \
imurig-capture plan six-position\n  \
imurig-capture plan eleven-position --rig lab.toml\n  \
imurig-capture plan capture/examples/plans/custom.toml")]
    Plan(PlanArgs),
    /// Serve the simulated devices on pseudo-terminals (real time) until Ctrl-C.
    #[command(after_help = "Example:\n  \
imurig-capture sim-devices --rig capture/examples/rigs/sim.toml > pty-rig.toml\n  \
imurig-capture record --rig pty-rig.toml --plan six-position --out s.mcap   # other shell\n\n\
Prints a rig configuration whose ports point at the pseudo-terminals on stdout; the \
real serial drivers then talk to the simulator as to hardware.")]
    SimDevices(SimDevicesArgs),
    /// Measure the X and Y counts per degree with the fork inclinometer.
    #[command(after_help = "Examples:\n  \
imurig-capture calibrate-rig --rig lab.toml            # measure and print\n  \
imurig-capture calibrate-rig --rig lab.toml --write    # and write into lab.toml\n  \
imurig-capture calibrate-rig --sim --rig capture/examples/rigs/sim.toml\n\n\
Thesis procedure: 10 relative moves each of 1000, 5000 and 10000 counts on X and on Y, \
each measured with the fork inclinometer; degrees per count, inverted.")]
    CalibrateRig(CalibrateArgs),
    /// Write fitted calibrations into the sensors' memory, read them back, store and apply.
    #[command(after_help = "Examples:\n  \
imurig-capture write-cal cal/exls3-a_*.json --rig lab.toml --dry-run   # what would be sent\n  \
imurig-capture write-cal cal/exls3-a_*.json --rig lab.toml\n  \
imurig-capture record --sim --write-cal cal/exls3-a_*.json --plan verify --out verify.mcap\n\n\
Each FIT is a calibration result of `imurig-analyze fit` (one sensor, instrument and range). \
The sensor id must be in the rig, the range offered by the sensor, the values finite and C's \
diagonal positive. Per sensor every register is written, read back and compared bit for bit \
(the device stores f32); only when all match are they stored (CS) and applied on board (CE1). \
Sensors whose protocol has no calibration memory (text streams) are refused: apply their \
fit in the analyzer (`imurig-analyze verify --fits`). With --sim the in-process simulator \
forgets the calibration when the command ends: to record with it, use `record --write-cal`.")]
    WriteCal(WriteCalArgs),
}

#[derive(Debug, Args)]
struct WriteCalArgs {
    /// Calibration results (fit JSON files of `imurig-analyze fit`).
    #[arg(required = true, value_name = "FIT.json")]
    fits: Vec<PathBuf>,
    #[command(flatten)]
    rig: RigArgs,
    /// Check the files and print the commands; open no device.
    #[arg(long)]
    dry_run: bool,
}

#[derive(Debug, Args)]
struct RigArgs {
    /// Rig configuration (TOML). With --sim it may be omitted: the built-in simulated rig.
    #[arg(long, value_name = "RIG.toml")]
    rig: Option<PathBuf>,
    /// Use the in-process simulated rig instead of real ports.
    #[arg(long)]
    sim: bool,
    /// Simulator seed (default: the rig file's [sim] seed, else 1).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
}

// Independent command-line switches.
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Args)]
struct RecordArgs {
    #[command(flatten)]
    rig: RigArgs,
    /// Built-in plan (`six-position`, `eleven-position`, `long-static[:SECONDS]`) or a plan file.
    #[arg(long, value_name = "PLAN")]
    plan: String,
    /// Session file to write (its directory is created; not `-`: the MCAP writer seeks).
    #[arg(long, short = 'o', value_name = "SESSION.mcap")]
    out: PathBuf,
    /// Print the end summary as one JSON document on stdout (nothing else on stdout).
    #[arg(long)]
    json: bool,
    /// With --sim: run the simulator in real time instead of as fast as possible.
    #[arg(long)]
    realtime: bool,
    /// Log all serial traffic on /serial/<device>.
    #[arg(long)]
    log_serial: bool,
    /// With --sim: write the simulator's ground truth as metadata `imurig.truth` (the
    /// default in sim mode; `--no-truth` leaves it out).
    #[arg(long, conflicts_with = "no_truth")]
    write_truth: bool,
    /// With --sim: do not write the simulator's ground truth.
    #[arg(long)]
    no_truth: bool,
    /// Skip the quick fit at the end.
    #[arg(long)]
    no_fit: bool,
    /// Encoder poll rate for /rig/joints, Hz.
    #[arg(long, default_value_t = 50.0, value_name = "HZ")]
    joint_rate: f64,
    /// Write these calibrations (fit JSON files) into the sensors before the run, verified by
    /// read-back, and record with them applied on board (a verification run; see
    /// `write-cal`).
    #[arg(long, value_name = "FIT.json", num_args = 1..)]
    write_cal: Vec<PathBuf>,
    /// Session start as Unix seconds (default: now). Log times in the file are this plus
    /// the session clock; fix it for byte-identical simulated sessions.
    #[arg(long, value_name = "UNIX_S")]
    start_unix_s: Option<u64>,
}

#[derive(Debug, Args)]
struct PlanArgs {
    /// Built-in plan name or plan file.
    name: String,
    /// Rig configuration (default: the built-in simulated rig).
    #[arg(long, value_name = "RIG.toml")]
    rig: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct SimDevicesArgs {
    /// Rig configuration the simulator mirrors (default: the built-in simulated rig).
    #[arg(long, value_name = "RIG.toml")]
    rig: Option<PathBuf>,
    /// Simulator seed (default: the rig file's [sim] seed, else 1).
    #[arg(long, value_name = "N")]
    seed: Option<u64>,
    /// Write the rig configuration pointing at the pseudo-terminals here (default `-`:
    /// stdout).
    #[arg(long, short = 'o', value_name = "RIG.toml", default_value = imurig_cli::output::STDOUT)]
    out: PathBuf,
}

#[derive(Debug, Args)]
struct CalibrateArgs {
    #[command(flatten)]
    rig: RigArgs,
    /// Write the measured counts per degree into the rig file (comments kept).
    #[arg(long)]
    write: bool,
    /// Also measure Z counts per degree (gyro transfer from inclinometer-measured X moves to
    /// whole Z turns; needs the fixture's IMUs; about 10 minutes).
    #[arg(long)]
    z_rate: bool,
}

/// An input file that cannot be read is bad input (exit code 2), not a device failure.
pub fn as_input(e: Error) -> Error {
    match e {
        Error::Io { context, source } => Error::Config {
            path: PathBuf::from(context),
            message: source.to_string(),
        },
        other => other,
    }
}

/// The convention's own errors (`--out -` refused, stdout closed, JSON): `-` refused is bad
/// input, the others are output failures.
pub fn from_cli(e: imurig_cli::Error) -> Error {
    match e {
        imurig_cli::Error::StdoutRefused { .. } => Error::Cli(e),
        imurig_cli::Error::Write { what, source } => Error::Io {
            context: format!("writing {what}"),
            source,
        },
        imurig_cli::Error::Json(j) => Error::Io {
            context: "writing the JSON document".to_owned(),
            source: std::io::Error::other(j),
        },
    }
}

/// A plan by built-in name or file; an unreadable file is bad input.
pub fn load_plan(name: &str) -> Result<crate::plan::Plan> {
    crate::plan::Plan::resolve(name).map_err(as_input)
}

/// Load `path`, or the built-in simulated rig when `path` is `None` and `allow_builtin`.
pub fn load_rig(path: Option<&PathBuf>, allow_builtin: bool) -> Result<RigConfig> {
    match path {
        // An unreadable rig file is a rig error, so bad input like an invalid one.
        Some(p) => Ok(RigConfig::load(p)?),
        None if allow_builtin => Ok(RigConfig::from_toml_str(
            SIM_RIG_TOML,
            "<built-in sim.toml>",
        )?),
        None => Err(Error::RigRequired),
    }
}

/// The seed to use: given, else the rig's `[sim] seed`, else 1.
pub fn seed_for(rig: &RigConfig, seed: Option<u64>) -> Result<u64> {
    if let Some(s) = seed {
        return Ok(s);
    }
    Ok(crate::sim::SimOverrides::from_rig(rig)?.seed.unwrap_or(1))
}

/// True for errors that mean bad input (exit code 2) rather than a failure.
pub fn is_bad_input(e: &Error) -> bool {
    match e {
        Error::Config { .. }
        | Error::Limit { .. }
        | Error::Plan { .. }
        | Error::PlanName { .. }
        | Error::SpinHorizon { .. }
        | Error::RealtimeWithoutSim
        | Error::RigRequired
        | Error::WriteWithoutRigFile
        | Error::SimRigWithoutSim { .. }
        | Error::Cli(_)
        | Error::NoCalibrationMemory { .. }
        | Error::NoOpenDriver { .. }
        // Kept as it was when these were `Invalid` strings: every refusal or failed check
        // of the self-calibration exits 2.
        | Error::Calibrate(_)
        | Error::Rig(_)
        | Error::FixedRanges { .. }
        | Error::BadCommand { .. }
        | Error::NotAnInteger { .. }
        | Error::DriveLimits { .. }
        | Error::TargetRange { .. }
        | Error::VelocityRange { .. }
        | Error::NoMoveStarted { .. }
        | Error::SimPortWithoutSim { .. }
        | Error::UnknownAxis { .. }
        | Error::UnknownLine { .. }
        | Error::UnknownParser { .. }
        | Error::NoCsvTable { .. } => true,
        // A poisoned lock or a reader thread that ended are failures, not bad input.
        // The simulator's refusals are bad input; a pseudo-terminal that fails is not.
        Error::Sim(s) => !matches!(s, crate::sim::Error::Io { .. }),
        _ => false,
    }
}

fn exit_for(console: &Console, e: &Error) -> ExitCode {
    console.error(e);
    ExitCode::from(if is_bad_input(e) {
        exit::BAD_INPUT
    } else {
        exit::FAILURE
    })
}

/// Parse `args` (program name first) and run; every outcome is an exit code.
pub fn main_with<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli: Cli = match imurig_cli::parse(args.into_iter().map(Into::into)) {
        Ok(c) => c,
        Err(code) => return ExitCode::from(code),
    };
    let console = cli.global.init("imurig-capture");
    let result = match cli.command {
        Command::Record(a) => record_cmd::run(&a, &console),
        Command::Plan(a) => plan_cmd::run(&a, &console),
        Command::SimDevices(a) => sim_devices::run(&a, &console),
        Command::CalibrateRig(a) => calibrate_cmd::run(&a, &console),
        Command::WriteCal(a) => write_cal_cmd::run(&a, &console),
    };
    result.unwrap_or_else(|e| exit_for(&console, &e))
}
