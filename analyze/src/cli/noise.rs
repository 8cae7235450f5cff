//! `imurig-analyze noise`: Allan deviation and IEEE 952 noise terms of long static windows
//! (`imurig_pipeline::noise`), written as `noise.json` (docs/NOISE.md), `allan.csv` and one
//! log-log figure per sensor, instrument and range.

use std::path::PathBuf;

use clap::Args;

use imurig_pipeline::noise::{NoiseOptions, analyze_sessions, output};
use imurig_report::plot::{allan, render};
use imurig_report::{Error, Result};
use imurig_schemas::exit;

use imurig_cli::Console;

use crate::cli::{check_inputs, from_cli, refuse_dir_stdout};

/// Arguments of `noise`.
#[derive(Debug, Clone, Args)]
#[command(after_help = "Examples:\n  \
    imurig-capture record --sim --plan long-static --out static.mcap   2 h static dwell\n  \
    imurig-analyze noise static.mcap --out noise/\n  \
    imurig-analyze noise imported.mcap --out noise/    a static log without markers: all of it\n  \
    imurig-analyze noise bag_dir/ --topic /camera/imu --out noise/   any rosbag2 / ROS 2 MCAP\n  \
    imurig-analyze noise static.mcap -o noise/ --json | jq '.results[0]'   noise.json on stdout\n\n\
    The longest static window (STATIC_BEGIN..END) per sensor is used; a session without static\n\
    markers is taken whole. N is the two-sided density (Allan deviation at tau = 1 s).")]
pub struct NoiseArgs {
    /// Session files (MCAP).
    #[arg(value_name = "SESSION.mcap", required = true)]
    pub sessions: Vec<PathBuf>,
    /// Output directory (`noise.json`, `allan.csv`, `allan_*.svg/png`).
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Print the noise result (the `noise.json` document) on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Seconds cut from the start of a static window (settling after the move).
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub settle_s: f64,
    /// Fewest samples a window must hold.
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub min_samples: u64,
    /// Largest cluster size (samples) computed fully overlapping; larger ones are pre-averaged
    /// (bounded memory).
    #[arg(long, default_value_t = imurig_core::noise::allan::DEFAULT_EXACT_MAX_M, value_name = "M")]
    pub exact_max_m: usize,
    /// Skip the figures.
    #[arg(long)]
    pub no_plots: bool,
    /// Read only this `sensor_msgs/msg/Imu` topic (repeat for several; default: all). Any
    /// ROS 2 MCAP file or rosbag2 directory is read, imurig metadata or not.
    #[arg(long = "topic", value_name = "TOPIC")]
    pub topics: Vec<String>,
}

/// Runs `noise`; exit 3 when a window or session part was left out.
pub fn run_noise(a: &NoiseArgs, console: &Console) -> Result<u8> {
    refuse_dir_stdout(&a.out)?;
    check_inputs(&a.sessions)?;
    if !(a.settle_s.is_finite() && a.settle_s >= 0.0) {
        return Err(Error::invalid(
            "--settle-s",
            "a finite number of seconds >= 0",
            a.settle_s,
        ));
    }
    let opts = NoiseOptions {
        settle_s: a.settle_s,
        min_samples: a.min_samples.max(2),
        exact_max_m: a.exact_max_m.max(1),
        progress: console.progress(),
        imu_topics: a.topics.clone(),
    };
    let report = analyze_sessions(&a.sessions, &opts)?;
    let mut files = output::write_outputs(&report, &a.out)?;
    if !a.no_plots {
        for r in &report.results {
            let p = render(&allan::from_result(r), &a.out, &allan::stem(r))?;
            files.push(p.svg_path);
            files.push(p.png_path);
        }
    }
    if a.json {
        imurig_cli::output::print_json(&output::noise_file(&report)).map_err(from_cli)?;
    } else {
        console.out(&output::render_table(&report));
    }
    for n in &report.notes {
        console.problem(n);
    }
    for f in &files {
        tracing::info!("wrote {}", f.display());
    }
    Ok(if report.notes.is_empty() {
        exit::OK
    } else {
        exit::DATA_LOST
    })
}
