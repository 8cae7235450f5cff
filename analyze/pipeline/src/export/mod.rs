//! `imurig-analyze export CAL.json --format ...`: one calibration in the layout another tool
//! reads. Every format states our convention (`raw = S * ref + b; calibrated = C * (raw - b);
//! C = S^-1`) and the target's, and converts between them:
//!
//! | format | target applies | we write |
//! |---|---|---|
//! | [`ros`] (`imu_calib`) | `corrected = SM * raw - bias` | `SM = C`, `bias = C * b` |
//! | [`c_header`] | `calibrated = C * (raw - b)` | `C`, `b`, an inline apply function |
//! | [`px4`] | `corrected = (raw - OFF) .* SCALE` | `OFF = b`, `SCALE = diag(C)` (accel); gyro `OFF = b` only |
//! | [`ardupilot`] | accel `(raw - OFFS) .* SCAL`, gyro `raw - OFFS` | `OFFS = b`, `SCAL = diag(C)` |
//! | [`json`] | | the canonical calibration JSON, validated, pretty-printed |
//! | [`kalibr`] (`imu.yaml`) | noise model only | `N`, `K` of the sensor from `--noise FILE` |
//! | [`openvins`] (`kalibr_imu_chain.yaml`) | identity intrinsics | noise as Kalibr; data pre-corrected |
//!
//! `kalibr` and `openvins` need an `imurig.noise/1` file (`docs/NOISE.md`, the `noise`
//! command's output); without one they are refused.
//!
//! The autopilot formats hold a diagonal model only: the misalignment (off-diagonal `C`) is
//! dropped, which [`export`] reports as a warning (printed to stderr by [`run_export`] and
//! written into the file as a comment). `diag(C)` rather than `1 / diag(S)` is used because, for
//! references spread over all directions, it is the diagonal matrix closest to `C` (least
//! squares over the entries), so it is the best diagonal correction of `raw - b`.

pub mod ardupilot;
pub mod c_header;
pub mod compass;
pub mod json;
pub mod kalibr;
pub mod openvins;
#[cfg(test)]
pub(crate) mod param_check;
pub mod px4;
pub mod ros;
pub mod thermal_params;

use crate::noise_file::NoiseFile;

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use imurig_core::fit::{CONVENTION, Calibration};

/// Export formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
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
    /// Kalibr `imu.yaml` (noise densities, random walks, topic, rate; needs a noise file).
    Kalibr,
    /// `OpenVINS` `kalibr_imu_chain.yaml` (needs a noise file).
    OpenVins,
}

impl ExportFormat {
    /// Whether the format needs an `imurig.noise/1` file.
    pub fn needs_noise(self) -> bool {
        matches!(self, Self::Kalibr | Self::OpenVins)
    }
}

/// The numeric range of a calibration's range label (`"2g"` -> 2, `"250dps"` -> 250);
/// `None` for `unknown`.
pub fn range_value(label: &str) -> Option<f64> {
    let digits = label.trim_end_matches(|c: char| c.is_ascii_alphabetic());
    digits.parse().ok()
}

/// What [`run_export`] reads, converts and writes (the CLI's `export` options).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportArgs {
    /// A calibration JSON written by `imurig-analyze fit` (one sensor, instrument and range).
    pub calibration: PathBuf,
    /// Target format: ros (`imu_calib` YAML), c-header, px4, ardupilot (both diagonal only:
    /// misalignment is dropped, with a warning) or json (canonical, validated).
    pub format: ExportFormat,
    /// Write here instead of stdout.
    pub out: Option<PathBuf>,
    /// Autopilot sensor instance (PX4 `CAL_ACC<n>`, `ArduPilot` `INS_ACC`, `INS_ACC2`, ...).
    pub instance: u8,
    /// An `imurig.noise/1` file (`docs/NOISE.md`), required by `kalibr` and `openvins`.
    pub noise: Option<PathBuf>,
}

/// What an export produced.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ExportOutput {
    /// The file text.
    pub text: String,
    /// Warnings (also in the text as comments, except for JSON, which has no comments).
    pub warnings: Vec<String>,
    /// Where it was written (`None`: stdout).
    pub path: Option<PathBuf>,
}

