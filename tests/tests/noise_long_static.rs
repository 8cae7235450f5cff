//! End to end: the recorder runs the built-in `long-static` plan at Z+ on a simulated rig in
//! fast mode, and the analyzer's noise analysis (`imurig_pipeline::noise`) of that file
//! recovers the simulator's noise truth (`RangeTruth::noise`, docs/NOISE.md).
//!
//! Two IMUs at 20 Hz (an `EXLs3`, id `exls3-a`: a name the topic spells `exls3_a`, and a
//! Galaxy S4 mini, both over IRF1, slow bias processes
//! on) and the simulator's coarsest physics step keep the recording cheap. Each term is
//! checked where the recording resolves it (the term dominates a stretch of the curve with
//! enough degrees of freedom):
//! - `N` within 5 %: every instrument and axis of both IMUs (white noise dominates below 1 s);
//! - `B` within 25 %: the Galaxy accelerometer, each axis (its Gauss-Markov bias, 0.1 mg with
//!   `tau_c` = 100 s, stands above the white noise and the random walk from 30 s to 1000 s);
//! - `K` within 30 %: the Galaxy gyroscope, the mean over its three axes (its random walk,
//!   0.001 deg/s/sqrt(s), dominates from about 300 s to the 2400 s that 2 h allow; one axis
//!   alone has only a few degrees of freedom there, a 1-sigma error of about 15 %, so the
//!   three independent axes of the same simulated process are pooled).
//!
//! The 2 h test records 2 h of session (about 80 s wall in a debug build, 10 s in release):
//! it is `#[ignore]`d in the default test run and `.ci/run` runs it in release
//! (`cargo test --release -p imurig-tests --test noise_long_static -- --ignored`). The
//! 20 min test runs by default and checks `N` only (B and K need the hours). Both then export
//! the result as a Kalibr `imu.yaml` and check that its values are the result's.
// exact float equality is intended: the export copies the values
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    clippy::float_cmp
)]

use std::time::Instant;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::sim::{GroundTruth, SimHandle};
use imurig_core::fit::rig::{RigObservation, RigOptions, fit_rig};
use imurig_core::fit::{Calibration, CalibrationMeta, Instrument};
use imurig_pipeline::noise::{NoiseInstrument, NoiseOptions, NoiseReport, analyze_sessions};
use imurig_pipeline::noise_file::NoiseFile;
use imurig_tests::sim_session::{fast_options, record_fast};
use nalgebra::{Matrix3, Vector3};

const IMUS: &str = r#"
[[imus]]
id = "exls3-a"
model = "exls3"
serial = "SIM-EX-0001"
port = "sim"
sample_rate_hz = 20.0
mounting = "identity"

[[imus]]
id = "phone"
model = "galaxy_s4_mini"
serial = "SIM-S4-0001"
port = "sim"
protocol = "irf1"
sample_rate_hz = 20.0
mounting = "identity"
"#;

/// The simulated rig's file with its four IMUs replaced by the two above.
fn rig() -> RigConfig {
    let head = SIM_RIG_TOML
        .split("\n[[imus]]")
        .next()
        .expect("sim.toml has IMUs");
    // static only: a 10 ms physics step (the limit; the IMUs sample at 20 Hz) keeps fast mode fast
    let sim = "[sim]\nphysics_step_us = 10000\n";
    RigConfig::from_toml_str(&format!("{head}\n{IMUS}\n{sim}"), "sim-noise.toml").unwrap()
}

/// Records `plan` on the two-IMU rig (seed 5) in fast mode and analyses it.
fn record_and_analyze(plan_name: &str) -> (GroundTruth, NoiseReport) {
    let rig = rig();
    let sim = SimHandle::from_rig(&rig, 5).unwrap();
    let truth = sim.truth().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("long-static.mcap");
    let plan = Plan::resolve(plan_name).unwrap();
    let t = Instant::now();
    let outcome = record_fast(&rig, sim, &plan, &fast_options(&out, plan_name));
    eprintln!(
        "recorded {:.0} s of session in {:.1} s wall",
        outcome.summary.session_s,
        t.elapsed().as_secs_f64()
    );
    assert!(outcome.fault.is_none(), "{:?}", outcome.fault);
    assert!(outcome.data_lost.is_empty(), "{:?}", outcome.data_lost);

    if let Ok(keep) = std::env::var("IMURIG_NOISE_KEEP") {
        std::fs::copy(&out, keep).unwrap();
    }
    let t = Instant::now();
    let report = analyze_sessions(std::slice::from_ref(&out), &NoiseOptions::default()).unwrap();
    eprintln!("noise analysis in {:.1} s wall", t.elapsed().as_secs_f64());
    eprintln!("{}", imurig_pipeline::noise::output::render_table(&report));
    assert_eq!(report.results.len(), 4, "{:?}", report.notes);
    (truth, report)
}

