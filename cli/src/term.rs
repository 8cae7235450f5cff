//! The global switches ([`GlobalArgs`]), parsing with them ([`parse`]) and the process's
//! console ([`Console`]): logging, colour, progress and where each kind of text goes.

use std::ffi::OsString;
use std::fmt::Display;
use std::io::{IsTerminal as _, Write as _};

use clap::{ArgMatches, ValueEnum};
use imurig_schemas::exit;
use tracing_subscriber::EnvFilter;

/// `--color WHEN`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub enum ColorArg {
    /// Colour only on a terminal, and not when `NO_COLOR` is set (to anything but "").
    #[default]
    Auto,
    /// Always colour, even into a pipe or a file (and despite `NO_COLOR`).
    Always,
    /// Never colour.
    Never,
}

/// True when `NO_COLOR` is set to a non-empty value (<https://no-color.org>).
fn no_color_env() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

impl ColorArg {
    /// Whether a stream gets colour: `is_terminal` of the stream, `no_color` = `NO_COLOR`.
    pub fn enabled(self, is_terminal: bool, no_color: bool) -> bool {
        match self {
            Self::Always => true,
            Self::Never => false,
            Self::Auto => is_terminal && !no_color,
        }
    }

    fn clap(self) -> clap::ColorChoice {
        match self {
            Self::Always => clap::ColorChoice::Always,
            Self::Never => clap::ColorChoice::Never,
            // clap's auto also looks at the terminal and NO_COLOR; say it explicitly anyway.
            Self::Auto if no_color_env() => clap::ColorChoice::Never,
            Self::Auto => clap::ColorChoice::Auto,
        }
    }
}

/// The help heading of the global switches.
const GLOBAL: &str = "Global options (docs/CLI.md)";

/// The switches every command of every imurig binary takes (before or after the subcommand).
#[derive(Debug, Clone, Default, PartialEq, Eq, clap::Args)]
pub struct GlobalArgs {
    /// Print nothing but errors: no progress, notes or tables (`--json` documents and data
    /// written to `--out -` still go to stdout).
    #[arg(short, long, global = true, conflicts_with = "verbose", help_heading = GLOBAL)]
    pub quiet: bool,
    /// More diagnostics on stderr, with time stamps: -v debug, -vv trace (default: info;
    /// without -q or -v, `RUST_LOG` sets the filter when it is set).
    #[arg(short, long, global = true, action = clap::ArgAction::Count, help_heading = GLOBAL)]
    pub verbose: u8,
    /// Colour of help, errors, diagnostics and progress bars: auto (only on a terminal, and
    /// not when `NO_COLOR` is set), always or never.
    #[arg(
        long,
        global = true,
        value_enum,
        default_value_t,
        value_name = "WHEN",
        hide_possible_values = true,
        help_heading = GLOBAL
    )]
    pub color: ColorArg,
    /// No progress bars (they are also off with -q and when stderr is not a terminal).
    #[arg(long, global = true, help_heading = GLOBAL)]
    pub no_progress: bool,
}

/// The value of a `--color` among raw arguments (before parsing, so that clap's own help
/// and usage errors follow it); `None` when absent or not a valid value (clap reports that).
pub fn color_in_args(args: &[OsString]) -> Option<ColorArg> {
    let mut it = args.iter().skip(1).filter_map(|a| a.to_str());
    while let Some(a) = it.next() {
        if a == "--" {
            break;
        }
        if a == "--color" {
            return it.next().and_then(|v| ColorArg::from_str(v, true).ok());
        }
        if let Some(v) = a.strip_prefix("--color=") {
            return ColorArg::from_str(v, true).ok();
        }
    }
    None
}

/// Parses `args` (program name first) into `C`, with clap's help and errors coloured as
/// `--color` says. On `--help`, `--version` or a usage error the text is printed and the
/// exit code returned: 0 for help and version, [`exit::BAD_INPUT`] for an error.
pub fn parse<C: clap::Parser>(args: impl IntoIterator<Item = OsString>) -> Result<C, u8> {
    let args: Vec<OsString> = args.into_iter().collect();
    let color = color_in_args(&args).unwrap_or_default();
    let mut cmd = C::command().color(color.clap());
    let parsed = cmd
        .try_get_matches_from_mut(args)
        .and_then(|mut m: ArgMatches| C::from_arg_matches_mut(&mut m));
    parsed.map_err(|e| {
        let e = e.format(&mut cmd);
        let _ = e.print();
        if e.use_stderr() {
            exit::BAD_INPUT
        } else {
            exit::OK
        }
    })
}

impl GlobalArgs {
    /// The tracing filter: `-q` errors only, `-v` debug, `-vv` trace; otherwise `RUST_LOG`
    /// when set, else info.
    pub fn filter(&self) -> EnvFilter {
        if self.quiet {
            return EnvFilter::new("error");
        }
        match self.verbose {
            0 => EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info")),
            1 => EnvFilter::new("debug"),
            _ => EnvFilter::new("trace"),
        }
    }