/// Fails on the first number of `values` that is NaN, infinite or, when `float32` (a C
/// `float`, a PX4 or `ArduPilot` parameter), beyond the range of a 32-bit float.
fn check_numbers<'a>(
    field: &str,
    values: impl IntoIterator<Item = &'a f64>,
    float32: bool,
) -> Result<()> {
    for v in values {
        if !v.is_finite() {
            return Err(Error::invalid(field, "finite numbers", v));
        }
        if float32 && v.abs() > f64::from(f32::MAX) {
            return Err(Error::invalid(
                field,
                "numbers within the range of a 32-bit float (|v| <= 3.4e38)",
                v,
            ));
        }
    }
    Ok(())
}

/// Checks that a calibration is internally consistent: our convention, a sensor id safe in a
/// file ([`imurig_schemas::topics::check_name`]), finite numbers (every field), units matching
/// the instrument, and `C * S = I`.
pub fn validate(cal: &Calibration) -> Result<()> {
    imurig_schemas::topics::check_name(&cal.sensor_id)
        .map_err(|e| Error::invalid("sensor_id", "a safe sensor id", e))?;
    if cal.convention != CONVENTION {
        return Err(Error::invalid("convention", CONVENTION, &cal.convention));
    }
    if cal.units != cal.instrument.si_unit() {
        return Err(Error::invalid(
            "units",
            cal.instrument.si_unit(),
            &cal.units,
        ));
    }
    check_numbers("S", cal.s.iter().flatten(), false)?;
    check_numbers("C", cal.c.iter().flatten(), false)?;
    check_numbers("b", &cal.b, false)?;
    check_numbers("S_std", cal.s_std.iter().flatten(), false)?;
    check_numbers("b_std", &cal.b_std, false)?;
    check_numbers("residual_rms", [&cal.residual_rms], false)?;
    check_numbers("covariance", cal.covariance.iter().flatten(), false)?;
    check_numbers(
        "S_std_stat",
        cal.s_std_stat.iter().flatten().flatten(),
        false,
    )?;
    check_numbers("S_std_sys", cal.s_std_sys.iter().flatten().flatten(), false)?;
    check_numbers("b_std_stat", cal.b_std_stat.iter().flatten(), false)?;
    check_numbers("b_std_sys", cal.b_std_sys.iter().flatten(), false)?;
    let err = (cal.c_matrix() * cal.s_matrix() - nalgebra::Matrix3::identity())
        .abs()
        .max();
    if err > 1e-6 {
        return Err(Error::invalid(
            "C",
            "the inverse of S (|C*S - I| <= 1e-6)",
            format!("{err:e}"),
        ));
    }
    Ok(())
}

/// `imurig_analyze` version and the calibration's identity, for headers.
pub(crate) fn provenance(cal: &Calibration) -> String {
    format!(
        "{} {} {} ({:?} fit, {} windows, sessions: {}, residual rms {:e} {}), exported by imurig-analyze {}",
        cal.sensor_id,
        cal.instrument.name(),
        cal.range,
        cal.method,
        cal.windows_used,
        if cal.sessions.is_empty() {
            "-".to_owned()
        } else {
            cal.sessions.join(", ")
        },
        cal.residual_rms,
        cal.units,
        env!("CARGO_PKG_VERSION"),
    )
}

/// The warning of the diagonal-only formats, with the largest dropped entry of the
/// normalized matrix (each row of C divided by its diagonal entry, so that the number is the
/// misalignment angle whatever the scale: a calibration of raw counts has C far from 1).
pub(crate) fn misalignment_warning(cal: &Calibration, target: &str) -> Option<String> {
    let mut worst = 0.0_f64;
    for i in 0..3 {
        for j in 0..3 {
            if i != j {
                let d = cal.c[i][i];
                let r = if d == 0.0 {
                    f64::INFINITY
                } else {
                    cal.c[i][j] / d
                };
                worst = worst.max(r.abs());
            }
        }
    }
    (worst > 0.0).then(|| {
        format!(
            "{target} holds a diagonal scale only: the misalignment (off-diagonal C normalized by its diagonal, largest |C_ij / C_ii| = {worst:.3e}, about {:.2} mrad) is dropped",
            worst * 1e3
        )
    })
}

