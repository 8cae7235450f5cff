//! The report's repeatability and percent-error tables against values computed independently
//! here from per-session fits (3 synthetic sessions with known S and b).
// Tests read long: each builds a report and checks many of its numbers in one place.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

mod report_common;

use std::collections::BTreeMap;
use std::path::Path;

use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{Calibration, CalibrationMeta, Instrument};
use imurig_core::segment::{WindowFlags, WindowKind};
use imurig_report::{ReportArgs, SessionWindows, run_report};
use nalgebra::{Matrix3, Vector3};
use report_common::*;

fn fit_in_test(sessions: &[&SessionWindows]) -> Calibration {
    let first = sessions[0];
    let mut meta = CalibrationMeta::new(&first.sensor_id, first.instrument, &first.range);
    meta.sessions = sessions.iter().map(|s| s.session.clone()).collect();
    let obs: Vec<RigObservation> = sessions
        .iter()
        .flat_map(|s| s.windows.iter().map(move |w| (s, w)))
        .filter(|(_, w)| {
            w.used && (first.instrument == Instrument::Gyroscope || w.kind == WindowKind::Static)
        })
        .map(|(s, w)| RigObservation {
            label: format!("{}/{}", s.session, w.label),
            mean: Vector3::from(w.mean),
            cov_of_mean: Matrix3::from_fn(|i, j| w.cov_of_mean[i][j]),
            reference: Vector3::from(w.reference),
            flags: WindowFlags::default(),
            context: imurig_core::fit::window_noise::WindowContext::default(),
        })
        .collect();
    fit_rig(&meta, &obs, &RigOptions::default())
        .unwrap()
        .calibration
}

fn three_sessions(sensor: &str, bias_shift: f64) -> Vec<SessionWindows> {
    let mut out = Vec::new();
    for (k, id) in ["s1", "s2", "s3"].iter().enumerate() {
        // Bias drifts a little from run to run, so the std is not only noise.
        let drift = Vector3::new(1.0, -0.5, 0.25) * (k as f64 * 0.004);
        let ba = b_accel() + Vector3::repeat(bias_shift) + drift;
        out.push(accel_session(
            id,
            sensor,
            &s_accel(),
            &ba,
            2e-3,
            10 + k as u64,
        ));
        out.push(gyro_session(
            id,
            sensor,
            &s_gyro(),
            &(b_gyro() + drift * 0.01),
            2e-4,
            20 + k as u64,
        ));
    }
    out
}

fn write_input(dir: &Path, sessions: &[SessionWindows]) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("windows.json");
    std::fs::write(&p, serde_json::to_string(sessions).unwrap()).unwrap();
    p
}

fn run(dir: &Path, input: &Path, spec: Option<&Path>) -> std::path::PathBuf {
    let out = dir.join("report");
    let args = ReportArgs {
        inputs: vec![input.to_path_buf()],
        out: out.clone(),
        spec: spec.map(Path::to_path_buf),
        quiet: true,
    };
    run_report(&args).unwrap();
    out
}

fn f(s: &str) -> f64 {
    s.parse().unwrap()
}

