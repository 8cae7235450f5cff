//! [`ImportArgs`]: the `import` subcommand's options (clap), their conversion to
//! [`ImportOptions`], and [`run_import`].
//!
//! Embed it in the CLI as a subcommand variant and call [`run_import`]:
//! ```
//! use clap::{Parser, Subcommand};
//! use imurig_analyze::cli::import::{IMPORT_ABOUT, ImportArgs};
//!
//! #[derive(Parser)]
//! struct Cli {
//!     #[command(subcommand)]
//!     command: Command,
//! }
//! #[derive(Subcommand)]
//! enum Command {
//!     #[command(about = IMPORT_ABOUT)]
//!     Import(ImportArgs),
//! }
//! let cli = Cli::parse_from(["imurig-analyze", "import", "log.csv", "--out", "s.mcap",
//!                            "--rate", "100", "--gyro-unit", "dps"]);
//! let Command::Import(args) = cli.command;
//! assert_eq!(args.rate, Some(100.0));
//! // imurig_analyze::cli::import::run_import(&args, false) then writes the session and returns the report.
//! ```

use std::path::PathBuf;

use imurig_pipeline::import::columns::parse_column_list;
use imurig_pipeline::import::units::{AccelUnit, GyroUnit, MagUnit, TimeUnit};
use imurig_pipeline::import::{
    Delimiter, HeaderMode, ImportError, ImportOptions, ImportReport, import_file,
};

/// One-line description for the subcommand list.
pub const IMPORT_ABOUT: &str =
    "Convert a delimited text log (CSV, TSV, whitespace) from another tool into a session";

/// Examples shown by `import --help`.
pub const IMPORT_AFTER_HELP: &str = "\
Examples:
  # Header `n_samples,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z`, 102.4 Hz, gyro deg/s, acc m/s^2:
  imurig-analyze import session.csv --out session.mcap --rate 102.4 --gyro-unit dps

  # Raw counts with a label column (x_p, x_a, ..., x_rot) that becomes session events:
  imurig-analyze import annotated.csv --out a.mcap --rate 204.8 \\
      --columns label,_,ax,ay,az,gx,gy,gz --accel-unit counts:2048 --gyro-unit counts:16.384

  # No header, whitespace separated, time in seconds, accelerometer only:
  imurig-analyze import xsens_acc.mat --out acc.mcap --columns t,ax,ay,az \\
      --accel-unit counts:4060 --gravity 9.81744

  # The imu_tk layout: accelerometer and gyroscope in two files, merged by time:
  imurig-analyze import xsens_acc.mat --gyro-file xsens_gyro.mat --out imu.mcap \\
      --columns t,ax,ay,az --gyro-columns t,gx,gy,gz --accel-unit counts:4060 --gyro-unit counts:109.2

Column names: t (time), n (sample index), ax ay az, gx gy gz, mx my mz, temp, label, _ (ignore).
Header names are mapped automatically where they are unambiguous (acc_x -> ax, gyr_x -> gx,
time_ms -> t in ms, part -> label); the report says which mapping was used.

Units: values are converted to SI. counts:L means raw counts with a nominal sensitivity L
(LSB per g, or LSB per deg/s); the session then holds counts / L in SI, and the fitted scale
matrix S absorbs the difference between the nominal and the true sensitivity.

Exit codes: 0 ok, 2 bad usage or bad input (the error names the line and column),
3 imported but rows were skipped (--skip-bad-rows) or samples are missing.";

/// Field delimiter choice on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DelimiterChoice {
    /// Sniff from the first lines.
    Auto,
    /// This one.
    Fixed(Delimiter),
}

fn parse_delimiter(s: &str) -> Result<DelimiterChoice, ImportError> {
    Ok(match Delimiter::parse_option(s)? {
        Some(d) => DelimiterChoice::Fixed(d),
        None => DelimiterChoice::Auto,
    })
}

/// `--format` names a format that does not exist.
#[derive(Debug, thiserror::Error)]
#[error("expected csv, tsv, ssv, psv, whitespace or auto, got {got:?}")]
pub struct UnknownFormat {
    /// What was given.
    pub got: String,
}

