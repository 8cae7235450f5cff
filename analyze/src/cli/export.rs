//! `imurig-analyze export`: the clap options, converted to [`imurig_pipeline::export::ExportArgs`],
//! and [`run_export`] (`--out -` or no `--out`: the text on stdout).

use std::path::PathBuf;

use imurig_pipeline::export::{ExportArgs, ExportFormat};
use imurig_report::Result;
use imurig_schemas::exit;

/// One-line help of the `export` subcommand.
pub const EXPORT_ABOUT: &str = "Write a calibration for ROS imu_calib, firmware (C header), PX4, ArduPilot, Kalibr, OpenVINS or as canonical JSON";

/// Extended help of the `export` subcommand.
pub const EXPORT_AFTER_HELP: &str = "\
Our convention: raw = S * ref + b; calibrated = C * (raw - b); C = S^-1. Each format converts:
  ros        imu_calib YAML: corrected = SM * raw - bias, so SM = C and bias = C * b
  c-header   static const float C[3][3] and B[3], an apply function, include guard
  px4        CAL_ACC<n>_XOFF.. = b, CAL_ACC<n>_XSCALE.. = diag(C); gyro: CAL_GYRO<n>_XOFF.. only
  ardupilot  INS_ACCOFFS_X.. = b, INS_ACCSCAL_X.. = diag(C); gyro: INS_GYROFFS_X.. and
             INS_GYR_CAL,0 (else ArduPilot re-estimates the offsets at every boot)
  json       the calibration itself, validated (convention, units, C = S^-1) and pretty-printed
  kalibr     imu.yaml: noise densities (N) and random walks (K) of the sensor, rostopic,
             update_rate, from --noise FILE (imurig.noise/1, docs/NOISE.md)
  openvins   kalibr_imu_chain.yaml: the same noise values, identity intrinsics (feed OpenVINS
             data corrected with the imurig calibration), from --noise FILE
px4 and ardupilot hold a diagonal model: the misalignment is dropped, with a warning on stderr
and in the file.

Examples:
  imurig-analyze export cal/imu0_accelerometer_2g.json --format ros --out imu_calib.yaml
  imurig-analyze export cal/imu0_accelerometer_2g.json --format px4 --instance 1 -o -
  imurig-analyze export cal/imu0_gyroscope_250dps.json --format kalibr --noise noise.json";

/// Export formats (`--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatArg {
    /// ROS `imu_calib` YAML (`SM`, `bias`).
    Ros,
    /// C header for firmware (`static const float` C and b, include guard).
    CHeader,
    /// PX4 parameter file (`QGroundControl` format; diagonal only).
    Px4,
    /// `ArduPilot` parameter file (diagonal only).
    Ardupilot,
    /// The canonical calibration JSON, validated and pretty-printed.
    Json,
    /// Kalibr `imu.yaml` (noise values from `--noise FILE`).
    Kalibr,
    /// `OpenVINS` `kalibr_imu_chain.yaml` (noise values from `--noise FILE`).
    Openvins,
}

impl From<FormatArg> for ExportFormat {
    fn from(f: FormatArg) -> Self {
        match f {
            FormatArg::Ros => ExportFormat::Ros,
            FormatArg::CHeader => ExportFormat::CHeader,
            FormatArg::Px4 => ExportFormat::Px4,
            FormatArg::Ardupilot => ExportFormat::Ardupilot,
            FormatArg::Json => ExportFormat::Json,
            FormatArg::Kalibr => ExportFormat::Kalibr,
            FormatArg::Openvins => ExportFormat::OpenVins,
        }
    }
}

/// Arguments of `imurig-analyze export`.
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct ExportCommand {
    /// A calibration JSON written by `imurig-analyze fit` (one sensor, instrument and range).
    #[arg(value_name = "CAL.json")]
    pub calibration: PathBuf,
    /// Target format: ros (`imu_calib` YAML), c-header, px4, ardupilot (both diagonal only:
    /// misalignment is dropped, with a warning), json (canonical, validated), kalibr or
    /// openvins (both need --noise).
    #[arg(long, value_enum)]
    pub format: FormatArg,
    /// Write here instead of stdout (`-`: stdout, the default).
    #[arg(long, short = 'o', value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Autopilot sensor instance (PX4 `CAL_ACC<n>`, `ArduPilot` `INS_ACC`, `INS_ACC2`, ...).
    #[arg(long, default_value_t = 0)]
    pub instance: u8,
    /// Noise file (`imurig.noise/1`, see docs/NOISE.md; the `noise` command writes it):
    /// required by `kalibr` and `openvins`.
    #[arg(long, value_name = "NOISE.json")]
    pub noise: Option<PathBuf>,
}

impl From<ExportCommand> for ExportArgs {
    fn from(c: ExportCommand) -> Self {
        Self {
            calibration: c.calibration,
            format: c.format.into(),
            out: c.out.filter(|p| !imurig_cli::output::is_stdout(p)),
            instance: c.instance,
            noise: c.noise,
        }
    }
}

/// Runs `export`: the exported text goes to the file or to stdout (whatever `-q` says: it is
/// the command's data); each warning is printed once, on stderr.
pub fn run_export(a: ExportCommand) -> Result<u8> {
    let out = imurig_pipeline::export::run_export(&a.into())?;
    for w in &out.warnings {
        tracing::warn!("{w}");
    }
    match &out.path {
        Some(p) => tracing::info!("wrote {}", p.display()),
        None => imurig_cli::output::write_or_stdout(
            std::path::Path::new(imurig_cli::output::STDOUT),
            out.text.as_bytes(),
        )
        .map_err(super::from_cli)?,
    }
    Ok(exit::OK)
}