/// Checks the numbers `format` writes, derived ones included (`C * b` for ROS), are finite
/// and, for the formats that store 32-bit floats, within their range: no `NaN`, `inf` or
/// overflowing literal ever reaches a file.
fn check_written(cal: &Calibration, format: ExportFormat, instance: u8) -> Result<()> {
    match format {
        ExportFormat::Ros => {
            let bias = cal.c_matrix() * cal.b_vector();
            check_numbers("bias = C * b", bias.iter(), false)
        }
        ExportFormat::CHeader => {
            check_numbers("C", cal.c.iter().flatten(), true)?;
            check_numbers("b", &cal.b, true)
        }
        ExportFormat::Px4 => px4::params(cal, instance)
            .iter()
            .try_for_each(|(name, v)| check_numbers(name, [v], true)),
        ExportFormat::Ardupilot => ardupilot::params(cal, instance)
            .iter()
            .try_for_each(|(name, v)| check_numbers(name, [v], true)),
        ExportFormat::Json | ExportFormat::Kalibr | ExportFormat::OpenVins => Ok(()),
    }
}

/// Renders `cal` in `format` (pure; no I/O). `kalibr` and `openvins` need noise values: use
/// [`export_with_noise`].
pub fn export(cal: &Calibration, format: ExportFormat, instance: u8) -> Result<ExportOutput> {
    export_with_noise(cal, format, instance, None)
}

/// [`export`] with the noise file the `kalibr` and `openvins` formats read (refused without).
pub fn export_with_noise(
    cal: &Calibration,
    format: ExportFormat,
    instance: u8,
    noise: Option<&NoiseFile>,
) -> Result<ExportOutput> {
    validate(cal)?;
    let need = |name: &str| {
        noise.ok_or_else(|| {
            Error::invalid(
                "--noise",
                &format!(
                    "an imurig.noise/1 file for --format {name} (its noise densities and random walks; see docs/NOISE.md, written by the noise command)"
                ),
                "none given",
            )
        })
    };
    let (text, warnings) = match format {
        ExportFormat::Ros => ros::render(cal),
        ExportFormat::CHeader => (c_header::render(cal), Vec::new()),
        ExportFormat::Px4 => px4::render(cal, instance)?,
        ExportFormat::Ardupilot => ardupilot::render(cal, instance)?,
        ExportFormat::Json => json::render(cal)?,
        ExportFormat::Kalibr => kalibr::render(cal, need("kalibr")?)?,
        ExportFormat::OpenVins => openvins::render(cal, need("openvins")?)?,
    };
    // After rendering, which checks the instance the parameter names are built from.
    check_written(cal, format, instance)?;
    Ok(ExportOutput {
        text,
        warnings,
        path: None,
    })
}

/// Reads and parses a calibration JSON.
pub fn read_calibration(path: &Path) -> Result<Calibration> {
    let what = format!("calibration {}", path.display());
    let text =
        std::fs::read_to_string(path).map_err(|e| Error::invalid(&what, "a readable file", e))?;
    serde_json::from_str(&text)
        .map_err(|e| Error::invalid(&what, "a calibration JSON (see docs/CONTRACTS.md)", e))
}

/// Runs `export`: reads, validates, converts; writes to `out` when given. Printing (the text
/// when there is no `out`, the warnings) is the caller's, so that each is printed once.
pub fn run_export(args: &ExportArgs) -> Result<ExportOutput> {
    let cal = read_calibration(&args.calibration)?;
    let noise = match &args.noise {
        Some(p) => Some(NoiseFile::read(p)?),
        None => None,
    };
    let mut out = export_with_noise(&cal, args.format, args.instance, noise.as_ref())?;
    if let Some(p) = &args.out {
        std::fs::write(p, &out.text).map_err(|e| Error::Output {
            path: p.display().to_string(),
            source: crate::error::SourceError::new(e),
        })?;
        out.path = Some(p.clone());
    }
    Ok(out)
}
