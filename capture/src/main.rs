//! `imurig-capture` command line: a thin shell over [`imurig_capture::cli::main_with`].

use std::process::ExitCode;

fn run() -> anyhow::Result<ExitCode> {
    Ok(imurig_capture::cli::main_with(std::env::args_os()))
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("imurig-capture: {e:#}");
            ExitCode::from(1)
        }
    }
}
