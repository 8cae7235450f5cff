//! `<sensor>_windows.csv`: one row per window and instrument of a sensor, over all sessions:
//! session, label, kind, instrument, range, n, mean xyz, std xyz, reference xyz, used, flag
//! reason. Raw values in SI (m/s^2, rad/s); an empty reference means the window has none.

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use crate::pipeline::{FitReport, pooled_label};
use crate::replay::ReplayedWindow;
use crate::replay::sensors::{accel_range_label, gyro_range_label};
use imurig_core::segment::WindowKind;
use imurig_core::stats::Welford3;

const HEADER: [&str; 20] = [
    "session",
    "step",
    "window",
    "kind",
    "instrument",
    "range",
    "start_s",
    "end_s",
    "n",
    "mean_x",
    "mean_y",
    "mean_z",
    "std_x",
    "std_y",
    "std_z",
    "ref_x",
    "ref_y",
    "ref_z",
    "used",
    "reason",
];

fn num(v: f64) -> String {
    format!("{v:e}")
}

fn row(
    w: &ReplayedWindow,
    instrument: &str,
    range: String,
    acc: &Welford3,
    reference: Option<[f64; 3]>,
    skipped: Option<&[String]>,
) -> Vec<String> {
    let mean = acc.mean();
    let std = acc.variance().map(f64::sqrt);
    let mut r = vec![
        w.session.clone(),
        w.step_index.map(|s| s.to_string()).unwrap_or_default(),
        w.mean.label.clone(),
        match w.kind() {
            WindowKind::Static => "static".to_owned(),
            WindowKind::Spin => "spin".to_owned(),
        },
        instrument.to_owned(),
        range,
        format!("{:.6}", w.mean.span_ns.0 as f64 * 1e-9),
        format!("{:.6}", w.mean.span_ns.1 as f64 * 1e-9),
        acc.count().to_string(),
    ];
    r.extend((0..3).map(|i| num(mean[i])));
    r.extend((0..3).map(|i| num(std[i])));
    match reference {
        Some(v) => r.extend(v.iter().map(|&x| num(x))),
        None => r.extend(std::iter::repeat_n(String::new(), 3)),
    }
    let mut reasons: Vec<String> = w.mean.flags.reasons();
    if reference.is_none() {
        reasons.push(format!(
            "no reference: {}",
            w.reference_note.as_deref().unwrap_or("unknown")
        ));
    }
    if let Some(s) = skipped {
        for x in s {
            if !reasons.contains(x) {
                reasons.push(x.clone());
            }
        }
    }
    let used = reasons.is_empty() && acc.count() > 0;
    r.push(if used { "yes" } else { "no" }.to_owned());
    r.push(reasons.join("; "));
    r
}

/// The CSV bytes per sensor id.
pub fn windows_csv(report: &FitReport) -> Result<BTreeMap<String, Vec<u8>>> {
    let mut by_sensor: BTreeMap<&str, Vec<&ReplayedWindow>> = BTreeMap::new();
    for s in &report.sessions {
        for w in &s.windows {
            by_sensor.entry(&w.sensor_id).or_default().push(w);
        }
    }
    // Reasons a fit left a window out, by (sensor, instrument, pooled label).
    let mut skipped: BTreeMap<(String, &str, String), Vec<String>> = BTreeMap::new();
    for f in &report.fits {
        for s in &f.skipped_windows {
            skipped
                .entry((
                    f.key.sensor_id.clone(),
                    f.key.instrument.as_str(),
                    s.label.clone(),
                ))
                .or_default()
                .extend(s.reasons.iter().cloned());
        }
    }
    let mut out = BTreeMap::new();
    for (sensor, ws) in by_sensor {
        let mut wr = csv::Writer::from_writer(Vec::new());
        let err = |e: csv::Error| Error::Output {
            path: format!("{sensor}_windows.csv"),
            source: crate::error::SourceError::new(e),
        };
        wr.write_record(HEADER).map_err(err)?;
        for w in ws {
            let label = pooled_label(w);
            let sk = |inst: &'static str| {
                skipped
                    .get(&(w.sensor_id.clone(), inst, label.clone()))
                    .map(Vec::as_slice)
            };
            if w.kind() == WindowKind::Static {
                wr.write_record(row(
                    w,
                    "accelerometer",
                    accel_range_label(w.accel_range_g),
                    &w.mean.accel,
                    w.accel_reference,
                    sk("accelerometer"),
                ))
                .map_err(err)?;
            }
            wr.write_record(row(
                w,
                "gyroscope",
                gyro_range_label(w.gyro_range_dps),
                &w.mean.gyro,
                w.gyro_reference,
                sk("gyroscope"),
            ))
            .map_err(err)?;
        }
        let bytes = wr.into_inner().map_err(|e| Error::Output {
            path: format!("{sensor}_windows.csv"),
            source: crate::error::SourceError::new(e),
        })?;
        out.insert(sensor.to_owned(), bytes);
    }
    Ok(out)
}
