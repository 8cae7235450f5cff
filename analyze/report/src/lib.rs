//! # imurig-report: the calibration report
//!
//! One job: the report of `imurig-analyze report` (and the recorder's demo): repeatability across sessions, the thesis's percent-error tables
//! (with an honest, leave-one-session-out calibrated column), a fleet overview with pass/fail
//! against a tolerance spec, plots (SVG and PNG), a self-contained HTML report, and Markdown
//! and CSV copies of every table.
//!
//! - [`input`]: what the report reads ([`SessionWindows`] per session/sensor/instrument/range,
//!   optional [`TimelineSeries`], calibrations from `fit`), JSON and fit-directory loading.
//! - [`from_replay`]: session files through the replay into [`ReportInput`].
//! - [`timeline`]: a decimating second pass over each session file for the timeline plot
//!   (joint angles, inclinometers, every IMU's norms, the event windows; about 1000 points).
//! - [`analysis`]: per-session fits, repeatability, pooled fit, percent errors.
//! - [`group`]: the groups (sensor, instrument, range) and their repeatability over
//!   per-session calibrations ([`group::Repeatability`]), accumulated one at a time.
//! - [`bounded`]: running statistics and name lists in bounded memory.
//! - [`given`]: calibration JSONs given as inputs, reduced as they are read (memory bounded
//!   by the number of groups, not of results).
//! - [`spec`]: the tolerance spec (default `analyze/report/assets/spec_default.toml`).
//! - [`verdict`]: datasheet tolerance (information) and calibration verdict (pass/fail).
//! - [`summary`]: the first screen's pooled calibration table and verdict line.
//! - [`tables`], [`table`]: the tables and their CSV / Markdown / HTML renderings.
//! - `render`, `document`: the per-group parts and the document's sections.
//! - [`html`]: the HTML document.
//! - [`certificate`]: one sensor's calibration certificate (print-ready HTML).
//! - [`verification`]: the before/after section from a `verification.json` input.
//! - [`rig_geometry`]: the spin-axis tilt the given gyroscope fits estimated, pooled, with
//!   warnings.
//! - [`magtemp`]: the magnetometer and temperature tables from `mag` / `thermal` outputs.
//! - [`plot`]: the plots (plotters, SVG and PNG); this is the only imurig crate that links
//!   plotters.
//! - [`error`]: the crate's [`Error`] (wraps [`imurig_pipeline::Error`]).
//!
//! ## Output directory
//! ```text
//! DIR/report.html          one file, plots inline (SVG): the verdict and the pooled
//!                          calibration table first, per-group details folded
//! DIR/report.md            every table in Markdown, figures linked
//! DIR/tables/<id>.csv|.md  every table (calibration, fleet, repeatability, percent_errors, ...)
//! DIR/fits/<group>.json    the pooled calibration of each group (the `fit` command's format)
//! DIR/plots/<name>.svg|.png
//! ```
//!
//! ## Example
//! ```no_run
//! use imurig_report::{ReportArgs, run_report};
//! let args = ReportArgs {
//!     inputs: vec!["windows.json".into()],
//!     out: "report".into(),
//!     spec: None,
//!     quiet: true,
//! };
//! // Writes report/report.html, report.md, tables/ and plots/.
//! let summary = run_report(&args).unwrap();
//! println!("{}", summary.html.display());
//! ```

pub mod analysis;
pub mod bounded;
pub mod certificate;
mod document;
pub mod error;
pub mod from_replay;
pub mod given;
pub mod group;
pub mod html;
pub mod input;
pub mod magtemp;
pub mod plot;
mod render;
pub mod rig_geometry;
pub mod spec;
pub mod summary;
pub mod table;
pub mod tables;
pub mod timeline;
pub mod verdict;
pub mod verification;
pub mod z_rate;

use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub use crate::error::{Error, Result};
use crate::given::GivenCalibrations;
use imurig_core::fit::rig::RigOptions;
pub use input::{ReportInput, SessionWindows, TimelineSeries, WindowRecord};
pub use spec::Spec;
use table::Table;

/// What [`run_report`] reads and where it writes (the CLI's `report` options).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReportArgs {
    /// Inputs: session files (.mcap, replayed as `fit` does), a `fit` output directory (its
    /// `<sensor>_windows.csv` files), calibration JSONs from `fit` (one per session:
    /// repeatability and fleet only), report-input JSON files (window means per session and
    /// sensor), or directories holding such JSON files.
    pub inputs: Vec<PathBuf>,
    /// Output directory (created): report.html, report.md, tables/, plots/.
    pub out: PathBuf,
    /// Tolerance spec (TOML) for the fleet pass/fail column; default: the embedded
    /// `analyze/report/assets/spec_default.toml`, which documents every key.
    pub spec: Option<PathBuf>,
    /// No progress bars on stderr.
    pub quiet: bool,
}

