//! Residuals (mean minus model) of the pooled fit per window and axis, in mg or deg/s; axes in
//! Okabe-Ito vermillion, green and blue, window labels thinned to what fits the axis.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Draw, DrawResult, OI_BLUE, OI_GREEN, OI_VERMILLION, e2s, legend, longest, padded_range,
    thinned_label, tick_budget,
};

/// Data of one residual figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualPlot {
    /// Figure title.
    pub title: String,
    /// Window labels.
    pub labels: Vec<String>,
    /// Residual per window and axis, in `unit`.
    pub residuals: Vec<[f64; 3]>,
    /// `mg` or `deg/s`.
    pub unit: String,
}

impl Draw for ResidualPlot {
    fn size(&self) -> (u32, u32) {
        (1100, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let n = self.labels.len().max(1);
        let x_ticks = tick_budget(self.size().0 - 90, longest(&self.labels), 10);
        let (lo, hi) = padded_range(self.residuals.iter().flatten().copied().chain([0.0]));
        let hi = hi + (hi - lo) * 0.25;
        let mut chart = ChartBuilder::on(root)
            .margin(10)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .caption(&self.title, ("sans-serif", 20))
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
            .map_err(e2s)?;
        chart
            .configure_mesh()
            // One bold line per window is grid enough; light lines between them would
            // be thousands of SVG elements.
            .max_light_lines(0)
            .x_labels(n + 1)
            .x_label_formatter(&|x| thinned_label(&self.labels, *x, x_ticks))
            .x_label_style(("sans-serif", 10))
            .x_desc("window (labels thinned to what fits)")
            .y_desc(format!("residual [{}]", self.unit))
            .draw()
            .map_err(e2s)?;
        chart
            .draw_series(LineSeries::new([(-0.5, 0.0), (n as f64 - 0.5, 0.0)], BLACK))
            .map_err(e2s)?;
        for (axis, (name, color)) in [("X", OI_VERMILLION), ("Y", OI_GREEN), ("Z", OI_BLUE)]
            .into_iter()
            .enumerate()
        {
            let dx = (axis as f64 - 1.0) * 0.15;
            chart
                .draw_series(
                    self.residuals
                        .iter()
                        .enumerate()
                        .map(|(i, r)| Circle::new((i as f64 + dx, r[axis]), 4, color.filled())),
                )
                .map_err(e2s)?
                .label(name)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        }
        legend(&mut chart)?;
        Ok(())
    }
}
