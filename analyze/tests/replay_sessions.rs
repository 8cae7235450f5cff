//! Replay of generated sessions: truth recovered within the reported uncertainty (rig method,
//! pooled over two sessions), event windows found and trimmed, dropped samples counted and
//! flagged, and the signal fallback for sessions without events.

#![allow(clippy::expect_used)] // test helpers outside #[test] functions

mod common;

use std::path::PathBuf;

use common::{Drop, POSES, SPIN_POSES, SPIN_RATES_DPS, SessionSpec, write_session};
use imurig_core::Instrument;
use imurig_core::segment::WindowKind;
use imurig_pipeline::pipeline::{FitOptions, fit_sessions};
use imurig_pipeline::replay::{ReplayOptions, SegmentationUsed, WindowOrigin, replay_session};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

const N_SPINS: usize = SPIN_POSES.len() * SPIN_RATES_DPS.len() * 2;

#[test]
fn rig_fit_pooled_over_two_sessions_recovers_truth_within_four_sigma() {
    let dir = tmp();
    let paths: Vec<PathBuf> = [("run1", 11), ("run2", 12)]
        .iter()
        .map(|(id, seed)| {
            write_session(
                &SessionSpec::new(id, *seed),
                &dir.path().join(format!("{id}.mcap")),
            )
        })
        .collect();
    let report = fit_sessions(&paths, &FitOptions::default()).expect("fit");
    assert!(report.skipped_fits.is_empty(), "{:?}", report.skipped_fits);
    assert!(report.problems().is_empty(), "{:?}", report.problems());
    assert_eq!(report.fits.len(), 4);
    let truth = common::default_sensors();
    let mut worst: f64 = 0.0;
    for f in &report.fits {
        let c = &f.calibration;
        assert_eq!(c.sessions, vec!["run1".to_owned(), "run2".to_owned()]);
        let t = truth.iter().find(|t| t.id == c.sensor_id).expect("sensor");
        let (s, b) = match c.instrument {
            Instrument::Accelerometer => {
                assert_eq!(c.windows_used, 2 * POSES.len());
                (t.s_a, t.b_a)
            }
            Instrument::Gyroscope => {
                assert_eq!(c.windows_used, 2 * (POSES.len() + N_SPINS));
                (t.s_g, t.b_g)
            }
        };
        for i in 0..3 {
            for j in 0..3 {
                let z = (c.s[i][j] - s[(i, j)]) / c.s_std[i][j];
                assert!(c.s_std[i][j] > 0.0);
                assert!(
                    z.abs() < 4.0,
                    "{} {:?} S[{i}][{j}] = {} truth {} std {}",
                    c.sensor_id,
                    c.instrument,
                    c.s[i][j],
                    s[(i, j)],
                    c.s_std[i][j]
                );
                worst = worst.max(z.abs());
            }
            let z = (c.b[i] - b[i]) / c.b_std[i];
            assert!(
                z.abs() < 4.0,
                "{} {:?} b[{i}] = {} truth {} std {}",
                c.sensor_id,
                c.instrument,
                c.b[i],
                b[i],
                c.b_std[i]
            );
            worst = worst.max(z.abs());
        }
        // The uncertainty is small enough to mean something.
        let max_std = c.s_std.iter().flatten().copied().fold(0.0, f64::max);
        assert!(
            max_std < 2e-3,
            "{} {:?}: S std {max_std}",
            c.sensor_id,
            c.instrument
        );
    }
    eprintln!("largest normalized error: {worst:.2}");
}

