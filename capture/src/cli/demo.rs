//! `imurig-capture demo`: record a simulated fleet several times, fit and report it
//! ([`crate::demo::run_demo`]). Stdout: the summary, then the report path as the last line.
//! Exit codes: 0 ok, 1 a run faulted, 2 bad usage, 3 some data was lost or skipped (listed on
//! stderr).

use std::process::ExitCode;

use imurig_schemas::exit;

use super::DemoArgs;
use crate::demo::{DemoOptions, run_demo};
use crate::error::Result;

pub(super) fn run(a: &DemoArgs) -> Result<ExitCode> {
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
                "imurig-capture: demo completed, but some data was lost or skipped:\n  {}",
                out.data_lost.join("\n  ")
            );
            ExitCode::from(exit::DATA_LOST)
        }
    } else {
        eprintln!(
            "imurig-capture: demo: run(s) stopped early:\n  {}",
            out.faults.join("\n  ")
        );
        ExitCode::from(exit::FAILURE)
    };
    println!("{}", out.html.display());
    Ok(code)
}
