//! The report's magnetometer and temperature section: magnetometer calibrations
//! (`imurig-analyze mag`'s `<sensor>_magnetometer.json`) and temperature models
//! (`imurig-analyze thermal`'s `*_thermal.json`) given to `report` as inputs, as tables:
//! hard and soft iron with their standard errors and the field found; per temperature model
//! the polynomial orders, the linear coefficients with their standard errors and `b(T)` at
//! the coldest, middle and warmest calibrated temperature. (No plot yet.)

use imurig_core::mag::MagCalibration;
use imurig_core::thermal::ThermalModel;

use std::path::Path;

use imurig_schemas::units::STANDARD_GRAVITY_MPS2;

use crate::error::Result;
use crate::html::{Part, Section};
use crate::plot::thermal::ThermalBiasPlot;
use crate::plot::{RenderedPlot, render};
use crate::table::Table;

fn mag_table(cals: &[MagCalibration]) -> Table {
    let mut t = Table::new(
        "magnetometer",
        "Magnetometer: hard iron b and soft iron S (raw = S h + b, tesla)",
        &[
            "sensor",
            "method",
            "b x / y / z [uT]",
            "b std [uT]",
            "S diagonal",
            "S diagonal std",
            "max |S off-diagonal|",
            "inclination / azimuth [deg]",
            "chi2 / dof",
        ],
    )
    .with_note(
        "Rig method: field direction estimated, S includes the misalignment to the nominal \
         mounting; ellipsoid method: symmetric S. Standard errors from the fit's covariance.",
    );
    let three = |v: [f64; 3], f: &dyn Fn(f64) -> String| {
        v.iter().map(|x| f(*x)).collect::<Vec<_>>().join(" / ")
    };
    for c in cals {
        let diag = [c.s[0][0], c.s[1][1], c.s[2][2]];
        let diag_std = [c.s_std[0][0], c.s_std[1][1], c.s_std[2][2]];
        let off = [
            c.s[0][1], c.s[0][2], c.s[1][0], c.s[1][2], c.s[2][0], c.s[2][1],
        ]
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max);
        let field = match (c.field.inclination_deg, c.field.azimuth_deg) {
            (Some(i), Some(a)) => format!("{i:.2} / {a:.2}"),
            _ => "-".to_owned(),
        };
        t.push(vec![
            c.sensor_id.clone(),
            format!("{:?}", c.method).to_lowercase(),
            three(c.b.map(|v| v * 1e6), &|x| format!("{x:+.3}")),
            three(c.b_std.map(|v| v * 1e6), &|x| format!("{x:.3}")),
            three(diag, &|x| format!("{x:.5}")),
            three(diag_std, &|x| format!("{x:.1e}")),
            format!("{off:.5}"),
            field,
            c.chi2
                .map_or("-".to_owned(), |x| format!("{:.2}", x.reduced)),
        ]);
    }
    t
}

fn thermal_table(models: &[ThermalModel]) -> Table {
    let mut t = Table::new(
        "temperature",
        "Temperature models: b(T) and scale(T) (calibrated = C(T) (raw - b(T)))",
        &[
            "sensor",
            "instrument",
            "range",
            "T range [deg C]",
            "bias orders x / y / z",
            "db/dT x / y / z [SI per deg C]",
            "db/dT std",
            "dS_ii/dT / S_ii x / y / z [ppm per deg C]",
            "b at T min / mid / max, x [SI]",
        ],
    )
    .with_note("Polynomials in T - reference, order chosen by the data (chi-square drop > 9).");
    for m in models {
        let c1 = |p: &imurig_core::thermal::Poly| p.coeffs.get(1).copied().unwrap_or(0.0);
        let s1 = |p: &imurig_core::thermal::Poly| c1(p) / p.coeffs[0] * 1e6;
        let join = |v: Vec<String>| v.join(" / ");
        let mid = 0.5 * (m.t_min_c + m.t_max_c);
        t.push(vec![
            m.sensor_id.clone(),
            m.instrument.clone(),
            m.range.clone(),
            format!("{:.1}..{:.1}", m.t_min_c, m.t_max_c),
            join(m.bias.iter().map(|p| p.order.to_string()).collect()),
            join(m.bias.iter().map(|p| format!("{:+.3e}", c1(p))).collect()),
            join(
                m.bias
                    .iter()
                    .map(|p| format!("{:.1e}", p.coeffs_std.get(1).copied().unwrap_or(0.0)))
                    .collect(),
            ),
            join(m.scale.iter().map(|p| format!("{:+.1}", s1(p))).collect()),
            join(
                [m.t_min_c, mid, m.t_max_c]
                    .iter()
                    .map(|&x| format!("{:+.5}", m.b_at(x).x))
                    .collect(),
            ),
        ]);
    }
    t
}

