//! End to end, temperature: the same simulated fleet (fixed truth seed, thermal coefficients
//! on) is recorded by the recorder in a chamber at four temperatures (one session per set
//! point), each session is fitted with the rig method, and the temperature model over the
//! sessions recovers the simulator's linear bias and scale coefficients and the quadratic
//! bias coefficients within 10 % and
//! reduces the residual bias over the temperature range at least tenfold against a constant
//! calibration.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::too_many_lines)]

use std::fmt::Write as _;
use std::path::Path;

use imurig_analyze::cli::thermal::{ThermalArgs, ThermalExportArg, run_thermal};
use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::sim::thermal::InstrumentThermal;
use imurig_capture::sim::truth::GroundTruth;
use imurig_core::thermal::ThermalModel;
use imurig_pipeline::FitOptions;
use imurig_pipeline::thermal::fit_thermal_sessions;
use imurig_tests::honesty::{PlanTiming, plan};
use imurig_tests::sim_session::{ideal_geometry_toml, record_seeded};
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

fn record_at(t_c: f64, seed: u64, out: &Path) -> GroundTruth {
    let rig = RigConfig::from_toml_str(&rig_toml(t_c), "thermal.toml").unwrap();
    record_seeded(&rig, seed, &plan(&PlanTiming::quick()), out)
}

/// `(coefficient checks, constant-model rms, thermal-model rms)` of one model.
fn check(m: &ThermalModel, truth: &GroundTruth, log: &mut String) -> (Vec<String>, f64, f64) {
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
        let max_k2 = tc.bias_c2.iter().map(|v| v.abs()).fold(0.0, f64::max);
        if tc.bias_c2[i].abs() > 0.2 * max_k2
            && (k2 - tc.bias_c2[i]).abs() > 0.1 * tc.bias_c2[i].abs()
        {
            fails.push(format!(
                "{} {} bias k2[{i}] {k2} vs {}",
                m.sensor_id, m.instrument, tc.bias_c2[i]
            ));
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
    (fails, rms(&|_| constant), rms(&|t| m.b_at(t)))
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
    let models = fit_thermal_sessions(&paths, &FitOptions::default(), 25.0).unwrap();
    let keys: Vec<String> = models
        .iter()
        .map(|m| format!("{} {}", m.sensor_id, m.instrument))
        .collect();
    // the phone (a text stream) carries no temperature: three sensors, two instruments each
    assert_eq!(models.len(), 6, "{keys:?}");
    let mut log = String::new();
    let mut fails = Vec::new();
    for m in &models {
        assert_eq!(m.temperatures_c.len(), 4);
        let (f, constant, model) = check(m, &truth, &mut log);
        let _ = writeln!(
            log,
            "{} {}: residual bias rms constant {constant:.3e}, model {model:.3e} ({:.0}x)",
            m.sensor_id,
            m.instrument,
            constant / model
        );
        fails.extend(f);
        if constant / model < 10.0 {
            fails.push(format!(
                "{} {}: only {:.1}x",
                m.sensor_id,
                m.instrument,
                constant / model
            ));
        }
    }
    eprintln!("{log}");
    assert!(fails.is_empty(), "{}", fails.join("\n"));

    // the command: JSON per model and both autopilot files
    let out = dir.path().join("tc");
    let code = run_thermal(
        &ThermalArgs {
            sessions: paths.clone(),
            out: out.clone(),
            reference_c: 25.0,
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
