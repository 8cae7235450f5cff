//! Repeatability error bars per matrix entry: for each entry of `S` (ppm) and of the offset `b`
//! (mg or deg/s), every session's deviation from the mean over sessions (dots) and the bar
//! +/- one sample standard deviation around zero. The absolute values are in the tables; the
//! plot shows the spread, which is what repeatability is about. Over more sessions than a
//! [`Running`] keeps, the dots are its uniform sample and two ticks mark the smallest and
//! largest deviation of all sessions, so the figure's size does not grow with the fleet.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, DrawResult, OI_BLUE, e2s, index_label, padded_range};
use crate::bounded::Running;

/// One entry: its name and the spread of its sessions (display units).
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// `Sxy`, `bz`, ...
    pub name: String,
    /// Sessions.
    pub n: usize,
    /// Sample standard deviation over the sessions (0 with one).
    pub std: f64,
    /// Deviations from the mean of the sessions drawn: all of them, or a uniform sample.
    pub deviations: Vec<f64>,
    /// Smallest and largest deviation over all sessions.
    pub range: (f64, f64),
}

impl Entry {
    /// The entry of running statistics, in display units (`scale` times SI, positive).
    pub fn of(name: String, r: &Running, scale: f64) -> Self {
        let stats = r.stats();
        let dev = |v: f64| (v - stats.mean) * scale;
        let (lo, hi) = r.range().unwrap_or((stats.mean, stats.mean));
        Self {
            name,
            n: r.n(),
            std: stats.std.unwrap_or(0.0) * scale,
            deviations: r.sample().iter().map(|v| dev(*v)).collect(),
            range: (dev(lo), dev(hi)),
        }
    }

    /// True when the dots are a sample of the sessions.
    fn sampled(&self) -> bool {
        self.deviations.len() < self.n
    }
}

/// Data of one repeatability figure.
#[derive(Debug, Clone, PartialEq)]
pub struct RepeatabilityPlot {
    /// Figure title.
    pub title: String,
    /// The nine entries of `S`, in ppm.
    pub s_ppm: Vec<Entry>,
    /// The three offsets in `b_unit`.
    pub b: Vec<Entry>,
    /// `mg` or `deg/s`.
    pub b_unit: String,
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    entries: &[Entry],
) -> DrawResult {
    let labels: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    let (lo, hi) = padded_range(
        entries
            .iter()
            .flat_map(|e| [-e.std, e.std, e.range.0, e.range.1])
            .chain([0.0]),
    );
    let n = entries.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .caption(caption, ("sans-serif", 16))
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
        .map_err(e2s)?;
    chart
        .configure_mesh()
        .x_labels(n + 1)
        .x_label_formatter(&|x| index_label(&labels, *x))
        .y_desc(y_desc)
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(e2s)?;
    chart
        .draw_series(entries.iter().enumerate().map(|(i, e)| {
            ErrorBar::new_vertical(i as f64, -e.std, 0.0, e.std, OI_BLUE.filled(), 14)
        }))
        .map_err(e2s)?;
    chart
        .draw_series(entries.iter().enumerate().flat_map(|(i, e)| {
            let k = e.deviations.len().max(1) as f64;
            // Spread the sessions' dots a little sideways so they do not hide each other,
            // within +/- 0.3 of the entry however many there are.
            let step = if k > 1.0 {
                (0.6 / (k - 1.0)).min(0.08)
            } else {
                0.0
            };
            e.deviations.iter().enumerate().map(move |(j, v)| {
                let x = i as f64 + (j as f64 - (k - 1.0) / 2.0) * step;
                Circle::new((x, *v), 3, BLACK.filled())
            })
        }))
        .map_err(e2s)?;
    chart
        .draw_series(
            entries
                .iter()
                .enumerate()
                .filter(|(_, e)| e.sampled())
                .flat_map(|(i, e)| {
                    let x = i as f64;
                    [e.range.0, e.range.1].map(|y| {
                        PathElement::new(vec![(x - 0.35, y), (x + 0.35, y)], BLACK.stroke_width(2))
                    })
                }),
        )
        .map_err(e2s)?;
    Ok(())
}

impl RepeatabilityPlot {
    /// What the dots are, for the panel captions.
    fn dots(&self) -> String {
        match self.s_ppm.first().filter(|e| e.sampled()) {
            Some(e) => format!(
                " ({} of {} sessions drawn at random; ticks: the extremes)",
                e.deviations.len(),
                e.n
            ),
            None => String::new(),
        }
    }
}

impl Draw for RepeatabilityPlot {
    fn size(&self) -> (u32, u32) {
        (1100, 450)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root.titled(&self.title, ("sans-serif", 20)).map_err(e2s)?;
        let (left, right) = titled.split_horizontally(760);
        let dots = self.dots();
        panel(
            &left,
            &format!("S: deviation from the mean over sessions{dots}"),
            "deviation [ppm]",
            &self.s_ppm,
        )?;
        panel(
            &right,
            "b: deviation from the mean",
            &format!("deviation [{}]", self.b_unit),
            &self.b,
        )?;
        Ok(())
    }
}
