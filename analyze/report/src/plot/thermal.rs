//! A temperature model's bias `b(T)` per axis over the calibrated temperature range, in mg or
//! deg/s (axes in Okabe-Ito vermillion, green and blue), with a marker at each calibration
//! temperature: where the model is measured and where it is only interpolated.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, DrawResult, OI_BLUE, OI_GREEN, OI_VERMILLION, e2s, legend, padded_range};

/// Data of one bias-versus-temperature figure.
#[derive(Debug, Clone, PartialEq)]
pub struct ThermalBiasPlot {
    /// Figure title.
    pub title: String,
    /// Temperatures of the curve, deg C (increasing).
    pub t_c: Vec<f64>,
    /// `b[axis][i]` at `t_c[i]`, in `unit`.
    pub b: [Vec<f64>; 3],
    /// Calibration temperatures, deg C, with `b` there per axis.
    pub marks: Vec<(f64, [f64; 3])>,
    /// `mg` or `deg/s`.
    pub unit: String,
}

impl Draw for ThermalBiasPlot {
    fn size(&self) -> (u32, u32) {
        (900, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (t0, t1) = match (self.t_c.first(), self.t_c.last()) {
            (Some(&a), Some(&b)) if b > a => (a, b),
            (Some(&a), _) => (a - 1.0, a + 1.0),
            _ => (0.0, 1.0),
        };
        let (lo, hi) = padded_range(self.b.iter().flatten().copied());
        let hi = hi + (hi - lo) * 0.25;
        let mut chart = ChartBuilder::on(root)
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .caption(&self.title, ("sans-serif", 20))
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(e2s)?;
        chart
            .configure_mesh()
            .x_labels(8)
            .y_labels(6)
            .x_desc("temperature [deg C]")
            .y_desc(format!("bias b(T) [{}]", self.unit))
            .draw()
            .map_err(e2s)?;
        for (axis, (name, color)) in [("X", OI_VERMILLION), ("Y", OI_GREEN), ("Z", OI_BLUE)]
            .into_iter()
            .enumerate()
        {
            chart
                .draw_series(LineSeries::new(
                    self.t_c.iter().copied().zip(self.b[axis].iter().copied()),
                    color.stroke_width(2),
                ))
                .map_err(e2s)?
                .label(name)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color));
            chart
                .draw_series(
                    self.marks
                        .iter()
                        .map(|(t, b)| Circle::new((*t, b[axis]), 4, color.filled())),
                )
                .map_err(e2s)?;
        }
        legend(&mut chart)?;
        Ok(())
    }
}
