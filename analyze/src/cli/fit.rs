//! `imurig-analyze fit`: replay, pool, fit, write the files, print the table.

use std::path::PathBuf;

use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

use imurig_cli::Console;
use imurig_schemas::exit;

use crate::cli::{MethodArg, WindowArgs, check_inputs, from_cli, refuse_dir_stdout};
use imurig_core::Calibration;
use imurig_pipeline::output::{Summary, fit_table, summary_of, write_outputs};
use imurig_pipeline::pipeline::choose::method_for;
use imurig_pipeline::pipeline::{
    FitOptions, FitReport, GeometryOverride, check_sessions_once, fit_replays,
};
use imurig_pipeline::replay::{SegmentSource, SessionReplay, replay_session};
use imurig_report::Result;

/// Arguments of `fit`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-analyze fit run1.mcap --out cal/\n  \
    imurig-analyze fit run*.mcap --out cal/ --jobs 2      pool several runs of the same sensors\n  \
    imurig-analyze fit hand.mcap --out cal/ --method gravity-norm\n  \
    imurig-analyze fit --manifest fleet.txt --shard env/4 --out results/   one array task\n  \
    imurig-analyze report results/report-inputs --out report/            the reduction\n  \
    imurig-analyze fit bag_dir/ --topic /camera/imu --out cal/   any rosbag2 / ROS 2 MCAP\n  \
    imurig-analyze fit run1.mcap -o cal/ --json | jq '.calibrations[].b'   machine output\n\n\
    Writes DIR/<sensor>_<instrument>_<range>.json (raw = S * ref + b; calibrated = C * (raw - b);\n\
    C = S^-1; SI units), DIR/<sensor>_windows.csv and DIR/summary.json, and prints a table\n\
    (diagonal of S and b with standard errors; b in mg or deg/s) or, with --json, one JSON\n\
    document (the summary and every calibration, SI).")]
pub struct FitArgs {
    /// Session files (MCAP); several sessions of the same sensor are pooled into one fit.
    #[arg(required_unless_present = "manifest", value_name = "SESSION.mcap")]
    pub sessions: Vec<PathBuf>,
    /// A fleet: a text file of session paths, each fitted on its own into
    /// DIR/sessions/<k>-<name>/ (skipped when already there for the same input and version),
    /// with DIR/report-inputs/ for `report` to reduce over.
    #[arg(long, value_name = "FILE", conflicts_with = "sessions")]
    pub manifest: Option<PathBuf>,
    /// With --manifest: this task's share, I/N (0 <= I < N), or env/N to take I from
    /// `SLURM_ARRAY_TASK_ID` or `JOB_COMPLETION_INDEX`.
    #[arg(long, value_name = "I/N", requires = "manifest")]
    pub shard: Option<String>,
    /// Output directory (created if missing).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Fitting method [default: from the data: rig references -> rig; Ferraris face or
    /// turn labels -> ferraris; otherwise gravity-norm; the choice is printed].
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Where windows come from (markers fall back to signals in sessions without events).
    #[arg(long = "from", value_enum, default_value = "markers")]
    pub from: crate::cli::FromArg,
    /// `ferraris`: signed turns of each `x_rot`/`y_rot`/`z_rot` window about its axis
    /// (right-handed; imucal's default direction is -1). Without it: one turn each, the
    /// direction inferred from the data (and printed). Turns are integrated over the whole
    /// window, margins are not cut from them.
    #[arg(long, allow_negative_numbers = true, value_name = "N")]
    pub turns: Option<f64>,
    /// `rig`: noise parameters (bias instability, random walk) from a `noise` result
    /// (`imurig.noise/1`, docs/NOISE.md) instead of the sessions' datasheet values.
    #[arg(long, value_name = "FILE")]
    pub noise: Option<PathBuf>,
    /// `rig`: scale each covariance by its reduced chi-square (off by default; see
    /// docs/NOISE.md).
    #[arg(long)]
    pub scale_by_chi2: bool,
    /// Write calibrations whose `S` has a negative or near-zero diagonal (a flipped or dead
    /// axis) instead of refusing them with exit code 2.
    #[arg(long)]
    pub allow_flip: bool,
    /// `rig`: standard deviation of a rotation of the reference frame common to all windows,
    /// degrees per axis (overrides the sessions' `frame_std_deg`; imports state none: 0).
    #[arg(long, value_name = "DEG")]
    pub frame_std_deg: Option<f64>,
    /// `rig`: standard deviation of the spin axis against the gravity frame, degrees per axis
    /// (gyroscope only; overrides the sessions' `spin_axis_std_deg`).
    #[arg(long, value_name = "DEG")]
    pub spin_axis_std_deg: Option<f64>,
    /// `rig`: standard deviation of each pose's pointing error, degrees, shared by the
    /// pose's windows in every pooled run (overrides the sessions' `pointing_std_deg`).
    #[arg(long, value_name = "DEG")]
    pub pointing_std_deg: Option<f64>,
    /// `rig`: standard deviation of the part of each pose's pointing error a run has on its
    /// own (its positioning loop and homing), degrees: shared within the run, independent
    /// between pooled runs (overrides the sessions' `run_pointing_std_deg`).
    #[arg(long, value_name = "DEG")]
    pub run_pointing_std_deg: Option<f64>,
    /// `rig`: standard deviation of the loop inclinometer's zero offset, degrees per axis: the
    /// tilt homing leaves in every pose (overrides the sessions' `inclinometer_accuracy_deg`).
    #[arg(long, value_name = "DEG")]
    pub inclinometer_std_deg: Option<f64>,
    /// `rig`: standard deviation of each of the Z-X and X-Y non-orthogonalities, degrees
    /// (overrides the sessions' `non_orthogonality_std_deg`).
    #[arg(long, value_name = "DEG")]
    pub non_orthogonality_std_deg: Option<f64>,
    /// `rig`: relative standard error of the rig's Z counts per degree, ppm: every spin rate
    /// and so every gyroscope scale shares it (overrides the sessions' `z_rate_std_ppm`,
    /// which `imurig-capture calibrate-rig --z-rate --write` puts into the rig file).
    #[arg(long, value_name = "PPM")]
    pub z_rate_std_ppm: Option<f64>,
    /// Print one JSON document on stdout (the summary and every calibration) instead of the
    /// table.
    #[arg(long, conflicts_with = "manifest")]
    pub json: bool,
    /// Margins and threads.
    #[command(flatten)]
    pub window: WindowArgs,
}

