//! End to end: the recorder runs an eleven-position plan with gyro spins at two rates on the
//! simulated four-IMU rig (fast mode), writes a session, and the analyzer's `rig` fit of that
//! file recovers every sensor's true `S` and `b` within the uncertainty it reports.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::too_many_lines,
    clippy::needless_range_loop
)]

use std::fmt::Write as _;
use std::time::Instant;

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::{Plan, SpinSpec};
use imurig_capture::record::RecordOutcome;
use imurig_capture::sim::SimHandle;
use imurig_schemas::{EventKind, SessionEvent, SessionReader, topics};
use imurig_tests::sim_session::{self, eleven_poses, fast_options};
use nalgebra::Matrix3;

/// Eleven poses (six faces, five 45-degree tilts), short dwells to keep the debug build
/// quick, spins at 100 and 200 deg/s (both directions) at the six faces.
fn plan() -> Plan {
    let spins = vec![
        SpinSpec {
            rate_dps: Some(100.0),
            rate_fraction: None,
            both_directions: true,
            dwell_s: 4.0,
        },
        SpinSpec {
            rate_dps: Some(200.0),
            rate_fraction: None,
            both_directions: true,
            dwell_s: 4.0,
        },
    ];
    eleven_poses(
        "eleven-position-short",
        "test: eleven poses, spins at two rates",
        5.0,
        spins,
    )
}

/// The simulated rig with ideal geometry (`sim_session::ideal_geometry_toml`): level base,
/// orthogonal axes, no backlash, no inclinometer zero offsets. With these a real rig leaves
/// errors of a few hundredths of a
/// degree that no calibration can see (see `imurig_schemas::rig`), which the fit's white-noise
/// standard errors do not include; the test checks the recorder and the fit at the noise level.
/// The slow bias processes are off too: with them the bias wanders away from the truth's
/// constant `b` by more than the white noise allows over a four-minute session. The rig file
/// states the geometry budget to match: no pointing or spin-axis error, and a frame known to
/// the fork inclinometer's 0.01 deg resolution (homing levels the fork to a quantized reading:
/// uniform within +/-0.005 deg, 1-sigma 0.01 / sqrt(12) = 0.003 deg), which a gyro's
/// misalignment resolves at the white-noise level.
fn ideal_rig() -> RigConfig {
    let ids = ["exls3-a", "exls3-b", "wavetrack1", "phone"];
    let text = sim_session::ideal_geometry_toml(SIM_RIG_TOML, "", &ids, "");
    RigConfig::from_toml_str(&text, "sim-ideal.toml").unwrap()
}

/// Records the short eleven-position plan on `sim` in fast mode, without the quick fit.
fn record_fast(rig: &RigConfig, sim: SimHandle, out: &std::path::Path) -> RecordOutcome {
    sim_session::record_fast(
        rig,
        sim,
        &plan(),
        &fast_options(out, "eleven-position-short"),
    )
}