// Long on purpose: the per-session fits are computed once and every entry of the
// repeatability table is compared with them; splitting would refit for each check.
#[test]
fn repeatability_matches_mean_and_std_of_per_session_fits() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = three_sessions("imu0", 0.0);
    let out = run(dir.path(), &write_input(dir.path(), &sessions), None);
    let (header, rows) = read_csv(&out.join("tables/repeatability.csv"));
    assert_eq!(
        header,
        [
            "sensor_id",
            "instrument",
            "range",
            "quantity",
            "row",
            "col",
            "n",
            "mean",
            "std",
            "unit"
        ]
    );
    let mut got: BTreeMap<(String, String, String, String), (f64, f64)> = BTreeMap::new();
    for r in &rows {
        assert_eq!(r[6], "3");
        got.insert(
            (r[1].clone(), r[3].clone(), r[4].clone(), r[5].clone()),
            (f(&r[7]), f(&r[8])),
        );
    }
    for instrument in [Instrument::Accelerometer, Instrument::Gyroscope] {
        let name = if instrument == Instrument::Accelerometer {
            "accelerometer"
        } else {
            "gyroscope"
        };
        let cals: Vec<Calibration> = sessions
            .iter()
            .filter(|s| s.instrument == instrument)
            .map(|s| fit_in_test(&[s]))
            .collect();
        assert_eq!(cals.len(), 3);
        let key = |q: &str, r: usize, c: Option<usize>| {
            (
                name.to_owned(),
                q.to_owned(),
                r.to_string(),
                c.map(|c| c.to_string()).unwrap_or_default(),
            )
        };
        let check = |q: &str, r: usize, c: Option<usize>, values: Vec<f64>| {
            let (m, s) = mean_std(&values);
            let (gm, gs) = got[&key(q, r, c)];
            assert!(
                close(gm, m, 1e-9),
                "{name} {q}[{r}][{c:?}] mean {gm} vs {m}"
            );
            assert!(close(gs, s, 1e-7), "{name} {q}[{r}][{c:?}] std {gs} vs {s}");
        };
        for r in 0..3 {
            for c in 0..3 {
                check("S", r, Some(c), cals.iter().map(|k| k.s[r][c]).collect());
                check("C", r, Some(c), cals.iter().map(|k| k.c[r][c]).collect());
                if r != c {
                    check(
                        "misalignment",
                        r,
                        Some(c),
                        cals.iter().map(|k| k.s[r][c] * 1e3).collect(),
                    );
                }
            }
            check("b", r, None, cals.iter().map(|k| k.b[r]).collect());
            check(
                "scale_error",
                r,
                Some(r),
                cals.iter().map(|k| (k.s[r][r] - 1.0) * 1e6).collect(),
            );
            let to_unit = |v: f64| match instrument {
                Instrument::Accelerometer => v / 9.80665 * 1000.0,
                Instrument::Gyroscope => v.to_degrees(),
            };
            check(
                "bias",
                r,
                None,
                cals.iter().map(|k| to_unit(k.b[r])).collect(),
            );
        }
        // The fits find the truth, and the std reflects the injected drift (not zero).
        let (_, sb) = mean_std(&cals.iter().map(|k| k.b[0]).collect::<Vec<_>>());
        assert!(
            sb > 1e-4
                * if instrument == Instrument::Accelerometer {
                    10.0
                } else {
                    0.1
                },
            "{sb}"
        );
    }
    // The thesis-form table shows "mean ± std" cells.
    let (h, t) = read_csv(&out.join("tables/repeat_s_imu0_accelerometer_2g.csv"));
    assert_eq!(h, ["axis", "S[.,x]", "S[.,y]", "S[.,z]", "b [mg]"]);
    assert_eq!(t.len(), 3);
    assert!(
        t[0][1].starts_with("1.02") && t[0][1].contains(" ± "),
        "{}",
        t[0][1]
    );
}

