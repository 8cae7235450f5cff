//! `imurig-demo --quick` end to end (through the library the CLI calls): two runs of
//! the simulated four-IMU fleet are recorded, fitted and reported; the report and every plot
//! file exist and are valid images, the report has a session timeline per run, the runs hold
//! the same simulated sensors (same ground truth, different noise), and the pooled fits
//! recover that truth within the fit's reported uncertainty plus a rig-geometry budget.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use std::path::Path;

use imurig_capture::sim::GroundTruth;
use imurig_core::Instrument;
use imurig_demo::{DemoOptions, run_demo};
use imurig_schemas::metadata::{keys, names};
use imurig_schemas::{SessionReader, topics};
use nalgebra::Matrix3;

/// Rig-geometry budget of `S` (dimensionless, about radians): the shipped simulated rig has
/// a base tilt of (0.04, -0.025) deg, axis non-orthogonalities of 0.02-0.03 deg, 0.01 deg of
/// backlash and inclinometer zero offsets up to 0.03 deg; together about 0.1 deg = 1.7e-3
/// rad of pose error that enters `S` as misalignment and that the fit's white-noise standard
/// errors do not include (see `record_eleven_position.rs`, which measures 2e-3 at most).
const S_GEOMETRY: f64 = 2e-3;
/// Accelerometer bias budget, m/s^2: the same geometry times g in the bias (about 1e-2),
/// plus the bias instability and random walk of the shipped presets over a run.
const B_ACCEL: f64 = 0.015;
/// Gyroscope bias budget, rad/s: the slow bias processes (instability, random walk) over a
/// run and the horizontal Earth rate left out of the references (5.2e-5 rad/s in Bologna).
const B_GYRO: f64 = 5e-4;
/// Standard errors allowed on top of the budget.
const K_STD: f64 = 4.0;

fn mat(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

fn truth_of(path: &Path) -> GroundTruth {
    let r = SessionReader::open(path).unwrap();
    let json = &r.metadata(names::TRUTH).expect("imurig.truth record")[keys::truth::JSON];
    GroundTruth::from_json(json).unwrap()
}

fn first_accels(path: &Path, sensor: &str, n: usize) -> Vec<[f64; 3]> {
    let mut r = SessionReader::open(path).unwrap();
    let topic = topics::imu(sensor);
    let mut out = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == topic {
            out.push(m.imu_sample().unwrap().accel_mps2);
            if out.len() == n {
                break;
            }
        }
    }
    out
}

fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    if bytes.len() < 24 || &bytes[..8] != b"\x89PNG\r\n\x1a\n" || &bytes[12..16] != b"IHDR" {
        return None;
    }
    let be = |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    Some((be(16), be(20)))
}

