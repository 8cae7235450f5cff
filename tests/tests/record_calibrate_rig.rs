//! Rig self-calibration on the simulator: the thesis's repeated relative moves, measured
//! with the fork inclinometer, recover the simulator's true counts per degree (which differ
//! from the rig file's) within the inclinometer-limited uncertainty, and `--write` puts
//! them into the rig file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::time::Duration;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::record::calibrate::{calibrate_rig, render, write_counts_per_degree};
use imurig_capture::rig_io::RigDrivers;
use imurig_capture::sim::SimHandle;

#[test]
fn calibrate_rig_recovers_true_counts_per_degree() {
    let truth = [("x", 1349.5), ("y", 1362.25)];
    let text = format!(
        "{SIM_RIG_TOML}\n[sim.axes.x]\ntrue_counts_per_deg = {}\n[sim.axes.y]\ntrue_counts_per_deg = {}\n",
        truth[0].1, truth[1].1
    );
    let rig = RigConfig::from_toml_str(&text, "sim-cal.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 21).unwrap();
    let mut drivers = RigDrivers::open_sim(&rig, &sim, None).unwrap();
    let results = calibrate_rig(&rig, &mut drivers, Duration::ZERO).unwrap();
    eprintln!("{}", render(&results));
    assert_eq!(results.len(), 2);
    for (r, (axis, want)) in results.iter().zip(truth) {
        assert_eq!(r.axis, axis);
        assert_eq!(r.moves.len(), 30);
        assert!((r.configured - 1357.2).abs() < 1e-9);
        // 0.01 deg resolution and 0.004 deg noise over moves of 0.7..7.4 deg: about 1 count/deg.
        assert!(r.std_error > 0.0 && r.std_error < 2.0, "{r:?}");
        let z = (r.counts_per_degree - want) / r.std_error;
        assert!(
            z.abs() < 4.0,
            "axis {axis}: measured {} +/- {}, true {want} ({z:.1} sigma)",
            r.counts_per_degree,
            r.std_error
        );
    }
    // The drives are left disabled.
    for axis in ["x", "y", "z"] {
        assert!(!sim.lock().unwrap().drive(axis).unwrap().motor.enabled);
    }
    // Writing the result into the file keeps everything else.
    let values: Vec<(&str, f64, f64)> = results
        .iter()
        .map(|r| (r.axis.as_str(), r.counts_per_degree, r.std_error))
        .collect();
    let updated = write_counts_per_degree(&text, &values).unwrap();
    let cfg = RigConfig::from_toml_str(&updated, "updated.toml").unwrap();
    assert!((cfg.axes.x.counts_per_degree() - results[0].counts_per_degree).abs() < 1e-3);
    assert!((cfg.axes.y.counts_per_degree() - results[1].counts_per_degree).abs() < 1e-3);
    assert_eq!(cfg.imu_specs.len(), 4);
    assert!(updated.contains("# A faster profile than the thesis scripts"));
}

/// Gyro diag `S` error of `exls3-a` (largest |fit - truth| over the diagonal) on a session
/// recorded with `rig_text` on a simulator whose Z gear is 1.16 % off (`sim_text`), the
/// quick honesty plan with `z_rate` as its `[z_rate]` step; with the run summary's warnings.
fn gyro_diag_error(
    rig_text: &str,
    sim_text: &str,
    z_rate: Option<imurig_capture::plan::ZRatePlan>,
    dir: &std::path::Path,
) -> (f64, Vec<String>) {
    use imurig_capture::record::{RecordOptions, RigSource, record};
    use imurig_pipeline::pipeline::{FitOptions, fit_sessions};
    use imurig_tests::honesty::{PlanTiming, plan};
    let rig = RigConfig::from_toml_str(rig_text, "rec.toml").unwrap();
    let sim_rig = RigConfig::from_toml_str(sim_text, "sim.toml").unwrap();
    let sim = SimHandle::from_rig(&sim_rig, 23).unwrap();
    let truth = sim.truth().unwrap();
    let out = dir.join("z.mcap");
    let mut opts = RecordOptions::new(&out, "z-check");
    opts.progress = false;
    opts.quick_fit = false;
    opts.start_unix_s = Some(1_800_000_000);
    let src = RigSource::Sim {
        handle: sim,
        realtime: false,
    };
    let mut plan = plan(&PlanTiming::quick());
    plan.z_rate = z_rate;
    let outcome = record(&rig, &plan, src, &opts).unwrap();
    let report = fit_sessions(std::slice::from_ref(&out), &FitOptions::default()).unwrap();
    let f = report
        .fits
        .iter()
        .find(|f| {
            f.calibration.sensor_id == "exls3-a"
                && f.calibration.instrument == imurig_core::Instrument::Gyroscope
        })
        .unwrap();
    if let Some(t) = f.calibration.spin_axis_tilt {
        eprintln!(
            "fitted spin-axis tilt e1 {:+.4} +/- {:.4} deg, e2 {:+.4} +/- {:.4} deg; truth: base tilt {:?} deg, fork inclinometer offset {:?} deg",
            t.tilt_rad[0].to_degrees(),
            t.std_rad[0].to_degrees(),
            t.tilt_rad[1].to_degrees(),
            t.std_rad[1].to_degrees(),
            truth.rig.base_tilt_deg,
            truth.rig.inclinometer_offsets_deg.get("fork")
        );
    }
    let imu = truth.imu("exls3-a").unwrap();
    let rt = imu
        .gyro
        .iter()
        .find(|r| r.label == f.calibration.range)
        .unwrap();
    let m = |a: &[[f64; 3]; 3]| nalgebra::Matrix3::from_fn(|i, j| a[i][j]);
    let eff =
        m(&rt.s) * m(&imu.sensor_from_fixture) * m(&imu.nominal_sensor_from_fixture).transpose();
    let worst = (0..3)
        .map(|i| (f.calibration.s[i][i] - eff[(i, i)]).abs())
        .fold(0.0, f64::max);
    (worst, outcome.summary.warnings)
}

/// The Z gear ratio 1.16 % off the rig file (the original rig's X/Y error): the gyro transfer
/// from inclinometer-measured X moves to whole Z turns, after aligning the Z turns' axis with
/// the X moves', recovers the true counts per degree (the issue asks for 20 ppm; the default
/// procedure's standard error is about 7 ppm, the bench `z_rate` has its spread over 20 rigs;
/// the test asserts 3.5 standard errors and 25 ppm). A session recorded with the measured
/// value written into the rig file then has its gyro diagonal `S` within 50 ppm of the
/// truth; with the file's nominal ratio it is off by the gear error.
#[test]
fn calibrate_z_recovers_the_true_gear_ratio() {
    use imurig_capture::record::calibrate::calibrate_z;
    use imurig_capture::record::calibrate::z_rate::ZRateOptions;
    let text = format!("{SIM_RIG_TOML}\n[sim.axes.z]\ngear_error_ppm = 11600.0\n");
    let rig = RigConfig::from_toml_str(&text, "sim-z.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 22).unwrap();
    let truth = sim.truth().unwrap();
    let true_cpd = truth.rig.axes["z"].true_counts_per_deg;
    let configured = rig.axes.z.counts_per_degree();
    assert!((true_cpd / configured - 1.0116).abs() < 1e-9);
    let mut drivers = RigDrivers::open_sim(&rig, &sim, None).unwrap();
    let r = calibrate_z(&rig, &mut drivers, &ZRateOptions::default()).unwrap();
    eprint!("{}", r.render());
    eprintln!("per IMU {:?}", r.per_imu);
    let ppm = (r.counts_per_degree / true_cpd - 1.0) * 1e6;
    let std_ppm = r.std_error / true_cpd * 1e6;
    eprintln!("error {ppm:+.1} ppm, std {std_ppm:.1} ppm");
    assert_eq!(r.imus.len(), 4);
    assert!(ppm.abs() < 25.0, "{ppm} ppm");
    assert!(std_ppm > 1.0 && std_ppm < 15.0, "{r:?}");
    // The alignment brought the Z turns' axis closer to the X moves'.
    let (Some(before), Some(after)) = r.misalignment_rad else {
        panic!("no misalignment reported: {r:?}");
    };
    assert!(after < 0.5 * before, "{before} -> {after} rad");
    assert!((ppm / std_ppm).abs() < 3.5, "{ppm} +/- {std_ppm} ppm");
    for axis in ["x", "y", "z"] {
        assert!(!sim.lock().unwrap().drive(axis).unwrap().motor.enabled);
    }
    // Without and with the calibration (the file's Z counts per degree, as --write puts it).
    let dir = tempfile::tempdir().unwrap();
    let (without, _) = gyro_diag_error(&text, &text, None, dir.path());
    let written =
        write_counts_per_degree(&text, &[("z", r.counts_per_degree, r.std_error)]).unwrap();
    // The simulator keeps its truth: the file's nominal value plus the gear error.
    let sim_text = format!("{SIM_RIG_TOML}\n[sim.axes.z]\ntrue_counts_per_deg = {true_cpd}\n");
    let (with, _) = gyro_diag_error(&written, &sim_text, None, dir.path());
    eprintln!(
        "exls3-a gyro diag S error: {:.0} ppm with the nominal Z ratio, {:.0} ppm with the calibrated one",
        without * 1e6,
        with * 1e6
    );
    assert!(without > 0.01, "{without}");
    assert!(with < 5e-5, "{with}");
}

/// The plan's `[z_rate]` step on the same 1.16 % gear error: the recorder measures the Z
/// ratio right after homing (`calibrate-rig`'s default procedure), commands the spins with it and writes `imurig.z_rate`; the fit of that one
/// session, with the rig file's nominal ratio untouched, has its gyro diagonal `S` within
/// 50 ppm of the truth.
#[test]
fn the_plan_step_measures_the_z_ratio_and_the_spins_use_it() {
    use imurig_capture::plan::ZRatePlan;
    let text = format!("{SIM_RIG_TOML}\n[sim.axes.z]\ngear_error_ppm = 11600.0\n");
    let dir = tempfile::tempdir().unwrap();
    let (with, warnings) = gyro_diag_error(&text, &text, Some(ZRatePlan::default()), dir.path());
    // The rig file's nominal ratio is 1.16 % off the measured one: the summary says so.
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("z ratio: the rig file's 159.2889 counts/deg is +11")),
        "{warnings:?}"
    );
    let reader = imurig_schemas::SessionReader::open(dir.path().join("z.mcap")).unwrap();
    let z = reader.z_rate().unwrap().expect("an imurig.z_rate record");
    let rig = RigConfig::from_toml_str(&text, "sim-z.toml").unwrap();
    let true_cpd = rig.axes.z.counts_per_degree() * 1.0116;
    let ppm = (z.counts_per_degree / true_cpd - 1.0) * 1e6;
    eprintln!(
        "plan step: {:.4} counts/deg ({ppm:+.1} ppm vs truth, std {:.1} ppm); exls3-a gyro diag S error {:.0} ppm",
        z.counts_per_degree,
        z.std_ppm,
        with * 1e6
    );
    assert!((z.configured - rig.axes.z.counts_per_degree()).abs() < 1e-9);
    assert_eq!(z.imus.len(), 4);
    assert!(ppm.abs() < 25.0, "{ppm} ppm");
    assert!(
        (ppm / z.std_ppm).abs() < 3.5,
        "{ppm} ppm, std {}",
        z.std_ppm
    );
    assert!(z.std_ppm > 1.0 && z.std_ppm < 15.0, "{z:?}");
    // The fit takes the measurement's uncertainty, not the rig file's.
    let g = reader.rig_geometry().unwrap();
    assert_eq!(g.z_rate_std_ppm, Some(z.std_ppm));
    // The certificate shows the measured value next to the file's nominal one.
    let (_, rows) = imurig_report::certificate::rig_state(&reader).unwrap();
    let row = rows
        .iter()
        .find(|(k, _)| k.starts_with("axis z: counts per degree measured"))
        .expect("a measured Z row");
    assert!(
        row.1
            .starts_with(&format!("{:.4} +/-", z.counts_per_degree))
            && row.1.contains(&format!(
                "{:+.0} ppm from the file's",
                (z.counts_per_degree / z.configured - 1.0) * 1e6
            )),
        "{row:?}"
    );
    assert!(with < 5e-5, "{with}");
    // The gyroscope fits carry the session's measurement, and the report, which reads only
    // fit results, shows it against the rig file's with the warning.
    let fits = imurig_pipeline::pipeline::fit_sessions(
        &[dir.path().join("z.mcap")],
        &imurig_pipeline::pipeline::FitOptions::default(),
    )
    .unwrap();
    let given: imurig_report::given::GivenCalibrations =
        fits.fits.iter().map(|f| f.calibration.clone()).collect();
    for f in &fits.fits {
        let gyro = f.calibration.instrument == imurig_core::Instrument::Gyroscope;
        assert_eq!(f.calibration.z_rate.len(), usize::from(gyro), "{:?}", f.key);
    }
    let (_, geometry) = given.into_parts();
    assert_eq!(
        geometry.z_rate.len(),
        1,
        "one session, however many gyroscopes"
    );
    let section = imurig_report::rig_geometry::section_checked(
        &geometry,
        &imurig_core::fit::rig::RigOptions::default(),
    )
    .expect("a rig geometry section");
    assert!(
        section
            .intro
            .contains("1 session(s) measured a Z counts per degree"),
        "{}",
        section.intro
    );
    let part = section
        .parts
        .iter()
        .find(|p| p.id == "rig-z-rate")
        .expect("the Z part");
    let row = &part.tables[0].rows[0];
    assert!(
        row[1].starts_with(&format!("{:.4} +/-", z.counts_per_degree)) && row[3].starts_with("+11"),
        "{row:?}"
    );
}