fn parse_format(s: &str) -> Result<DelimiterChoice, UnknownFormat> {
    Ok(match s {
        "csv" => DelimiterChoice::Fixed(Delimiter::Char(b',')),
        "tsv" => DelimiterChoice::Fixed(Delimiter::Char(b'\t')),
        "ssv" => DelimiterChoice::Fixed(Delimiter::Char(b';')),
        "psv" => DelimiterChoice::Fixed(Delimiter::Char(b'|')),
        "whitespace" | "txt" => DelimiterChoice::Fixed(Delimiter::Whitespace),
        "auto" => DelimiterChoice::Auto,
        _ => {
            return Err(UnknownFormat { got: s.to_owned() });
        }
    })
}

fn parse_unit<T: std::str::FromStr<Err = imurig_schemas::units::UnitError>>(
    s: &str,
) -> Result<T, imurig_schemas::units::UnitError> {
    s.parse()
}

/// Options of `imurig-analyze import FILE --out SESSION.mcap`.
#[derive(Debug, Clone, clap::Args)]
#[command(after_long_help = IMPORT_AFTER_HELP)]
// Command-line switches are independent booleans by nature.
#[allow(clippy::struct_excessive_bools)]
pub struct ImportArgs {
    /// The text log to import: CSV, TSV, semicolon- or whitespace-separated, one sample a row.
    pub file: PathBuf,

    /// The session file to write (MCAP).
    #[arg(long, short = 'o', value_name = "SESSION.mcap")]
    pub out: PathBuf,

    /// Field delimiter: one character (`,` `;` `|`), `tab`, `whitespace` (runs of spaces or
    /// tabs), or `auto` to detect it from the first lines.
    #[arg(long, value_name = "CHAR|tab|whitespace|auto", default_value = "auto", value_parser = parse_delimiter)]
    pub delimiter: DelimiterChoice,

    /// Text format, a shorthand for the delimiter: `csv` (,), `tsv` (tab), `ssv` (;), `psv`
    /// (|), `whitespace`, or `auto`.
    #[arg(long, value_name = "csv|tsv|ssv|psv|whitespace|auto", value_parser = parse_format, conflicts_with = "delimiter")]
    pub format: Option<DelimiterChoice>,

    /// Skip this many lines at the top of the file before anything else (e.g. a preamble).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub skip_lines: u64,

    /// Lines whose first non-blank character is this are comments and are skipped.
    #[arg(long, value_name = "CHAR")]
    pub comment: Option<char>,

    /// The first row is a header (default: detected: a row of names above numbers).
    #[arg(long, conflicts_with = "no_header")]
    pub header: bool,

    /// The file has no header row; every row is data.
    #[arg(long)]
    pub no_header: bool,

    /// Names for the file's columns, in order: t, n (sample index), ax,ay,az, gx,gy,gz,
    /// mx,my,mz, temp, label, `_` to ignore one. Default: mapped from the header row.
    #[arg(long, value_name = "t,ax,ay,az,gx,gy,gz,...")]
    pub columns: Option<String>,

    /// A second file holding the gyroscope (the `imu_tk` layout: one file per sensor), merged
    /// by time: the gyroscope is interpolated linearly at each row of the main file. Both
    /// files need a time column on the same clock; read with the same options.
    #[arg(long, value_name = "FILE")]
    pub gyro_file: Option<PathBuf>,

    /// Names for the `--gyro-file` columns, as `--columns` (default: from its header).
    #[arg(long, value_name = "t,gx,gy,gz", requires = "gyro_file")]
    pub gyro_columns: Option<String>,

    /// Unit of the time column: s, ms, us or ns (default s, or the header's suffix: `time_ms`).
    #[arg(long, value_name = "s|ms|us|ns", value_parser = parse_unit::<TimeUnit>)]
    pub time_unit: Option<TimeUnit>,

    /// Sample rate in Hz when there is no time column: time = row (or sample index) / rate.
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,

    /// Accelerometer unit: mps2, g, or `counts:LSB_PER_G` (raw counts, nominal sensitivity).
    #[arg(long, value_name = "mps2|g|counts:LSB_PER_G", default_value = "mps2", value_parser = parse_unit::<AccelUnit>)]
    pub accel_unit: AccelUnit,

    /// Gyroscope unit: radps, dps, or `counts:LSB_PER_DPS` (raw counts, nominal sensitivity).
    #[arg(long, value_name = "radps|dps|counts:LSB_PER_DPS", default_value = "radps", value_parser = parse_unit::<GyroUnit>)]
    pub gyro_unit: GyroUnit,

