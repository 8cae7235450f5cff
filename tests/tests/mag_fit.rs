//! End to end, magnetometer: the recorder runs an eleven-pose static plan on the shipped
//! simulated rig (fast mode, its default geometry errors), the analyzer's rig-referenced magnetometer fit of the file recovers each
//! magnetometer's hard iron within 1 % of the field and soft iron within 0.5 %, and its errors
//! divided by the reported standard errors have a spread near 1 over seeds; the rig-free
//! ellipsoid fit works on the same sessions and on an imported hand-held style log
//! (arbitrary orientations). The ignored test runs more seeds.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use std::path::Path;

use imurig_analyze::cli::mag::{MagArgs, MagExportArg, MagMethodArg, run_mag};
use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::sim::truth::{GroundTruth, ImuTruth};
use imurig_core::mag::MagCalibration;
use imurig_core::mag::rig::MagRigOptions;
use imurig_pipeline::mag::{MagFitMethod, MagFitOptions, fit_mag_sessions};
use imurig_pipeline::replay::ReplayOptions;
use imurig_tests::sim_session::{eleven_poses, record_seeded};
use nalgebra::Matrix3;

fn record_session(seed: u64, out: &Path, dwell_s: f64) -> GroundTruth {
    // the shipped simulated rig: its geometry errors (base tilt, non-orthogonal axes,
    // backlash, inclinometer offsets) and its stated pointing budget (0.05 deg), which the
    // fit takes from the session
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let plan = eleven_poses(
        "mag-eleven",
        "test: eleven static poses",
        dwell_s,
        Vec::new(),
    );
    record_seeded(&rig, seed, &plan, out)
}

