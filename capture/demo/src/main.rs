//! `imurig-demo`: record a simulated fleet several times, fit and report it
//! ([`imurig_demo::run_demo`]). Stdout: the summary, then the report path as the last line.
//! Exit codes: 0 ok, 1 a run faulted, 2 bad usage, 3 some data was lost or skipped (listed on
//! stderr). Diagnostics go to stderr; `-q`, `-v`, `--color` and `--no-progress` follow the
//! shared convention (`imurig_cli`, docs/CLI.md; `-q` prints nothing but errors).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use imurig_cli::{Console, GlobalArgs};
use imurig_demo::{DemoOptions, Result, run_demo};
use imurig_schemas::exit;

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
    /// -q (nothing but errors), -v, --color, --no-progress (docs/CLI.md).
    #[command(flatten)]
    global: GlobalArgs,
}

fn run(a: &DemoArgs, console: &Console) -> Result<ExitCode> {
    let opts = DemoOptions {
        out: a.out.clone(),
        runs: a.runs.unwrap_or(if a.quick { 2 } else { 3 }),
        seed: a.seed,
        quick: a.quick,
        progress: !a.global.quiet && !a.global.no_progress,
    };
    let out = run_demo(&opts)?;
    console.out(&out.render());
    let code = if out.faults.is_empty() {
        if out.data_lost.is_empty() {
            ExitCode::SUCCESS
        } else {
            console.alert(&format!(
                "demo completed, but some data was lost or skipped:\n  {}",
                out.data_lost.join("\n  ")
            ));
            ExitCode::from(exit::DATA_LOST)
        }
    } else {
        console.alert(&format!(
            "run(s) stopped early:\n  {}",
            out.faults.join("\n  ")
        ));
        ExitCode::from(exit::FAILURE)
    };
    console.out(&format!("{}\n", out.html.display()));
    Ok(code)
}

fn main() -> ExitCode {
    let args: DemoArgs = match imurig_cli::parse(std::env::args_os()) {
        Ok(a) => a,
        Err(code) => return ExitCode::from(code),
    };
    let console = args.global.init("imurig-demo");
    run(&args, &console).unwrap_or_else(|e| {
        console.error(&e);
        ExitCode::from(if e.is_bad_input() {
            exit::BAD_INPUT
        } else {
            exit::FAILURE
        })
    })
}
