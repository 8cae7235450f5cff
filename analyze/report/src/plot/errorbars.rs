//! Percent errors per window, raw (vermillion) versus calibrated (blue), one panel per axis:
//! the thesis's error-bar plot, on a log scale because calibration moves the errors down by
//! decades. A marker is the mean over sessions, its bar +/- one sample standard deviation over
//! sessions (no bar with a single session; the lower end is clipped to the axis).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Draw, DrawResult, OI_BLUE, OI_VERMILLION, e2s, longest, mean_band, thinned_label, tick_budget,
};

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

/// A log-axis tick as plain decimals with one significant digit (`0.001`, `0.5`, `20`).
fn log_label(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    let d = (-v.log10().floor()).max(0.0) as usize;
    format!("{v:.d$}")
}

impl Draw for PercentErrorPlot {
    fn size(&self) -> (u32, u32) {
        (1000, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root.titled(&self.title, ("sans-serif", 22)).map_err(e2s)?;
        let panels = titled.split_evenly((3, 1));
        let n = self.labels.len().max(1);
        let (w, h) = self.size();
        // Plot area: the figure less the y label area and margins; a third of the height.
        let x_ticks = tick_budget(w - 80, longest(&self.labels), 12);
        let y_ticks = tick_budget(h / 3 - 70, 1, 12) / 2;
        for (axis, area) in panels.iter().enumerate() {
            let positive: Vec<f64> = self.raw[axis]
                .iter()
                .chain(self.cal[axis].iter())
                .flatten()
                .copied()
                .filter(|v| v.is_finite() && *v > 0.0)
                .collect();
            let lo = positive.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = positive.iter().copied().fold(0.0, f64::max);
            let (y_lo, y_hi) = if lo.is_finite() && hi > 0.0 {
                // A factor below and, for the legend, a decade above.
                (lo / 2.0, hi * 10.0)
            } else {
                (1e-3, 10.0)
            };
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .caption(format!("axis {}", AXES[axis]), ("sans-serif", 16))
                .build_cartesian_2d(-0.5..(n as f64 - 0.5), (y_lo..y_hi).log_scale())
                .map_err(e2s)?;
            chart
                .configure_mesh()
                // One bold line per window is grid enough; light lines between them would
                // be thousands of SVG elements.
                .max_light_lines(0)
                .x_labels(n + 1)
                .x_label_formatter(&|x| thinned_label(&self.labels, *x, x_ticks))
                .y_labels(y_ticks.max(3))
                .y_label_formatter(&|v| log_label(*v))
                .x_desc(if axis == 2 { "window" } else { "" })
                .y_desc("percent error [%]")
                .label_style(("sans-serif", 12))
                .draw()
                .map_err(e2s)?;
            for (series, color, dx, legend) in [
                (&self.raw[axis], OI_VERMILLION, -0.12, "raw".to_owned()),
                (&self.cal[axis], OI_BLUE, 0.12, self.cal_legend.clone()),
            ] {
                let bands: Vec<(f64, (f64, f64, f64))> = series
                    .iter()
                    .enumerate()
                    .filter_map(|(i, v)| mean_band(v).map(|b| (i as f64 + dx, b)))
                    .map(|(x, (lo, m, hi))| (x, (lo.max(y_lo), m.max(y_lo), hi.max(y_lo))))
                    .collect();
                chart
                    .draw_series(bands.iter().map(|&(x, (lo, m, hi))| {
                        ErrorBar::new_vertical(x, lo, m, hi, color.filled(), 8)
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