    /// Sets up the process's console: the tracing subscriber on stderr (ANSI only when
    /// stderr gets colour), the progress bars' colour, and the [`Console`] the commands
    /// print through. A subscriber already installed (a test calling twice) is kept.
    pub fn init(&self, program: &'static str) -> Console {
        let no_color = no_color_env();
        let color_stderr = self
            .color
            .enabled(std::io::stderr().is_terminal(), no_color);
        let color_stdout = self
            .color
            .enabled(std::io::stdout().is_terminal(), no_color);
        ::console::set_colors_enabled_stderr(color_stderr);
        ::console::set_colors_enabled(color_stdout);
        let fmt = tracing_subscriber::fmt()
            .with_env_filter(self.filter())
            .with_writer(std::io::stderr)
            .with_ansi(color_stderr)
            .with_target(false);
        // Time stamps only when asked for more detail (-v): a command's own notes read
        // better without them.
        let _ = if self.verbose > 0 {
            fmt.try_init()
        } else {
            fmt.without_time().try_init()
        };
        Console {
            program,
            quiet: self.quiet,
            progress: !self.quiet && !self.no_progress && std::io::stderr().is_terminal(),
            color_stderr,
        }
    }
}

/// Where the text of a command goes, after [`GlobalArgs::init`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Console {
    program: &'static str,
    quiet: bool,
    progress: bool,
    color_stderr: bool,
}

impl Console {
    /// A console without colour or progress (for library callers and tests).
    pub fn plain(program: &'static str, quiet: bool) -> Self {
        Self {
            program,
            quiet,
            progress: false,
            color_stderr: false,
        }
    }

    /// `-q` was given.
    pub fn quiet(&self) -> bool {
        self.quiet
    }

    /// Progress bars may be drawn (not `-q`, not `--no-progress`, stderr is a terminal).
    pub fn progress(&self) -> bool {
        self.progress
    }

    /// Stderr gets colour.
    pub fn color_stderr(&self) -> bool {
        self.color_stderr
    }

    /// A result for people (a table, a summary) on stdout; nothing with `-q`. A closed
    /// stdout (`| head`) is not an error.
    pub fn out(&self, text: &str) {
        if !self.quiet {
            let mut o = std::io::stdout().lock();
            let _ = o.write_all(text.as_bytes()).and_then(|()| o.flush());
        }
    }

    /// A note for people on stderr (what is being done, what was written); nothing with
    /// `-q`.
    pub fn note(&self, text: &str) {
        if !self.quiet {
            let _ = writeln!(std::io::stderr(), "{text}");
        }
    }

    /// Text that explains a non-zero exit code (data lost, a fault, the rig may be moving):
    /// always printed, `-q` or not, prefixed with the program name.
    pub fn alert(&self, text: &str) {
        let _ = writeln!(std::io::stderr(), "{}: {text}", self.program);
    }

    /// A problem behind a non-zero exit code that is not an error (data lost or skipped): a
    /// tracing warning normally, and with `-q` (which silences warnings) still printed, as
    /// [`Console::alert`].
    pub fn problem(&self, text: &str) {
        if self.quiet {
            self.alert(text);
        } else {
            tracing::warn!("{text}");
        }
    }

    /// An error: always printed, once, as `<program>: error: <message>` (`error` in bold
    /// red when stderr gets colour).
    pub fn error(&self, e: &dyn Display) {
        let label = if self.color_stderr {
            "\x1b[1;31merror\x1b[0m"
        } else {
            "error"
        };
        let _ = writeln!(std::io::stderr(), "{}: {label}: {e}", self.program);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Cli {
        #[command(flatten)]
        global: GlobalArgs,
        #[command(subcommand)]
        cmd: Sub,
    }

    #[derive(Debug, clap::Subcommand)]
    enum Sub {
        Run,
    }

    fn os(v: &[&str]) -> Vec<OsString> {
        v.iter().map(OsString::from).collect()
    }

    #[test]
    fn colour_follows_the_terminal_no_color_and_the_flag() {
        assert!(ColorArg::Auto.enabled(true, false));
        assert!(!ColorArg::Auto.enabled(false, false), "piped: no colour");
        assert!(!ColorArg::Auto.enabled(true, true), "NO_COLOR: no colour");
        assert!(ColorArg::Always.enabled(false, true));
        assert!(!ColorArg::Never.enabled(true, false));
    }

    #[test]
    fn the_color_flag_is_found_before_parsing() {
        assert_eq!(
            color_in_args(&os(&["x", "run", "--color", "never"])),
            Some(ColorArg::Never)
        );
        assert_eq!(
            color_in_args(&os(&["x", "--color=always", "run"])),
            Some(ColorArg::Always)
        );
        assert_eq!(
            color_in_args(&os(&["x", "run", "--", "--color", "never"])),
            None
        );
        assert_eq!(color_in_args(&os(&["x", "--color", "purple"])), None);
    }

    #[test]
    fn global_switches_parse_on_either_side_of_the_subcommand() {
        let c: Cli = parse(os(&["x", "-q", "run"])).unwrap();
        assert!(c.global.quiet);
        let c: Cli = parse(os(&["x", "run", "-vv", "--color", "never"])).unwrap();
        assert_eq!(c.global.verbose, 2);
        assert_eq!(c.global.color, ColorArg::Never);
        assert!(matches!(c.cmd, Sub::Run));
        assert_eq!(
            parse::<Cli>(os(&["x", "run", "-q", "-v"])).unwrap_err(),
            exit::BAD_INPUT
        );
        assert_eq!(parse::<Cli>(os(&["x", "--help"])).unwrap_err(), exit::OK);
    }

    #[test]
    fn quiet_means_errors_only() {
        let q = GlobalArgs {
            quiet: true,
            ..GlobalArgs::default()
        };
        assert_eq!(q.filter().to_string(), "error");
        let v = GlobalArgs {
            verbose: 1,
            ..GlobalArgs::default()
        };
        assert_eq!(v.filter().to_string(), "debug");
    }
}
