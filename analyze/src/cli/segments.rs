//! `imurig-analyze segments`: the windows of one session as a table or JSON.

use std::collections::BTreeMap;
use std::path::PathBuf;

use clap::Args;
use serde::Serialize;

use imurig_schemas::exit;

use imurig_cli::Console;

use crate::cli::{FromArg, WindowArgs, check_inputs, from_cli};
use imurig_core::segment::{Disagreement, WindowFlags, WindowKind};
use imurig_pipeline::output::segments_table;
use imurig_pipeline::replay::{
    ReplayedWindow, SegmentationUsed, SensorTotals, SessionReplay, WindowOrigin, replay_session,
};
use imurig_report::Result;

/// Arguments of `segments`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-analyze segments run1.mcap\n  \
    imurig-analyze segments run1.mcap --from both         markers, signals and their disagreements\n  \
    imurig-analyze segments old.mcap --from signals --json | jq '.windows | length'")]
pub struct SegmentsArgs {
    /// Session file (MCAP).
    #[arg(value_name = "SESSION.mcap")]
    pub session: PathBuf,
    /// Print the windows as one JSON document on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Where windows come from.
    #[arg(long = "from", value_enum, default_value = "markers")]
    pub from: FromArg,
    /// Margins and threads.
    #[command(flatten)]
    pub window: WindowArgs,
}

/// One window in `--json`.
#[derive(Debug, Clone, Serialize)]
pub struct WindowJson {
    /// Sensor id.
    pub sensor_id: String,
    /// `static` or `spin`.
    pub kind: WindowKind,
    /// `markers` or `signals`.
    pub origin: WindowOrigin,
    /// Label.
    pub label: String,
    /// Plan step (markers).
    pub step_index: Option<u32>,
    /// Trimmed start, s (session clock).
    pub start_s: f64,
    /// Trimmed end, s.
    pub end_s: f64,
    /// Duration, s.
    pub duration_s: f64,
    /// Samples.
    pub n: u64,
    /// Flags.
    pub flags: WindowFlags,
    /// Flags as text.
    pub reasons: Vec<String>,
    /// Accelerometer range, g.
    pub accel_range_g: u16,
    /// Gyroscope range, deg/s.
    pub gyro_range_dps: u16,
    /// Commanded rate, rad/s.
    pub spin_rate_radps: f64,
    /// Mean accelerometer, m/s^2.
    pub accel_mean_mps2: [f64; 3],
    /// Mean gyroscope, rad/s.
    pub gyro_mean_radps: [f64; 3],
    /// Accelerometer reference, m/s^2.
    pub accel_reference_mps2: Option<[f64; 3]>,
    /// Gyroscope reference, rad/s.
    pub gyro_reference_radps: Option<[f64; 3]>,
    /// Pose of the last `POSE_REACHED` before the window (target, encoder and inclinometer
    /// angles); `null` for signal windows.
    pub pose: Option<imurig_pipeline::replay::PoseInfo>,
}

/// The whole `--json` document.
#[derive(Debug, Clone, Serialize)]
pub struct SegmentsJson {
    /// The file.
    pub path: String,
    /// Session id.
    pub session_id: String,
    /// Which segmentation the windows come from.
    pub segmentation: SegmentationUsed,
    /// Truncation reason, if any.
    pub truncated: Option<String>,
    /// Totals per sensor.
    pub sensors: BTreeMap<String, SensorTotals>,
    /// Windows used (markers, or signals as fallback).
    pub windows: Vec<WindowJson>,
    /// Signal windows (with `--from both`).
    pub signal_windows: Vec<WindowJson>,
    /// Disagreements per sensor (with `--from both`).
    pub disagreements: BTreeMap<String, Vec<Disagreement>>,
    /// Notes.
    pub notes: Vec<String>,
}

fn v3(v: nalgebra::Vector3<f64>) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

fn window_json(w: &ReplayedWindow) -> WindowJson {
    let (a, b) = w.mean.span_ns;
    WindowJson {
        sensor_id: w.sensor_id.clone(),
        kind: w.kind(),
        origin: w.origin,
        label: w.mean.label.clone(),
        step_index: w.step_index,
        start_s: a as f64 * 1e-9,
        end_s: b as f64 * 1e-9,
        duration_s: (b - a) as f64 * 1e-9,
        n: w.mean.accel.count(),
        flags: w.mean.flags,
        reasons: w.mean.flags.reasons(),
        accel_range_g: w.accel_range_g,
        gyro_range_dps: w.gyro_range_dps,
        spin_rate_radps: w.spin_rate_radps,
        accel_mean_mps2: v3(w.mean.accel.mean()),
        gyro_mean_radps: v3(w.mean.gyro.mean()),
        accel_reference_mps2: w.accel_reference,
        gyro_reference_radps: w.gyro_reference,
        pose: w.pose.clone(),
    }
}

/// The `--json` document of a replay.
pub fn segments_json(r: &SessionReplay) -> SegmentsJson {
    SegmentsJson {
        path: r.path.display().to_string(),
        session_id: r.session_id.clone(),
        segmentation: r.segmentation.clone(),
        truncated: r.truncated.as_ref().map(|t| {
            format!(
                "at byte {} of {}: {} ({} complete chunks read)",
                t.offset, t.file_len, t.reason, t.complete_chunks
            )
        }),
        sensors: r.sensors.clone(),
        windows: r.windows.iter().map(window_json).collect(),
        signal_windows: r.signal_windows.iter().map(window_json).collect(),
        disagreements: r.disagreements.clone(),
        notes: r.notes.clone(),
    }
}

/// Runs `segments`.
pub fn run_segments(a: &SegmentsArgs, console: &Console) -> Result<u8> {
    check_inputs(std::slice::from_ref(&a.session))?;
    let opts = a.window.replay_options(a.from.into())?;
    let r = a.window.in_pool(|| replay_session(&a.session, &opts))??;
    if let SegmentationUsed::Signals { reason } = &r.segmentation {
        tracing::warn!("{}: windows from signals: {reason}", r.path.display());
    }
    for n in &r.notes {
        tracing::warn!("{}: {n}", r.path.display());
    }
    if a.json {
        imurig_cli::output::print_json(&segments_json(&r)).map_err(from_cli)?;
    } else {
        console.out(&segments_table(&r));
    }
    let mut incomplete = false;
    if let Some(t) = &r.truncated {
        console.problem(&format!(
            "{}: truncated at byte {} of {} ({})",
            r.path.display(),
            t.offset,
            t.file_len,
            t.reason
        ));
        incomplete = true;
    }
    for (id, t) in &r.sensors {
        if t.dropped > 0 {
            console.problem(&format!(
                "{}: sensor {id}: {} samples dropped",
                r.path.display(),
                t.dropped
            ));
            incomplete = true;
        }
    }
    Ok(if incomplete {
        exit::DATA_LOST
    } else {
        exit::OK
    })
}
