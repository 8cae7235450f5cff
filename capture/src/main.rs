//! `imurig-capture` command line: a thin shell over [`imurig_capture::cli::main_with`].
//! Diagnostics (driver warnings, retries) go to stderr; `RUST_LOG` sets the level (default
//! `warn`).

use std::process::ExitCode;

use tracing_subscriber::EnvFilter;

fn run() -> anyhow::Result<ExitCode> {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("warn"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init()
        .map_err(|e| anyhow::anyhow!("setting up logging: {e}"))?;
    Ok(imurig_capture::cli::main_with(std::env::args_os()))
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("imurig-capture: {e:#}");
            ExitCode::from(imurig_schemas::exit::FAILURE)
        }
    }
}
