//! End to end, temperature: the same simulated fleet (fixed truth seed, thermal coefficients
//! on) is recorded by the recorder in a chamber at four temperatures (one session per set
//! point), each session is fitted with the rig method, and the temperature model over the
//! sessions recovers the simulator's linear bias and scale coefficients and the quadratic
//! bias coefficients within 10 % and
//! reduces the residual bias over the temperature range at least tenfold against a constant
//! calibration. One more session steps the chamber itself: the plan's `[temperature]` set
//! points, the recorder waiting for the IMUs to settle at each, and the same checks on the
//! temperature points the thermal fit groups within that one session.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use std::fmt::Write as _;
use std::path::Path;

use imurig_analyze::cli::thermal::{ThermalArgs, ThermalExportArg, run_thermal};
use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::sim::SimHandle;
use imurig_capture::sim::thermal::InstrumentThermal;
use imurig_capture::sim::truth::GroundTruth;
use imurig_core::thermal::ThermalModel;
use imurig_pipeline::FitOptions;
use imurig_pipeline::thermal::{DEFAULT_STEP_C, fit_thermal_sessions};
use imurig_tests::honesty::{PlanTiming, plan};
use imurig_tests::sim_session::{
    START_UNIX_S, fast_options, ideal_geometry_toml, record_fast, record_seeded,
};
use nalgebra::Vector3;

const IDS: [&str; 4] = ["exls3-a", "exls3-b", "wavetrack1", "phone"];
const TEMPS: [f64; 4] = [5.0, 20.0, 35.0, 50.0];

fn rig_toml(t_c: f64) -> String {
    // the chamber holds t_c from power-on; the schedule is a table of its own
    let mut s = ideal_geometry_toml(
        SIM_RIG_TOML,
        "truth_seed = 77\n",
        &IDS,
        "[sim.imus.{id}.thermal]\nenabled = true\n",
    );
    let _ = write!(s, "[sim.temperature]\nschedule = [[0.0, {t_c}]]\n");
    s
}

/// Records the quick plan at `t_c` with `seed`; the session starts `seed` hours after the
/// shared test start, so that the chamber sessions have distinct session ids (the thermal
/// fit, like `fit`, refuses a session given twice).
fn record_at(t_c: f64, seed: u64, out: &Path) -> GroundTruth {
    let rig = RigConfig::from_toml_str(&rig_toml(t_c), "thermal.toml").unwrap();
    let plan = plan(&PlanTiming::quick());
    let sim = SimHandle::from_rig(&rig, seed).unwrap();
    let truth = sim.truth().unwrap();
    let mut opts = fast_options(out, &plan.name);
    opts.start_unix_s = Some(START_UNIX_S + 3600 * seed);
    let o = record_fast(&rig, sim, &plan, &opts);
    assert!(o.fault.is_none(), "{:?}", o.fault);
    truth
}

/// What one model's check found.
struct Checked {
    /// Failed coefficient checks.
    fails: Vec<String>,
    /// RMS residual bias over 5..50 deg C of a constant calibration and of the model.
    constant_rms: f64,
    model_rms: f64,
    /// Every quadratic bias coefficient that matters is measured by the data (see
    /// [`quadratic_std`]), so the tenfold reduction can be asked for.
    measurable: bool,
}

/// The standard error of axis `i`'s quadratic bias coefficient: its own where the data chose
/// order 2 or more, else the smallest of the model's other axes at that order (the axes of
/// one instrument share the temperature points and nearly their weights); `None` when no
/// axis has it.
fn quadratic_std(m: &ThermalModel, i: usize) -> Option<f64> {
    let own = |p: &imurig_core::thermal::Poly| p.coeffs_std.get(2).copied();
    own(&m.bias[i]).or_else(|| m.bias.iter().filter_map(own).min_by(f64::total_cmp))
}