#[test]
fn event_windows_are_found_and_trimmed() {
    let dir = tmp();
    let spec = SessionSpec::new("run1", 5);
    let path = write_session(&spec, &dir.path().join("s.mcap"));
    let r = replay_session(&path, &ReplayOptions::default()).expect("replay");
    assert_eq!(r.segmentation, SegmentationUsed::Markers);
    assert!(r.truncated.is_none());
    for sensor in ["imu0", "imu1"] {
        let ws: Vec<_> = r.windows.iter().filter(|w| w.sensor_id == sensor).collect();
        let statics: Vec<_> = ws
            .iter()
            .filter(|w| w.kind() == WindowKind::Static)
            .collect();
        let spins: Vec<_> = ws.iter().filter(|w| w.kind() == WindowKind::Spin).collect();
        assert_eq!(statics.len(), POSES.len());
        assert_eq!(spins.len(), N_SPINS);
        for w in &statics {
            assert_eq!(w.origin, WindowOrigin::Markers);
            let (b, e) = w.marker_span_ns.expect("marker span");
            assert_eq!(w.mean.span_ns, (b + 1_000_000_000, e - 200_000_000));
            // 6 s at 100 Hz minus 1 s settle and 0.2 s tail: 480 samples (+1 at the edge).
            let n = w.mean.accel.count();
            assert!((480..=481).contains(&n), "{}: n = {n}", w.mean.label);
            assert!(w.mean.is_usable(), "{:?}", w.mean.flags);
            assert!(w.accel_reference.is_some() && w.gyro_reference.is_some());
            let pose = w.pose.as_ref().expect("pose");
            assert_eq!(pose.name, w.mean.label);
            assert_eq!(pose.encoder_angles_rad.len(), 3);
        }
        for w in &spins {
            // 1 s ramp + 8 s steady between the markers; 2 s ramp margin, 0.2 s tail.
            let n = w.mean.gyro.count();
            assert!((680..=681).contains(&n), "{}: n = {n}", w.mean.label);
            assert!(w.mean.is_usable(), "{}: {:?}", w.mean.label, w.mean.flags);
            assert!(w.accel_reference.is_none());
            let reference = w.gyro_reference.expect("gyro reference");
            let rate = reference.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((rate - w.spin_rate_radps.abs()).abs() < 1e-3);
        }
    }
    // The reference of the home pose is +g on the sensor z axis of imu0.
    let home = r
        .windows
        .iter()
        .find(|w| w.sensor_id == "imu0" && w.mean.label == "z_up")
        .expect("z_up");
    let a = home.accel_reference.expect("reference");
    assert!((a[2] - spec.gravity).abs() < 1e-9 && a[0].abs() < 1e-9);
    // x = +90 deg (y_up): gravity on imu0's +y, on imu1 (rotated -90 deg about z) on +x.
    for (sensor, axis) in [("imu0", 1), ("imu1", 0)] {
        let w = r
            .windows
            .iter()
            .find(|w| w.sensor_id == sensor && w.mean.label == "y_up")
            .expect("y_up");
        let a = w.accel_reference.expect("reference");
        assert!((a[axis] - spec.gravity).abs() < 1e-9, "{sensor}: {a:?}");
        // The measured mean agrees with the reference through the true S and b (sanity).
        let m = w.mean.accel.mean();
        assert!((m[axis] - spec.gravity).abs() < 0.5, "{sensor}: {m:?}");
    }
    let tot = &r.sensors["imu0"];
    assert_eq!(tot.dropped, 0);
    assert_eq!(tot.clipped, 0);
    assert!(tot.samples > 10_000);
}

#[test]
fn a_sequence_gap_is_counted_and_its_window_flagged_and_skipped() {
    let dir = tmp();
    let mut spec = SessionSpec::new("run1", 9);
    spec.drop = Some(Drop {
        sensor: "imu1".into(),
        pose: 3,
        count: 7,
    });
    let path = write_session(&spec, &dir.path().join("gap.mcap"));
    let r = replay_session(&path, &ReplayOptions::default()).expect("replay");
    assert_eq!(r.sensors["imu1"].dropped, 7);
    assert_eq!(r.sensors["imu0"].dropped, 0);
    let label = POSES[3].0;
    let w = r
        .windows
        .iter()
        .find(|w| w.sensor_id == "imu1" && w.mean.label == label)
        .expect("window");
    assert_eq!(w.mean.flags.dropped, 7);
    assert!(!w.mean.is_usable());
    let other = r
        .windows
        .iter()
        .find(|w| w.sensor_id == "imu0" && w.mean.label == label)
        .expect("window");
    assert!(other.mean.is_usable());
    let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
    let accel = report
        .fits
        .iter()
        .find(|f| {
            f.key.sensor_id == "imu1" && f.calibration.instrument == Instrument::Accelerometer
        })
        .expect("imu1 accel fit");
    assert_eq!(accel.calibration.windows_used, POSES.len() - 1);
    assert!(
        accel
            .skipped_windows
            .iter()
            .any(|s| s.label.ends_with(label) && s.reasons.iter().any(|r| r.contains("7 dropped"))),
        "{:?}",
        accel.skipped_windows
    );
    let problems = report.problems().join("\n");
    assert!(problems.contains("7 samples dropped"), "{problems}");
    assert!(problems.contains(label), "{problems}");
}

