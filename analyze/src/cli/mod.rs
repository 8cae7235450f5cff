//! The `imurig-analyze` command line (clap derive): `fit`, `segments`, `verify`,
//! `certificate`, `report`,
//! `export`, `import`, their arguments, and
//! [`run`], which `main.rs` calls. Results go to stdout and files, diagnostics to stderr
//! (tracing). Exit codes are [`imurig_schemas::exit`] (table in `docs/CONTRACTS.md`): 0 ok,
//! 1 failure, 2 bad usage or bad input, 3 completed but some data was lost or skipped,
//! 5 `report --fail-on-reject` with a rejected calibration.

pub mod certificate;
pub mod export;
pub mod fit;
pub mod fleet;
pub mod import;
pub mod mag;
pub mod noise;
pub mod report;
pub mod segments;
pub mod thermal;
pub mod verify;

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use imurig_cli::{Console, GlobalArgs};
use imurig_core::fit::Method;
use imurig_pipeline::Error as PipelineError;
use imurig_pipeline::replay::{ReplayOptions, SegmentSource};
use imurig_report::{Error, Result};

use imurig_schemas::exit;

/// imurig analyzer: segments calibration sessions (MCAP) and fits IMU scale, misalignment and
/// bias with honest uncertainty.
#[derive(Debug, Parser)]
#[command(
    name = "imurig-analyze",
    version,
    after_help = "Examples:\n  \
        imurig-analyze segments run1.mcap                  windows found from the session events\n  \
        imurig-analyze segments run1.mcap --from both      ... and where the signals disagree\n  \
        imurig-analyze fit run1.mcap run2.mcap --out cal/  pooled rig fit per sensor and range\n  \
        imurig-analyze noise static.mcap --out noise/      Allan deviation, noise.json\n\n\
        Exit codes: 0 ok, 1 failure, 2 bad usage or bad input, 3 completed but some data was lost\n\
        or skipped (truncated file, a sensor stream that stopped mid-session, dropped samples,\n\
        skipped windows or fits; listed on stderr and in summary.json), 5 `report --fail-on-reject`\n\
        and some calibration was rejected."
)]
pub struct Cli {
    /// -q, -v, --color, --no-progress (docs/CLI.md).
    #[command(flatten)]
    pub global: GlobalArgs,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Fit S and b per sensor, instrument and range from one or more sessions.
    Fit(fit::FitArgs),
    /// Print the windows found in a session.
    Segments(segments::SegmentsArgs),
    /// Allan deviation and noise terms (N, B, K, R, Q) of long static windows: noise.json.
    Noise(noise::NoiseArgs),
    /// Reports from sessions or `fit` outputs (provided by `imurig_report`).
    #[command(about = report::REPORT_ABOUT, after_help = report::REPORT_AFTER_HELP)]
    Report(report::ReportCommand),
    /// Calibration in another tool's format (provided by `imurig_pipeline::export`).
    #[command(about = export::EXPORT_ABOUT, after_help = export::EXPORT_AFTER_HELP)]
    Export(export::ExportCommand),
    // IMPORT: options in `import`, the work in `imurig_pipeline::import`.
    #[command(about = import::IMPORT_ABOUT, after_help = import::IMPORT_AFTER_HELP)]
    /// Convert a delimited text log into a session.
    Import(import::ImportArgs),
    /// Check calibrations out of sample against a verification run.
    Verify(verify::VerifyArgs),
    /// One sensor's calibration certificate (HTML, print-ready).
    Certificate(certificate::CertificateArgs),
    /// Magnetometer hard and soft iron (rig-referenced or ellipsoid), autopilot exports.
    Mag(mag::MagArgs),
    /// Bias(T) and scale(T) from sessions at several temperatures, autopilot exports.
    Thermal(thermal::ThermalArgs),
}

/// `--method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Known references from the rig poses (the thesis method).
    Rig,
    /// Rig-free: calibrated accelerometer norm = local g (accelerometer only for now).
    GravityNorm,
    /// Six faces (from the rig references or `x_p`.. labels) plus `x_rot`.. full turns.
    Ferraris,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Rig => Method::Rig,
            MethodArg::GravityNorm => Method::GravityNorm,
            MethodArg::Ferraris => Method::Ferraris,
        }
    }
}

/// `--from`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FromArg {
    /// Session events (falls back to signals when a session has none).
    Markers,
    /// The signals alone.
    Signals,
    /// Both, and report where they disagree.
    Both,
}

impl From<FromArg> for SegmentSource {
    fn from(f: FromArg) -> Self {
        match f {
            FromArg::Markers => SegmentSource::Markers,
            FromArg::Signals => SegmentSource::Signals,
            FromArg::Both => SegmentSource::Both,
        }
    }
}

/// Margins and flags shared by the subcommands.
#[derive(Debug, Clone, Args)]
pub struct WindowArgs {
    /// Seconds cut from the start of a static window (settling after the move).
    #[arg(long, default_value_t = 1.0, value_name = "S")]
    pub settle_s: f64,
    /// Seconds cut from the start of a spin window (ramp to the commanded rate) [default: 2;
    /// 0 for recorder sessions, whose `SPIN_BEGIN` already follows the ramp and settle time].
    #[arg(long, value_name = "S")]
    pub ramp_s: Option<f64>,
    /// Seconds cut from the end of every window.
    #[arg(long, default_value_t = 0.2, value_name = "S")]
    pub tail_s: f64,
    /// Shortest window kept after trimming, seconds (shorter ones are flagged).
    #[arg(long, default_value_t = 1.0, value_name = "S")]
    pub min_window_s: f64,
    /// Worker threads (default: all cores).
    #[arg(long, short = 'j', value_name = "N")]
    pub jobs: Option<usize>,
    /// Read only this `sensor_msgs/msg/Imu` topic (repeat for several; default: all). Any
    /// ROS 2 MCAP file or rosbag2 directory is read, imurig metadata or not.
    #[arg(long = "topic", value_name = "TOPIC")]
    pub topics: Vec<String>,
}