fn mat(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

// Long on purpose: one recorded session is fitted once and every sensor,
// instrument and parameter is compared with the simulator's truth in turn.
#[test]
fn eleven_position_session_fits_the_simulators_truth() {
    let rig = ideal_rig();
    assert_eq!(rig.imu_specs.len(), 4);
    let sim = SimHandle::from_rig(&rig, 11).unwrap();
    let truth = sim.truth().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eleven.mcap");
    let t = Instant::now();
    let outcome = record_fast(&rig, sim, &out);
    let wall = t.elapsed().as_secs_f64();
    let summary = &outcome.summary;
    eprintln!("{}", summary.render());
    eprintln!(
        "fast mode: {:.1} s of session time in {wall:.1} s wall",
        summary.session_s
    );
    assert!(outcome.fault.is_none(), "{:?}", outcome.fault);
    assert!(outcome.data_lost.is_empty(), "{:?}", outcome.data_lost);
    assert_eq!(summary.steps_run, summary.steps_planned);
    // 11 poses + 2 homes, each reached within tolerance where the inclinometer reads.
    assert_eq!(summary.poses.len(), 13);
    for p in &summary.poses {
        assert!(p.within_tolerance, "{p:?}");
    }

    // The file: events mark every step; 24 spins at two rates, 11 static windows.
    let mut r = SessionReader::open(&out).unwrap();
    assert!(r.truncated().is_none());
    let mut kinds = std::collections::BTreeMap::new();
    let mut rates = std::collections::BTreeSet::new();
    let mut imu_msgs = 0u64;
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == topics::SESSION_EVENTS {
            let ev: SessionEvent = m.decode().unwrap();
            *kinds.entry(format!("{:?}", ev.kind)).or_insert(0) += 1;
            if ev.kind == EventKind::SpinBegin {
                rates.insert((ev.spin_rate_radps.to_degrees().abs() / 10.0).round() as i64);
            }
        } else if m.topic().starts_with("/imu/") && !m.topic().ends_with("mag") {
            imu_msgs += 1;
        }
    }
    assert_eq!(kinds["StaticBegin"], 11, "{kinds:?}");
    assert_eq!(kinds["SpinBegin"], 24, "{kinds:?}");
    assert_eq!(kinds["PoseReached"], 13, "{kinds:?}");
    assert_eq!(kinds["SessionBegin"], 1);
    assert_eq!(kinds["SessionEnd"], 1);
    assert!(!kinds.contains_key("Fault"));
    assert_eq!(rates.into_iter().collect::<Vec<_>>(), vec![10, 20]);
    assert!(imu_msgs > 50_000, "{imu_msgs}");

    // The analyzer's quick fit (rig method) against the truth.
    let report = imurig_pipeline::quick_fit(&out).unwrap();
    assert_eq!(report.fits.len(), 8, "problems: {:?}", report.problems());
    let mut worst: f64 = 0.0;
    let mut failures = Vec::new();
    for f in &report.fits {
        let c = &f.calibration;
        let imu = truth.imu(&c.sensor_id).unwrap();
        let accel = c.units.contains("s^2");
        let rt = if accel {
            imu.accel.iter().find(|r| r.label == c.range)
        } else {
            imu.gyro.iter().find(|r| r.label == c.range)
        }
        .unwrap_or_else(|| panic!("no truth for {} {}", c.sensor_id, c.range));
        // The fit knows only the nominal mounting: it sees S * true_from_nominal.
        let eff = mat(&rt.s)
            * mat(&imu.sensor_from_fixture)
            * mat(&imu.nominal_sensor_from_fixture).transpose();
        let mut line = format!("{} {}:", c.sensor_id, c.range);
        for i in 0..3 {
            for j in 0..3 {
                let z = (c.s[i][j] - eff[(i, j)]) / c.s_std[i][j];
                worst = worst.max(z.abs());
                let _ = write!(line, " S{i}{j} {z:+.1}");
                if z.abs() >= 5.0 {
                    failures.push(format!(
                        "{} {} S[{i}][{j}]: fit {} truth {} std {} ({z:.1} sigma)",
                        c.sensor_id,
                        c.range,
                        c.s[i][j],
                        eff[(i, j)],
                        c.s_std[i][j]
                    ));
                }
            }
            let z = (c.b[i] - rt.b[i]) / c.b_std[i];
            worst = worst.max(z.abs());
            let _ = write!(line, " b{i} {z:+.1}");
            if z.abs() >= 5.0 {
                failures.push(format!(
                    "{} {} b[{i}]: fit {} truth {} std {} ({z:.1} sigma)",
                    c.sensor_id, c.range, c.b[i], rt.b[i], c.b_std[i]
                ));
            }
        }
        eprintln!("{line}");
    }
    eprintln!("largest |fit - truth| = {worst:.2} reported standard errors");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The largest |fit - truth| / allowed over every parameter of every fit, and a line per fit.
/// `S` is compared against `S * M_true * M_nominal^T` (the fit knows only the nominal
/// mounting); the allowance of `S` is its reported (total) standard error; the allowance of
/// `b` is the reported standard error with the sensor's own bias drift over the session in
/// quadrature (the truth's `b` is the constant part; the simulated bias wanders by its
/// instability and random walk, `sqrt(bi^2 + rw^2 T / 3)` for the session mean over `T`
/// seconds: a property of the sensor the rig fit does not model, see analyze's README).
fn worst_normalized(
    report: &imurig_pipeline::pipeline::FitReport,
    truth: &imurig_capture::sim::truth::GroundTruth,
    session_s: f64,
) -> (f64, Vec<String>) {
    let mut worst: f64 = 0.0;
    let mut lines = Vec::new();
    for f in &report.fits {
        let c = &f.calibration;
        let imu = truth.imu(&c.sensor_id).unwrap();
        let accel = c.units.contains("s^2");
        let rt = if accel { &imu.accel } else { &imu.gyro }
            .iter()
            .find(|r| r.label == c.range)
            .unwrap();
        let eff = mat(&rt.s)
            * mat(&imu.sensor_from_fixture)
            * mat(&imu.nominal_sensor_from_fixture).transpose();
        let drift = (rt.bias_instability.powi(2) + rt.random_walk.powi(2) * session_s / 3.0).sqrt();
        let mut line = format!("{} {}:", c.sensor_id, c.range);
        for i in 0..3 {
            for j in 0..3 {
                let z = (c.s[i][j] - eff[(i, j)]) / c.s_std[i][j];
                worst = worst.max(z.abs());
                let _ = write!(line, " S{i}{j} {z:+.1}");
            }
        }
        for i in 0..3 {
            let z = (c.b[i] - rt.b[i]) / c.b_std[i].hypot(drift);
            worst = worst.max(z.abs());
            let _ = write!(line, " b{i} {z:+.1}");
        }
        lines.push(line);
    }
    (worst, lines)
}

/// The rig geometry combined over the session's fits (4 IMUs, accelerometer and gyroscope) is
/// the joint estimate with their shared errors (`imurig_core::fit::geometry_fusion`): every
/// parameter within 4 of its standard errors of the simulator's truth, each standard error
/// no wider than the covariance intersection's (the joint estimate is the best combination;
/// the intersection only bounds it), and the observable parameters to better than 0.005 deg.
fn joint_geometry_is_within_its_errors(
    report: &imurig_pipeline::pipeline::FitReport,
    truth: &imurig_capture::sim::truth::GroundTruth,
) {
    use imurig_core::fit::geometry_fusion::GeometryFusion;
    use imurig_core::fit::rig_geometry::GEOMETRY_NAMES;
    let g = imurig_tests::honesty::geometry_truth_rad(truth).unwrap();
    let mut fusion = GeometryFusion::default();
    for f in &report.fits {
        let e = f.calibration.rig_geometry.as_ref().unwrap();
        assert!(!e.shared_errors.is_empty(), "{:?}: no shared errors", f.key);
        assert!(
            e.rig.is_some(),
            "{:?}: the session's rig is not named",
            f.key
        );
        assert!(fusion.add(e));
    }
    let joint = fusion.result().unwrap();
    let ci = fusion.intersection().unwrap();
    assert!(joint.joint && !ci.joint);
    assert_eq!(joint.fits, report.fits.len());
    for (i, name) in GEOMETRY_NAMES.iter().enumerate() {
        let err = joint.value_rad[i] - g[i];
        let z = err / joint.std_rad[i];
        eprintln!(
            "joint geometry {name}: {:+.4} deg off, std {:.4} deg (CI {:.4}), z {z:+.2}",
            err.to_degrees(),
            joint.std_rad[i].to_degrees(),
            ci.std_rad[i].to_degrees()
        );
        assert!(z.abs() < 4.0, "{name}: z {z:.2}");
        assert!(
            joint.std_rad[i] <= ci.std_rad[i] * 1.000_001,
            "{name}: joint std {} above the intersection's {}",
            joint.std_rad[i],
            ci.std_rad[i]
        );
        // inclinometer y: a rotation about fixture y common to every reference, no pose sees it
        if name != &"inclinometer_y" {
            assert!(err.to_degrees().abs() < 0.005, "{name}: {err}");
        }
    }
}

/// The same session on the simulated rig as shipped (`sim.toml`: base tilt, inclinometer zero
/// offsets and axis non-orthogonalities drawn from its `[geometry]` tolerances, backlash,
/// 0.1 deg mounting errors, bias drift). The rig's geometry errors are a few hundredths of a
/// degree, ~100 times the white-noise standard errors; the recorder writes the rig's geometry
/// budget (inclinometer 0.03 deg, spin axis 0.06 deg, non-orthogonality 0.03 deg, pointing
/// 0.005 deg, no further frame term) into the session and the fit maps it through every
/// window's joint angles (docs/NOISE.md, "Rig geometry"), so every parameter must land within
/// 4 reported (total) standard errors. Without the budget the same fit is off by tens of
/// standard errors.
// Long on purpose: one recording is fitted with and without the geometry budget and both
// fits are checked against the truth; splitting would record the session twice.
#[test]
fn eleven_position_on_the_shipped_rig_is_within_the_total_uncertainty() {
    use imurig_pipeline::pipeline::{FitOptions, GeometryOverride, fit_sessions};
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 11).unwrap();
    let truth = sim.truth().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("shipped.mcap");
    let o = record_fast(&rig, sim, &out);
    assert!(o.fault.is_none());
    let session_s = o.summary.session_s;

    // The session states the rig's geometry budget and its spin-marker policy (keys added in
    // format 1.1; the recorder writes 2.0, which keeps them).
    let r = SessionReader::open(&out).unwrap();
    assert_eq!(r.format_version().to_string(), "2.0");
    let geo = r.rig_geometry().unwrap();
    assert_eq!(geo.frame_std_deg, Some(0.0));
    assert_eq!(geo.spin_axis_std_deg, Some(0.06));
    assert_eq!(geo.pointing_std_deg, Some(0.005));
    assert_eq!(geo.inclinometer_accuracy_deg, Some(0.03));
    assert_eq!(geo.non_orthogonality_std_deg, Some(0.03));
    assert_eq!(geo.spin_settled_s, Some(rig.motion.spin_settle_s));

    let report = imurig_pipeline::quick_fit(&out).unwrap();
    assert_eq!(report.fits.len(), 8, "problems: {:?}", report.problems());
    let (worst, lines) = worst_normalized(&report, &truth, session_s);
    for l in &lines {
        eprintln!("{l}");
    }
    let (mut max_ds, mut max_db_a, mut max_db_g) = (0.0f64, 0.0f64, 0.0f64);
    for f in &report.fits {
        let c = &f.calibration;
        let imu = truth.imu(&c.sensor_id).unwrap();
        let accel = c.units.contains("s^2");
        let rt = if accel { &imu.accel } else { &imu.gyro }
            .iter()
            .find(|r| r.label == c.range)
            .unwrap();
        let eff = mat(&rt.s)
            * mat(&imu.sensor_from_fixture)
            * mat(&imu.nominal_sensor_from_fixture).transpose();
        let (sys, stat) = (c.s_std_sys.unwrap(), c.s_std_stat.unwrap());
        for i in 0..3 {
            for j in 0..3 {
                max_ds = max_ds.max((c.s[i][j] - eff[(i, j)]).abs());
                // total^2 = stat^2 + sys^2.
                let t = stat[i][j].hypot(sys[i][j]);
                assert!((t - c.s_std[i][j]).abs() <= 1e-9 * c.s_std[i][j], "{t}");
            }
            let d = (c.b[i] - rt.b[i]).abs();
            if accel {
                max_db_a = max_db_a.max(d);
            } else {
                max_db_g = max_db_g.max(d);
            }
        }
        // The systematic part is the rig geometry's (no further frame term): what of it no
        // pose can see stays in `S` (the inclinometer's offset about fixture y at least, a
        // rotation common to every reference), what the poses see is mostly taken out (about
        // fixture x: the X zero shows at Y = +-90 deg), and no entry carries more than all
        // the priors together (inclinometer 0.03, spin axis 0.06, two non-orthogonalities
        // 0.03 deg) times the row's scale.
        // The spin axis is one of the geometry parameters: no separate tilt estimate.
        assert!(
            c.spin_axis_tilt.is_none(),
            "a second model of the spin axis"
        );
        assert!(c.rig_geometry.is_some(), "no geometry estimate");
        let most = [0.03f64, 0.06, 0.03, 0.03]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt()
            .to_radians();
        let mut largest = 0.0f64;
        for i in 0..3 {
            for j in (0..3).filter(|&j| j != i) {
                let scale = c.s[i][i].abs();
                largest = largest.max(sys[i][j] / scale);
                assert!(
                    sys[i][j] < most * scale,
                    "{} {} S_std_sys[{i}][{j}] {}",
                    c.sensor_id,
                    c.range,
                    sys[i][j]
                );
            }
            // A rotation leaves scales alone to first order: the diagonal gets much less.
            assert!(
                sys[i][i] < 0.25 * most,
                "{} {} diagonal S_std_sys[{i}][{i}] {}",
                c.sensor_id,
                c.range,
                sys[i][i]
            );
        }
        assert!(
            largest > 0.01f64.to_radians(),
            "{} {}: no off-diagonal carries the unobservable geometry ({largest})",
            c.sensor_id,
            c.range
        );
    }
    eprintln!(
        "shipped rig: max |dS| {max_ds:.2e}, max |db| accel {max_db_a:.2e} m/s^2, gyro {max_db_g:.2e} rad/s; largest error {worst:.2} total standard errors"
    );
    // The rig's geometry is drawn from its tolerances (1-sigma up to 0.06 deg, 1e-3 rad):
    // up to about 3e-3 in S, 1.5 mg in accel b, 0.03 deg/s in gyro b.
    assert!(max_ds < 3e-3, "{max_ds}");
    assert!(max_db_a < 0.015, "{max_db_a}");
    assert!(max_db_g < 5e-4, "{max_db_g}");
    assert!(
        worst < 4.0,
        "largest error {worst:.2} total standard errors:\n{}",
        lines.join("\n")
    );
    joint_geometry_is_within_its_errors(&report, &truth);

    // The same fit without the geometry budget: the white-noise errors are dishonest.
    let zero = FitOptions {
        geometry: GeometryOverride {
            frame_std_deg: Some(0.0),
            spin_axis_std_deg: Some(0.0),
            pointing_std_deg: Some(0.0),
            run_pointing_std_deg: Some(0.0),
            inclinometer_accuracy_deg: Some(0.0),
            non_orthogonality_std_deg: Some(0.0),
            z_rate_std_ppm: None,
        },
        ..FitOptions::default()
    };
    let bare = fit_sessions(&[out], &zero).unwrap();
    let (bare_worst, _) = worst_normalized(&bare, &truth, session_s);
    eprintln!("without the geometry budget: largest error {bare_worst:.1} standard errors");
    assert!(bare_worst > 20.0, "{bare_worst}");
}

