//! `imurig-analyze report`: the clap options, converted to [`imurig_report::ReportArgs`], and
//! [`run_report`] (the summary as text or, with `--json`, as one JSON document).

use std::path::PathBuf;

use serde::Serialize;

use imurig_cli::Console;
use imurig_report::{ReportSummary, Result};
use imurig_schemas::exit;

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

Fleets: calibration JSONs (e.g. the report-inputs of `fit --manifest` array tasks) are reduced
as they are read, so memory does not grow with their number: per sensor, instrument and range
the repeatability statistics run over the files, its plot draws a uniform sample of 100
sessions (with ticks at the extremes), and the tables name the first 10 sessions.

Honesty: with several sessions the calibrated percent errors of each session use the
calibration fitted on the other sessions (leave-one-session-out); with one session they are
in-sample and the tables say so.

Examples:
  imurig-analyze report run1.mcap run2.mcap run3.mcap --out report/
  imurig-analyze report cal/ --out report/ --spec my_tolerances.toml
  imurig-analyze report fits/ --out report/ --fail-on-reject   # CI: exit 5 on a rejected fit
  imurig-analyze report cal/ -o report/ --json | jq '.verdicts[] | select(.pass | not)'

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
    #[arg(long, short = 'o', value_name = "DIR")]
    pub out: PathBuf,
    /// Tolerance spec (TOML) for the fleet pass/fail column; default: the embedded
    /// `analyze/report/assets/spec_default.toml`, which documents every key.
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Exit with code 5 when some calibration is rejected (for CI).
    #[arg(long)]
    pub fail_on_reject: bool,
    /// Print the summary (verdicts, files written, problems) as one JSON document on stdout.
    #[arg(long)]
    pub json: bool,
}

impl ReportCommand {
    /// The library's arguments; `progress`: draw progress bars (the global `-q` and
    /// `--no-progress` decide).
    pub fn to_args(&self, progress: bool) -> imurig_report::ReportArgs {
        imurig_report::ReportArgs {
            inputs: self.inputs.clone(),
            out: self.out.clone(),
            spec: self.spec.clone(),
            quiet: !progress,
        }
    }
}

/// One group's verdict in `report --json`.
#[derive(Debug, Clone, Serialize)]
pub struct VerdictJson {
    /// `imu0 accelerometer 2g`.
    pub group: String,
    /// The calibration passes.
    pub pass: bool,
    /// `PASS` or `FAIL: reasons`.
    pub verdict: String,
    /// `within` or `outside: ...` (information only).
    pub datasheet: String,
}

/// The `report --json` document.
#[derive(Debug, Clone, Serialize)]
pub struct ReportJson {
    /// Output directory.
    pub out: PathBuf,
    /// The HTML report.
    pub html: PathBuf,
    /// The Markdown report.
    pub markdown: PathBuf,
    /// Groups reported, passed, failed.
    pub groups: usize,
    /// Groups whose calibration passes.
    pub passed: usize,
    /// Groups whose calibration is rejected.
    pub failed: usize,
    /// Groups whose raw sensor is outside a datasheet tolerance (information).
    pub outside_datasheet: usize,
    /// Per group.
    pub verdicts: Vec<VerdictJson>,
    /// Pooled calibration files written.
    pub fits: Vec<PathBuf>,
    /// Table files written.
    pub tables: Vec<PathBuf>,
    /// Plot files written.
    pub plots: Vec<PathBuf>,
    /// Data lost or skipped (exit code 3).
    pub problems: Vec<String>,
    /// Everything the Notes section lists.
    pub notes: Vec<String>,
}

impl From<&ReportSummary> for ReportJson {
    fn from(s: &ReportSummary) -> Self {
        Self {
            out: s.out.clone(),
            html: s.html.clone(),
            markdown: s.markdown.clone(),
            groups: s.groups,
            passed: s.passed,
            failed: s.failed,
            outside_datasheet: s.outside_datasheet,
            verdicts: s
                .verdicts
                .iter()
                .zip(&s.datasheet)
                .map(|((g, v), (_, d))| VerdictJson {
                    group: g.clone(),
                    pass: v == "PASS",
                    verdict: v.clone(),
                    datasheet: d.clone(),
                })
                .collect(),
            fits: s.fits.clone(),
            tables: s.tables.clone(),
            plots: s.plots.clone(),
            problems: s.problems.clone(),
            notes: s.notes.clone(),
        }
    }
}

/// Runs `report`; exit 5 with `--fail-on-reject` and a rejected calibration, 3 when data was
/// skipped.
pub fn run_report(a: &ReportCommand, console: &Console) -> Result<u8> {
    super::refuse_dir_stdout(&a.out)?;
    let summary = imurig_report::run_report(&a.to_args(console.progress()))?;
    if a.json {
        imurig_cli::output::print_json(&ReportJson::from(&summary)).map_err(super::from_cli)?;
    } else {
        console.out(&summary.to_string());
    }
    for p in &summary.problems {
        console.problem(p);
    }
    if a.fail_on_reject && summary.rejected() && (console.quiet() || a.json) {
        // The reason for exit 5 is shown whatever -q says (the summary above has it).
        for (g, v) in summary.verdicts.iter().filter(|(_, v)| v != "PASS") {
            console.alert(&format!("calibration rejected: {g}: {v}"));
        }
    }
    Ok(if a.fail_on_reject && summary.rejected() {
        exit::CALIBRATION_REJECTED
    } else if summary.lost_data() {
        exit::DATA_LOST
    } else {
        exit::OK
    })
}
