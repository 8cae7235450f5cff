//! Percent errors per window, raw (red) versus calibrated (green), one panel per axis: the
//! thesis's error-bar plot. A marker is the mean over sessions, its bar +/- one sample standard
//! deviation over sessions (no bar with a single session).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, DrawResult, e2s, mean_band, padded_range, thinned_label};

/// Data of one percent-error figure.
#[derive(Debug, Clone, PartialEq)]
pub struct PercentErrorPlot {
    /// Figure title.
    pub title: String,
    /// Window labels (x axis).
    pub labels: Vec<String>,
    /// `raw[axis][window]`: raw percent errors over sessions.
    pub raw: [Vec<Vec<f64>>; 3],
    /// `cal[axis][window]`: calibrated percent errors over sessions.
    pub cal: [Vec<Vec<f64>>; 3],
    /// Legend text of the calibrated series (says in-sample or leave-one-session-out).
    pub cal_legend: String,
}

const AXES: [&str; 3] = ["X", "Y", "Z"];

impl Draw for PercentErrorPlot {
    fn size(&self) -> (u32, u32) {
        (1000, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root.titled(&self.title, ("sans-serif", 22)).map_err(e2s)?;
        let panels = titled.split_evenly((3, 1));
        let n = self.labels.len().max(1);
        for (axis, area) in panels.iter().enumerate() {
            let all = self.raw[axis]
                .iter()
                .chain(self.cal[axis].iter())
                .flatten()
                .copied()
                .chain([0.0]);
            let (_, hi) = padded_range(all);
            // Head room for the legend.
            let hi = hi * 1.3;
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .caption(format!("axis {}", AXES[axis]), ("sans-serif", 16))
                .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..hi)
                .map_err(e2s)?;
            chart
                .configure_mesh()
                .x_labels(n + 1)
                .x_label_formatter(&|x| thinned_label(&self.labels, *x, 24))
                .y_desc("percent error [%]")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(e2s)?;
            for (series, color, dx, legend) in [
                (&self.raw[axis], RED, -0.12, "raw".to_owned()),
                (&self.cal[axis], GREEN, 0.12, self.cal_legend.clone()),
            ] {
                let bands: Vec<(f64, (f64, f64, f64))> = series
                    .iter()
                    .enumerate()
                    .filter_map(|(i, v)| mean_band(v).map(|b| (i as f64 + dx, b)))
                    .collect();
                chart
                    .draw_series(bands.iter().map(|&(x, (lo, m, hi))| {
                        ErrorBar::new_vertical(x, lo.max(0.0), m, hi, color.filled(), 8)
                    }))
                    .map_err(e2s)?
                    .label(legend)
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                chart
                    .draw_series(
                        bands
                            .iter()
                            .map(|&(x, (_, m, _))| Circle::new((x, m), 4, color.filled())),
                    )
                    .map_err(e2s)?;
            }
            if axis > 0 {
                continue;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(e2s)?;
        }
        Ok(())
    }
}