    /// Magnetometer unit: t, ut, nt, gauss or mgauss.
    #[arg(long, value_name = "UNIT", default_value = "ut", value_parser = parse_unit::<MagUnit>)]
    pub mag_unit: MagUnit,

    /// Sensor id: the samples go to /imu/<ID>.
    #[arg(long, value_name = "ID", default_value = "imu0")]
    pub sensor_id: String,

    /// Local gravity in m/s^2 for the site record (default: standard gravity 9.80665).
    #[arg(long, value_name = "MPS2")]
    pub gravity: Option<f64>,

    /// Latitude in degrees for the site record (default: unknown, written as NaN).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub latitude: Option<f64>,

    /// Labels that name a rotation (spin windows), comma separated. Default: labels ending
    /// in `rot` (`x_rot`, `y_rot`, `z_rot`); every other label is a static window.
    #[arg(long, value_name = "LABEL,...")]
    pub spin_labels: Option<String>,

    /// Skip rows that cannot be read (wrong field count, bad number, time going backwards)
    /// instead of stopping; they are counted and the first few listed (exit code 3).
    #[arg(long)]
    pub skip_bad_rows: bool,

    /// Session id (default: the file name without extension).
    #[arg(long, value_name = "ID")]
    pub session_id: Option<String>,

    /// Session start time, RFC 3339 (default: from a Unix-epoch time column, else unknown).
    #[arg(long, value_name = "RFC3339")]
    pub start_time: Option<String>,

    /// Accelerometer range in g for the IMU record (default 0 = unknown).
    #[arg(long, value_name = "G", default_value_t = 0)]
    pub accel_range_g: u16,

    /// Gyroscope range in deg/s for the IMU record (default 0 = unknown).
    #[arg(long, value_name = "DPS", default_value_t = 0)]
    pub gyro_range_dps: u16,
}

impl ImportArgs {
    /// A canonical command line for these options (recorded in the session).
    pub fn command_line(&self) -> String {
        let mut v = vec![
            "imurig-analyze".to_owned(),
            "import".to_owned(),
            quote(&self.file.display().to_string()),
            "--out".to_owned(),
            quote(&self.out.display().to_string()),
        ];
        let mut opt = |name: &str, value: Option<String>| {
            if let Some(x) = value {
                v.push(format!("--{name}"));
                v.push(quote(&x));
            }
        };
        opt(
            "delimiter",
            match self.format.unwrap_or(self.delimiter) {
                DelimiterChoice::Auto => None,
                DelimiterChoice::Fixed(d) => Some(d.to_string()),
            },
        );
        opt(
            "skip-lines",
            (self.skip_lines > 0).then(|| self.skip_lines.to_string()),
        );
        opt("comment", self.comment.map(String::from));
        opt("columns", self.columns.clone());
        opt(
            "gyro-file",
            self.gyro_file.as_ref().map(|p| p.display().to_string()),
        );
        opt("gyro-columns", self.gyro_columns.clone());
        opt("time-unit", self.time_unit.map(|u| u.to_string()));
        opt("rate", self.rate.map(|r| r.to_string()));
        opt("accel-unit", Some(self.accel_unit.to_string()));
        opt("gyro-unit", Some(self.gyro_unit.to_string()));
        opt("mag-unit", Some(self.mag_unit.to_string()));
        opt("sensor-id", Some(self.sensor_id.clone()));
        opt("gravity", self.gravity.map(|g| g.to_string()));
        opt("latitude", self.latitude.map(|g| g.to_string()));
        opt("spin-labels", self.spin_labels.clone());
        opt("session-id", self.session_id.clone());
        opt("start-time", self.start_time.clone());
        opt(
            "accel-range-g",
            (self.accel_range_g > 0).then(|| self.accel_range_g.to_string()),
        );
        opt(
            "gyro-range-dps",
            (self.gyro_range_dps > 0).then(|| self.gyro_range_dps.to_string()),
        );
        if self.header {
            v.push("--header".to_owned());
        }
        if self.no_header {
            v.push("--no-header".to_owned());
        }
        if self.skip_bad_rows {
            v.push("--skip-bad-rows".to_owned());
        }
        v.join(" ")
    }
}

