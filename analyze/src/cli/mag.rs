//! `imurig-analyze mag`: magnetometer hard and soft iron from sessions
//! ([`imurig_pipeline::mag`]), written as `<sensor>_magnetometer.json` and, with
//! `--export`, as `ArduPilot` / PX4 parameter files ([`imurig_pipeline::export::compass`]).

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use imurig_core::mag::rig::MagRigOptions;
use imurig_pipeline::Error as PipelineError;
use imurig_pipeline::export::compass;
use imurig_pipeline::mag::{MagFitMethod, MagFitOptions, fit_mag_sessions, write_mag_outputs};
use imurig_pipeline::replay::ReplayOptions;
use imurig_report::{Error, Result};
use imurig_schemas::exit;

/// `--method` of `mag`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MagMethodArg {
    /// Rig-referenced when at least six static windows have poses, else the ellipsoid.
    Auto,
    /// Rig-referenced: orientations from the rig, field direction estimated.
    Rig,
    /// Rig-free ellipsoid fit of all readings (hand-held or imported data).
    Ellipsoid,
}

/// `--export` of `mag`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MagExportArg {
    /// `ArduPilot` `COMPASS_OFS*`, `COMPASS_DIA*`, `COMPASS_ODI*` (`NAME,VALUE`).
    Ardupilot,
    /// PX4 `CAL_MAG<n>_*` (`QGroundControl` format).
    Px4,
}

/// Arguments of `mag`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-analyze mag run1.mcap --field-ut 47.0 --out mag/\n  \
    imurig-analyze mag handheld.mcap --field-ut 47.0 --method ellipsoid --export px4 --out mag/\n\n\
    Model: raw = S * h_sensor + b (tesla); calibrated = C * (raw - b), C = S^-1. The field\n\
    intensity of the site (--field-ut, from a geomagnetic model such as WMM) sets the scale of\n\
    S; the rig fit estimates the field's inclination and azimuth. See docs/MAGNETOMETER_TEMPERATURE.md.")]
pub struct MagArgs {
    /// Session files.
    #[arg(required = true)]
    pub sessions: Vec<PathBuf>,
    /// Output directory.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Intensity of the local magnetic field, microtesla.
    #[arg(long, value_name = "UT")]
    pub field_ut: f64,
    /// Which fit.
    #[arg(long, value_enum, default_value = "auto")]
    pub method: MagMethodArg,
    /// Random pointing error of each pose (1-sigma per axis), degrees (rig fit); the
    /// sessions' stated `pointing_std_deg` is used when larger.
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    pub pointing_std_deg: f64,
    /// Standard deviation floor per axis of each window mean, microtesla (rig fit).
    #[arg(long, value_name = "UT", default_value_t = 0.0)]
    pub floor_ut: f64,
    /// Also write autopilot parameter files.
    #[arg(long, value_enum)]
    pub export: Vec<MagExportArg>,
    /// Autopilot compass instance (slot).
    #[arg(long, default_value_t = 0)]
    pub instance: u8,
}

/// Runs `mag`.
pub fn run_mag(a: &MagArgs, console: &imurig_cli::Console) -> Result<u8> {
    crate::cli::check_inputs(&a.sessions)?;
    let opts = MagFitOptions {
        method: match a.method {
            MagMethodArg::Auto => MagFitMethod::Auto,
            MagMethodArg::Rig => MagFitMethod::Rig,
            MagMethodArg::Ellipsoid => MagFitMethod::Ellipsoid,
        },
        rig: MagRigOptions {
            field_intensity_t: a.field_ut * 1e-6,
            mean_std_floor_t: a.floor_ut * 1e-6,
            reference_angle_std_rad: a.pointing_std_deg.to_radians(),
            ..MagRigOptions::default()
        },
        session_pointing: true,
    };
    let cals = fit_mag_sessions(&a.sessions, &ReplayOptions::default(), &opts)?;
    if cals.is_empty() {
        return Err(Error::Pipeline(PipelineError::invalid(
            "sessions",
            "magnetometer messages (/imu/<id>/mag)",
            "none",
        )));
    }
    write_mag_outputs(&a.out, &cals)?;
    console.out(
        "sensor        method     b (uT)                          diag S                   chi2/dof\n",
    );
    for c in &cals {
        let b = c.b.map(|v| v * 1e6);
        console.out(&format!(
            "{:<13} {:<10} [{:+8.3} {:+8.3} {:+8.3}] [{:.5} {:.5} {:.5}] {}\n",
            c.sensor_id,
            format!("{:?}", c.method).to_lowercase(),
            b[0],
            b[1],
            b[2],
            c.s[0][0],
            c.s[1][1],
            c.s[2][2],
            c.chi2
                .map_or("-".to_owned(), |x| format!("{:.2}", x.reduced)),
        ));
        for e in &a.export {
            let (text, warnings, ext) = match e {
                MagExportArg::Ardupilot => {
                    let (t, w) = compass::render_ardupilot(c, a.instance)?;
                    (t, w, "ardupilot.param")
                }
                MagExportArg::Px4 => {
                    let (t, w) = compass::render_px4(c, a.instance)?;
                    (t, w, "px4.params")
                }
            };
            for w in warnings {
                tracing::warn!("{}: {w}", c.sensor_id);
            }
            let p = a.out.join(format!("{}_magnetometer.{ext}", c.sensor_id));
            std::fs::write(&p, text).map_err(|e| PipelineError::output(&p, e))?;
        }
    }
    Ok(exit::OK)
}