/// The `fit --json` document.
#[derive(Debug, Clone, Serialize)]
pub struct FitJson {
    /// Output directory.
    pub out: PathBuf,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// `summary.json`.
    pub summary: Summary,
    /// Every calibration written (the files' contents).
    pub calibrations: Vec<Calibration>,
}

/// What [`fit_and_write`] did.
pub struct Fitted {
    /// The exit code so far.
    pub code: u8,
    /// The fit (`None` for a manifest shard or when nothing was written).
    pub report: Option<FitReport>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

impl Fitted {
    /// The `--json` document (`None` without a fit).
    pub fn json(&self, out: &std::path::Path) -> Option<FitJson> {
        self.report.as_ref().map(|r| FitJson {
            out: out.to_path_buf(),
            files: self.written.clone(),
            summary: summary_of(r),
            calibrations: r.fits.iter().map(|f| f.calibration.clone()).collect(),
        })
    }
}

fn method_name(m: imurig_core::fit::Method) -> &'static str {
    match m {
        imurig_core::fit::Method::Rig => "rig",
        imurig_core::fit::Method::GravityNorm => "gravity-norm",
        imurig_core::fit::Method::Ferraris => "ferraris",
    }
}

fn std_deg(v: Option<f64>, name: &str) -> Result<Option<f64>> {
    match v {
        Some(d) if !(d.is_finite() && d >= 0.0) => Err(imurig_report::Error::invalid(
            name,
            "a finite number >= 0",
            d,
        )),
        v => Ok(v),
    }
}

fn progress(n: usize, console: &Console) -> Option<indicatif::ProgressBar> {
    if !console.progress() {
        return None;
    }
    let pb = indicatif::ProgressBar::new(n as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} replaying {pos}/{len} sessions {wide_bar}",
    ) {
        pb.set_style(style);
    }
    Some(pb)
}

/// Prints what was inferred (Ferraris turn directions) and each fit's chi-square.
fn print_fit_notes(report: &FitReport, console: &Console) {
    for f in &report.fits {
        let what = format!(
            "{} {} {}",
            f.key.sensor_id,
            f.key.instrument.as_str(),
            f.key.range
        );
        if let Some([x, y, z]) = f.inferred_turns {
            console.note(&format!(
                "{what}: turns inferred from the data: x {x:+} y {y:+} z {z:+} (give --turns to set them)"
            ));
        }
        // The table shows the reduced chi-square; the p-value is detail (-v).
        if let Some(c) = f.calibration.chi2 {
            tracing::debug!(
                "{what}: reduced chi-square {:.2} ({} degrees of freedom, p = {:.3e})",
                c.reduced,
                c.dof,
                c.p_value
            );
        }
    }
}

/// False (after saying what to check) when a calibration has a flipped or dead axis and the
/// user did not allow it (`--allow-flip`); then nothing is written and the exit code is 2.
fn flips_allowed(report: &FitReport, allow: bool, console: &Console) -> bool {
    let flipped = report.flipped_axes();
    for m in &flipped {
        if allow {
            tracing::warn!("{m}");
        } else {
            console.error(m);
        }
    }
    if !flipped.is_empty() && !allow {
        console.error(&format!(
            "{} calibration axis(es) flipped or dead; nothing written",
            flipped.len()
        ));
        return false;
    }
    true
}