#[test]
fn percent_errors_are_leave_one_session_out_and_match_the_definition() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = three_sessions("imu0", 0.0);
    let out = run(dir.path(), &write_input(dir.path(), &sessions), None);
    let (header, rows) = read_csv(&out.join("tables/percent_errors.csv"));
    assert_eq!(
        header[..7],
        [
            "sensor_id",
            "instrument",
            "range",
            "session",
            "window",
            "kind",
            "magnitude"
        ]
    );
    let got: BTreeMap<(String, String, String), &Vec<String>> = rows
        .iter()
        .map(|r| ((r[1].clone(), r[3].clone(), r[4].clone()), r))
        .collect();
    // 11 poses x 3 sessions (accelerometer) + 6 spins x 3 sessions (gyroscope).
    assert_eq!(rows.len(), 33 + 18);
    let mut loo_vs_in_sample = 0.0_f64;
    for instrument in [Instrument::Accelerometer, Instrument::Gyroscope] {
        let name = if instrument == Instrument::Accelerometer {
            "accelerometer"
        } else {
            "gyroscope"
        };
        let group: Vec<&SessionWindows> = sessions
            .iter()
            .filter(|s| s.instrument == instrument)
            .collect();
        let pooled = fit_in_test(&group);
        for (k, s) in group.iter().enumerate() {
            let others: Vec<&SessionWindows> = group
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, s)| *s)
                .collect();
            let loo = fit_in_test(&others);
            for w in &s.windows {
                let row_kind = if instrument == Instrument::Accelerometer {
                    WindowKind::Static
                } else {
                    WindowKind::Spin
                };
                let key = (name.to_owned(), s.session.clone(), w.label.clone());
                if w.kind != row_kind {
                    assert!(!got.contains_key(&key), "{key:?} should not be a row");
                    continue;
                }
                let r = got[&key];
                let mag = w.reference_magnitude.unwrap();
                assert!(close(f(&r[6]), mag, 1e-12));
                let cal = loo.apply(w.mean);
                let ins = pooled.apply(w.mean);
                for a in 0..3 {
                    let raw = 100.0 * (w.mean[a] - w.reference[a]).abs() / mag;
                    let c = 100.0 * (cal[a] - w.reference[a]).abs() / mag;
                    assert!(
                        close(f(&r[7 + a]), raw, 1e-9),
                        "{key:?} raw {a}: {} vs {raw}",
                        r[7 + a]
                    );
                    assert!(
                        close(f(&r[10 + a]), c, 1e-6),
                        "{key:?} cal {a}: {} vs {c}",
                        r[10 + a]
                    );
                    let i = 100.0 * (ins[a] - w.reference[a]).abs() / mag;
                    loo_vs_in_sample = loo_vs_in_sample.max((c - i).abs());
                }
                let expect: Vec<&str> = others.iter().map(|o| o.session.as_str()).collect();
                assert_eq!(r[13], format!("fit on {}", expect.join("+")));
            }
        }
    }
    // The calibrated column is really out of sample.
    assert!(loo_vs_in_sample > 1e-6, "{loo_vs_in_sample}");
    // Calibration helps: raw errors of percent size, calibrated well below.
    let raw_max = rows
        .iter()
        .flat_map(|r| (7..10).map(|i| f(&r[i])))
        .fold(0.0, f64::max);
    let cal_max = rows
        .iter()
        .flat_map(|r| (10..13).map(|i| f(&r[i])))
        .fold(0.0, f64::max);
    assert!(
        raw_max > 2.0 && cal_max < 0.2,
        "raw {raw_max} cal {cal_max}"
    );
    // The per-group table says leave-one-session-out in its header.
    let (h, _) = read_csv(&out.join("tables/percent_imu0_gyroscope_250dps.csv"));
    assert!(h[5].contains("leave-one-session-out"), "{h:?}");
}

#[test]
fn a_single_session_is_in_sample_and_labelled_so() {
    let dir = tempfile::tempdir().unwrap();
    let s = accel_session("only", "imu0", &s_accel(), &b_accel(), 2e-3, 5);
    let out = run(
        dir.path(),
        &write_input(dir.path(), std::slice::from_ref(&s)),
        None,
    );
    let (h, rows) = read_csv(&out.join("tables/percent_imu0_accelerometer_2g.csv"));
    assert!(
        h[5].contains("in-sample") && h[7].contains("in-sample"),
        "{h:?}"
    );
    let cal = fit_in_test(&[&s]);
    for (r, w) in rows.iter().zip(&s.windows) {
        assert_eq!(r[1], w.label);
        let c = cal.apply(w.mean);
        let expect = 100.0 * (c[2] - w.reference[2]).abs() / w.reference_magnitude.unwrap();
        assert!((f(&r[7]) - expect).abs() < 1.5e-3, "{} vs {expect}", r[7]);
        assert_eq!(r[8], "in-sample");
    }
    let (_, rep) = read_csv(&out.join("tables/repeatability.csv"));
    assert!(rep.iter().all(|r| r[6] == "1" && r[8].is_empty()));
    let md = std::fs::read_to_string(out.join("tables/percent_imu0_accelerometer_2g.md")).unwrap();
    assert!(md.contains("IN-SAMPLE"));
}

