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
//!   (joint angles, inclinometers, one IMU's norms, the event windows; about 2000 points).
//! - [`analysis`]: per-session fits, repeatability, pooled fit, percent errors.
//! - [`spec`]: the tolerance spec (default `analyze/report/assets/spec_default.toml`).
//! - [`tables`], [`table`]: the tables and their CSV / Markdown / HTML renderings.
//! - [`html`]: the HTML document.
//! - [`certificate`]: one sensor's calibration certificate (print-ready HTML).
//! - [`plot`]: the plots (plotters, SVG and PNG); this is the only imurig crate that links
//!   plotters.
//! - [`error`]: the crate's [`Error`] (wraps [`imurig_pipeline::Error`]).
//!
//! ## Output directory
//! ```text
//! DIR/report.html          one file, plots inline (SVG), table of contents
//! DIR/report.md            every table in Markdown, figures linked
//! DIR/tables/<id>.csv|.md  every table (fleet, repeatability, percent_errors, per group ...)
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
pub mod certificate;
pub mod error;
pub mod from_replay;
pub mod html;
pub mod input;
pub mod plot;
pub mod spec;
pub mod table;
pub mod tables;
pub mod timeline;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::error::SourceError;
pub use crate::error::{Error, Result};
use crate::plot::errorbars::PercentErrorPlot;
use crate::plot::repeat::{Entry as RepeatEntry, RepeatabilityPlot};
use crate::plot::residuals::ResidualPlot;
use crate::plot::timeline::TimelinePlot;
use crate::plot::{RenderedPlot, render};
use analysis::{GroupAnalysis, display_unit, to_display};
use html::{Part, Section};
use imurig_core::fit::rig::RigOptions;
pub use input::{ReportInput, SessionWindows, TimelineSeries, WindowRecord};
pub use spec::Spec;
use table::{Table, slug};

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
    /// Groups (sensor, instrument, range) reported.
    pub groups: usize,
    /// Groups passing the spec.
    pub passed: usize,
    /// Groups failing the spec.
    pub failed: usize,
    /// Everything the Notes section lists (problems and information).
    pub notes: Vec<String>,
    /// The subset of `notes` that means data was lost or skipped (flagged windows, failed
    /// fits, truncated files, windows without references): exit code 3.
    pub problems: Vec<String>,
    /// Fleet verdict per group: (`imu0 accelerometer 2g`, `PASS` or `FAIL: ...`).
    pub verdicts: Vec<(String, String)>,
}

impl ReportSummary {
    /// True when some data was lost or skipped (the CLI's exit code 3).
    pub fn lost_data(&self) -> bool {
        !self.problems.is_empty()
    }
}