/// Compares the fit with the truth: `N` everywhere, with `long` also `B` and `K` as the module
/// documentation says.
fn check(truth: &GroundTruth, report: &NoiseReport, min_duration_s: f64, long: bool) {
    let mut failures = Vec::new();
    let mut k_axes = Vec::new();
    let mut k_truth = 0.0;
    for r in &report.results {
        assert!(r.duration_s > min_duration_s, "{} s", r.duration_s);
        let imu = truth.imu(&r.sensor).unwrap();
        let rt = match r.instrument {
            NoiseInstrument::Accel => imu.accel_range(r.range as u16),
            NoiseInstrument::Gyro => imu.gyro_range(r.range as u16),
        }
        .unwrap();
        let nt = rt.noise.as_ref().unwrap();
        for (axis, fit) in ["x", "y", "z"].iter().zip(&r.axes) {
            let t = nt.axes[*axis];
            let name = format!("{} {} {axis}", r.sensor, r.instrument.name());
            let mut check = |term: &str, got: Option<f64>, want: Option<f64>, tol: f64| {
                let want = want.unwrap();
                let rel = got.map_or(f64::INFINITY, |g| g / want - 1.0);
                eprintln!(
                    "{name} {term}: fit {got:?} truth {want:e} ({:+.1} %)",
                    rel * 100.0
                );
                if rel.abs() > tol {
                    failures.push(format!("{name} {term}: {got:?} vs {want:e} ({rel:+.3})"));
                }
            };
            check("N", fit.n.map(|p| p.value), t.n.map(|p| p.value), 0.05);
            let phone = r.sensor == "phone";
            if long && phone && r.instrument == NoiseInstrument::Accel {
                check("B", fit.b.map(|p| p.value), t.b.map(|p| p.value), 0.25);
            }
            if long && phone && r.instrument == NoiseInstrument::Gyro {
                let want = t.k.unwrap().value;
                let got = fit.k.map_or(0.0, |p| p.value);
                eprintln!(
                    "{name} K: fit {got:e} truth {want:e} ({:+.1} %)",
                    (got / want - 1.0) * 100.0
                );
                k_axes.push(got);
                k_truth = want;
            }
        }
    }
    if long {
        assert_eq!(k_axes.len(), 3);
        let mean = k_axes.iter().sum::<f64>() / 3.0;
        let rel = mean / k_truth - 1.0;
        eprintln!(
            "phone gyro K, mean of the axes: {mean:e} truth {k_truth:e} ({:+.1} %)",
            rel * 100.0
        );
        if rel.abs() > 0.30 {
            failures.push(format!(
                "phone gyro K (mean of x, y, z): {mean:e} vs {k_truth:e} ({rel:+.3})"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// A calibration of `sensor`'s gyroscope at `range` (an ideal one: the Kalibr file carries
/// only the noise, the calibration names the sensor and the range).
fn gyro_calibration(sensor: &str, range: &str) -> Calibration {
    let obs: Vec<RigObservation> = (0..6)
        .map(|k| {
            let mut r = Vector3::zeros();
            r[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
            RigObservation {
                label: format!("w{k}"),
                mean: r,
                cov_of_mean: Matrix3::identity() * 1e-12,
                reference: r,
                flags: imurig_core::segment::WindowFlags::default(),
                context: imurig_core::fit::window_noise::WindowContext::default(),
            }
        })
        .collect();
    let meta = CalibrationMeta::new(sensor, Instrument::Gyroscope, range);
    fit_rig(&meta, &obs, &RigOptions::default())
        .unwrap()
        .calibration
}

/// The chain a VIO user runs: the `noise` result written as `noise.json`, read back, exported
/// as a Kalibr `imu.yaml`. The file's values are the result's largest axis of `N` and of `K`
/// (or of the bound `K_upper` where the recording does not resolve `K`, said in the file),
/// equal after the text round trip.
fn check_kalibr_file(report: &NoiseReport) {
    let dir = tempfile::tempdir().unwrap();
    imurig_pipeline::noise::output::write_outputs(report, dir.path()).unwrap();
    let noise = NoiseFile::read(&dir.path().join("noise.json")).unwrap();
    for sensor in ["exls3-a", "phone"] {
        let of = |inst: NoiseInstrument| {
            report
                .results
                .iter()
                .find(|r| r.sensor == sensor && r.instrument == inst)
                .unwrap()
        };
        let gyro = of(NoiseInstrument::Gyro);
        let cal = gyro_calibration(sensor, &format!("{}dps", gyro.range));
        let (text, _) = imurig_pipeline::export::kalibr::render(&cal, &noise).unwrap();
        let value = |key: &str| -> f64 {
            text.lines()
                .find_map(|l| l.split('#').next()?.trim().strip_prefix(&format!("{key}:")))
                .unwrap_or_else(|| panic!("no {key} in\n{text}"))
                .trim()
                .parse()
                .unwrap()
        };
        for (name, inst) in [
            ("accelerometer", NoiseInstrument::Accel),
            ("gyroscope", NoiseInstrument::Gyro),
        ] {
            let r = of(inst);
            let max = |f: &dyn Fn(&imurig_core::noise::fit::NoiseFit) -> f64| {
                r.axes.iter().map(f).fold(0.0, f64::max)
            };
            let n = max(&|a| a.n.unwrap().value);
            let k = max(&|a| a.k.map_or_else(|| a.k_upper.unwrap(), |p| p.value));
            let bound = r.axes.iter().any(|a| a.k.is_none());
            eprintln!(
                "{sensor} {name}: N {n:e}, K {k:e}{}",
                if bound { " (bound)" } else { "" }
            );
            assert_eq!(value(&format!("{name}_noise_density")), n, "{text}");
            assert_eq!(value(&format!("{name}_random_walk")), k, "{text}");
            assert_eq!(
                text.contains(&format!("the {name} random walk is an upper bound")),
                bound,
                "{text}"
            );
        }
        assert!(
            (value("update_rate") - gyro.sample_rate_hz).abs() < 1e-9,
            "{text}"
        );
    }
}

#[test]
fn twenty_minute_static_session_recovers_white_noise() {
    let (truth, report) = record_and_analyze("long-static:1200");
    check(&truth, &report, 1150.0, false);
    check_kalibr_file(&report);
}

#[test]
#[ignore = "2 h of simulated session: about 80 s in a debug build; .ci/run runs it in release"]
fn two_hour_static_session_recovers_the_simulators_noise_truth() {
    let (truth, report) = record_and_analyze("long-static");
    check(&truth, &report, 7000.0, true);
    check_kalibr_file(&report);
}