#[test]
fn a_session_without_events_falls_back_to_signals_and_says_so() {
    let dir = tmp();
    let mut spec = SessionSpec::new("archive", 3);
    spec.with_events = false;
    // Receive times in bursts: the signal pass must use the regular device stamps.
    spec.bursty_log_time = true;
    spec.sensors.truncate(1);
    let path = write_session(&spec, &dir.path().join("noev.mcap"));
    let r = replay_session(&path, &ReplayOptions::default()).expect("replay");
    match &r.segmentation {
        SegmentationUsed::Signals { reason } => assert!(reason.contains("no window markers")),
        other @ SegmentationUsed::Markers => panic!("expected signals, got {other:?}"),
    }
    let statics = r
        .windows
        .iter()
        .filter(|w| w.kind() == WindowKind::Static && w.mean.is_usable())
        .count();
    assert!(statics >= POSES.len(), "{statics} static windows");
    assert!(r.windows.iter().all(|w| w.origin == WindowOrigin::Signals));
    assert!(r.windows.iter().all(|w| w.accel_reference.is_none()));
    // The rig method cannot fit without references, and says why.
    let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
    assert!(report.fits.is_empty());
    assert!(!report.skipped_fits.is_empty());
    let p = report.problems().join("\n");
    assert!(p.contains("no reference"), "{p}");
}

#[test]
fn gravity_norm_fits_accel_and_gyro_of_a_session_without_events() {
    let dir = tmp();
    let mut spec = SessionSpec::new("archive", 4);
    spec.with_events = false;
    spec.sensors.truncate(1);
    let path = write_session(&spec, &dir.path().join("noev.mcap"));
    let opts = FitOptions {
        method: imurig_core::Method::GravityNorm,
        ..FitOptions::default()
    };
    let report = fit_sessions(&[path], &opts).expect("fit");
    assert!(report.skipped_fits.is_empty(), "{:?}", report.skipped_fits);
    assert_eq!(report.fits.len(), 2);
    let t = &common::default_sensors()[0];
    for f in &report.fits {
        let c = &f.calibration;
        assert_eq!(c.method, imurig_core::Method::GravityNorm);
        let s = match c.instrument {
            Instrument::Accelerometer => t.s_a,
            Instrument::Gyroscope => t.s_g,
        };
        // Scale factors (the diagonal) do not depend on the method's frame convention.
        for i in 0..3 {
            let rel = (c.s[i][i] - s[(i, i)]).abs() / s[(i, i)];
            assert!(
                rel < 5e-3,
                "{:?} S[{i}][{i}] = {} truth {}",
                c.instrument,
                c.s[i][i],
                s[(i, i)]
            );
        }
    }
}

#[test]
fn clipped_spins_are_flagged_and_left_out() {
    let dir = tmp();
    let mut spec = SessionSpec::new("run1", 8);
    // A 150 deg/s range: the 200 deg/s spins saturate, the 100 deg/s ones do not.
    spec.sensors[0].gyro_range_dps = 150;
    let path = write_session(&spec, &dir.path().join("clip.mcap"));
    let r = replay_session(&path, &ReplayOptions::default()).expect("replay");
    assert!(r.sensors["imu0"].clipped > 0);
    assert_eq!(r.sensors["imu1"].clipped, 0);
    for w in r.windows.iter().filter(|w| w.sensor_id == "imu0") {
        let fast = w.spin_rate_radps.abs() > 150f64.to_radians();
        assert_eq!(
            w.mean.flags.clipped > 0,
            fast,
            "{}: {:?}",
            w.mean.label,
            w.mean.flags
        );
    }
    let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
    let gyro = report
        .fits
        .iter()
        .find(|f| f.key.sensor_id == "imu0" && f.calibration.instrument == Instrument::Gyroscope)
        .expect("imu0 gyro fit from the other windows");
    assert_eq!(gyro.key.range, "150dps");
    assert_eq!(gyro.calibration.windows_used, POSES.len() + N_SPINS / 2);
    assert_eq!(gyro.skipped_windows.len(), N_SPINS / 2);
    assert!(report.problems().iter().any(|p| p.contains("clipped")));
}

#[test]
fn range_changes_split_windows_and_fits_by_range() {
    let dir = tmp();
    let mut spec = SessionSpec::new("run1", 13);
    spec.sensors.truncate(1);
    // After y_up (index 5, the last spin pose): 8 g and 1000 deg/s for every sensor.
    spec.range_change = Some((5, 8, 1000));
    let path = write_session(&spec, &dir.path().join("ranges.mcap"));
    let r = replay_session(&path, &ReplayOptions::default()).expect("replay");
    for w in &r.windows {
        let after = POSES
            .iter()
            .position(|p| w.mean.label.starts_with(p.0))
            .expect("pose")
            > 5
            || (w.kind() == WindowKind::Spin && w.mean.label.starts_with("y_up"));
        let expected = if after { (8, 1000) } else { (2, 250) };
        assert_eq!(
            (w.accel_range_g, w.gyro_range_dps),
            expected,
            "{}",
            w.mean.label
        );
    }
    let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
    let keys: Vec<String> = report
        .fits
        .iter()
        .map(|f| f.key.range.clone())
        .chain(report.skipped_fits.iter().map(|f| f.key.range.clone()))
        .collect();
    for range in ["2g", "8g", "250dps", "1000dps"] {
        assert!(
            keys.iter().any(|k| k == range),
            "{range} missing in {keys:?}"
        );
    }
    let a2 = report
        .fits
        .iter()
        .find(|f| f.key.range == "2g")
        .expect("2g fit from the six faces");
    assert_eq!(a2.calibration.windows_used, 6);
}