/// The quadratic bias coefficient `k2` of axis `i` against the truth (see [`check`]):
/// `Ok(false)` when it matters but the data do not measure it, `Err` when it fails.
fn quadratic_check(
    m: &ThermalModel,
    tc: &InstrumentThermal,
    i: usize,
    k2: f64,
) -> Result<bool, String> {
    let max_k2 = tc.bias_c2.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let sigma2 = quadratic_std(m, i);
    let matters = tc.bias_c2[i].abs() > 0.2 * max_k2;
    let measured = sigma2.is_none_or(|s| tc.bias_c2[i].abs() >= 10.0 * s);
    let off = (k2 - tc.bias_c2[i]).abs();
    // Within 10 %, or 2 standard errors where those are wider: a coefficient measured at 10
    // standard errors has 10 % = 1 standard error, which an unbiased estimate with honest
    // errors misses one time in three.
    let bad = if measured {
        matters && off > (0.1 * tc.bias_c2[i].abs()).max(2.0 * sigma2.unwrap_or(0.0))
    } else {
        off > 4.0 * sigma2.unwrap_or(0.0)
    };
    if bad {
        return Err(format!(
            "{} {} bias k2[{i}] {k2} vs {} (std {sigma2:?}, measured: {measured})",
            m.sensor_id, m.instrument, tc.bias_c2[i]
        ));
    }
    Ok(measured || !matters)
}

/// One model against the truth. Coefficients that matter (at least a fifth of the largest
/// drawn) are required within 10 %. For the quadratic bias coefficients that holds only where
/// the data measure them (the truth at least 10 standard errors), and within 2 standard
/// errors where those are wider than 10 % (between 10 and 20 standard errors); below that (the 10-bit
/// `WaveTrack` gyroscope, whose constant-count windows and bias-drift budget leave its
/// quadratic terms at 2-3 standard errors, chosen or dropped by the order test from one noise
/// draw to the next) the fit must agree with the truth within 4 standard errors instead.
fn check(m: &ThermalModel, truth: &GroundTruth, log: &mut String) -> Checked {
    let imu = truth.imu(&m.sensor_id).unwrap();
    let th = imu.thermal.unwrap();
    let accel = m.instrument == "accelerometer";
    let (tc, ranges): (&InstrumentThermal, _) = if accel {
        (&th.accel, &imu.accel)
    } else {
        (&th.gyro, &imu.gyro)
    };
    let rt = ranges.iter().find(|r| r.label == m.range).unwrap();
    let dt0 = m.reference_c - th.reference_c;
    assert!(
        dt0.abs() < 1e-12,
        "the test fits at the simulator's reference"
    );
    let mut fails = Vec::new();
    let mut measurable = true;
    let max_k1 = tc.bias_c1.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let max_s1 = tc.scale_c1.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for i in 0..3 {
        let b = &m.bias[i];
        let k1 = b.coeffs.get(1).copied().unwrap_or(0.0);
        let s = &m.scale[i];
        let s1 = s.coeffs.get(1).copied().unwrap_or(0.0) / s.coeffs[0];
        let k2 = b.coeffs.get(2).copied().unwrap_or(0.0);
        let k2_std = b.coeffs_std.get(2).copied().unwrap_or(f64::NAN);
        let _ = writeln!(
            log,
            "{} {} axis {i}: k2 {k2:.3e} (truth {:.3e}, std {k2_std:.1e})",
            m.sensor_id, m.instrument, tc.bias_c2[i]
        );
        let _ = writeln!(
            log,
            "{} {} axis {i}: bias order {} k1 {k1:.4e} (truth {:.4e}, std {:.1e}); scale order {} s1 {s1:.3e} (truth {:.3e})",
            m.sensor_id,
            m.instrument,
            b.order,
            tc.bias_c1[i],
            b.coeffs_std.get(1).copied().unwrap_or(0.0),
            s.order,
            tc.scale_c1[i]
        );
        match quadratic_check(m, tc, i, k2) {
            Ok(measured) => measurable &= measured,
            Err(e) => fails.push(e),
        }
        // coefficients that matter (at least a fifth of the largest drawn) within 10 %
        if tc.bias_c1[i].abs() > 0.2 * max_k1
            && (k1 - tc.bias_c1[i]).abs() > 0.1 * tc.bias_c1[i].abs()
        {
            fails.push(format!(
                "{} {} bias k1[{i}] {k1} vs {}",
                m.sensor_id, m.instrument, tc.bias_c1[i]
            ));
        }
        if tc.scale_c1[i].abs() > 0.2 * max_s1
            && (s1 - tc.scale_c1[i]).abs() > 0.1 * tc.scale_c1[i].abs()
        {
            fails.push(format!(
                "{} {} scale s1[{i}] {s1} vs {}",
                m.sensor_id, m.instrument, tc.scale_c1[i]
            ));
        }
    }
    // residual bias over the range: the model against a constant calibration (the mean b)
    let truth_b = |t: f64| {
        let d = t - th.reference_c;
        Vector3::from_fn(|i, _| rt.b[i] + tc.bias_c1[i] * d + tc.bias_c2[i] * d * d)
    };
    let grid: Vec<f64> = (0..=45).map(|k| 5.0 + f64::from(k)).collect();
    let constant = TEMPS.iter().map(|&t| m.b_at(t)).sum::<Vector3<f64>>() / TEMPS.len() as f64;
    let rms = |f: &dyn Fn(f64) -> Vector3<f64>| {
        (grid
            .iter()
            .map(|&t| (truth_b(t) - f(t)).norm_squared())
            .sum::<f64>()
            / grid.len() as f64)
            .sqrt()
    };
    Checked {
        fails,
        constant_rms: rms(&|_| constant),
        model_rms: rms(&|t| m.b_at(t)),
        measurable,
    }
}

