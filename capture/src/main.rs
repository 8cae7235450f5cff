//! `imurig-capture` command line: a thin shell over [`imurig_capture::cli::main_with`].
//! Results go to stdout, diagnostics (driver warnings, retries) to stderr; `-q`, `-v` and
//! `--color` follow the shared convention (`imurig_cli`, docs/CLI.md); without them
//! `RUST_LOG` sets the level (default `info`).

use std::process::ExitCode;

fn main() -> ExitCode {
    imurig_capture::cli::main_with(std::env::args_os())
}
