//! The report's files: every plot is a valid PNG and SVG, the HTML is one self-contained file
//! with a table of contents linking every section, and every table has CSV and Markdown copies.
// Tests read long: each builds a report and checks many of its numbers in one place.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

mod report_common;

use std::path::Path;

use imurig_core::segment::WindowKind;
use imurig_report::input::{NamedSeries, ReportInput, TimelineSeries, TimelineWindow};
use imurig_report::{ReportArgs, ReportSummary, SessionWindows, run_report};
use nalgebra::Vector3;
use report_common::*;

fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let sig = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if bytes.len() < 24 || bytes[..8] != sig || &bytes[12..16] != b"IHDR" {
        return None;
    }
    Some((
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    ))
}

/// A crude XML check: an `<svg` root, balanced start/end tags of the root, and every `<` of a
/// tag closed by a `>`.
fn check_svg(text: &str) {
    let body = text.trim_start();
    let body = if body.starts_with("<?xml") {
        &body[body.find("?>").unwrap() + 2..]
    } else {
        body
    }
    .trim_start();
    assert!(body.starts_with("<svg"), "{}", &body[..body.len().min(60)]);
    assert!(body.trim_end().ends_with("</svg>"));
    assert_eq!(body.matches("<svg").count(), body.matches("</svg>").count());
    assert_eq!(body.matches('<').count(), body.matches('>').count());
    let w = body
        .split("width=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert!(w.parse::<u32>().unwrap() > 100);
}

fn timeline() -> TimelineSeries {
    let t: Vec<f64> = (0..300).map(|k| f64::from(k) * 0.2).collect();
    TimelineSeries {
        session: "s1".into(),
        sensor_id: "imu0".into(),
        joints_deg: vec![NamedSeries {
            name: "y".into(),
            values: t.iter().map(|t| (t / 10.0).floor() * 30.0).collect(),
        }],
        inclinometer_deg: vec![NamedSeries {
            name: "fork y".into(),
            values: t.iter().map(|t| (t / 10.0).floor() * 30.0 + 0.05).collect(),
        }],
        accel_norm_g: t.iter().map(|_| 1.0).collect(),
        gyro_norm_dps: t
            .iter()
            .map(|t| if *t > 45.0 { 250.0 } else { 0.0 })
            .collect(),
        // Issue 14 added every IMU's norms; this input, as older ones, has none.
        accel_norms_g: Vec::new(),
        gyro_norms_dps: Vec::new(),
        windows: vec![TimelineWindow {
            start_s: 2.0,
            end_s: 8.0,
            kind: WindowKind::Static,
            label: "z_p".into(),
        }],
        t_s: t,
    }
}

// Long on purpose: one report is built once and every file it wrote is checked in turn;
// splitting the checks would build it again for each.
#[test]
fn every_file_is_valid_and_the_html_links_every_section() {
    let dir = tempfile::tempdir().unwrap();
    let mut input = ReportInput::default();
    for (k, id) in ["r1", "r2", "r3"].iter().enumerate() {
        let drift = Vector3::repeat(k as f64 * 1e-3);
        input.sessions.push(accel_session(
            id,
            "imu0",
            &s_accel(),
            &(b_accel() + drift),
            2e-3,
            k as u64,
        ));
        input.sessions.push(gyro_session(
            id,
            "imu0",
            &s_gyro(),
            &b_gyro(),
            2e-4,
            50 + k as u64,
        ));
        input.sessions.push(accel_session(
            id,
            "imu1",
            &s_accel(),
            &b_accel(),
            3e-3,
            90 + k as u64,
        ));
    }
    input.timelines.push(timeline());
    let in_path = dir.path().join("input.json");
    std::fs::write(&in_path, serde_json::to_string(&input).unwrap()).unwrap();
    let out = dir.path().join("out");
    let summary = run_report(&ReportArgs {
        inputs: vec![in_path.clone()],
        out: out.clone(),
        spec: None,
        quiet: true,
    })
    .unwrap();
    if let Ok(keep) = std::env::var("IMURIG_KEEP_REPORT") {
        let _ = std::fs::create_dir_all(&keep);
        let _ = std::fs::copy(&in_path, std::path::Path::new(&keep).join("input.json"));
    }
    assert_eq!(summary.groups, 3);
    assert_eq!(summary.passed + summary.failed, 3);
    // 3 groups x (repeatability, percent, residuals) + 1 timeline, each SVG and PNG.
    assert_eq!(summary.plots.len(), 2 * (3 * 3 + 1));
    for p in &summary.plots {
        let bytes = std::fs::read(p).unwrap();
        match p.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                let (w, h) =
                    png_size(&bytes).unwrap_or_else(|| panic!("{} is not a PNG", p.display()));
                assert!(w >= 800 && h >= 400, "{}: {w}x{h}", p.display());
            }
            Some("svg") => check_svg(&String::from_utf8(bytes).unwrap()),
            other => panic!("unexpected plot file {other:?}"),
        }
    }
    // Every table in CSV and Markdown.
    for stem in [
        "fleet",
        "repeatability",
        "percent_errors",
        "repeat_s_imu0_accelerometer_2g",
        "repeat_c_imu0_gyroscope_250dps",
        "repeat_summary_imu1_accelerometer_2g",
        "percent_imu0_gyroscope_250dps",
        "residuals_imu1_accelerometer_2g",
    ] {
        for ext in ["csv", "md"] {
            let p = out.join("tables").join(format!("{stem}.{ext}"));
            assert!(summary.tables.contains(&p), "{} not listed", p.display());
            assert!(std::fs::metadata(&p).unwrap().len() > 20, "{}", p.display());
        }
    }
    assert_eq!(summary.tables.len() % 2, 0);
    let html = std::fs::read_to_string(&summary.html).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    for id in [
        "fleet",
        "repeatability",
        "percent-errors",
        "residuals",
        "timelines",
        "notes",
        "data",
        "repeat-imu0_accelerometer_2g",
        "percent-imu1_accelerometer_2g",
        "residuals-imu0_gyroscope_250dps",
        "timeline-s1-imu0",
    ] {
        assert!(
            html.contains(&format!("href=\"#{id}\"")),
            "no TOC link to {id}"
        );
        assert!(
            html.contains(&format!("<section id=\"{id}\">")),
            "no section {id}"
        );
    }
    // Plots are inline (one <svg> per figure), nothing external, no scripts.
    assert_eq!(html.matches("<figure>").count(), 10);
    assert!(html.matches("<svg").count() >= 10);
    assert!(!html.contains("<script"));
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(!html.contains("<img") && !html.contains("<link rel=\"stylesheet\""));
    assert!(html.contains("leave-one-session-out"));
    let md = std::fs::read_to_string(&summary.markdown).unwrap();
    assert!(
        md.contains("### Fleet overview") && md.contains("plots/percent_imu0_accelerometer_2g.svg")
    );
}

