//! The report on real session files (MCAP, written by the shared in-test generator): the
//! replay adapter feeds the report, and its per-session fits agree with `fit_sessions` run on
//! each session alone (the same windows, references, error-model contexts and options as the fit command).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
mod report_common;

use std::collections::BTreeMap;

use common::{SessionSpec, write_session};
use imurig_core::fit::Calibration;
use imurig_pipeline::output::write_outputs;
use imurig_pipeline::pipeline::{FitOptions, fit_sessions};
use imurig_report::{ReportArgs, run_report};
use report_common::{close, mean_std, read_csv};

#[test]
fn report_from_session_files_matches_the_fit_command_per_session() {
    let dir = tempfile::tempdir().unwrap();
    let paths: Vec<_> = [("run1", 11), ("run2", 12), ("run3", 13)]
        .iter()
        .map(|(id, seed)| {
            let mut spec = SessionSpec::new(id, *seed);
            spec.sensors.truncate(2);
            write_session(&spec, &dir.path().join(format!("{id}.mcap")))
        })
        .collect();
    let out = dir.path().join("report");
    let summary = run_report(&ReportArgs {
        inputs: paths.clone(),
        out: out.clone(),
        spec: None,
        quiet: true,
    })
    .unwrap();
    assert!(summary.groups >= 4, "{summary:?}");
    // Per-session fits by the fit pipeline, one session at a time.
    let mut per: BTreeMap<(String, String, String), Vec<Calibration>> = BTreeMap::new();
    for p in &paths {
        let rep = fit_sessions(std::slice::from_ref(p), &FitOptions::default()).unwrap();
        for f in rep.fits {
            let c = f.calibration;
            let inst = serde_json::to_value(c.instrument)
                .unwrap()
                .as_str()
                .unwrap()
                .to_owned();
            per.entry((c.sensor_id.clone(), inst, c.range.clone()))
                .or_default()
                .push(c);
        }
    }
    let (_, rows) = read_csv(&out.join("tables/repeatability.csv"));
    let mut checked = 0;
    for r in rows.iter().filter(|r| r[3] == "S" || r[3] == "b") {
        let key = (r[0].clone(), r[1].clone(), r[2].clone());
        let cals = &per[&key];
        assert_eq!(r[6], cals.len().to_string());
        let row: usize = r[4].parse().unwrap();
        let v: Vec<f64> = match r[3].as_str() {
            "S" => {
                let col: usize = r[5].parse().unwrap();
                cals.iter().map(|c| c.s[row][col]).collect()
            }
            _ => cals.iter().map(|c| c.b[row]).collect(),
        };
        let (m, s) = mean_std(&v);
        let (gm, gs): (f64, f64) = (r[7].parse().unwrap(), r[8].parse().unwrap());
        assert!(close(gm, m, 1e-9), "{key:?} {} mean {gm} vs {m}", r[3]);
        assert!(
            (gs - s).abs() <= 1e-6 * s.max(1e-12) + 1e-15,
            "{key:?} {} std {gs} vs {s}",
            r[3]
        );
        checked += 1;
    }
    assert_eq!(checked, per.len() * 12);
    // Percent-error rows are the static poses (accelerometer) and spins (gyroscope), each
    // session corrected with the other two.
    let (_, pe) = read_csv(&out.join("tables/percent_errors.csv"));
    assert!(pe.iter().any(|r| r[1] == "gyroscope" && r[5] == "spin"));
    assert!(
        pe.iter()
            .filter(|r| r[1] == "accelerometer")
            .all(|r| r[5] == "static")
    );
    assert!(
        pe.iter()
            .filter(|r| r[3] == "run1")
            .all(|r| r[13] == "fit on run2+run3")
    );
    // Session files get timelines from a second, decimating pass: one plot per session.
    let html = std::fs::read_to_string(&summary.html).unwrap();
    assert!(!html.contains("No time series were given"));
    for id in ["run1", "run2", "run3"] {
        let svg = summary
            .plots
            .iter()
            .find(|p| {
                let name = p.file_name().unwrap().to_string_lossy();
                name.starts_with(&format!("timeline_{id}")) && name.ends_with(".svg")
            })
            .unwrap_or_else(|| panic!("no timeline plot of {id}: {:?}", summary.plots));
        let text = std::fs::read_to_string(svg).unwrap();
        assert!(text.contains("|accel|") && text.contains("|gyro|"));
        assert!(html.contains(&format!("Session {id} (")));
    }
    assert!(
        !summary
            .notes
            .iter()
            .any(|n| n.contains("timeline plots omitted"))
    );
}

#[test]
fn report_from_a_fit_directory_reads_the_windows_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let paths: Vec<_> = [("a1", 21), ("a2", 22)]
        .iter()
        .map(|(id, seed)| {
            let mut spec = SessionSpec::new(id, *seed);
            spec.sensors.truncate(1);
            write_session(&spec, &dir.path().join(format!("{id}.mcap")))
        })
        .collect();
    let fit_dir = dir.path().join("cal");
    std::fs::create_dir_all(&fit_dir).unwrap();
    let rep = fit_sessions(&paths, &FitOptions::default()).unwrap();
    write_outputs(&rep, &fit_dir).unwrap();
    let from_dir = run_report(&ReportArgs {
        inputs: vec![fit_dir],
        out: dir.path().join("r_dir"),
        spec: None,
        quiet: true,
    })
    .unwrap();
    let from_mcap = run_report(&ReportArgs {
        inputs: paths,
        out: dir.path().join("r_mcap"),
        spec: None,
        quiet: true,
    })
    .unwrap();
    assert_eq!(from_dir.groups, from_mcap.groups);
    let (_, a) = read_csv(&from_dir.out.join("tables/percent_errors.csv"));
    let (_, b) = read_csv(&from_mcap.out.join("tables/percent_errors.csv"));
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    for (x, y) in a.iter().zip(&b) {
        // Same rows in the same order. Raw percent errors agree but for the denominator: the
        // CSV route divides spins by the reference norm, which includes the vertical Earth
        // rate (~4e-5 relative at 100 deg/s), not by the commanded rate. The calibrated ones
        // agree closely (the CSV has no cross-axis covariances, so the weights differ).
        assert_eq!(x[..6], y[..6]);
        for k in 7..10 {
            let (p, q): (f64, f64) = (x[k].parse().unwrap(), y[k].parse().unwrap());
            assert!((p - q).abs() < 1e-4 * (1.0 + q.abs()), "{x:?} vs {y:?}");
        }
        for k in 10..13 {
            let (p, q): (f64, f64) = (x[k].parse().unwrap(), y[k].parse().unwrap());
            assert!((p - q).abs() < 0.02, "{x:?} vs {y:?}");
        }
    }
}