/// Checks every model against the truth (coefficients, tenfold residual reduction) and
/// panics with all failures at once.
fn assert_models(models: &[ThermalModel], points: usize, truth: &GroundTruth) {
    let keys: Vec<String> = models
        .iter()
        .map(|m| format!("{} {}", m.sensor_id, m.instrument))
        .collect();
    // the phone (a text stream) carries no temperature: three sensors, two instruments each
    assert_eq!(models.len(), 6, "{keys:?}");
    let mut log = String::new();
    let mut fails = Vec::new();
    for m in models {
        assert_eq!(m.temperatures_c.len(), points, "{}", m.sensor_id);
        let c = check(m, truth, &mut log);
        let gain = c.constant_rms / c.model_rms;
        let _ = writeln!(
            log,
            "{} {}: residual bias rms constant {:.3e}, model {:.3e} ({gain:.0}x; quadratic terms measured: {})",
            m.sensor_id, m.instrument, c.constant_rms, c.model_rms, c.measurable
        );
        fails.extend(c.fails);
        // tenfold where the data measure every term that matters; a model that must leave a
        // term it cannot see still has to improve on the constant calibration
        let want = if c.measurable { 10.0 } else { 2.0 };
        if gain < want {
            fails.push(format!(
                "{} {}: only {gain:.1}x (want {want}x)",
                m.sensor_id, m.instrument
            ));
        }
    }
    eprintln!("{log}");
    assert!(fails.is_empty(), "{}", fails.join("\n"));
}

#[test]
fn chamber_sessions_recover_the_thermal_coefficients() {
    let dir = tempfile::tempdir().unwrap();
    let mut paths = Vec::new();
    let mut truth = None;
    for (k, &t) in TEMPS.iter().enumerate() {
        let p = dir.path().join(format!("chamber{t}.mcap"));
        truth = Some(record_at(t, 10 + k as u64, &p));
        paths.push(p);
    }
    let truth = truth.unwrap();
    let fit = fit_thermal_sessions(&paths, &FitOptions::default(), 25.0, DEFAULT_STEP_C).unwrap();
    assert_eq!(fit.points.len(), 3 * TEMPS.len(), "{:?}", fit.points);
    let models = fit.models;
    assert_models(&models, TEMPS.len(), &truth);

    // the command: JSON per model and both autopilot files
    let out = dir.path().join("tc");
    let code = run_thermal(
        &ThermalArgs {
            sessions: paths.clone(),
            out: out.clone(),
            reference_c: 25.0,
            temperature_step: DEFAULT_STEP_C,
            export: vec![ThermalExportArg::Px4, ThermalExportArg::Ardupilot],
            instance: 0,
        },
        &imurig_cli::Console::plain("imurig-analyze", true),
    )
    .unwrap();
    assert_eq!(code, 0);
    let m = &models[0];
    let name = format!("{}_{}_{}_thermal.json", m.sensor_id, m.instrument, m.range);
    let json = std::fs::read_to_string(out.join(name)).unwrap();
    let back: ThermalModel = serde_json::from_str(&json).unwrap();
    assert_eq!(back.bias.len(), 3);
    let ardu = std::fs::read_to_string(out.join("exls3-a_thermal.ardupilot.param")).unwrap();
    assert!(ardu.contains("\nINS_TCAL1_ACC1_X,") && ardu.contains("\nINS_TCAL1_GYR3_Z,"));
    let px4 = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".px4.params")
        })
        .count();
    assert_eq!(px4, 6);

    check_report(&paths[0], &out, models.len(), dir.path());
}