#[test]
fn flagged_windows_are_left_out_and_noted() {
    let dir = tempfile::tempdir().unwrap();
    let mut sessions = three_sessions("imu0", 0.0);
    sessions[0].windows[3].used = false;
    // A wild mean in the flagged window would wreck the fit if it were used.
    sessions[0].windows[3].mean[0] += 5.0;
    let out = run(dir.path(), &write_input(dir.path(), &sessions), None);
    let (_, rows) = read_csv(&out.join("tables/percent_errors.csv"));
    let label = &sessions[0].windows[3].label;
    assert!(
        !rows
            .iter()
            .any(|r| r[3] == "s1" && &r[4] == label && r[1] == "accelerometer")
    );
    assert_eq!(rows.iter().filter(|r| r[1] == "accelerometer").count(), 32);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("s1: 1 flagged window(s) left out"));
}

/// Column of the fleet table by header name.
fn col(h: &[String], name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap()
}

// Issue 14 changed this test: a raw sensor outside a datasheet tolerance (bias, scale) is
// information in the `datasheet` column, no longer a FAIL of the verdict.
#[test]
fn fleet_verdict_follows_the_spec_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut sessions = three_sessions("imu0", 0.0);
    // imu1: accelerometer bias about 61 mg on every axis.
    sessions.extend(three_sessions("imu1", 0.6));
    let input = write_input(dir.path(), &sessions);
    let out = run(dir.path(), &input, None);
    let (h, rows) = read_csv(&out.join("tables/fleet.csv"));
    assert_eq!(h.last().unwrap(), "verdict");
    let (v, d) = (col(&h, "verdict"), col(&h, "datasheet"));
    assert_eq!(rows.len(), 4);
    assert!(rows.iter().all(|r| r[v] == "PASS"), "{rows:?}");
    assert!(rows.iter().all(|r| r[d] == "within"), "{rows:?}");
    let bias_imu1 = f(&rows
        .iter()
        .find(|r| r[0] == "imu1" && r[1] == "accelerometer")
        .unwrap()[col(&h, "bias max")]);
    assert!(
        (bias_imu1 - (0.6 + 0.18 + 0.004) / 9.80665 * 1000.0).abs() < 2.0,
        "{bias_imu1}"
    );

    let spec = dir.path().join("tight.toml");
    std::fs::write(
        &spec,
        "[accelerometer]\nmax_bias_mg = 40.0\nmax_bias_std_mg = 0.01\n\
         [gyroscope]\nmax_scale_error_ppm = 1000.0\n",
    )
    .unwrap();
    let dir2 = tempfile::tempdir().unwrap();
    let out = run(dir2.path(), &input, Some(&spec));
    let (_, rows) = read_csv(&out.join("tables/fleet.csv"));
    let cell = |sensor: &str, inst: &str, c: usize| {
        rows.iter()
            .find(|r| r[0] == sensor && r[1] == inst)
            .unwrap()[c]
            .clone()
    };
    // Datasheet tolerances are information: the verdict still passes on them alone.
    assert!(
        cell("imu1", "accelerometer", d).starts_with("outside: bias 79.9"),
        "{rows:?}"
    );
    assert_eq!(cell("imu0", "accelerometer", d), "within");
    // Gyro scale error is 18000 ppm > 1000 ppm.
    assert!(cell("imu0", "gyroscope", d).starts_with("outside: scale error 18000"));
    assert_eq!(cell("imu0", "gyroscope", v), "PASS");
    // An uncertainty limit rejects the calibration, naming value and limit.
    assert!(
        cell("imu0", "accelerometer", v).starts_with("FAIL: bias std error 0.0"),
        "{rows:?}"
    );
    assert!(cell("imu0", "accelerometer", v).ends_with("> 0.01 mg"));
}