/// The report made from a session file fits it as `fit` does: the same windows, contexts,
/// geometry budget and bias drift (the simulated IMUs state datasheet drift), so the pooled
/// calibration it writes for a one-session group is `fit`'s, uncertainties included.
#[test]
fn the_report_of_a_session_file_fits_it_as_fit_does() {
    use imurig_pipeline::pipeline::{FitOptions, fit_sessions};
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    let sim = SimHandle::from_rig(&rig, 12).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("one.mcap");
    let o = record_fast(&rig, sim, &path);
    assert!(o.fault.is_none());
    let out = dir.path().join("report");
    imurig_report::run_report(&imurig_report::ReportArgs {
        inputs: vec![path.clone()],
        out: out.clone(),
        spec: None,
        quiet: true,
    })
    .unwrap();
    let fits = fit_sessions(std::slice::from_ref(&path), &FitOptions::default()).unwrap();
    let mut compared = 0;
    for f in &fits.fits {
        let c = &f.calibration;
        let inst = serde_json::to_value(c.instrument).unwrap();
        let name = format!(
            "{}_{}_{}.json",
            c.sensor_id,
            inst.as_str().unwrap(),
            c.range
        );
        let text = std::fs::read_to_string(out.join("fits").join(&name))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let r: imurig_core::fit::Calibration = serde_json::from_str(&text).unwrap();
        let rel = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-15;
        for i in 0..3 {
            assert!(
                rel(r.b_std[i], c.b_std[i]),
                "{name} b_std {} vs {}",
                r.b_std[i],
                c.b_std[i]
            );
            for j in 0..3 {
                assert!(
                    rel(r.s[i][j], c.s[i][j]),
                    "{name} S {} vs {}",
                    r.s[i][j],
                    c.s[i][j]
                );
                assert!(
                    rel(r.s_std[i][j], c.s_std[i][j]),
                    "{name} S_std {} vs {}",
                    r.s_std[i][j],
                    c.s_std[i][j]
                );
            }
        }
        compared += 1;
    }
    assert_eq!(compared, fits.fits.len());
    assert!(compared >= 8, "{compared}");
    report_shows_the_joint_geometry(&out, &fits);
}

