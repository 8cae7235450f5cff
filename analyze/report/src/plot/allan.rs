//! Allan deviation on log-log axes: the measured points with their confidence intervals per
//! axis, the fitted model, and the fitted terms as straight lines of their slopes (`Q` -1,
//! `N` -1/2, `B` 0, `K` +1/2, `R` +1). Axes in the colour-blind-safe palette; tick labels
//! bounded by the axis length ([`tick_budget`]) and written with two significant digits where
//! one would print two ticks alike (a short window spans less than a decade).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, DrawResult, PALETTE, e2s, legend, tick_budget};

/// A log-axis tick in scientific notation: `1e-2`, `1.5e-2`.
fn sci(v: f64) -> String {
    let s = format!("{v:.1e}");
    s.replacen(".0e", "e", 1)
}

/// One axis of an Allan figure.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanAxis {
    /// `x`, `y` or `z`.
    pub name: String,
    /// `(tau s, adev, ci lo, ci hi)` per point.
    pub points: Vec<(f64, f64, f64, f64)>,
    /// Fitted model deviation at each point's tau.
    pub model: Vec<(f64, f64)>,
    /// Fitted terms `(name, value)` among `Q, N, B, K, R` (SI); `B` of a Gauss-Markov bump
    /// is drawn as its flicker floor.
    pub terms: Vec<(String, f64)>,
}

/// An Allan deviation figure of one sensor, instrument and range.
#[derive(Debug, Clone, PartialEq)]
pub struct AllanPlot {
    /// Title.
    pub title: String,
    /// Unit of the deviation (`m/s^2`, `rad/s`).
    pub unit: String,
    /// Axes x, y, z.
    pub axes: Vec<AllanAxis>,
}

/// The straight line of a term's slope at `tau`.
fn term_line(name: &str, v: f64, tau: f64) -> Option<f64> {
    Some(match name {
        "Q" => 3f64.sqrt() * v / tau,
        "N" => v / tau.sqrt(),
        "B" => v * (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt(),
        "K" => v * (tau / 3.0).sqrt(),
        "R" => v * tau / 2f64.sqrt(),
        _ => return None,
    })
}

impl Draw for AllanPlot {
    fn size(&self) -> (u32, u32) {
        (900, 640)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let all = || self.axes.iter().flat_map(|a| a.points.iter());
        let t0 = all().map(|p| p.0).fold(f64::INFINITY, f64::min);
        let t1 = all().map(|p| p.0).fold(0.0, f64::max);
        let y0 = all()
            .map(|p| p.2)
            .filter(|v| *v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let y1 = all().map(|p| p.3).fold(0.0, f64::max);
        if !(t0.is_finite() && t1 > t0 && y0.is_finite() && y1 > y0) {
            return Err(super::DrawError("no Allan points to draw".to_owned()));
        }
        let (t0, t1, y0, y1) = (t0 / 1.5, t1 * 1.5, y0 / 2.0, y1 * 2.0);
        let mut chart = ChartBuilder::on(root)
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .caption(&self.title, ("sans-serif", 20))
            .build_cartesian_2d((t0..t1).log_scale(), (y0..y1).log_scale())
            .map_err(e2s)?;
        chart
            .configure_mesh()
            .x_desc("tau [s]")
            .y_desc(format!("Allan deviation [{}]", self.unit))
            .x_labels(tick_budget(900 - 100, 6, 12))
            .y_labels(tick_budget(640 - 110, 1, 12) / 2)
            .x_label_formatter(&|x| sci(*x))
            .y_label_formatter(&|y| sci(*y))
            .draw()
            .map_err(e2s)?;
        let colors = [PALETTE[0], PALETTE[1], PALETTE[2]];
        for (axis, color) in self.axes.iter().zip(colors) {
            chart
                .draw_series(axis.points.iter().map(|&(t, _, lo, hi)| {
                    PathElement::new(vec![(t, lo.max(y0)), (t, hi)], color.mix(0.6))
                }))
                .map_err(e2s)?;
            chart
                .draw_series(
                    axis.points
                        .iter()
                        .map(|&(t, v, _, _)| Circle::new((t, v), 3, color.filled())),
                )
                .map_err(e2s)?
                .label(format!("{} (68 % interval)", axis.name))
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, color.filled()));
            chart
                .draw_series(LineSeries::new(
                    axis.model.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(e2s)?;
            for (name, v) in &axis.terms {
                let line: Vec<(f64, f64)> = (0..=40)
                    .map(|i| t0 * (t1 / t0).powf(f64::from(i) / 40.0))
                    .filter_map(|t| term_line(name, *v, t).map(|y| (t, y)))
                    .filter(|&(_, y)| y > y0 && y < y1)
                    .collect();
                chart
                    .draw_series(DashedLineSeries::new(
                        line,
                        6,
                        4,
                        color.mix(0.5).stroke_width(1),
                    ))
                    .map_err(e2s)?;
            }
        }
        legend(&mut chart)?;
        Ok(())
    }
}

/// The figure of one noise result (`imurig_pipeline::noise`).
pub fn from_result(r: &imurig_pipeline::noise::NoiseResult) -> AllanPlot {
    use imurig_core::noise::fit::TERMS;
    let axes = ["x", "y", "z"]
        .iter()
        .zip(&r.axes)
        .map(|(name, f)| AllanAxis {
            name: (*name).to_owned(),
            points: f
                .points
                .iter()
                .map(|p| (p.point.tau_s, p.point.adev, p.lo, p.hi))
                .collect(),
            model: f.points.iter().map(|p| (p.point.tau_s, p.model)).collect(),
            terms: TERMS
                .iter()
                .zip(f.params())
                .filter_map(|(t, p)| p.map(|p| ((*t).to_owned(), p.value)))
                .collect(),
        })
        .collect();
    AllanPlot {
        title: format!(
            "{} {} {} ({}, {:.0} s at {:.1} Hz)",
            r.sensor,
            r.instrument.name(),
            r.range,
            r.window,
            r.duration_s,
            r.sample_rate_hz
        ),
        unit: r.instrument.unit().to_owned(),
        axes,
    }
}

/// File stem of a noise result's figure: `allan_<sensor>_<instrument>_<range>`.
pub fn stem(r: &imurig_pipeline::noise::NoiseResult) -> String {
    format!("allan_{}_{}_{}", r.sensor, r.instrument.name(), r.range)
}