/// The section, or `None` when neither kind of input was given.
pub fn section(mags: &[MagCalibration], thermals: &[ThermalModel]) -> Option<Section> {
    let mut parts = Vec::new();
    if !mags.is_empty() {
        parts.push(Part {
            id: "magnetometer-table".into(),
            title: "Magnetometers".into(),
            tables: vec![mag_table(mags)],
            ..Part::default()
        });
    }
    if !thermals.is_empty() {
        parts.push(Part {
            id: "temperature-table".into(),
            title: "Temperature models".into(),
            tables: vec![thermal_table(thermals)],
            ..Part::default()
        });
    }
    (!parts.is_empty()).then(|| Section {
        id: "magnetometer-temperature".into(),
        title: "Magnetometer and temperature".into(),
        intro: "See docs/MAGNETOMETER_TEMPERATURE.md for the models and conventions.".into(),
        parts,
    })
}

/// `b(T)` of `m` over its calibrated range in mg (accelerometer) or deg/s (gyroscope), with
/// the calibration temperatures marked.
fn bias_plot(m: &ThermalModel) -> ThermalBiasPlot {
    let (scale, unit) = if m.instrument == "accelerometer" {
        (1e3 / STANDARD_GRAVITY_MPS2, "mg")
    } else {
        (1.0f64.to_degrees(), "deg/s")
    };
    let at = |t: f64| -> [f64; 3] {
        let b = m.b_at(t);
        [b.x * scale, b.y * scale, b.z * scale]
    };
    let n = 60;
    let t_c: Vec<f64> = (0..=n)
        .map(|i| m.t_min_c + (m.t_max_c - m.t_min_c) * f64::from(i) / f64::from(n))
        .collect();
    let curve: Vec<[f64; 3]> = t_c.iter().map(|&t| at(t)).collect();
    ThermalBiasPlot {
        title: format!("{} {} {}: bias b(T)", m.sensor_id, m.instrument, m.range),
        b: std::array::from_fn(|a| curve.iter().map(|v| v[a]).collect()),
        t_c,
        marks: m.temperatures_c.iter().map(|&t| (t, at(t))).collect(),
        unit: unit.to_owned(),
    }
}

/// Inserts the section (when there is one) before the notes and the data sections, with one
/// `b(T)` figure per temperature model drawn into `plots_dir`; returns those plots.
pub(crate) fn insert(
    sections: &mut Vec<Section>,
    input: &crate::input::ReportInput,
    plots_dir: &Path,
) -> Result<Vec<RenderedPlot>> {
    let mut section = section(&input.magnetometers, &input.thermal_models);
    let mut plots = Vec::new();
    if let Some(part) = section
        .as_mut()
        .and_then(|s| s.parts.iter_mut().find(|p| p.id == "temperature-table"))
    {
        for m in &input.thermal_models {
            let fig = bias_plot(m);
            let stem: String = format!("thermal_{}_{}_{}", m.sensor_id, m.instrument, m.range)
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            let rp = render(&fig, plots_dir, &stem)?;
            part.figures.push((fig.title.clone(), rp.svg()));
            plots.push(rp);
        }
    }
    let at = sections.len().saturating_sub(2);
    sections.splice(at..at, section);
    Ok(plots)
}
