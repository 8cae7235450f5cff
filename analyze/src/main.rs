//! `imurig-analyze` command line: a thin wrapper over [`imurig_analyze::cli::run`].

use std::process::ExitCode;

use clap::Parser as _;
use imurig_analyze::cli::{Cli, exit_code_of, run as run_cli};

fn run() -> anyhow::Result<ExitCode> {
    tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_target(false)
        .try_init()
        .map_err(|e| anyhow::anyhow!("setting up diagnostics: {e}"))?;
    let cli = Cli::parse();
    match run_cli(cli) {
        Ok(code) => Ok(ExitCode::from(code)),
        Err(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(exit_code_of(&e)))
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(imurig_schemas::exit::FAILURE)
        }
    }
}