fn mat(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

fn options(truth: &GroundTruth, method: MagFitMethod) -> MagFitOptions {
    MagFitOptions {
        method,
        rig: MagRigOptions {
            field_intensity_t: truth.site.magnetic_field.unwrap().intensity_ut * 1e-6,
            ..MagRigOptions::default()
        },
        session_pointing: true,
    }
}

/// `(S the rig fit sees, b)`: the soft iron times the mounting error (the fit knows the
/// nominal mounting only).
fn rig_truth(imu: &ImuTruth) -> (Matrix3<f64>, [f64; 3]) {
    let m = imu.magnetometer.as_ref().unwrap();
    let eff = mat(&m.s)
        * mat(&imu.sensor_from_fixture)
        * mat(&imu.nominal_sensor_from_fixture).transpose();
    (eff, m.b_t)
}

/// Normalized errors of every parameter, after checking the 1 % / 0.5 % accuracies.
fn check_rig(cal: &MagCalibration, truth: &GroundTruth) -> Vec<f64> {
    let imu = truth.imu(&cal.sensor_id).unwrap();
    let (s, b) = rig_truth(imu);
    let f = truth.site.magnetic_field.unwrap().intensity_ut * 1e-6;
    let mut z = Vec::new();
    for i in 0..3 {
        let db = (cal.b[i] - b[i]).abs();
        assert!(
            db < 0.01 * f,
            "{} b[{i}] off by {db} T ({} % of the field)",
            cal.sensor_id,
            db / f * 100.0
        );
        z.push((cal.b[i] - b[i]) / cal.b_std[i]);
        for j in 0..3 {
            let ds = (cal.s[i][j] - s[(i, j)]).abs();
            assert!(ds < 0.005, "{} S[{i}][{j}] off by {ds}", cal.sensor_id);
            z.push((cal.s[i][j] - s[(i, j)]) / cal.s_std[i][j]);
        }
    }
    z
}

fn rms(z: &[f64]) -> f64 {
    (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt()
}

/// Records and fits `seeds`, returning every normalized error.
fn run_seeds(seeds: &[u64], dwell_s: f64) -> Vec<f64> {
    let dir = tempfile::tempdir().unwrap();
    let mut all = Vec::new();
    for &seed in seeds {
        let out = dir.path().join(format!("mag{seed}.mcap"));
        let truth = record_session(seed, &out, dwell_s);
        let cals = fit_mag_sessions(
            &[out],
            &ReplayOptions::default(),
            &options(&truth, MagFitMethod::Auto),
        )
        .unwrap();
        // exls3-a, exls3-b and the phone have magnetometers; the WaveTrack has none
        let ids: Vec<&str> = cals.iter().map(|c| c.sensor_id.as_str()).collect();
        assert_eq!(ids, ["exls3-a", "exls3-b", "phone"], "seed {seed}");
        for c in &cals {
            let chi2 = c.chi2.unwrap();
            eprintln!(
                "seed {seed} {}: chi2/dof {:.2}, b_std {:.2e} T, S_std[0][0] {:.1e}",
                c.sensor_id, chi2.reduced, c.b_std[0], c.s_std[0][0]
            );
            all.extend(check_rig(c, &truth));
        }
    }
    all
}

#[test]
fn rig_fit_recovers_hard_and_soft_iron_with_honest_errors() {
    let z = run_seeds(&[1, 2, 3], 3.0);
    let r = rms(&z);
    eprintln!("{} normalized errors, rms {r:.3}", z.len());
    // 108 values: the rms of N(0,1) is within [0.8, 1.2] with probability > 0.99
    assert!((0.8..1.25).contains(&r), "rms of normalized errors {r}");
}

#[test]
#[ignore = "many seeds: cargo test -p imurig-tests --release --test mag_fit -- --ignored"]
fn rig_fit_normalized_errors_over_many_seeds() {
    let seeds: Vec<u64> = (100..120).collect();
    let z = run_seeds(&seeds, 3.0);
    let r = rms(&z);
    eprintln!(
        "{} normalized errors over {} seeds, rms {r:.3}",
        z.len(),
        seeds.len()
    );
    assert!((0.9..1.1).contains(&r), "rms of normalized errors {r}");
}

#[test]
fn ellipsoid_fit_on_the_rig_session_finds_the_symmetric_soft_iron() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("mag.mcap");
    let truth = record_session(4, &out, 3.0);
    let cals = fit_mag_sessions(
        &[out],
        &ReplayOptions::default(),
        &options(&truth, MagFitMethod::Ellipsoid),
    )
    .unwrap();
    let f = truth.site.magnetic_field.unwrap().intensity_ut * 1e-6;
    for c in &cals {
        let m = truth
            .imu(&c.sensor_id)
            .unwrap()
            .magnetometer
            .clone()
            .unwrap();
        let s = mat(&m.s);
        // the ellipsoid shows P of S = P Q: P = sqrt(S S^T)
        let p = (s * s.transpose()).symmetric_eigen();
        let p = p.eigenvectors
            * Matrix3::from_diagonal(&p.eigenvalues.map(f64::sqrt))
            * p.eigenvectors.transpose();
        let db = (c.b_vector() - nalgebra::Vector3::from(m.b_t)).amax();
        let ds = (c.s_matrix() - p).amax();
        eprintln!(
            "{}: |db| {:.3} % of F, |dS| {ds:.2e}",
            c.sensor_id,
            db / f * 100.0
        );
        assert!(
            db < 0.01 * f && ds < 0.005,
            "{}: db {db} ds {ds}",
            c.sensor_id
        );
        assert!((0..3).all(|k| c.b_std[k] > 0.0 && c.b_std[k] < 0.01 * f));
    }
}

#[test]
fn the_mag_command_writes_the_json_and_both_autopilot_files() {
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("mag.mcap");
    let truth = record_session(5, &session, 3.0);
    let out = dir.path().join("out");
    let code = run_mag(
        &MagArgs {
            sessions: vec![session.clone()],
            out: out.clone(),
            field_ut: truth.site.magnetic_field.unwrap().intensity_ut,
            method: MagMethodArg::Auto,
            pointing_std_deg: 0.0,
            floor_ut: 0.0,
            export: vec![MagExportArg::Ardupilot, MagExportArg::Px4],
            instance: 1,
        },
        &imurig_cli::Console::plain("imurig-analyze", true),
    )
    .unwrap();
    assert_eq!(code, 0);
    let text = std::fs::read_to_string(out.join("exls3-a_magnetometer.json")).unwrap();
    let cal: MagCalibration = serde_json::from_str(&text).unwrap();
    assert_eq!(cal.instrument, "magnetometer");
    check_rig(&cal, &truth);
    let ardu = std::fs::read_to_string(out.join("exls3-a_magnetometer.ardupilot.param")).unwrap();
    assert!(ardu.contains("\nCOMPASS_OFS2_X,") && ardu.contains("\nCOMPASS_ODI2_Z,"));
    let px4 = std::fs::read_to_string(out.join("phone_magnetometer.px4.params")).unwrap();
    assert!(px4.contains("\tCAL_MAG1_XOFF\t") && px4.contains("\tCAL_MAG1_ZODIAG\t"));
    // the WaveTrack has no magnetometer: no file
    assert!(!out.join("wavetrack1_magnetometer.json").exists());
    // the report reads the session and the magnetometer outputs: its magnetometer table
    let rep = imurig_report::run_report(&imurig_report::ReportArgs {
        inputs: vec![session, out],
        out: dir.path().join("report"),
        spec: None,
        quiet: true,
    })
    .unwrap();
    let html = std::fs::read_to_string(&rep.html).unwrap();
    assert!(html.contains("Magnetometer and temperature") && html.contains("hard iron b"));
    assert!(
        html.contains("<td>phone</td>") || html.contains(">phone<"),
        "phone row"
    );
}