// Issue 14: an injected bad sensor (one pose's window mean corrupted by 1 m/s^2 in every
// session, as a slipping mount would) fails with its reason, while the healthy one passes;
// the summary counts it and lists it in the pooled calibration table.
#[test]
fn an_injected_bad_sensor_fails_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let mut sessions = three_sessions("good", 0.0);
    let mut bad = three_sessions("bad", 0.0);
    for s in bad
        .iter_mut()
        .filter(|s| s.instrument == Instrument::Accelerometer)
    {
        s.windows[3].mean[0] += 1.0;
    }
    sessions.extend(bad);
    let input = write_input(dir.path(), &sessions);
    let out = dir.path().join("report");
    let summary = run_report(&ReportArgs {
        inputs: vec![input],
        out: out.clone(),
        spec: None,
        quiet: true,
    })
    .unwrap();
    assert_eq!((summary.passed, summary.failed), (3, 1), "{summary}");
    assert!(summary.rejected());
    let verdict = |g: &str| {
        summary
            .verdicts
            .iter()
            .find(|(k, _)| k == g)
            .unwrap()
            .1
            .clone()
    };
    assert_eq!(verdict("good accelerometer 2g"), "PASS");
    let bad = verdict("bad accelerometer 2g");
    assert!(
        bad.starts_with("FAIL: ") && bad.contains("reduced chi2") && bad.contains("> 25"),
        "{bad}"
    );
    let (h, rows) = read_csv(&out.join("tables/calibration.csv"));
    let row = rows
        .iter()
        .find(|r| r[0] == "bad" && r[1] == "accelerometer")
        .unwrap();
    assert_eq!(row[col(&h, "verdict")], bad);
    assert_eq!(row[col(&h, "fit JSON")], "fits/bad_accelerometer_2g.json");
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("fits/bad_accelerometer_2g.json")).unwrap(),
    )
    .unwrap();
    assert!(json["reduced_chi2"].as_f64().unwrap() > 25.0);
    let html = std::fs::read_to_string(&summary.html).unwrap();
    assert!(html.contains("3 of 4 calibration(s) pass, 1 FAIL."));

    // The command line: exit 5 only with --fail-on-reject, and the reason on stdout.
    let input = dir.path().join("windows.json");
    let cli = |extra: &[&str]| {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
            .arg("report")
            .arg(&input)
            .arg("--out")
            .arg(dir.path().join("cli"))
            .arg("--no-progress")
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    assert_eq!(cli(&[]).0, Some(0));
    let (code, stdout) = cli(&["--fail-on-reject"]);
    assert_eq!(
        code,
        Some(imurig_schemas::exit::CALIBRATION_REJECTED.into())
    );
    assert!(stdout.contains("bad accelerometer 2g: FAIL: "), "{stdout}");
    quiet_still_names_the_rejected(&input, &dir.path().join("cli-q"));
    let healthy = write_input(&dir.path().join("ok"), &three_sessions("good", 0.0));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
        .args(["report", "-q", "--fail-on-reject", "--out"])
        .arg(dir.path().join("cli-ok"))
        .arg(&healthy)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
}

/// `report -q --fail-on-reject`: nothing on stdout, but the reason for exit 5 on stderr.
fn quiet_still_names_the_rejected(input: &std::path::Path, out: &std::path::Path) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_imurig-analyze"))
        .args(["-q", "report", "--fail-on-reject", "--out"])
        .arg(out)
        .arg(input)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(imurig_schemas::exit::CALIBRATION_REJECTED.into())
    );
    assert!(o.stdout.is_empty());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("bad accelerometer 2g: FAIL: "), "{stderr}");
    assert!(
        !stderr.contains("good"),
        "only the rejected groups: {stderr}"
    );
}

