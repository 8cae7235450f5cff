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
    let values: Vec<(&str, f64)> = results
        .iter()
        .map(|r| (r.axis.as_str(), r.counts_per_degree))
        .collect();
    let updated = write_counts_per_degree(&text, &values).unwrap();
    let cfg = RigConfig::from_toml_str(&updated, "updated.toml").unwrap();
    assert!((cfg.axes.x.counts_per_degree() - results[0].counts_per_degree).abs() < 1e-3);
    assert!((cfg.axes.y.counts_per_degree() - results[1].counts_per_degree).abs() < 1e-3);
    assert_eq!(cfg.imu_specs.len(), 4);
    assert!(updated.contains("# A faster profile than the thesis scripts"));
}