// Long on purpose: one demo run (the expensive part) is checked end to end in one place:
// files, plots, shared truth across runs and the pooled fits.
#[test]
fn quick_demo_reports_two_runs_of_the_same_fleet_and_recovers_the_truth() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("demo");
    let opts = DemoOptions {
        out: out_dir.clone(),
        runs: 2,
        seed: 5,
        quick: true,
        progress: false,
    };
    let out = run_demo(&opts).unwrap();
    eprintln!("{}", out.render());
    assert!(out.faults.is_empty(), "{:?}", out.faults);
    assert!(out.data_lost.is_empty(), "{:?}", out.data_lost);

    // Files: two sessions, the pooled fits and one directory per run, the report.
    let sessions: Vec<_> = (1..=2)
        .map(|k| out_dir.join(format!("sessions/run-{k}.mcap")))
        .collect();
    for s in &sessions {
        assert!(s.is_file(), "{}", s.display());
    }
    assert_eq!(out.html, out_dir.join("report/report.html"));
    let html = std::fs::read_to_string(&out.html).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") || html.starts_with("<!doctype html>"));
    assert_eq!(out.pooled.fits.len(), 8, "{:?}", out.pooled.problems());
    for f in &out.pooled.fits {
        let name = imurig_pipeline::output::calibration_file_name(&f.key);
        assert!(out_dir.join("fits").join(&name).is_file(), "{name}");
        for k in 1..=2 {
            assert!(out_dir.join(format!("fits/run-{k}/{name}")).is_file());
        }
    }

    // Every plot file is a valid image, and every file in plots/ is one the report lists.
    let plots_dir = out_dir.join("report/plots");
    let on_disk = std::fs::read_dir(&plots_dir).unwrap().count();
    assert_eq!(on_disk, out.report.plots.len());
    // 8 groups x (repeatability, percent errors, residuals) + 2 timelines, SVG and PNG each.
    assert_eq!(
        out.report.plots.len(),
        2 * (8 * 3 + 2),
        "{:?}",
        out.report.plots
    );
    for p in &out.report.plots {
        let bytes = std::fs::read(p).unwrap();
        match p.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                let (w, h) = png_size(&bytes).unwrap_or_else(|| panic!("{}", p.display()));
                assert!(w >= 100 && h >= 100, "{} {w}x{h}", p.display());
            }
            Some("svg") => {
                let text = String::from_utf8(bytes).unwrap();
                let t = text.trim();
                assert!(
                    t.starts_with("<svg") || t.starts_with("<?xml"),
                    "{}",
                    p.display()
                );
                assert!(t.ends_with("</svg>"), "{}", p.display());
                assert!(t.contains("<path") || t.contains("<polyline") || t.contains("<rect"));
            }
            _ => panic!("unexpected plot file {}", p.display()),
        }
    }

    // The healthy simulated sensors pass (issue 14: a raw sensor outside a datasheet
    // tolerance is information, not a failed calibration).
    assert_eq!(out.report.failed, 0, "{}", out.report);
    assert!(html.contains("calibration(s) pass, 0 FAIL."));

    // The session timelines: one per run, from the recorded joints, inclinometers and IMU.
    assert!(!html.contains("No time series were given"));
    // The loop is closed: every sensor's calibration was checked on the verification run
    // (the IRF1 sensors applied it on board), the report has the before/after section and
    // every sensor has a certificate.
    let v = &out.verification;
    assert_eq!(v.banks.len(), 8, "{:?}", v.not_verified);
    assert_eq!(v.banks.iter().filter(|b| b.onboard).count(), 6);
    for b in &v.banks {
        assert!(b.raw_percent_error.iter().any(|e| e.abs() > 0.5), "{b:?}");
        assert!(b.percent_error.iter().all(|c| c.value.abs() < 0.5), "{b:?}");
    }
    assert!(html.contains("id=\"verification\""));
    assert_eq!(v.certificates.len(), 4);
    for c in &v.certificates {
        assert!(c.is_file(), "{}", c.display());
    }
    let timelines: Vec<_> = out
        .report
        .plots
        .iter()
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("timeline_") && n.ends_with(".svg")
        })
        .collect();
    assert_eq!(timelines.len(), 2);
    for t in timelines {
        let svg = std::fs::read_to_string(t).unwrap();
        // Issue 14: the norm panels show every IMU, named by sensor id (they showed the first
        // sensor only, as `|accel|` and `|gyro|`).
        for label in [
            "x",
            "z (mod 360)",
            "fork x",
            "base y",
            "exls3-a",
            "exls3-b",
            "phone",
            "wavetrack1",
        ] {
            // plotters writes each text on its own line
            assert!(
                svg.contains(&format!("\n{label}\n")),
                "{} lacks the series {label}",
                t.display()
            );
        }
    }

    // The same sensors in both runs, with different noise.
    let (t1, t2) = (truth_of(&sessions[0]), truth_of(&sessions[1]));
    assert_eq!(t1.imus, t2.imus);
    assert_eq!(t1.rig, t2.rig);
    assert_ne!(t1.seed, t2.seed);
    // (through JSON, as the files hold it: the last bit of a float may differ otherwise)
    let mem = GroundTruth::from_json(&out.truth.to_json().unwrap()).unwrap();
    assert_eq!(t1.imus, mem.imus);
    let (a1, a2) = (
        first_accels(&sessions[0], "exls3-a", 200),
        first_accels(&sessions[1], "exls3-a", 200),
    );
    assert_eq!(a1.len(), 200);
    assert_ne!(a1, a2, "the two runs have the same noise");

    // Pooled fits against the truth the fit can see (S times the mounting error), within
    // K_STD reported standard errors plus the geometry (and bias-drift) budget.
    let mut failures = Vec::new();
    let mut worst_excess: f64 = 0.0;
    let (mut fit_scale_err, mut raw_scale_err) = (0.0, 0.0);
    for f in &out.pooled.fits {
        let c = &f.calibration;
        let imu = out.truth.imu(&c.sensor_id).unwrap();
        let ranges = match c.instrument {
            Instrument::Accelerometer => &imu.accel,
            Instrument::Gyroscope => &imu.gyro,
        };
        let rt = ranges.iter().find(|r| r.label == c.range).unwrap();
        let eff = mat(&rt.s)
            * mat(&imu.sensor_from_fixture)
            * mat(&imu.nominal_sensor_from_fixture).transpose();
        for i in 0..3 {
            for j in 0..3 {
                let d = (c.s[i][j] - eff[(i, j)]).abs();
                let bound = K_STD * c.s_std[i][j] + S_GEOMETRY;
                worst_excess = worst_excess.max(d / bound);
                if d > bound {
                    failures.push(format!(
                        "{} {} S[{i}][{j}]: |fit - truth| {d:.2e} > {bound:.2e}",
                        c.sensor_id, c.range
                    ));
                }
            }
            let budget = match c.instrument {
                Instrument::Accelerometer => B_ACCEL,
                Instrument::Gyroscope => B_GYRO,
            };
            let d = (c.b[i] - rt.b[i]).abs();
            let bound = K_STD * c.b_std[i] + budget;
            worst_excess = worst_excess.max(d / bound);
            if d > bound {
                failures.push(format!(
                    "{} {} b[{i}]: |fit - truth| {d:.2e} > {bound:.2e}",
                    c.sensor_id, c.range
                ));
            }
        }
        for k in 0..3 {
            fit_scale_err += (c.s[k][k] - eff[(k, k)]).abs();
            raw_scale_err += (eff[(k, k)] - 1.0).abs();
        }
    }
    // The bounds are not trivially met: over the fleet the fitted scales are more than ten
    // times closer to the truth than the nominal 1 is (the sensors are off by a few percent).
    assert!(
        fit_scale_err < 0.1 * raw_scale_err,
        "fit {fit_scale_err:.3e} vs uncalibrated {raw_scale_err:.3e}"
    );
    eprintln!("largest |fit - truth| / bound = {worst_excess:.2}");
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    // The summary compares the same numbers and shows the run-to-run spread.
    assert_eq!(out.compare.len(), 8);
    for g in &out.compare {
        assert_eq!(g.runs, 2);
        assert!(
            g.entries
                .iter()
                .all(|e| e.run_std.is_some_and(f64::is_finite))
        );
    }
    let text = out.render();
    assert!(text.contains("exls3-a accelerometer 2g"));
    assert!(text.contains("run-to-run"));

    check_golden(&out.pooled.fits);
}