fn ns(s: f64, name: &str) -> Result<i64> {
    if s.is_finite() && s >= 0.0 {
        Ok((s * 1e9).round() as i64)
    } else {
        Err(Error::invalid(name, "a finite number of seconds >= 0", s))
    }
}

impl WindowArgs {
    /// Replay options from the arguments.
    pub fn replay_options(&self, source: SegmentSource) -> Result<ReplayOptions> {
        let mut o = ReplayOptions {
            source,
            ..ReplayOptions::default()
        };
        o.margins.static_settle_ns = ns(self.settle_s, "--settle-s")?;
        if let Some(r) = self.ramp_s {
            o.margins.spin_ramp_ns = ns(r, "--ramp-s")?;
            o.spin_ramp_from_session = false;
        }
        o.margins.static_tail_ns = ns(self.tail_s, "--tail-s")?;
        o.margins.spin_tail_ns = o.margins.static_tail_ns;
        o.margins.min_duration_ns = ns(self.min_window_s, "--min-window-s")?;
        o.imu_topics.clone_from(&self.topics);
        Ok(o)
    }

    /// Runs `f` in a rayon pool of `--jobs` threads.
    pub fn in_pool<T: Send>(&self, f: impl FnOnce() -> T + Send) -> Result<T> {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.jobs {
            if n == 0 {
                return Err(Error::invalid("--jobs", "at least 1", "0"));
            }
            b = b.num_threads(n);
        }
        let pool = b
            .build()
            .map_err(|e| Error::invalid("--jobs", "a thread pool", e))?;
        Ok(pool.install(f))
    }
}

/// Exit code for an error: 2 for bad input (unreadable session, invalid argument), else 1.
pub fn exit_code_of(e: &Error) -> u8 {
    match e {
        Error::Pipeline(PipelineError::Import(e)) => e.exit_code(),
        Error::Pipeline(e) if e.is_bad_input() => exit::BAD_INPUT,
        _ => exit::FAILURE,
    }
}

/// Runs a parsed command line, printing through `console`; returns the exit code. Errors
/// are printed by the caller ([`Console::error`]).
pub fn run(cli: Cli, console: &Console) -> Result<u8> {
    match cli.command {
        Command::Fit(a) => fit::run_fit(&a, console),
        Command::Segments(a) => segments::run_segments(&a, console),
        Command::Verify(a) => verify::run_verify(&a, console),
        Command::Certificate(a) => certificate::run_certificate(&a, console),
        Command::Mag(a) => mag::run_mag(&a, console),
        Command::Thermal(a) => thermal::run_thermal(&a, console),
        Command::Noise(a) => noise::run_noise(&a, console),
        Command::Report(a) => report::run_report(&a, console),
        Command::Export(a) => export::run_export(a),
        Command::Import(a) => {
            refuse_stdout(
                &a.out,
                "a session (MCAP)",
                "the writer seeks back to close chunks and write the index",
                "file path",
            )?;
            let report = import::run_import(&a, console.progress())?;
            console.out(&report.to_string());
            Ok(if report.lost_data() {
                exit::DATA_LOST
            } else {
                exit::OK
            })
        }
    }
}

/// The convention's own errors as this binary's: `--out -` refused is bad input (exit 2),
/// a failed write to stdout an output failure.
pub fn from_cli(e: imurig_cli::Error) -> Error {
    match e {
        imurig_cli::Error::StdoutRefused { what, why, instead } => Error::invalid(
            "--out -",
            &format!("a {instead}"),
            format!("{what}, which cannot be written to stdout ({why})"),
        ),
        other => Error::output(std::path::Path::new("stdout"), other),
    }
}

/// `--out -` refused (exit 2) for commands that write a directory or a seekable file: `what`
/// they write, `why` it cannot be streamed, `instead` what to give.
pub fn refuse_stdout(out: &std::path::Path, what: &str, why: &str, instead: &str) -> Result<()> {
    imurig_cli::output::refuse_stdout(out, what, why, instead).map_err(from_cli)
}

/// `--out -` refused for commands that write a directory of files.
pub fn refuse_dir_stdout(out: &std::path::Path) -> Result<()> {
    refuse_stdout(
        out,
        "output of several files",
        "one stream holds one file",
        "directory",
    )
}

/// Checks the session paths exist (files, or rosbag2 directories) before any work, naming
/// the first missing one.
pub fn check_inputs(paths: &[PathBuf]) -> Result<()> {
    for p in paths {
        let bag_dir = p.is_dir()
            && p.join(imurig_pipeline::replay::source::ROSBAG2_METADATA)
                .is_file();
        if !p.is_file() && !bag_dir {
            return Err(PipelineError::BadSession {
                path: p.display().to_string(),
                message: if p.exists() {
                    "not a file (nor a rosbag2 directory with metadata.yaml)".to_owned()
                } else {
                    "no such file".to_owned()
                },
            }
            .into());
        }
    }
    Ok(())
}