/// The report over a session and the thermal models in `tc`: the temperature table and one
/// b(T) figure per model (files in plots/, inline in the HTML).
fn check_report(session: &Path, tc: &Path, models: usize, dir: &Path) {
    let rep = dir.join("report");
    let summary = imurig_report::run_report(&imurig_report::ReportArgs {
        inputs: vec![session.to_owned(), tc.to_owned()],
        out: rep,
        spec: None,
        quiet: true,
    })
    .unwrap();
    let html = std::fs::read_to_string(&summary.html).unwrap();
    assert!(
        html.contains("Temperature models"),
        "no temperature section"
    );
    let thermal_svgs: Vec<_> = summary
        .plots
        .iter()
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("thermal_") && n.ends_with(".svg")
        })
        .collect();
    assert_eq!(thermal_svgs.len(), models, "{:?}", summary.plots);
    for p in thermal_svgs {
        let svg = std::fs::read_to_string(p).unwrap();
        assert!(svg.contains("bias b(T)") && svg.contains("temperature [deg C]"));
        assert!(p.with_extension("png").is_file());
    }
    assert!(html.contains(": bias b(T)"));
}

/// The simulated chamber: starts at the first set point, its air ramps at 5 deg C/min and
/// each IMU follows with a 60 s time constant.
const CHAMBER: &str = "ambient_c = 5.0\nchamber_ramp_c_per_min = 5.0\nchamber_lag_s = 60.0\n";

/// The quick eleven-pose plan once per set point of [`TEMPS`] (the plan's `[temperature]`):
/// the recorder commands each set point and waits until the IMUs have settled.
fn chamber_plan() -> imurig_capture::plan::Plan {
    let mut stepped = plan(&PlanTiming::quick());
    stepped.name = "chamber-steps".into();
    stepped.temperature = Some(imurig_capture::plan::TemperaturePlan {
        set_points_c: TEMPS.to_vec(),
        band_c: 0.2,
        stable_s: 60.0,
        near_c: 5.0,
        timeout_s: 3600.0,
    });
    stepped
}

#[test]
fn one_session_stepping_the_chamber_recovers_the_thermal_coefficients() {
    let dir = tempfile::tempdir().unwrap();
    let stepped = chamber_plan();
    let toml = rig_toml(TEMPS[0]).replace(&format!("schedule = [[0.0, {}]]\n", TEMPS[0]), CHAMBER);
    assert!(toml.contains(CHAMBER), "the schedule line was replaced");
    let rig = RigConfig::from_toml_str(&toml, "thermal.toml").unwrap();
    let path = dir.path().join("stepped.mcap");
    let truth = record_seeded(&rig, 21, &stepped, &path);
    let fit = fit_thermal_sessions(
        std::slice::from_ref(&path),
        &FitOptions::default(),
        25.0,
        DEFAULT_STEP_C,
    )
    .unwrap();
    for p in &fit.points {
        eprintln!("{p:?}");
    }
    for n in &fit.notes {
        eprintln!("note: {n}");
    }
    // each sensor with a temperature: one point per set point of 11 static and 12 spin
    // windows, all fitted (the recorder waited for the chamber: no window was recorded
    // during a ramp)
    for id in &IDS[..3] {
        let full: Vec<_> = fit.points.iter().filter(|p| p.sensor_id == *id).collect();
        assert!(full.iter().all(|p| !p.fitted.is_empty()), "{id}: {full:?}");
        assert_eq!(full.len(), TEMPS.len(), "{id}: {full:?}");
        for (p, t) in full.iter().zip(TEMPS) {
            assert!((p.temperature_c - t).abs() < 1.5, "{id}: {p:?}");
            assert_eq!(p.windows, 23, "{id}: {p:?}");
        }
    }
    assert_models(&fit.models, TEMPS.len(), &truth);
}