/// Runs `fit`: the table (or with `--json` the document) on stdout.
pub fn run_fit(a: &FitArgs, console: &Console) -> Result<u8> {
    let done = fit_and_write(a, console)?;
    if let Some(r) = &done.report {
        match done.json(&a.out) {
            Some(doc) if a.json => imurig_cli::output::print_json(&doc).map_err(from_cli)?,
            _ => console.out(&fit_table(r)),
        }
    }
    Ok(done.code)
}

/// The geometry budget given on the command line (each value checked).
fn geometry_override(a: &FitArgs) -> Result<GeometryOverride> {
    Ok(GeometryOverride {
        frame_std_deg: std_deg(a.frame_std_deg, "--frame-std-deg")?,
        spin_axis_std_deg: std_deg(a.spin_axis_std_deg, "--spin-axis-std-deg")?,
        pointing_std_deg: std_deg(a.pointing_std_deg, "--pointing-std-deg")?,
        run_pointing_std_deg: std_deg(a.run_pointing_std_deg, "--run-pointing-std-deg")?,
        inclinometer_accuracy_deg: std_deg(a.inclinometer_std_deg, "--inclinometer-std-deg")?,
        non_orthogonality_std_deg: std_deg(
            a.non_orthogonality_std_deg,
            "--non-orthogonality-std-deg",
        )?,
        z_rate_std_ppm: std_deg(a.z_rate_std_ppm, "--z-rate-std-ppm")?,
    })
}

/// Replays, fits and writes the files of `fit` (or one manifest shard); prints notes and
/// warnings, not the table.
// long: the steps of one fit in order (options, replay in the pool, notes, checks, files).
pub fn fit_and_write(a: &FitArgs, console: &Console) -> Result<Fitted> {
    refuse_dir_stdout(&a.out)?;
    if a.manifest.is_none() {
        check_inputs(&a.sessions)?;
    }
    let source: SegmentSource = a.from.into();
    let replay = a.window.replay_options(source)?;
    let noise_file = match &a.noise {
        Some(p) => Some(imurig_pipeline::pipeline::noise_model::NoiseFile::read(p)?),
        None => None,
    };
    let mut defaults = FitOptions::default();
    defaults.rig_accel.scale_by_reduced_chi2 = a.scale_by_chi2;
    defaults.rig_gyro.scale_by_reduced_chi2 = a.scale_by_chi2;
    let mut opts = FitOptions {
        method: a.method.map_or(imurig_core::fit::Method::Rig, Into::into),
        replay,
        ferraris_turns: a.turns.map(|t| [t; 3]),
        noise_file,
        geometry: geometry_override(a)?,
        ..defaults
    };
    if let Some(m) = &a.manifest {
        let code = a.window.in_pool(|| {
            crate::cli::fleet::run_shard(m, a.shard.as_deref(), &a.out, &opts, console)
        })??;
        return Ok(Fitted {
            code,
            report: None,
            written: Vec::new(),
        });
    }
    let pb = progress(a.sessions.len(), console);
    let report = a.window.in_pool(|| -> Result<_> {
        let sessions: Vec<imurig_pipeline::Result<SessionReplay>> = a
            .sessions
            .par_iter()
            .map(|p| {
                let r = replay_session(p, &opts.replay);
                if let Some(pb) = &pb {
                    pb.inc(1);
                }
                r
            })
            .collect();
        let sessions = sessions
            .into_iter()
            .collect::<imurig_pipeline::Result<Vec<_>>>()?;
        check_sessions_once(&sessions)?;
        if a.method.is_none() {
            let (method, why) = method_for(&sessions);
            tracing::info!(
                "method: {} (chosen from the data: {why}; --method to override)",
                method_name(method)
            );
            opts.method = method;
        }
        Ok(fit_replays(sessions, &opts))
    })??;
    if let Some(pb) = pb {
        pb.finish_and_clear();
    }
    for s in &report.sessions {
        if let imurig_pipeline::replay::SegmentationUsed::Signals { reason } = &s.segmentation {
            tracing::warn!("{}: windows from signals: {reason}", s.path.display());
        }
        for n in &s.notes {
            tracing::warn!("{}: {n}", s.path.display());
        }
    }
    for n in &report.notes {
        tracing::info!("{n}");
    }
    print_fit_notes(&report, console);
    if !flips_allowed(&report, a.allow_flip, console) {
        return Ok(Fitted {
            code: exit::BAD_INPUT,
            report: None,
            written: Vec::new(),
        });
    }
    let written = write_outputs(&report, &a.out)?;
    tracing::info!("wrote {} files to {}", written.len(), a.out.display());
    let problems = report.problems();
    for p in &problems {
        console.problem(p);
    }
    Ok(Fitted {
        code: if problems.is_empty() {
            exit::OK
        } else {
            exit::DATA_LOST
        },
        report: Some(report),
        written,
    })
}
