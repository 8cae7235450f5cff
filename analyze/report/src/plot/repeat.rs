//! Repeatability error bars per matrix entry: for each entry of `S` (ppm) and of the offset `b`
//! (mg or deg/s), every session's deviation from the mean over sessions (dots) and the bar
//! +/- one sample standard deviation around zero. The absolute values are in the tables; the
//! plot shows the spread, which is what repeatability is about.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, DrawResult, OI_BLUE, e2s, index_label, padded_range};

/// One entry: its name and the value of every session (display units).
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// `Sxy`, `bz`, ...
    pub name: String,
    /// One value per session.
    pub values: Vec<f64>,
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

/// Deviations from the mean and the sample standard deviation (0 for one value).
fn spread(values: &[f64]) -> (Vec<f64>, f64) {
    let n = values.len() as f64;
    if values.is_empty() {
        return (Vec::new(), 0.0);
    }
    let m = values.iter().sum::<f64>() / n;
    let dev: Vec<f64> = values.iter().map(|v| v - m).collect();
    let s = if values.len() > 1 {
        (dev.iter().map(|d| d * d).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (dev, s)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    y_desc: &str,
    entries: &[Entry],
) -> DrawResult {
    let labels: Vec<String> = entries.iter().map(|e| e.name.clone()).collect();
    let spreads: Vec<(Vec<f64>, f64)> = entries.iter().map(|e| spread(&e.values)).collect();
    let (lo, hi) = padded_range(
        spreads
            .iter()
            .flat_map(|(d, s)| d.iter().copied().chain([-s, *s]))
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
        .draw_series(
            spreads.iter().enumerate().map(|(i, (_, s))| {
                ErrorBar::new_vertical(i as f64, -s, 0.0, *s, OI_BLUE.filled(), 14)
            }),
        )
        .map_err(e2s)?;
    chart
        .draw_series(spreads.iter().enumerate().flat_map(|(i, (d, _))| {
            let k = d.len().max(1) as f64;
            d.iter().enumerate().map(move |(j, v)| {
                // Spread the sessions' dots a little sideways so they do not hide each other.
                let x = i as f64 + (j as f64 - (k - 1.0) / 2.0) * 0.08;
                Circle::new((x, *v), 3, BLACK.filled())
            })
        }))
        .map_err(e2s)?;
    Ok(())
}

impl Draw for RepeatabilityPlot {
    fn size(&self) -> (u32, u32) {
        (1100, 450)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root.titled(&self.title, ("sans-serif", 20)).map_err(e2s)?;
        let (left, right) = titled.split_horizontally(760);
        panel(
            &left,
            "S: deviation from the mean over sessions",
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
