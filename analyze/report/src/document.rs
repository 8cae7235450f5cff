//! The document: the report's sections in order (summary first, then the fleet table, the
//! per-group details folded away, timelines, notes, data) and its Markdown copy.

use std::fmt::Write as _;
use std::path::Path;

use crate::html::{Part, Section};
use crate::plot::RenderedPlot;
use crate::render::Rendered;
use crate::spec::Spec;
use crate::table::Table;

/// The document's sections after the summary: fleet, repeatability, percent errors,
/// residuals, timelines, notes, machine-readable data. `long` holds the long-form
/// repeatability and percent-error tables. Each group's details are folded (`<details>`,
/// the first of each section open) so the page stays a few screens long.
pub(crate) fn sections(
    fleet: &Table,
    r: Rendered,
    notes: &[String],
    long: &(Table, Table),
    spec: &Spec,
) -> Vec<Section> {
    let mut sections = vec![
        Section {
            id: "fleet".into(),
            title: "Fleet overview".into(),
            intro: String::new(),
            parts: vec![Part {
                id: "fleet-table".into(),
                title: "Datasheet tolerance and calibration verdict against the spec".into(),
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
            intro: "Per window and axis, 100 * |mean measured - ideal| / reference magnitude, raw (vermillion) and calibrated (blue). With several sessions the calibrated column is leave-one-session-out; with one it is in-sample and labelled so.".into(),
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
    ];
    for s in &mut sections[1..5] {
        for (k, p) in s.parts.iter_mut().enumerate() {
            p.fold = Some(k == 0);
        }
    }
    sections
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

pub(crate) fn markdown(
    subtitle: &str,
    tables: &[Table],
    plots: &[RenderedPlot],
    out: &Path,
) -> String {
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
