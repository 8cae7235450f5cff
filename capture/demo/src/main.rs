//! `imurig-demo`: record a simulated fleet several times, fit and report it
//! ([`imurig_demo::run_demo`]). Stdout: the summary, then the report path as the last line.
//! Exit codes: 0 ok, 1 a run faulted, 2 bad usage, 3 some data was lost or skipped (listed on
//! stderr). Diagnostics go to stderr; `RUST_LOG` sets the level (default `warn`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use imurig_capture::Result;
use imurig_capture::cli::is_bad_input;
use imurig_demo::{DemoOptions, run_demo};
use imurig_schemas::exit;
use tracing_subscriber::EnvFilter;

/// Simulated fleet: record several runs of four IMUs, fit and report them in one go.
#[derive(Debug, Parser)]
#[command(
    name = "imurig-demo",
    version,
    about = "Simulated fleet: record several runs of four IMUs, fit and report them in one go",
    after_help = "Examples:\n  \
imurig-demo --out out/demo                  # 3 runs, about 7 min of rig time each\n  \
imurig-demo --out out/demo --quick          # 2 runs, 4 s dwells\n  \
imurig-demo --out out/demo --runs 5 --seed 7\n\n\
Writes DIR/sessions/run-<k>.mcap, DIR/fits/ (pooled fit; DIR/fits/run-<k>/ per run) and \
DIR/report/ (report.html, report.md, tables/, plots/), prints fitted versus true S and b \
per sensor with the run-to-run spread, and ends with the path of DIR/report/report.html. \
The runs are of the same simulated sensors (same true S and b), with new noise each run."
)]
struct DemoArgs {
    /// Output directory (created): sessions/, fits/, report/.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Runs of the fleet (default 3; 2 with --quick).
    #[arg(long, value_name = "N")]
    runs: Option<usize>,
    /// Seed of the fleet's sensors (run k draws its noise from seed * 1000 + k).
    #[arg(long, default_value_t = 1, value_name = "S")]
    seed: u64,
    /// Shorter dwells (4 s instead of 10 s) and 2 runs by default: for tests.
    #[arg(long)]
    quick: bool,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
}

fn run(a: &DemoArgs) -> Result<ExitCode> {
    let opts = DemoOptions {
        out: a.out.clone(),
        runs: a.runs.unwrap_or(if a.quick { 2 } else { 3 }),
        seed: a.seed,
        quick: a.quick,
        progress: !a.quiet,
    };
    let out = run_demo(&opts)?;
    print!("{}", out.render());
    let code = if out.faults.is_empty() {
        if out.data_lost.is_empty() {
            ExitCode::SUCCESS
        } else {
            eprintln!(
                "imurig-demo: demo completed, but some data was lost or skipped:\n  {}",
                out.data_lost.join("\n  ")
            );
            ExitCode::from(exit::DATA_LOST)
        }
    } else {
        eprintln!(
            "imurig-demo: run(s) stopped early:\n  {}",
            out.faults.join("\n  ")
        );
        ExitCode::from(exit::FAILURE)
    };
    println!("{}", out.html.display());
    Ok(code)
}

fn main() -> ExitCode {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn"));
    if let Err(e) = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init()
    {
        eprintln!("imurig-demo: setting up logging: {e}");
        return ExitCode::from(exit::FAILURE);
    }
    let args = match DemoArgs::try_parse() {
        Ok(a) => a,
        Err(e) => {
            let code = if e.use_stderr() {
                exit::BAD_INPUT
            } else {
                exit::OK
            };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    run(&args).unwrap_or_else(|e| {
        eprintln!("imurig-demo: {e}");
        ExitCode::from(if is_bad_input(&e) {
            exit::BAD_INPUT
        } else {
            exit::FAILURE
        })
    })
}