fn quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:,=+".contains(c))
    {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

impl TryFrom<&ImportArgs> for ImportOptions {
    type Error = ImportError;

    fn try_from(a: &ImportArgs) -> Result<Self, ImportError> {
        let comment = match a.comment {
            None => None,
            Some(c) if c.is_ascii() => Some(c as u8),
            Some(c) => {
                return Err(ImportError::usage(format!(
                    "--comment: expected one ASCII character, got {c:?}"
                )));
            }
        };
        Ok(Self {
            delimiter: match a.format.unwrap_or(a.delimiter) {
                DelimiterChoice::Auto => None,
                DelimiterChoice::Fixed(d) => Some(d),
            },
            skip_lines: a.skip_lines,
            comment,
            header: match (a.header, a.no_header) {
                (true, _) => HeaderMode::Yes,
                (_, true) => HeaderMode::No,
                _ => HeaderMode::Auto,
            },
            columns: a.columns.as_deref().map(parse_column_list).transpose()?,
            gyro_file: a.gyro_file.clone(),
            gyro_columns: a
                .gyro_columns
                .as_deref()
                .map(parse_column_list)
                .transpose()?,
            time_unit: a.time_unit,
            rate_hz: a.rate,
            accel_unit: a.accel_unit,
            gyro_unit: a.gyro_unit,
            mag_unit: a.mag_unit,
            sensor_id: a.sensor_id.clone(),
            gravity_mps2: a.gravity,
            latitude_deg: a.latitude,
            spin_labels: a.spin_labels.as_ref().map(|s| {
                s.split(',')
                    .map(|l| l.trim().to_owned())
                    .filter(|l| !l.is_empty())
                    .collect()
            }),
            skip_bad_rows: a.skip_bad_rows,
            session_id: a.session_id.clone(),
            start_time: a.start_time.clone(),
            accel_range_g: a.accel_range_g,
            gyro_range_dps: a.gyro_range_dps,
            // The global `--no-progress` / `-q` decide (`run_import`).
            progress: false,
            command_line: a.command_line(),
        })
    }
}

/// Runs `import` with command-line options: converts them and calls [`import_file`], with a
/// progress bar when `progress` (the global `-q` and `--no-progress` decide).
///
/// Map the outcome to exit codes with [`ImportError::exit_code`] (inside
/// [`imurig_pipeline::Error::Import`]) and [`ImportReport::lost_data`] (exit 3).
pub fn run_import(args: &ImportArgs, progress: bool) -> imurig_pipeline::Result<ImportReport> {
    let mut opts = ImportOptions::try_from(args)?;
    opts.progress = progress;
    import_file(&args.file, &opts, &args.out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: ImportArgs,
    }

    #[test]
    fn parses_and_converts() {
        let cli = Cli::try_parse_from([
            "x",
            "in.csv",
            "--out",
            "o.mcap",
            "--delimiter",
            "tab",
            "--accel-unit",
            "counts:2048",
            "--latitude",
            "-33.9",
            "--spin-labels",
            "a, b",
            "--columns",
            "t,ax,ay,az",
        ])
        .unwrap();
        let o = ImportOptions::try_from(&cli.args).unwrap();
        assert_eq!(o.delimiter, Some(Delimiter::Char(b'\t')));
        assert_eq!(o.accel_unit, AccelUnit::Counts { lsb_per_g: 2048.0 });
        assert_eq!(o.latitude_deg, Some(-33.9));
        assert_eq!(o.spin_labels, Some(vec!["a".to_owned(), "b".to_owned()]));
        assert!(
            o.command_line.contains("--delimiter tab"),
            "{}",
            o.command_line
        );
        assert!(Cli::try_parse_from(["x", "in.csv", "--out", "o", "--gyro-unit", "rpm"]).is_err());
        assert!(
            Cli::try_parse_from(["x", "in.csv", "--out", "o", "--header", "--no-header"]).is_err()
        );
        let cli = Cli::try_parse_from(["x", "in.txt", "--out", "o", "--format", "tsv"]).unwrap();
        let o = ImportOptions::try_from(&cli.args).unwrap();
        assert_eq!(o.delimiter, Some(Delimiter::Char(b'\t')));
        assert!(
            Cli::try_parse_from([
                "x",
                "f",
                "--out",
                "o",
                "--format",
                "csv",
                "--delimiter",
                ";"
            ])
            .is_err()
        );
        assert!(Cli::try_parse_from(["x", "f", "--out", "o", "--format", "xlsx"]).is_err());
    }

    #[test]
    fn help_teaches() {
        let help = Cli::command().render_long_help().to_string();
        assert!(help.contains("Examples:"), "{help}");
        assert!(help.contains("counts:LSB_PER_G"), "{help}");
    }
}
