//! A session timeline: gimbal angles, inclinometer angles, accelerometer norm (g) and gyroscope
//! norm (deg/s) of every IMU against time, with static windows shaded sky blue and spins
//! orange (Okabe-Ito).

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{
    Draw, DrawResult, OI_ORANGE, OI_SKY, PALETTE, e2s, finite_runs, padded_range, tick_budget,
};
use crate::input::{NamedSeries, TimelineSeries};
use imurig_core::segment::WindowKind;

/// The timeline figure of one [`TimelineSeries`].
#[derive(Debug, Clone, PartialEq)]
pub struct TimelinePlot<'a> {
    /// Figure title.
    pub title: String,
    /// The data.
    pub series: &'a TimelineSeries,
}

impl TimelinePlot<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        y_desc: &str,
        named: &[NamedSeries],
        last: bool,
    ) -> DrawResult {
        let t = &self.series.t_s;
        let (t0, t1) = padded_range(t.iter().copied());
        let (lo, hi) = padded_range(named.iter().flat_map(|s| s.values.iter().copied()));
        let mut chart = ChartBuilder::on(area)
            .margin(6)
            .x_label_area_size(if last { 35 } else { 10 })
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(e2s)?;
        let (w, h) = self.size();
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(y_desc)
            .label_style(("sans-serif", 12))
            // Four panels: a quarter of the height each; time labels up to 6 characters.
            .y_labels(tick_budget(h / 4 - 20, 1, 12) / 2)
            .max_light_lines(0)
            .x_labels(tick_budget(w - 80, 6, 12));
        if last {
            mesh.x_desc("time [s]");
        } else {
            mesh.x_label_formatter(&|_| String::new());
        }
        mesh.draw().map_err(e2s)?;
        chart
            .draw_series(self.series.windows.iter().map(|w| {
                let color = match w.kind {
                    WindowKind::Static => OI_SKY.mix(0.2),
                    WindowKind::Spin => OI_ORANGE.mix(0.25),
                };
                Rectangle::new([(w.start_s, lo), (w.end_s, hi)], color.filled())
            }))
            .map_err(e2s)?;
        for (k, s) in named.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let mut first = true;
            for run in finite_runs(t, &s.values) {
                let drawn = chart
                    .draw_series(LineSeries::new(run, color.stroke_width(2)))
                    .map_err(e2s)?;
                if first {
                    drawn.label(s.name.clone()).legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                    });
                    first = false;
                }
            }
        }
        if !named.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 11))
                .draw()
                .map_err(e2s)?;
        }
        Ok(())
    }
}

impl Draw for TimelinePlot<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let titled = root.titled(&self.title, ("sans-serif", 20)).map_err(e2s)?;
        let panels = titled.split_evenly((4, 1));
        let s = self.series;
        // Every IMU's norms when collected, else the main sensor's.
        let one = |name: &str, values: &[f64]| {
            vec![NamedSeries {
                name: name.to_owned(),
                values: values.to_vec(),
            }]
        };
        let norms_a = if s.accel_norms_g.is_empty() {
            one(&s.sensor_id, &s.accel_norm_g)
        } else {
            s.accel_norms_g.clone()
        };
        let norms_w = if s.gyro_norms_dps.is_empty() {
            one(&s.sensor_id, &s.gyro_norm_dps)
        } else {
            s.gyro_norms_dps.clone()
        };
        self.panel(&panels[0], "gimbal angle [deg]", &s.joints_deg, false)?;
        self.panel(
            &panels[1],
            "inclinometer angle [deg]",
            &s.inclinometer_deg,
            false,
        )?;
        self.panel(&panels[2], "|accel| [g]", &norms_a, false)?;
        self.panel(&panels[3], "|gyro| [deg/s]", &norms_w, true)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::TimelineWindow;
    use crate::plot::render;
    use crate::plot::test_util::png_size;

    #[test]
    fn synthetic_timeline_renders_valid_svg_and_png() {
        let t: Vec<f64> = (0..600).map(|k| f64::from(k) * 0.1).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|&t| if t < 20.0 { 0.0 } else { 90.0 })
            .collect();
        let z: Vec<f64> = t.iter().map(|&t| (t * 25.0) % 360.0).collect();
        // The inclinometer cannot read near 90 deg: NaN there.
        let incl: Vec<f64> = x
            .iter()
            .map(|&a| if a > 80.0 { f64::NAN } else { a })
            .collect();
        let series = TimelineSeries {
            session: "s1".into(),
            sensor_id: "imu0".into(),
            t_s: t.clone(),
            joints_deg: vec![
                NamedSeries {
                    name: "x".into(),
                    values: x,
                },
                NamedSeries {
                    name: "z".into(),
                    values: z,
                },
            ],
            inclinometer_deg: vec![NamedSeries {
                name: "fork x".into(),
                values: incl,
            }],
            accel_norm_g: t.iter().map(|_| 1.0).collect(),
            gyro_norm_dps: t
                .iter()
                .map(|&t| if t > 40.0 { 250.0 } else { 0.1 })
                .collect(),
            accel_norms_g: Vec::new(),
            gyro_norms_dps: Vec::new(),
            windows: vec![
                TimelineWindow {
                    start_s: 5.0,
                    end_s: 15.0,
                    kind: WindowKind::Static,
                    label: "z_p".into(),
                },
                TimelineWindow {
                    start_s: 42.0,
                    end_s: 58.0,
                    kind: WindowKind::Spin,
                    label: "spin".into(),
                },
            ],
        };
        let dir = tempfile::tempdir().unwrap();
        let fig = TimelinePlot {
            title: "timeline".into(),
            series: &series,
        };
        let r = render(&fig, dir.path(), "timeline").unwrap();
        let png = std::fs::read(&r.png_path).unwrap();
        assert_eq!(png_size(&png), Some((1100, 900)));
        let svg = std::fs::read_to_string(&r.svg_path).unwrap();
        assert!(
            svg.trim_start().starts_with("<svg"),
            "{}",
            &svg[..40.min(svg.len())]
        );
        assert!(svg.trim_end().ends_with("</svg>"));
        // Two shaded windows in each of four panels, and the legend text.
        assert!(svg.contains("fork x"));
        assert!(svg.matches("<rect").count() >= 8);
    }
}
