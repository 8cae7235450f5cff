//! Rendering the per-group and per-session parts of the report: each group's repeatability,
//! percent-error and residual tables and plots, each session's timeline, collected in
//! [`Rendered`] for the document ([`crate::document`]).

use std::path::Path;

use indicatif::ProgressBar;

use crate::Result;
use crate::analysis::{GroupAnalysis, display_unit, to_display};
use crate::html::Part;
use crate::input::TimelineSeries;
use crate::plot::errorbars::PercentErrorPlot;
use crate::plot::repeat::{Entry as RepeatEntry, RepeatabilityPlot};
use crate::plot::residuals::ResidualPlot;
use crate::plot::timeline::TimelinePlot;
use crate::plot::{RenderedPlot, render};
use crate::table::{Table, slug};
use crate::tables;

/// Every table and plot rendered so far, and the document parts that show them.
#[derive(Default)]
pub(crate) struct Rendered {
    pub(crate) tables: Vec<Table>,
    pub(crate) plots: Vec<RenderedPlot>,
    pub(crate) repeat: Vec<Part>,
    pub(crate) percent: Vec<Part>,
    pub(crate) residuals: Vec<Part>,
    pub(crate) timelines: Vec<Part>,
}

/// Renders every group's parts and every session's timeline (one `pb` step per plot kind).
pub(crate) fn render_all(
    groups: &[GroupAnalysis],
    timelines: &[TimelineSeries],
    plots_dir: &Path,
    pb: &ProgressBar,
) -> Result<Rendered> {
    let mut r = Rendered::default();
    for g in groups {
        render_group(g, plots_dir, &mut r, pb)?;
    }
    for ts in timelines {
        render_timeline(ts, plots_dir, &mut r)?;
        pb.inc(1);
    }
    Ok(r)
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
        part.figures.push((p.title.clone(), rp.svg()));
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
    let imus = ts.accel_norms_g.len();
    let p = TimelinePlot {
        title: if imus > 1 {
            format!("Session {} ({imus} IMUs)", ts.session)
        } else {
            format!("Session {} ({})", ts.session, ts.sensor_id)
        },
        series: ts,
    };
    let rp = render(&p, plots_dir, &stem)?;
    r.timelines.push(Part {
        id: stem.replace('_', "-"),
        title: p.title.clone(),
        figures: vec![(
            "gimbal angles, inclinometer, the norms of every IMU; static windows shaded blue, spins orange".to_owned(),
            rp.svg(),
        )],
        ..Part::default()
    });
    r.plots.push(rp);
    Ok(())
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
    let r = g.repeatability.as_ref()?;
    let i = g.key.instrument();
    let ax = ["x", "y", "z"];
    let mut s_ppm = Vec::new();
    for row in 0..3 {
        for col in 0..3 {
            s_ppm.push(RepeatEntry::of(
                format!("S{}{}", ax[row], ax[col]),
                &r.s[row][col],
                1e6,
            ));
        }
    }
    let b = (0..3)
        .map(|k| RepeatEntry::of(format!("b{}", ax[k]), &r.b[k], to_display(i, 1.0)))
        .collect();
    Some(RepeatabilityPlot {
        title: format!("Repeatability over {} session(s): {}", r.n(), g.key.title()),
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
        figures: vec![(caption.to_string(), plot.svg())],
        ..Part::default()
    }
}