/// The report shows the rig's geometry from its own fits, jointly (as fit's calibrations
/// combine): the same estimate, row by row, in the HTML, the Markdown and the CSV table.
fn report_shows_the_joint_geometry(
    out: &std::path::Path,
    fits: &imurig_pipeline::pipeline::FitReport,
) {
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let joint = imurig_core::fit::rig_geometry::GeometryEstimate::fuse(
        &fits
            .fits
            .iter()
            .filter_map(|f| f.calibration.rig_geometry.as_ref())
            .collect::<Vec<_>>(),
    )
    .unwrap();
    assert!(joint.joint);
    assert!(
        html.contains(&format!(
            "Estimated jointly from {} fit(s)",
            fits.fits.len()
        )),
        "no joint geometry in the report:\n{}",
        html.lines()
            .filter(|l| l.contains("eometry") || l.contains("inclinometer"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    for (i, name) in imurig_core::fit::rig_geometry::GEOMETRY_NAMES
        .iter()
        .enumerate()
    {
        let md_deg = |v: f64| v.to_degrees() * 1e3;
        let cell = format!(
            "{:+.2} +/- {:.2}",
            md_deg(joint.value_rad[i]),
            md_deg(joint.std_rad[i])
        );
        assert!(
            html.lines().any(|l| l.contains(name) && l.contains(&cell)),
            "{name}: {cell} not in the report"
        );
        // the same table in report.md and tables/ (CSV)
        for file in ["report.md", "tables/rig_geometry_errors.csv"] {
            let text = std::fs::read_to_string(out.join(file)).unwrap();
            assert!(
                text.lines().any(|l| l.contains(name) && l.contains(&cell)),
                "{name}: {cell} not in {file}"
            );
        }
    }
}