/// The report of the one session `s`, written to `dir/w.json`, into `dir/o`.
fn report_of_one_session(dir: &Path, s: &SessionWindows) -> ReportSummary {
    let p = dir.join("w.json");
    std::fs::write(&p, serde_json::to_string(s).unwrap()).unwrap();
    run_report(&ReportArgs {
        inputs: vec![p],
        out: dir.join("o"),
        spec: None,
        quiet: true,
    })
    .unwrap()
}

#[test]
fn without_time_series_the_report_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let s = accel_session("a", "imu0", &s_accel(), &b_accel(), 2e-3, 1);
    let summary = report_of_one_session(dir.path(), &s);
    assert!(
        summary
            .notes
            .iter()
            .any(|n| n.contains("timeline plots omitted"))
    );
    // Missing time series is information, not lost data; the stdout summary ends with the path.
    assert!(!summary.lost_data(), "{:?}", summary.problems);
    let text = summary.to_string();
    assert!(
        text.trim_end()
            .ends_with(&format!("report: {}", summary.html.display())),
        "{text}"
    );
    assert!(text.contains("imu0 accelerometer 2g: PASS"), "{text}");
    let html = std::fs::read_to_string(&summary.html).unwrap();
    assert!(html.contains("No time series were given"));
}

#[test]
fn flagged_windows_count_as_lost_data() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = accel_session("a", "imu0", &s_accel(), &b_accel(), 2e-3, 1);
    s.windows[0].used = false;
    let summary = report_of_one_session(dir.path(), &s);
    assert!(summary.lost_data());
    assert!(
        summary
            .to_string()
            .contains("skipped: imu0 accelerometer 2g: a: 1 flagged window(s) left out")
    );
}

#[test]
fn bad_inputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.json");
    std::fs::write(&p, "{\"hello\": 1}").unwrap();
    let e = run_report(&ReportArgs {
        inputs: vec![p.clone()],
        out: dir.path().join("o"),
        spec: None,
        quiet: true,
    })
    .unwrap_err();
    assert!(e.to_string().contains("x.json"), "{e}");
    std::fs::write(&p, "[]").unwrap();
    let e = run_report(&ReportArgs {
        inputs: vec![p],
        out: dir.path().join("o"),
        spec: None,
        quiet: true,
    })
    .unwrap_err();
    assert!(e.to_string().contains("at least one sensor"), "{e}");
}