/// What a report run wrote and found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    /// The output directory.
    pub out: PathBuf,
    /// The HTML report.
    pub html: PathBuf,
    /// The Markdown report.
    pub markdown: PathBuf,
    /// Every table file (CSV and Markdown).
    pub tables: Vec<PathBuf>,
    /// Every plot file (SVG and PNG).
    pub plots: Vec<PathBuf>,
    /// The pooled calibration of each group as JSON (`fits/<group>.json`).
    pub fits: Vec<PathBuf>,
    /// Groups (sensor, instrument, range) reported.
    pub groups: usize,
    /// Groups whose calibration passes the spec.
    pub passed: usize,
    /// Groups whose calibration is rejected (residuals, chi-square, uncertainty, ...).
    pub failed: usize,
    /// Groups whose raw sensor is outside a datasheet tolerance (information only).
    pub outside_datasheet: usize,
    /// Everything the Notes section lists (problems and information).
    pub notes: Vec<String>,
    /// The subset of `notes` that means data was lost or skipped (flagged windows, failed
    /// fits, truncated files, windows without references): exit code 3.
    pub problems: Vec<String>,
    /// Calibration verdict per group: (`imu0 accelerometer 2g`, `PASS` or `FAIL: reasons`).
    pub verdicts: Vec<(String, String)>,
    /// Datasheet tolerance per group (`within` or `outside: ...`, information only).
    pub datasheet: Vec<(String, String)>,
}

impl ReportSummary {
    /// True when some data was lost or skipped (the CLI's exit code 3).
    pub fn lost_data(&self) -> bool {
        !self.problems.is_empty()
    }

    /// True when some calibration was rejected (`report --fail-on-reject`).
    pub fn rejected(&self) -> bool {
        self.failed > 0
    }
}

/// The stdout summary: verdicts, problems, and the path of the report last.
impl std::fmt::Display for ReportSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} group(s): {} pass, {} fail ({} raw sensor(s) outside a datasheet tolerance: information)",
            self.groups, self.passed, self.failed, self.outside_datasheet
        )?;
        for ((g, v), (_, d)) in self.verdicts.iter().zip(&self.datasheet) {
            if d == "within" {
                writeln!(f, "  {g}: {v}")?;
            } else {
                writeln!(f, "  {g}: {v} (datasheet: {d})")?;
            }
        }
        for p in &self.problems {
            writeln!(f, "skipped: {p}")?;
        }
        writeln!(
            f,
            "tables: {} files, plots: {} files in {}",
            self.tables.len(),
            self.plots.len(),
            self.out.display()
        )?;
        writeln!(f, "report: {}", self.html.display())
    }
}

/// Options of [`build_report`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// Tolerances.
    pub spec: Spec,
    /// Rig fit options of the accelerometer (per-session, pooled and leave-one-out fits).
    pub rig_accel: RigOptions,
    /// Rig fit options of the gyroscope (the replay adds the horizontal Earth-rate floor).
    pub rig_gyro: RigOptions,
    /// Show progress bars on stderr.
    pub progress: bool,
}

fn out_err(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::output(path, e)
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(|e| out_err(path, e))
}

/// Loads the spec of `args` (or the default).
pub fn load_spec(path: Option<&Path>) -> Result<Spec> {
    match path {
        None => Spec::default_spec(),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                Error::invalid(&format!("spec file {}", p.display()), "a readable file", e)
            })?;
            Spec::from_toml(&text)
        }
    }
}

/// Runs `report`: session files (`.mcap`) are replayed (see [`from_replay`]), JSON inputs
/// are read (see [`input`]), and the report is written to `args.out`.
pub fn run_report(args: &ReportArgs) -> Result<ReportSummary> {
    let mcap: Vec<PathBuf> = args.inputs.iter().filter(|p| is_mcap(p)).cloned().collect();
    let (replayed, rig) = if mcap.is_empty() {
        (
            ReportInput::default(),
            (RigOptions::default(), RigOptions::default()),
        )
    } else {
        let (mut input, opts) = from_replay::replay_inputs(&mcap, !args.quiet)?;
        from_replay::add_timelines(&mut input, &mcap);
        (input, opts)
    };
    run_report_inner(args, replayed, rig)
}

