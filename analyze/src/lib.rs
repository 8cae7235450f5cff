//! # imurig-analyze: the analyzer's command line
//!
//! One job: the `imurig-analyze` binary's command line (clap): `fit`, `segments`, `verify`,
//! `certificate`, `report`, `export` and `import`, their options, and [`cli::run`], which `main.rs` calls. This is the
//! only analyzer crate that parses arguments; the work is done by `imurig-core` (numbers),
//! `imurig-pipeline` (sessions, fits, outputs, export, import) and `imurig-report` (plots and
//! the HTML report), which take plain option structs.
//!
//! ## Example
//! ```
//! use clap::Parser as _;
//! use imurig_analyze::cli::{Cli, Command};
//!
//! let cli = Cli::parse_from(["imurig-analyze", "segments", "run1.mcap", "--from", "both"]);
//! assert!(matches!(cli.command, Command::Segments(_)));
//! ```

pub mod cli;
