//! `imurig-analyze report`: the clap options, converted to [`imurig_report::ReportArgs`].

use std::path::PathBuf;

/// One-line help of the `report` subcommand.
pub const REPORT_ABOUT: &str = "Repeatability, percent-error tables, fleet pass/fail, plots and an HTML report from sessions or fits";

/// Extended help of the `report` subcommand.
pub const REPORT_AFTER_HELP: &str = "\
Inputs: session files (.mcap, replayed like `fit` does), a `fit` output directory (read through
its <sensor>_windows.csv files), calibration JSONs from `fit` (repeatability and fleet only),
JSON window means (report inputs), or directories of JSON files.

What you get in --out DIR:
  report.html   one self-contained file: first the verdict and the pooled calibration table
                (S, b with standard errors, reduced chi-square, pass/fail), then the fleet
                table, repeatability (mean ± std of every entry of S, C and b over sessions),
                percent errors per pose/spin raw vs calibrated (thesis definition),
                residuals, timelines, notes; details folded, plots inline
  report.md     the same tables in Markdown
  tables/       every table as CSV and Markdown (calibration.csv, fleet.csv, repeatability.csv ...)
  fits/         the pooled calibration of each sensor, instrument and range (fit's JSON format)
  plots/        every plot as SVG and PNG

Honesty: with several sessions the calibrated percent errors of each session use the
calibration fitted on the other sessions (leave-one-session-out); with one session they are
in-sample and the tables say so.

Examples:
  imurig-analyze report run1.mcap run2.mcap run3.mcap --out report/
  imurig-analyze report cal/ --out report/ --spec my_tolerances.toml
  imurig-analyze report fits/ --out report/ --fail-on-reject   # CI: exit 5 on a rejected fit

Verdicts: each calibration PASSes or FAILs on its own quality (residuals, reduced chi-square,
standard errors, repeatability, calibrated error against --spec); a raw sensor outside its
datasheet tolerance (scale, misalignment, bias) is reported as information, not as a failure.

Exit codes: 0 ok, 1 failure, 2 bad input, 3 report written but some data was skipped (listed),
5 with --fail-on-reject: some calibration FAILed (listed with its reason).";

/// Arguments of `imurig-analyze report`.
#[derive(Debug, Clone, PartialEq, Eq, clap::Args)]
pub struct ReportCommand {
    /// Inputs: session files (.mcap, replayed as `fit` does), a `fit` output directory (its
    /// `<sensor>_windows.csv` files), calibration JSONs from `fit` (one per session:
    /// repeatability and fleet only), report-input JSON files (window means per session and
    /// sensor), or directories holding such JSON files.
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
    /// Output directory (created): report.html, report.md, tables/, plots/.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Tolerance spec (TOML) for the fleet pass/fail column; default: the embedded
    /// `analyze/report/assets/spec_default.toml`, which documents every key.
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// No progress bars on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// Exit with code 5 when some calibration is rejected (for CI).
    #[arg(long)]
    pub fail_on_reject: bool,
}

impl From<ReportCommand> for imurig_report::ReportArgs {
    fn from(c: ReportCommand) -> Self {
        Self {
            inputs: c.inputs,
            out: c.out,
            spec: c.spec,
            quiet: c.quiet,
        }
    }
}