/// Runs `report` on an input already in memory (e.g. built by the caller from replays) plus
/// the JSON inputs named in `args.inputs` (`.mcap` paths there are ignored).
pub fn run_report_with(args: &ReportArgs, extra: ReportInput) -> Result<ReportSummary> {
    run_report_inner(args, extra, (RigOptions::default(), RigOptions::default()))
}

fn is_mcap(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "mcap")
}

fn run_report_inner(
    args: &ReportArgs,
    extra: ReportInput,
    (rig_accel, rig_gyro): (RigOptions, RigOptions),
) -> Result<ReportSummary> {
    let json: Vec<PathBuf> = args
        .inputs
        .iter()
        .filter(|p| !is_mcap(p))
        .cloned()
        .collect();
    // Calibrations are reduced as they are read (see `given`), the extra ones after them.
    let mut given = GivenCalibrations::default();
    let mut input = input::read_json_inputs(&json, &mut |c| given.add(c))?;
    let mut extra = extra;
    given.extend(std::mem::take(&mut extra.calibrations));
    input.extend(extra);
    // Saved inputs carry the options their sessions gave; session files replayed here give
    // them directly.
    let (rig_accel, rig_gyro) = match input.rig_options {
        Some(saved) if (rig_accel, rig_gyro) == (RigOptions::default(), RigOptions::default()) => {
            saved
        }
        _ => (rig_accel, rig_gyro),
    };
    let opts = ReportOptions {
        spec: load_spec(args.spec.as_deref())?,
        rig_accel,
        rig_gyro,
        progress: !args.quiet,
    };
    build(&input, given, &opts, &args.out)
}

