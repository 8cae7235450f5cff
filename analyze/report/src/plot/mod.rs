//! Report figures drawn with plotters, each written as SVG and PNG.
//!
//! - [`allan`]: Allan deviation (log-log) with intervals, the fitted model and term slopes;
//! - [`errorbars`]: percent errors per window, raw (vermillion) versus calibrated (blue), one
//!   panel per axis on a log scale (raw and calibrated errors are decades apart), as in the
//!   thesis's error-bar plots;
//! - [`repeat`]: repeatability error bars per matrix entry (`S - I` in ppm) and offset;
//! - [`residuals`]: pooled-fit residuals per window and axis;
//! - [`thermal`]: a temperature model's bias `b(T)` over its calibrated range;
//! - [`timeline`]: a session's gimbal angles, inclinometer, IMU norms, windows shaded.
//!
//! Text uses the bundled `DejaVu Sans` (registered once as `sans-serif` through plotters'
//! `ab_glyph` feature), so figures look the same on every machine and need no system fonts.
//! Colours are the Okabe-Ito palette ([`PALETTE`]), which stays distinct for colour-blind
//! readers; the number of tick labels on an axis is bounded by its length in pixels
//! ([`tick_budget`]) so labels never overlap. Every plot type implements [`Draw`] once, generic over the backend; [`render`] draws it to
//! an SVG string and a PNG file.

pub mod allan;
pub mod errorbars;
pub mod repeat;
pub mod residuals;
pub mod thermal;
pub mod timeline;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{DrawError, Error, Result, SourceError};

/// Okabe-Ito blue.
pub const OI_BLUE: RGBColor = RGBColor(0, 114, 178);
/// Okabe-Ito vermillion.
pub const OI_VERMILLION: RGBColor = RGBColor(213, 94, 0);
/// Okabe-Ito bluish green.
pub const OI_GREEN: RGBColor = RGBColor(0, 158, 115);
/// Okabe-Ito orange.
pub const OI_ORANGE: RGBColor = RGBColor(230, 159, 0);
/// Okabe-Ito sky blue.
pub const OI_SKY: RGBColor = RGBColor(86, 180, 233);
/// Okabe-Ito reddish purple.
pub const OI_PURPLE: RGBColor = RGBColor(204, 121, 167);
/// The Okabe-Ito palette in the order series use it (black last).
pub const PALETTE: [RGBColor; 7] = [
    OI_BLUE,
    OI_VERMILLION,
    OI_GREEN,
    OI_ORANGE,
    OI_SKY,
    OI_PURPLE,
    BLACK,
];

/// How many tick labels of up to `label_chars` characters in a `font_px` font fit side by
/// side on an axis `axis_px` long, with a gap between them (at least 2). For a vertical axis
/// pass 1 character: the label's height is about one font size.
pub fn tick_budget(axis_px: u32, label_chars: usize, font_px: u32) -> usize {
    // DejaVu Sans averages about 0.62 em per character; 12 px keeps labels apart.
    let width = label_chars.max(1) as f64 * f64::from(font_px) * 0.62 + 12.0;
    ((f64::from(axis_px) / width).floor() as usize).max(2)
}

/// The longest label, in characters.
pub(crate) fn longest(labels: &[String]) -> usize {
    labels.iter().map(|l| l.chars().count()).max().unwrap_or(1)
}

/// The bundled font (`DejaVu Sans`, license next to it in `assets/fonts/`).
pub const FONT_TTF: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled font as `sans-serif` (once per process).
pub fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<std::result::Result<(), DrawError>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_TTF)
                .map_err(|_| DrawError("the bundled DejaVu Sans is not a valid font".to_owned()))
        })
        .clone()
        .map_err(|e| Error::Output {
            path: "font".to_owned(),
            source: SourceError::new(e),
        })
}

/// Result of a drawing step; plotters' errors are kept as [`DrawError`] text.
pub type DrawResult = std::result::Result<(), DrawError>;

/// A figure that can draw itself on any plotters backend.
pub trait Draw {
    /// Pixel size (width, height).
    fn size(&self) -> (u32, u32);
    /// Draws on `root` (already cleared to white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

/// The files of one rendered figure (the HTML report embeds the SVG file as it writes
/// itself, so the text is not kept).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderedPlot {
    /// SVG file.
    pub svg_path: PathBuf,
    /// PNG file.
    pub png_path: PathBuf,
}

