//! Repeatability error bars per matrix entry: `S - I` in ppm (diagonal: scale error,
//! off-diagonal: misalignment in micro-radians) and the offset `b` in mg or deg/s; marker = mean
//! over sessions, bar = +/- one sample standard deviation.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Draw, DrawResult, e2s, index_label, padded_range};

/// One entry: name, mean, standard deviation (0 when unknown).
pub type Entry = (String, f64, f64);

/// Data of one repeatability figure.
#[derive(Debug, Clone, PartialEq)]
pub struct RepeatabilityPlot {
    /// Figure title.
    pub title: String,
    /// The nine entries of `S - I`, ppm.
    pub s_minus_i_ppm: Vec<Entry>,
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
    let labels: Vec<String> = entries.iter().map(|e| e.0.clone()).collect();
    let (lo, hi) = padded_range(
        entries
            .iter()
            .flat_map(|e| [e.1 - e.2, e.1 + e.2])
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
            ErrorBar::new_vertical(i as f64, e.1 - e.2, e.1, e.1 + e.2, BLUE.filled(), 10)
        }))
        .map_err(e2s)?;
    chart
        .draw_series(
            entries
                .iter()
                .enumerate()
                .map(|(i, e)| Circle::new((i as f64, e.1), 4, BLUE.filled())),
        )
        .map_err(e2s)?;
    Ok(())
}

impl Draw for RepeatabilityPlot {
    fn size(&self) -> (u32, u32) {
        (1100, 450)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root
            .titled(&self.title, ("sans-serif", 20))
            .map_err(e2s)?;
        let (left, right) = titled.split_horizontally(760);
        panel(&left, "S - I", "ppm", &self.s_minus_i_ppm)?;
        panel(&right, "offset b", &self.b_unit, &self.b)?;
        Ok(())
    }
}