fn bar(len: usize, msg: &'static str, show: bool) -> ProgressBar {
    let target = if show {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let pb = ProgressBar::with_draw_target(Some(len as u64), target);
    if let Ok(style) = ProgressStyle::with_template("{msg:>10} [{bar:30}] {pos}/{len}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_message(msg);
    pb
}

/// Computes, renders and writes the whole report into `out`: fits the groups, judges them
/// ([`verdict`]), writes the pooled calibrations ([`summary`]), renders every plot and table
/// (`render::render_all`), writes the tables, then assembles the document (summary first,
/// then `document::sections`) and writes the HTML and Markdown.
pub fn build_report(
    input: &ReportInput,
    opts: &ReportOptions,
    out: &Path,
) -> Result<ReportSummary> {
    let given: GivenCalibrations = input.calibrations.iter().cloned().collect();
    build(input, given, opts, out)
}

/// [`build_report`] with the calibrations already reduced into `given` (`input.calibrations`
/// is not read).
// Long: the steps above share their intermediates (tables, rendered parts, notes) in order.
fn build(
    input: &ReportInput,
    given: GivenCalibrations,
    opts: &ReportOptions,
    out: &Path,
) -> Result<ReportSummary> {
    if input.sessions.is_empty() && given.is_empty() {
        return Err(Error::invalid(
            "report input",
            "window means or calibrations of at least one sensor",
            "nothing",
        ));
    }
    let tables_dir = out.join("tables");
    let plots_dir = out.join("plots");
    for d in [out, &tables_dir, &plots_dir] {
        std::fs::create_dir_all(d).map_err(|e| out_err(d, e))?;
    }
    let pb = bar(count_groups(input, &given), "fitting", opts.progress);
    let (given, geometry) = given.into_parts();
    let groups = analysis::analyse(input, given, &opts.rig_accel, &opts.rig_gyro, &|| {
        pb.inc(1);
    })?;
    pb.finish_and_clear();

    let mut notes: Vec<String> = input.notes.clone();
    for g in &groups {
        notes.extend(g.notes.iter().map(|n| format!("{}: {n}", g.key.title())));
    }
    let problems = notes.clone();
    if input.timelines.is_empty() {
        notes.push("no time series given: timeline plots omitted".to_owned());
    }
    let (fleet, fleet_rows) = verdict::fleet_table(&groups, &opts.spec);
    let passed = fleet_rows.iter().filter(|r| r.passed()).count();
    let calibration = summary::calibration_table(&groups, &fleet_rows);
    let fit_files = summary::write_fit_jsons(&groups, out)?;

    let bars = groups.len() * 3 + input.timelines.len();
    let pb = bar(bars, "plotting", opts.progress);
    let mut r = render::render_all(&groups, &input.timelines, &plots_dir, &pb)?;
    r.tables.splice(0..0, [calibration.clone(), fleet.clone()]);
    pb.finish_and_clear();
    let geometry = geometry_section(geometry, &groups, &opts.rig_gyro, &mut r.tables);
    let long = (
        tables::repeatability_long(&groups),
        tables::percent_long(&groups),
    );
    r.tables.extend([long.0.clone(), long.1.clone()]);
    let table_files = write_tables(&r.tables, &tables_dir)?;

    let sessions: std::collections::BTreeSet<&str> =
        input.sessions.iter().map(|s| s.session.as_str()).collect();
    let subtitle = format!(
        "imurig-analyze {} · {} sensor/instrument/range group(s) · {} session(s) · model raw = S * ref + b, calibrated = C * (raw - b), C = S^-1",
        env!("CARGO_PKG_VERSION"),
        groups.len(),
        sessions.len(),
    );
    let html_path = out.join("report.html");
    let md_path = out.join("report.md");
    write(
        &md_path,
        &document::markdown(&subtitle, &r.tables, &r.plots, out),
    )?;
    let mut plot_files: Vec<PathBuf> = r
        .plots
        .iter()
        .flat_map(|p| [p.svg_path.clone(), p.png_path.clone()])
        .collect();
    let (ok, verdict) = summary::verdict_line(&fleet_rows);
    let first = html::Summary {
        ok,
        verdict,
        table: calibration,
        links: summary_links(),
    };
    let mut sections = document::sections(&fleet, r, &notes, &long, &opts.spec);
    sections.splice(1..1, verification::section(&input.verification)); // after the fleet
    sections.extend(geometry);
    for p in magtemp::insert(&mut sections, input, &plots_dir)? {
        plot_files.extend([p.svg_path, p.png_path]);
    }
    html::write(
        &html_path,
        "IMU calibration report",
        &subtitle,
        &first,
        &sections,
    )?;
    Ok(ReportSummary {
        out: out.to_path_buf(),
        html: html_path,
        markdown: md_path,
        tables: table_files,
        plots: plot_files,
        fits: fit_files,
        groups: groups.len(),
        passed,
        failed: fleet_rows.len() - passed,
        outside_datasheet: verdict::outside_count(&fleet_rows),
        notes,
        problems,
        verdicts: per_group(&groups, &fleet_rows, |r| r.verdict.clone()),
        datasheet: per_group(&groups, &fleet_rows, verdict::FleetRow::datasheet),
    })
}

/// `(group title, f(row))` for every group.
fn per_group(
    groups: &[analysis::GroupAnalysis],
    rows: &[verdict::FleetRow],
    f: impl Fn(&verdict::FleetRow) -> String,
) -> Vec<(String, String)> {
    groups
        .iter()
        .zip(rows)
        .map(|(g, r)| (g.key.title(), f(r)))
        .collect()
}

/// The files the summary links to.
fn summary_links() -> Vec<(String, String)> {
    [
        ("fits/", "one calibration JSON per row"),
        ("tables/calibration.csv", "this table"),
        ("tables/fleet.csv", "every criterion"),
        ("tables/percent_errors.csv", "all windows"),
        ("tables/repeatability.csv", "all entries"),
        ("report.md", "Markdown copy"),
        ("plots/", "SVG and PNG"),
    ]
    .iter()
    .map(|(a, b)| ((*a).to_owned(), (*b).to_owned()))
    .collect()
}

/// The number of (sensor, instrument, range) groups of the window means and the given
/// calibrations, for the progress bar.
fn count_groups(input: &ReportInput, given: &GivenCalibrations) -> usize {
    let mut keys: std::collections::BTreeSet<analysis::GroupKey> = input
        .sessions
        .iter()
        .map(analysis::GroupKey::of_windows)
        .collect();
    keys.extend(given.keys().cloned());
    keys.len()
}

/// Writes every table as CSV and Markdown into `dir`; returns the files.
/// The rig-geometry section (the given calibrations' geometry, or the pooled fits' when none
/// carries one), its tables added to `tables` (for `tables/` and `report.md`).
fn geometry_section(
    geometry: rig_geometry::GivenGeometry,
    groups: &[analysis::GroupAnalysis],
    rig_gyro: &imurig_core::fit::rig::RigOptions,
    tables: &mut Vec<Table>,
) -> Option<html::Section> {
    let geometry = analysis::or_pooled_geometry(geometry, groups);
    let section = rig_geometry::section_checked(&geometry, rig_gyro);
    tables.extend(
        section
            .iter()
            .flat_map(|s| s.parts.iter().flat_map(|p| p.tables.clone())),
    );
    section
}

fn write_tables(tables: &[Table], dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for t in tables {
        for (ext, text) in [("csv", t.to_csv()), ("md", t.to_markdown())] {
            let p = dir.join(format!("{}.{ext}", t.id));
            write(&p, &text)?;
            files.push(p);
        }
    }
    Ok(files)
}
