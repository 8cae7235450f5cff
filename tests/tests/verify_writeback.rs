//! Close the loop on the simulated rig, through the real recorder and analyzer code: record
//! the eleven-position plan, fit it, write the calibrations into the IRF1 sensors (read back
//! bit for bit, stored, applied on board), record the `verify` plan (poses and spin rates the
//! calibration never saw) and verify out of sample. A write corrupted in transit is caught by
//! the read-back and nothing is recorded.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::Plan;
use imurig_capture::record::{RecordOptions, RigSource, record};
use imurig_capture::sim::SimHandle;
use imurig_capture::write_cal::load_fits;
use imurig_pipeline::fit_sessions;
use imurig_pipeline::output::write_outputs;
use imurig_pipeline::pipeline::FitOptions;
use imurig_pipeline::verify::{PASS_SIGMA, onboard_applied, read_calibrations, verify_all};
use imurig_schemas::SessionReader;
use imurig_schemas::metadata::names;

/// The IMUs that speak IRF1 (and so store a calibration) on the built-in simulated rig.
const IRF1: [&str; 3] = ["exls3-a", "exls3-b", "wavetrack1"];

fn record_plan(rig: &RigConfig, seed: u64, plan: &str, out: &Path, write_cal: &[PathBuf]) {
    let mut opts = RecordOptions::new(out, plan);
    opts.progress = false;
    opts.quick_fit = false;
    opts.start_unix_s = Some(1_800_000_000);
    opts.write_cal = load_fits(write_cal, rig).unwrap();
    let outcome = record(
        rig,
        &Plan::resolve(plan).unwrap(),
        RigSource::Sim {
            handle: SimHandle::from_rig(rig, seed).unwrap(),
            realtime: false,
        },
        &opts,
    )
    .unwrap();
    assert!(outcome.fault.is_none(), "{:?}", outcome.fault);
}

fn fit_into(session: &Path, dir: &Path) {
    let report = fit_sessions(&[session.to_path_buf()], &FitOptions::default()).unwrap();
    assert_eq!(report.fits.len(), 8, "{:?}", report.problems());
    write_outputs(&report, dir).unwrap();
}

fn irf1_fits(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy().into_owned();
            p.extension().is_some_and(|x| x == "json")
                && IRF1.iter().any(|s| n.starts_with(&format!("{s}_")))
        })
        .collect();
    v.sort();
    v
}

#[test]
fn calibrations_written_on_board_verify_out_of_sample() {
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cal_session = dir.path().join("cal.mcap");
    let cal_dir = dir.path().join("cal");
    record_plan(&rig, 21, "eleven-position", &cal_session, &[]);
    fit_into(&cal_session, &cal_dir);
    let writes = irf1_fits(&cal_dir);
    assert_eq!(writes.len(), 6);

    let ver_session = dir.path().join("ver.mcap");
    let ver_dir = dir.path().join("ver");
    record_plan(&rig, 21, "verify", &ver_session, &writes);
    let r = SessionReader::open(&ver_session).unwrap();
    let onboard = r.metadata(names::ONBOARD_CALIBRATION).unwrap().clone();
    for s in IRF1 {
        assert_eq!(onboard[s], "2g,250dps", "{onboard:?}");
    }
    assert!(!onboard.contains_key("phone"));
    fit_into(&ver_session, &ver_dir);

    let applied = onboard_applied(std::slice::from_ref(&ver_session)).unwrap();
    let (rows, missing) = verify_all(
        &read_calibrations(&cal_dir).unwrap(),
        &read_calibrations(&ver_dir).unwrap(),
        &applied,
    );
    assert!(missing.is_empty(), "{missing:?}");
    assert_eq!(rows.len(), 8);
    let mut zs = Vec::new();
    for r in &rows {
        eprintln!(
            "{} {} {}: on board {}, percent error {:?}, max |z| {:.2}",
            r.sensor_id,
            r.instrument,
            r.range,
            r.onboard,
            r.percent_error.map(|c| (c.value * 1e3).round() / 1e3),
            r.max_abs_z
        );
        assert_eq!(r.onboard, IRF1.contains(&r.sensor_id.as_str()));
        // The on-board correction removed the raw errors: the calibrated output is within a
        // few hundredths of a percent of the truth (raw scale errors are up to several %).
        for c in &r.percent_error {
            assert!(c.value.abs() < 0.5, "{r:?}");
        }
        if r.onboard {
            assert!(
                r.pass,
                "{} {}: max |z| {} > {PASS_SIGMA}",
                r.sensor_id, r.range, r.max_abs_z
            );
            for c in r
                .percent_error
                .iter()
                .chain(&r.misalignment_mrad)
                .chain(&r.bias)
            {
                zs.push(c.z);
            }
        }
    }
    // Out of sample, the normalized errors of the healthy sensors have no more spread than
    // the fits predict (1 when the uncertainty is exact; the frame error both runs share
    // makes it smaller).
    let rms = (zs.iter().map(|z| z * z).sum::<f64>() / zs.len() as f64).sqrt();
    eprintln!(
        "RMS normalized verification error over {} values: {rms:.2}",
        zs.len()
    );
    assert!(rms < 1.3, "{rms}");
}

#[test]
fn a_write_corrupted_in_transit_is_caught_by_the_read_back() {
    let text = format!("{SIM_RIG_TOML}\n[sim.faults]\ncal_write_corruptions = [\"exls3-b\"]\n");
    let rig = RigConfig::from_toml_str(&text, "sim-corrupt.toml").unwrap();
    let dir = tempfile::tempdir().unwrap();
    let fit = dir.path().join("exls3-b_accelerometer_2g.json");
    std::fs::write(
        &fit,
        r#"{"sensor_id": "exls3-b", "instrument": "accelerometer", "range": "2g",
            "units": "m/s^2", "C": [[1.01, 0.002, 0], [0, 0.99, 0], [0, 0, 1.0]],
            "b": [0.05, -0.02, 0.1]}"#,
    )
    .unwrap();
    let out = dir.path().join("ver.mcap");
    let mut opts = RecordOptions::new(&out, "verify");
    opts.progress = false;
    opts.quick_fit = false;
    opts.write_cal = load_fits(&[fit], &rig).unwrap();
    let err = record(
        &rig,
        &Plan::resolve("verify").unwrap(),
        RigSource::Sim {
            handle: SimHandle::from_rig(&rig, 3).unwrap(),
            realtime: false,
        },
        &opts,
    )
    .expect_err("the corrupted register must be caught");
    let text = err.to_string();
    assert!(
        text.contains("exls3-b") && text.contains("read-back"),
        "{text}"
    );
    assert!(text.contains("register 0"), "{text}");
    assert!(
        !out.exists(),
        "nothing is recorded after a failed write-back"
    );
}
