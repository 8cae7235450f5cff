//! The command-line convention of `imurig-capture` and `imurig-analyze` (and `imurig-demo`),
//! in one place so that the binaries cannot drift apart (documented in `docs/CLI.md`):
//!
//! - [`GlobalArgs`]: `-q/--quiet` (nothing but errors), `-v/--verbose` (tracing levels),
//!   `--color auto|always|never` (auto: colour only on a terminal and not when `NO_COLOR` is
//!   set), `--no-progress`; flattened into each binary's top-level parser, global to every
//!   subcommand.
//! - [`parse`]: clap parsing whose help and usage errors follow `--color`, and the exit code
//!   of a usage error (2; `--help` and `--version` exit 0).
//! - [`Console`] (from [`GlobalArgs::init`], module [`term`]): the tracing subscriber on stderr with the chosen
//!   colour, the colour of the progress bars, and the three kinds of output: results on
//!   stdout ([`Console::out`], silenced by `-q`), notes on stderr ([`Console::note`], silenced
//!   by `-q`) and errors ([`Console::error`], always, naming the program once).
//! - [`output`]: `-` for stdout where a command writes a single file, a clear refusal where
//!   it cannot ([`output::refuse_stdout`]), and `--json` ([`output::print_json`]: one
//!   document on stdout, nothing else).

pub mod output;
pub mod term;

pub use term::{ColorArg, Console, GlobalArgs, parse};

/// What can go wrong in the convention's own output.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A `--json` document could not be serialized.
    #[error("serializing the JSON document: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing to stdout or to a file failed.
    #[error("writing {what}: {source}")]
    Write {
        /// `stdout` or the file.
        what: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// `--out -` given to a command that cannot write to stdout.
    #[error("--out -: {what} cannot be written to stdout ({why}); give a {instead} instead")]
    StdoutRefused {
        /// What the command writes.
        what: String,
        /// Why it cannot be streamed.
        why: String,
        /// What to give instead.
        instead: String,
    },
}