/// The stdout summary: verdicts, problems, and the path of the report last.
impl std::fmt::Display for ReportSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{} group(s): {} pass, {} fail",
            self.groups, self.passed, self.failed
        )?;
        for (g, v) in &self.verdicts {
            writeln!(f, "  {g}: {v}")?;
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
    Error::Output {
        path: path.display().to_string(),
        source: SourceError::new(e),
    }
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
    let mut input = input::read_json_inputs(&json)?;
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
    build_report(&input, &opts, &args.out)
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

/// Computes, renders and writes the whole report into `out`: fits the groups, renders every
/// plot and table (`render_group`, `render_timeline`), writes the tables, then assembles
/// the document in section order (`sections`) and writes the HTML and Markdown.
pub fn build_report(
    input: &ReportInput,
    opts: &ReportOptions,
    out: &Path,
) -> Result<ReportSummary> {
    if input.sessions.is_empty() && input.calibrations.is_empty() {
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
    let pb = bar(count_groups(input), "fitting", opts.progress);
    let groups = analysis::analyse(input, &opts.rig_accel, &opts.rig_gyro, &|| pb.inc(1))?;
    pb.finish_and_clear();

    let mut notes: Vec<String> = input.notes.clone();
    for g in &groups {
        notes.extend(g.notes.iter().map(|n| format!("{}: {n}", g.key.title())));
    }
    let problems = notes.clone();
    if input.timelines.is_empty() {
        notes.push("no time series given: timeline plots omitted".to_owned());
    }
    let (fleet, fleet_rows) = tables::fleet_table(&groups, &opts.spec);
    let passed = fleet_rows.iter().filter(|r| r.verdict == "PASS").count();

    let pb = bar(
        groups.len() * 3 + input.timelines.len(),
        "plotting",
        opts.progress,
    );
    let mut r = Rendered {
        tables: vec![fleet.clone()],
        ..Rendered::default()
    };
    for g in &groups {
        render_group(g, &plots_dir, &mut r, &pb)?;
    }
    for ts in &input.timelines {
        render_timeline(ts, &plots_dir, &mut r)?;
        pb.inc(1);
    }
    pb.finish_and_clear();
    let long = (
        tables::repeatability_long(&groups),
        tables::percent_long(&groups),
    );
    r.tables.push(long.0.clone());
    r.tables.push(long.1.clone());
    let table_files = write_tables(&r.tables, &tables_dir)?;

    let sessions: std::collections::BTreeSet<&str> =
        input.sessions.iter().map(|s| s.session.as_str()).collect();
    let subtitle = format!(
        "imurig-analyze {} · {} sensor/instrument/range group(s) · {} session(s) · {passed} pass, {} fail · model raw = S * ref + b, calibrated = C * (raw - b), C = S^-1",
        env!("CARGO_PKG_VERSION"),
        groups.len(),
        sessions.len(),
        fleet_rows.len() - passed
    );
    let html_path = out.join("report.html");
    let md_path = out.join("report.md");
    write(&md_path, &markdown(&subtitle, &r.tables, &r.plots, out))?;
    let plot_files = r
        .plots
        .iter()
        .flat_map(|p| [p.svg_path.clone(), p.png_path.clone()])
        .collect();
    let sections = sections(&fleet, r, &notes, &long, &opts.spec);
    write(
        &html_path,
        &html::render("IMU calibration report", &subtitle, &sections),
    )?;
    Ok(ReportSummary {
        out: out.to_path_buf(),
        html: html_path,
        markdown: md_path,
        tables: table_files,
        plots: plot_files,
        groups: groups.len(),
        passed,
        failed: fleet_rows.len() - passed,
        notes,
        problems,
        verdicts: groups
            .iter()
            .zip(&fleet_rows)
            .map(|(g, r)| (g.key.title(), r.verdict.clone()))
            .collect(),
    })
}

/// The number of (sensor, instrument, range) groups in `input`, for the progress bar.
fn count_groups(input: &ReportInput) -> usize {
    let mut keys: Vec<(String, String, String)> = input
        .sessions
        .iter()
        .map(|s| {
            (
                s.sensor_id.clone(),
                format!("{:?}", s.instrument),
                s.range.clone(),
            )
        })
        .chain(input.calibrations.iter().map(|c| {
            (
                c.sensor_id.clone(),
                format!("{:?}", c.instrument),
                c.range.clone(),
            )
        }))
        .collect();
    keys.sort();
    keys.dedup();
    keys.len()
}

/// Every table and plot rendered so far, and the document parts that show them.
#[derive(Default)]
struct Rendered {
    tables: Vec<Table>,
    plots: Vec<RenderedPlot>,
    repeat: Vec<Part>,
    percent: Vec<Part>,
    residuals: Vec<Part>,
    timelines: Vec<Part>,
}

/// Renders one group's repeatability, percent-error and residual tables and plots into `r`.
fn render_group(
    g: &GroupAnalysis,
    plots_dir: &Path,
    r: &mut Rendered,
    pb: &ProgressBar,
) -> Result<()> {
    let s = g.key.slug();
    let rt = tables::repeatability_tables(g);
    let mut part = Part {
        id: format!("repeat-{s}"),
        title: g.key.title(),
        tables: rt.clone(),
        ..Part::default()
    };
    r.tables.extend(rt);
    if let Some(p) = repeat_plot(g) {
        let rp = render(&p, plots_dir, &format!("repeat_{s}"))?;
        part.figures.push((p.title.clone(), rp.svg.clone()));
        r.plots.push(rp);
    }
    pb.inc(1);
    r.repeat.push(part);

    if !g.percent.is_empty() {
        let t = tables::percent_table(g);
        let p = percent_plot(g);
        let rp = render(&p, plots_dir, &format!("percent_{s}"))?;
        r.percent
            .push(table_figure_part("percent", g, &t, &p.title, &rp));
        r.plots.push(rp);
        r.tables.push(t);
    }
    pb.inc(1);
    if let Some(t) = tables::residual_table(g) {
        let p = residual_plot(g);
        let rp = render(&p, plots_dir, &format!("residuals_{s}"))?;
        r.residuals
            .push(table_figure_part("residuals", g, &t, &p.title, &rp));
        r.plots.push(rp);
        r.tables.push(t);
    }
    pb.inc(1);
    Ok(())
}

/// Renders one session's timeline plot into `r`.
fn render_timeline(ts: &TimelineSeries, plots_dir: &Path, r: &mut Rendered) -> Result<()> {
    let stem = format!(
        "timeline_{}",
        slug(&format!("{}_{}", ts.session, ts.sensor_id))
    );
    let p = TimelinePlot {
        title: format!("Session {} ({})", ts.session, ts.sensor_id),
        series: ts,
    };
    let rp = render(&p, plots_dir, &stem)?;
    r.timelines.push(Part {
        id: stem.replace('_', "-"),
        title: p.title.clone(),
        figures: vec![(
            "gimbal angles, inclinometer, IMU norms; static windows blue, spins orange".to_owned(),
            rp.svg.clone(),
        )],
        ..Part::default()
    });
    r.plots.push(rp);
    Ok(())
}

/// Writes every table as CSV and Markdown into `dir`; returns the files.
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

/// The document's sections in order: fleet, repeatability, percent errors, residuals,
/// timelines, notes, machine-readable data. `long` holds the long-form repeatability and
/// percent-error tables.
fn sections(
    fleet: &Table,
    r: Rendered,
    notes: &[String],
    long: &(Table, Table),
    spec: &Spec,
) -> Vec<Section> {
    vec![
        Section {
            id: "fleet".into(),
            title: "Fleet overview".into(),
            intro: fleet.note.clone(),
            parts: vec![Part {
                id: "fleet-table".into(),
                title: "Pass/fail against the spec".into(),
                tables: vec![fleet.clone()],
                ..Part::default()
            }],
        },
        Section {
            id: "repeatability".into(),
            title: "Repeatability".into(),
            intro: "Mean and sample standard deviation of every entry over the per-session fits, in the thesis's table form; the plot shows each session's deviation from the mean (dots) and +/- one standard deviation (bars) per entry of S (ppm) and b.".into(),
            parts: r.repeat,
        },
        Section {
            id: "percent-errors".into(),
            title: "Percent errors".into(),
            intro: "Per window and axis, 100 * |mean measured - ideal| / reference magnitude, raw (red) and calibrated (green). With several sessions the calibrated column is leave-one-session-out; with one it is in-sample and labelled so.".into(),
            parts: r.percent,
        },
        Section {
            id: "residuals".into(),
            title: "Residuals".into(),
            intro: "Window mean minus model of the fit on all sessions.".into(),
            parts: r.residuals,
        },
        Section {
            id: "timelines".into(),
            title: "Session timelines".into(),
            intro: if r.timelines.is_empty() {
                "No time series were given to this report (the replay did not provide them), so there are no timeline plots.".into()
            } else {
                String::new()
            },
            parts: r.timelines,
        },
        notes_section(notes),
        data_section(long, spec),
    ]
}

/// The Notes section: skipped windows, failed fits, missing data.
fn notes_section(notes: &[String]) -> Section {
    Section {
        id: "notes".into(),
        title: "Notes".into(),
        intro: if notes.is_empty() {
            "Nothing to report.".into()
        } else {
            String::new()
        },
        parts: if notes.is_empty() {
            Vec::new()
        } else {
            vec![Part {
                id: "notes-list".into(),
                title: "Skipped windows, failed fits, missing data".into(),
                paragraphs: notes.to_vec(),
                ..Part::default()
            }]
        },
    }
}

/// The section pointing to the machine-readable tables and showing the spec used.
fn data_section((long_r, long_p): &(Table, Table), spec: &Spec) -> Section {
    Section {
        id: "data".into(),
        title: "Machine-readable tables and spec".into(),
        intro:
            "Every table is also in tables/ as CSV and Markdown; plots in plots/ as SVG and PNG."
                .into(),
        parts: vec![
            Part {
                id: "data-repeatability".into(),
                title: "Repeatability, all entries".into(),
                paragraphs: vec![format!(
                    "{} rows in tables/repeatability.csv",
                    long_r.rows.len()
                )],
                ..Part::default()
            },
            Part {
                id: "data-percent".into(),
                title: "Percent errors, all windows".into(),
                paragraphs: vec![format!(
                    "{} rows in tables/percent_errors.csv",
                    long_p.rows.len()
                )],
                ..Part::default()
            },
            Part {
                id: "data-spec".into(),
                title: "Tolerance spec used".into(),
                pre: toml::to_string(spec).ok(),
                ..Part::default()
            },
        ],
    }
}

/// A part about group `g` (anchor `{kind}-{slug}`) with one table and one figure.
fn table_figure_part(
    kind: &str,
    g: &GroupAnalysis,
    table: &Table,
    caption: &str,
    plot: &RenderedPlot,
) -> Part {
    Part {
        id: format!("{kind}-{}", g.key.slug()),
        title: g.key.title(),
        tables: vec![table.clone()],
        figures: vec![(caption.to_string(), plot.svg.clone())],
        ..Part::default()
    }
}

fn markdown(subtitle: &str, tables: &[Table], plots: &[RenderedPlot], out: &Path) -> String {
    let mut md = format!("# IMU calibration report\n\n{subtitle}\n\n");
    for t in tables {
        md.push_str(&t.to_markdown());
        md.push('\n');
    }
    md.push_str("## Figures\n\n");
    for p in plots {
        let rel = p.svg_path.strip_prefix(out).unwrap_or(&p.svg_path);
        let _ = writeln!(md, "![{}]({})\n", rel.display(), rel.display());
    }
    md
}

fn window_labels(g: &GroupAnalysis) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    for r in &g.percent {
        if !labels.contains(&r.label) {
            labels.push(r.label.clone());
        }
    }
    labels
}

fn percent_plot(g: &GroupAnalysis) -> PercentErrorPlot {
    let labels = window_labels(g);
    let mut raw: [Vec<Vec<f64>>; 3] = std::array::from_fn(|_| vec![Vec::new(); labels.len()]);
    let mut cal: [Vec<Vec<f64>>; 3] = std::array::from_fn(|_| vec![Vec::new(); labels.len()]);
    for r in &g.percent {
        let Some(k) = labels.iter().position(|l| *l == r.label) else {
            continue;
        };
        for a in 0..3 {
            raw[a][k].push(r.raw[a]);
            if let Some(c) = r.cal {
                cal[a][k].push(c[a]);
            }
        }
    }
    PercentErrorPlot {
        title: format!("Percent errors: {}", g.key.title()),
        labels,
        raw,
        cal,
        cal_legend: if g.in_sample {
            "calibrated (in-sample)".to_owned()
        } else {
            "calibrated (leave-one-session-out)".to_owned()
        },
    }
}

fn repeat_plot(g: &GroupAnalysis) -> Option<RepeatabilityPlot> {
    if g.session_cals.is_empty() {
        return None;
    }
    let i = g.key.instrument();
    let ax = ["x", "y", "z"];
    let mut s_ppm = Vec::new();
    for row in 0..3 {
        for col in 0..3 {
            s_ppm.push(RepeatEntry {
                name: format!("S{}{}", ax[row], ax[col]),
                values: g.session_cals.iter().map(|c| c.s[row][col] * 1e6).collect(),
            });
        }
    }
    let b = (0..3)
        .map(|k| RepeatEntry {
            name: format!("b{}", ax[k]),
            values: g
                .session_cals
                .iter()
                .map(|c| to_display(i, c.b[k]))
                .collect(),
        })
        .collect();
    Some(RepeatabilityPlot {
        title: format!(
            "Repeatability over {} session(s): {}",
            g.session_cals.len(),
            g.key.title()
        ),
        s_ppm,
        b,
        b_unit: display_unit(i).to_owned(),
    })
}

fn residual_plot(g: &GroupAnalysis) -> ResidualPlot {
    let i = g.key.instrument();
    ResidualPlot {
        title: format!("Residuals of the pooled fit: {}", g.key.title()),
        labels: g.residuals.iter().map(|r| r.label.clone()).collect(),
        residuals: g
            .residuals
            .iter()
            .map(|r| std::array::from_fn(|k| to_display(i, r.residual[k])))
            .collect(),
        unit: display_unit(i).to_owned(),
    }
}