/// End to end (generator -> file -> replay -> references -> fit), the reported standard errors
/// are honest: the normalized errors have a spread near 1 for both instruments.
#[test]
fn normalized_errors_have_unit_spread_end_to_end() {
    let dir = tmp();
    let truth = common::default_sensors();
    let mut z2 = [0.0f64; 2];
    let mut n = [0usize; 2];
    for seed in 0..8u64 {
        let spec = SessionSpec::new(&format!("s{seed}"), 100 + seed);
        let path = write_session(&spec, &dir.path().join(format!("s{seed}.mcap")));
        let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
        assert_eq!(report.fits.len(), 4);
        for f in &report.fits {
            let c = &f.calibration;
            let t = truth.iter().find(|t| t.id == c.sensor_id).expect("sensor");
            let (k, s, b) = match c.instrument {
                Instrument::Accelerometer => (0, t.s_a, t.b_a),
                Instrument::Gyroscope => (1, t.s_g, t.b_g),
            };
            for i in 0..3 {
                for j in 0..3 {
                    z2[k] += ((c.s[i][j] - s[(i, j)]) / c.s_std[i][j]).powi(2);
                }
                z2[k] += ((c.b[i] - b[i]) / c.b_std[i]).powi(2);
                n[k] += 4;
            }
        }
    }
    let rms = [(z2[0] / n[0] as f64).sqrt(), (z2[1] / n[1] as f64).sqrt()];
    eprintln!(
        "normalized error spread: accel {:.3}, gyro {:.3}",
        rms[0], rms[1]
    );
    // 192 values each: the spread of a unit normal sample is within about 0.1 of 1.
    assert!((0.75..1.25).contains(&rms[0]), "accel spread {}", rms[0]);
    // The gyro windows carry the horizontal Earth-rate floor (a bound, correlated between
    // windows); measured about 1.09 here, 1.07 with no horizontal Earth rate at all.
    assert!((0.6..1.25).contains(&rms[1]), "gyro spread {}", rms[1]);
}

#[test]
fn nan_samples_leave_their_window_out_and_an_unrecorded_instrument_is_a_note() {
    let dir = tmp();
    let mut spec = SessionSpec::new("run1", 17);
    spec.nan = Some(Drop {
        sensor: "imu0".into(),
        pose: 4,
        count: 3,
    });
    let path = write_session(&spec, &dir.path().join("nan.mcap"));
    let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
    let accel = report
        .fits
        .iter()
        .find(|f| {
            f.key.sensor_id == "imu0" && f.calibration.instrument == Instrument::Accelerometer
        })
        .expect("fit from the finite windows");
    assert_eq!(accel.calibration.windows_used, POSES.len() - 1);
    assert!(accel.calibration.s.iter().flatten().all(|v| v.is_finite()));
    let label = POSES[4].0;
    assert!(
        accel.skipped_windows.iter().any(|s| s.label.ends_with(label)
            && s.reasons.iter().any(|r| r.contains("non-finite"))),
        "{:?}",
        accel.skipped_windows
    );
    // The gyro of the same windows is finite and fully used.
    let gyro = report
        .fits
        .iter()
        .find(|f| f.key.sensor_id == "imu0" && f.calibration.instrument == Instrument::Gyroscope)
        .expect("gyro");
    assert_eq!(gyro.calibration.windows_used, POSES.len() + N_SPINS);
    assert!(report.problems().iter().any(|p| p.contains("non-finite")));

    // An accelerometer that is NaN throughout (a gyro-only import) is not a failed fit.
    let mut spec = SessionSpec::new("gyro-only", 18);
    spec.sensors.truncate(1);
    spec.nan = Some(Drop {
        sensor: "imu0".into(),
        pose: 0,
        count: u64::MAX,
    });
    let path = write_session(&spec, &dir.path().join("gyro_only.mcap"));
    let report = fit_sessions(&[path], &FitOptions::default()).expect("fit");
    assert!(
        report
            .fits
            .iter()
            .all(|f| f.calibration.instrument == Instrument::Gyroscope),
        "{:?}",
        report.fits.iter().map(|f| &f.key).collect::<Vec<_>>()
    );
    assert!(
        report
            .notes
            .iter()
            .any(|n| n.contains("accelerometer") && n.contains("not recorded"))
    );
    assert!(
        report
            .skipped_fits
            .iter()
            .all(|f| f.key.instrument != imurig_pipeline::pipeline::InstrumentKey::Accelerometer)
    );
}