#[test]
fn calibration_jsons_alone_give_repeatability_and_a_fleet_row() {
    let dir = tempfile::tempdir().unwrap();
    let sessions = three_sessions("imu0", 0.0);
    let cal_dir = dir.path().join("fits");
    std::fs::create_dir_all(&cal_dir).unwrap();
    let mut s00 = Vec::new();
    for (k, s) in sessions
        .iter()
        .filter(|s| s.instrument == Instrument::Accelerometer)
        .enumerate()
    {
        let c = fit_in_test(&[s]);
        s00.push(c.s[0][0]);
        // The first file reports its reduced chi-square (an optional field of fit JSONs).
        let mut v = serde_json::to_value(&c).unwrap();
        if k == 0 {
            v["reduced_chi2"] = 1.25.into();
        }
        std::fs::write(
            cal_dir.join(format!("imu0_accel_{k}.json")),
            serde_json::to_string_pretty(&v).unwrap(),
        )
        .unwrap();
    }
    std::fs::write(cal_dir.join("summary.json"), "{\"not\": \"a calibration\"}").unwrap();
    let out = run(dir.path(), &cal_dir, None);
    let (_, rows) = read_csv(&out.join("tables/repeatability.csv"));
    let r = rows
        .iter()
        .find(|r| r[3] == "S" && r[4] == "0" && r[5] == "0")
        .unwrap();
    let (m, s) = mean_std(&s00);
    assert!(close(f(&r[7]), m, 1e-12) && close(f(&r[8]), s, 1e-9));
    let (_, pe) = read_csv(&out.join("tables/percent_errors.csv"));
    assert!(pe.is_empty());
    let (h, fleet) = read_csv(&out.join("tables/fleet.csv"));
    assert_eq!(fleet.len(), 1);
    assert_eq!(fleet[0][col(&h, "reduced chi2")], "1.25");
    let (h, cal) = read_csv(&out.join("tables/calibration.csv"));
    assert_eq!(cal[0][col(&h, "reduced chi2")], "1.25");
}

#[test]
fn a_fleet_of_calibration_jsons_gives_exact_statistics_and_a_bounded_plot() {
    use imurig_report::bounded::{NAMES, SAMPLE};
    let dir = tempfile::tempdir().unwrap();
    let sessions = three_sessions("imu0", 0.0);
    let template = fit_in_test(&[&sessions[0]]);
    let cal_dir = dir.path().join("fits");
    std::fs::create_dir_all(&cal_dir).unwrap();
    // More calibrations of one sensor than the plot keeps: S_xx and b_x move irregularly.
    let n = 3 * SAMPLE + 11;
    let (mut s00, mut b0) = (Vec::new(), Vec::new());
    for k in 0..n {
        let mut c = template.clone();
        let u = (k as f64 * 0.618_033_988_7).fract() - 0.5;
        c.s[0][0] += 3e-5 * u;
        c.b[0] -= 2e-3 * u * u;
        c.sessions = vec![format!("fleet-{k:04}")];
        s00.push(c.s[0][0]);
        b0.push(c.b[0]);
        std::fs::write(
            cal_dir.join(format!("s{k:04}.json")),
            serde_json::to_string(&c).unwrap(),
        )
        .unwrap();
    }
    let out = run(dir.path(), &cal_dir, None);
    let (_, rows) = read_csv(&out.join("tables/repeatability.csv"));
    let row = |q: &str, r: &str, c: &str| {
        rows.iter()
            .find(|x| x[3] == q && x[4] == r && x[5] == c)
            .unwrap()
            .clone()
    };
    for (r, v) in [(row("S", "0", "0"), &s00), (row("b", "0", ""), &b0)] {
        assert_eq!(r[6], n.to_string());
        let (m, s) = mean_std(v);
        assert!(close(f(&r[7]), m, 1e-12), "mean {} vs {m}", r[7]);
        assert!(close(f(&r[8]), s, 1e-9), "std {} vs {s}", r[8]);
    }
    // The thesis-form table names the first sessions only.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let first: Vec<String> = (0..NAMES).map(|k| format!("fleet-{k:04}")).collect();
    let note = format!("{n} session(s): {} and others", first.join(", "));
    assert!(md.contains(&note), "no note {note:?}");
    assert!(!md.contains(&format!("fleet-{NAMES:04}")));
    // The plot draws a sample: one dot per kept value and one per error bar, 12 entries.
    let svg = std::fs::read_to_string(
        std::fs::read_dir(out.join("plots"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| {
                p.file_name()
                    .unwrap()
                    .to_string_lossy()
                    .starts_with("repeat_")
                    && p.extension().is_some_and(|e| e == "svg")
            })
            .unwrap(),
    )
    .unwrap();
    assert_eq!(svg.matches("<circle").count(), 12 * (SAMPLE + 1));
    assert!(svg.contains(&format!("{SAMPLE} of {n} sessions drawn at random")));
}