impl RenderedPlot {
    /// The SVG file, for a figure of the HTML report.
    pub fn svg(&self) -> crate::html::Svg {
        crate::html::Svg::File(self.svg_path.clone())
    }
}

fn out_err(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::output(path, e)
}

/// Draws `fig` to `dir/stem.svg` and `dir/stem.png`.
pub fn render<D: Draw>(fig: &D, dir: &Path, stem: &str) -> Result<RenderedPlot> {
    ensure_font()?;
    std::fs::create_dir_all(dir).map_err(|e| out_err(dir, e))?;
    let svg_path = dir.join(format!("{stem}.svg"));
    let png_path = dir.join(format!("{stem}.png"));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| out_err(&svg_path, e))?;
        fig.draw(&root).map_err(|e| out_err(&svg_path, e))?;
        root.present().map_err(|e| out_err(&svg_path, e))?;
    }
    std::fs::write(&svg_path, &svg).map_err(|e| out_err(&svg_path, e))?;
    {
        let root = BitMapBackend::new(&png_path, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(|e| out_err(&png_path, e))?;
        fig.draw(&root).map_err(|e| out_err(&png_path, e))?;
        root.present().map_err(|e| out_err(&png_path, e))?;
    }
    Ok(RenderedPlot { svg_path, png_path })
}

/// The legend box of the figures: upper right, on a translucent white background, framed.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(e2s)
}

/// Maps a plotters error to a [`DrawError`] (for `?` inside [`Draw::draw`]).
pub(crate) fn e2s<E: std::fmt::Display>(e: E) -> DrawError {
    DrawError(e.to_string())
}

/// `[lo, hi]` covering the finite values with 8 % padding (a unit range when there are none
/// or all are equal).
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        return (lo - d, hi + d);
    }
    let pad = (hi - lo) * 0.08;
    (lo - pad, hi + pad)
}

/// Label of integer tick `x` from `labels`, empty between integers.
pub(crate) fn index_label(labels: &[String], x: f64) -> String {
    let i = x.round();
    if (x - i).abs() > 1e-6 || i < 0.0 {
        return String::new();
    }
    labels.get(i as usize).cloned().unwrap_or_default()
}

/// Like [`index_label`], but with more than `max` labels only every k-th is shown (k chosen so
/// that at most `max` remain), so long window lists stay readable.
pub(crate) fn thinned_label(labels: &[String], x: f64, max: usize) -> String {
    let step = labels.len().div_ceil(max.max(1)).max(1);
    let i = x.round();
    if i < 0.0 || !(i as usize).is_multiple_of(step) {
        return String::new();
    }
    index_label(labels, x)
}

/// Mean, and mean -/+ sample standard deviation (equal to the mean for one value).
pub(crate) fn mean_band(values: &[f64]) -> Option<(f64, f64, f64)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let s = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Some((m - s, m, m + s))
}

/// Splits a series at non-finite values into drawable runs.
pub(crate) fn finite_runs(t: &[f64], v: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur = Vec::new();
    for (&x, &y) in t.iter().zip(v) {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Crude image checks shared by the plot tests.

    /// Width and height from a PNG's IHDR chunk, after checking the signature.
    pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
        let sig = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
        if bytes.len() < 24 || bytes[..8] != sig || &bytes[12..16] != b"IHDR" {
            return None;
        }
        let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        Some((w, h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers() {
        assert_eq!(padded_range([f64::NAN]), (0.0, 1.0));
        let (lo, hi) = padded_range([1.0, 2.0]);
        assert!(lo < 1.0 && hi > 2.0);
        let labels = vec!["a".to_owned(), "b".to_owned()];
        assert_eq!(index_label(&labels, 1.0), "b");
        assert_eq!(index_label(&labels, 0.5), "");
        assert!((mean_band(&[1.0, 3.0]).unwrap().1 - 2.0).abs() < 1e-15);
        // 10-character labels at 12 px: about 86 px each, so 10 fit on 900 px, never 1.
        assert_eq!(tick_budget(900, 10, 12), 10);
        assert_eq!(tick_budget(50, 30, 12), 2);
        let runs = finite_runs(&[0.0, 1.0, 2.0, 3.0], &[1.0, f64::NAN, 2.0, 3.0]);
        assert_eq!(runs.len(), 2);
        assert_eq!(runs[1].len(), 2);
    }
}
