//! `imurig-analyze thermal`: bias(T) and scale(T) from sessions recorded at several
//! temperatures ([`imurig_pipeline::thermal`]), written as
//! `<sensor>_<instrument>_<range>_thermal.json` and, with `--export`, as PX4 `TC_A/TC_G` or
//! `ArduPilot` `INS_TCAL` parameter files ([`imurig_pipeline::export::thermal_params`]).
//! The per-session fits use the default `rig` method and options.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use imurig_core::thermal::ThermalModel;
use imurig_pipeline::Error as PipelineError;
use imurig_pipeline::FitOptions;
use imurig_pipeline::export::thermal_params;
use imurig_pipeline::thermal::{fit_thermal_sessions, write_thermal_outputs};
use imurig_report::Result;
use imurig_schemas::exit;

/// `--export` of `thermal`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ThermalExportArg {
    /// PX4 `TC_A<n>_*` / `TC_G<n>_*` (`QGroundControl` format), one file per model.
    Px4,
    /// `ArduPilot` `INS_TCAL<n>_*`, one file per sensor (accelerometer and gyroscope).
    Ardupilot,
}

/// Arguments of `thermal`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Example:\n  \
    imurig-analyze thermal cold.mcap room.mcap warm.mcap hot.mcap --out tc/ --export px4\n\n\
    Each window takes its sensor's temperature (/imu/<id>/temperature); one sensor's windows\n\
    of one session within --temperature-step of each other are one calibration (rig method)\n\
    at their mean temperature: record one session per chamber set point, or one session that\n\
    holds each set point for a whole pose sequence. Model:\n\
    calibrated = C(T) * (raw - b(T)), polynomials in T - reference, order chosen by the data.\n\
    See docs/MAGNETOMETER_TEMPERATURE.md.")]
pub struct ThermalArgs {
    /// Session files (one per temperature, or sessions stepping through several).
    #[arg(required = true)]
    pub sessions: Vec<PathBuf>,
    /// Output directory.
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Reference temperature of the polynomials, deg C.
    #[arg(long, value_name = "DEG_C", default_value_t = 25.0)]
    pub reference_c: f64,
    /// Width of one temperature point, deg C: windows of a session within this of the
    /// coldest of them are calibrated together.
    #[arg(long, value_name = "DEG_C", default_value_t = imurig_pipeline::thermal::DEFAULT_STEP_C)]
    pub temperature_step: f64,
    /// Also write autopilot parameter files.
    #[arg(long, value_enum)]
    pub export: Vec<ThermalExportArg>,
    /// Autopilot IMU instance (slot).
    #[arg(long, default_value_t = 0)]
    pub instance: u8,
}

fn write(p: &std::path::Path, text: &str) -> Result<()> {
    std::fs::write(p, text).map_err(|e| PipelineError::output(p, e))?;
    Ok(())
}

/// Runs `thermal`.
pub fn run_thermal(a: &ThermalArgs, console: &imurig_cli::Console) -> Result<u8> {
    crate::cli::check_inputs(&a.sessions)?;
    let fit = fit_thermal_sessions(
        &a.sessions,
        &FitOptions::default(),
        a.reference_c,
        a.temperature_step,
    )?;
    for p in &fit.points {
        console.note(&format!(
            "{} {}: {:.2} deg C ({:.2}..{:.2}), {} windows: {}",
            p.session_id,
            p.sensor_id,
            p.temperature_c,
            p.span_c.0,
            p.span_c.1,
            p.windows,
            if p.fitted.is_empty() {
                "no fit".to_owned()
            } else {
                p.fitted.join(", ")
            }
        ));
    }
    for n in &fit.notes {
        tracing::warn!("{n}");
    }
    let models = fit.models;
    write_thermal_outputs(&a.out, &models)?;
    let mut by_sensor: BTreeMap<&str, Vec<&ThermalModel>> = BTreeMap::new();
    for m in &models {
        let orders: Vec<String> = m.bias.iter().map(|p| p.order.to_string()).collect();
        console.out(&format!(
            "{} {} {}: {:.1}..{:.1} deg C, bias polynomial orders {}\n",
            m.sensor_id,
            m.instrument,
            m.range,
            m.t_min_c,
            m.t_max_c,
            orders.join("/")
        ));
        by_sensor.entry(&m.sensor_id).or_default().push(m);
        if a.export.contains(&ThermalExportArg::Px4) {
            let (text, warnings) = thermal_params::render_px4(m, a.instance)?;
            for w in warnings {
                tracing::warn!("{} {}: {w}", m.sensor_id, m.instrument);
            }
            let name = format!(
                "{}_{}_{}_thermal.px4.params",
                m.sensor_id, m.instrument, m.range
            );
            write(&a.out.join(name), &text)?;
        }
    }
    if a.export.contains(&ThermalExportArg::Ardupilot) {
        for (id, ms) in by_sensor {
            let (text, _) = thermal_params::render_ardupilot(&ms, a.instance)?;
            write(&a.out.join(format!("{id}_thermal.ardupilot.param")), &text)?;
        }
    }
    Ok(exit::OK)
}