/// The pooled fits of the quick demo, seed 5, as `tests/golden/demo_quick_seed5.json` holds
/// them: a refactoring that is meant to keep behaviour must leave them as they are (to 1e-9
/// relative: the same arithmetic, allowing a platform's libm its last bits). A change that
/// is meant to alter them (a simulator error source, a fit model) regenerates the file with
/// `IMURIG_BLESS_GOLDEN=1 cargo test -p imurig-tests --test demo` and says so in its commit.
fn check_golden(fits: &[imurig_pipeline::pipeline::FittedCalibration]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("golden/demo_quick_seed5.json");
    let now: serde_json::Map<String, serde_json::Value> = fits
        .iter()
        .map(|f| {
            let c = &f.calibration;
            let key = format!("{} {} {}", c.sensor_id, c.instrument.name(), c.range);
            let v = serde_json::json!({"S": c.s, "b": c.b, "S_std": c.s_std, "b_std": c.b_std});
            (key, v)
        })
        .collect();
    if std::env::var_os("IMURIG_BLESS_GOLDEN").is_some() {
        let text = serde_json::to_string_pretty(&now).unwrap();
        std::fs::write(&path, text + "\n").unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let golden: serde_json::Map<String, serde_json::Value> = serde_json::from_str(&text).unwrap();
    let keys =
        |m: &serde_json::Map<String, serde_json::Value>| m.keys().cloned().collect::<Vec<_>>();
    assert_eq!(
        keys(&now),
        keys(&golden),
        "fit groups differ from {}",
        path.display()
    );
    let mut diffs = Vec::new();
    for (k, v) in &now {
        let (a, b) = (flat(v), flat(&golden[k]));
        assert_eq!(
            a.len(),
            b.len(),
            "{k}: another shape than the golden file's"
        );
        a.into_iter()
            .zip(b)
            .enumerate()
            .filter(|(_, (a, b))| (a - b).abs() > 1e-9 * a.abs().max(b.abs()) + 1e-15)
            .for_each(|(i, (a, b))| diffs.push(format!("{k} value {i}: {a:e} now, {b:e} golden")));
    }
    assert!(
        diffs.is_empty(),
        "the demo's fits differ from {} (bless with IMURIG_BLESS_GOLDEN=1 if intended):\n{}",
        path.display(),
        diffs.join("\n")
    );
}

/// Every number in `v`, in order.
fn flat(v: &serde_json::Value) -> Vec<f64> {
    fn push(v: &serde_json::Value, out: &mut Vec<f64>) {
        match v {
            serde_json::Value::Number(n) => out.extend(n.as_f64()),
            serde_json::Value::Array(a) => a.iter().for_each(|x| push(x, out)),
            serde_json::Value::Object(o) => o.values().for_each(|x| push(x, out)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    push(v, &mut out);
    out
}
