//! `imurig-analyze` command line: a thin wrapper over [`imurig_analyze::cli::run`]. Results go
//! to stdout, diagnostics to stderr; `-q`, `-v` and `--color` follow the shared convention
//! (`imurig_cli`, docs/CLI.md); without them `RUST_LOG` sets the level (default `info`).

use std::process::ExitCode;

use imurig_analyze::cli::{Cli, exit_code_of, run};

fn main() -> ExitCode {
    let cli: Cli = match imurig_cli::parse(std::env::args_os()) {
        Ok(c) => c,
        Err(code) => return ExitCode::from(code),
    };
    let console = cli.global.init("imurig-analyze");
    match run(cli, &console) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            console.error(&e);
            ExitCode::from(exit_code_of(&e))
        }
    }
}
