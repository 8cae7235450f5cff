//! Simulated magnetometer and temperature: the mean of the magnetometer frames is
//! `S * sensor_from_world * h + b` at the pose the gimbal chain holds (the field turns with
//! the chain like gravity), the temperature in the frames follows the profile, and with the
//! thermal model on the accelerometer mean follows `S(T) * f + b(T)`.
// Tests: temperatures are whole 0.01 deg C steps, compared exactly.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

mod sim_common;

use imurig_capture::sim::{
    FrameDecoder, ImuFrame, Pose, SimHandle, SimRigConfig, TemperatureProfile, ThermalConfig,
};
use nalgebra::{Matrix3, Vector3};
use sim_common::{move_to, setup_xy};

fn drain_frames(sim: &SimHandle, line: &str) -> Vec<ImuFrame> {
    let mut rig = sim.lock().unwrap();
    let i = rig.line_index(line).unwrap();
    let bytes = rig.drain_host_bytes(i);
    let mut d = FrameDecoder::new();
    d.push(&bytes);
    std::iter::from_fn(|| d.next_frame()).collect()
}

fn mean(v: &[[f64; 3]]) -> Vector3<f64> {
    v.iter().map(|x| Vector3::from(*x)).sum::<Vector3<f64>>() / v.len() as f64
}

fn rows(m: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| m[r][c])
}

/// Mean magnetometer reading of `imu` over `secs` against the truth at the current pose.
fn check_mag_at_current_pose(sim: &SimHandle, secs: f64) -> Vector3<f64> {
    drain_frames(sim, "imu0");
    let t = sim.now_ns().unwrap();
    sim.advance_to(t + (secs * 1e9) as u64).unwrap();
    let frames = drain_frames(sim, "imu0");
    let m = mean(
        &frames
            .iter()
            .filter_map(ImuFrame::mag_t)
            .collect::<Vec<_>>(),
    );
    let truth = sim.truth().unwrap();
    let mt = truth.imus[0].magnetometer.clone().unwrap();
    let h = Vector3::from(truth.site.magnetic_field_world_t);
    let sfw = sim.lock().unwrap().sensor_from_world(0).unwrap();
    let expected = rows(&mt.s) * (sfw * h) + Vector3::from(mt.b_t);
    // white noise 0.6 uT over n samples plus the 0.3 uT step: 5 sigma of the mean
    let sd =
        ((mt.noise_t.powi(2) + mt.tesla_per_count.powi(2) / 12.0) / frames.len() as f64).sqrt();
    let err = (m - expected).amax();
    assert!(
        err < 5.0 * sd,
        "mean {m:?} vs {expected:?}: {err} T, sd {sd}"
    );
    // the hard iron is really there
    assert!(Vector3::from(mt.b_t).amax() > 1e-6);
    m
}

#[test]
fn magnetometer_turns_with_the_gimbal_chain() {
    let mut cfg = SimRigConfig::with_exls3_fleet(1, 200.0);
    cfg.imus[0].streaming_at_start = true;
    cfg.imus[0].bias_drift = false;
    let sim = SimHandle::new(cfg, 11).unwrap();
    let home = check_mag_at_current_pose(&sim, 20.0);
    let mut xy = sim.port("xy").unwrap();
    setup_xy(&mut xy, 300, 3000);
    // X to +60 deg, Y to -45 deg
    move_to(&mut xy, 2, (60.0 * 1357.2) as i64);
    move_to(&mut xy, 1, (-45.0 * 1357.2) as i64);
    let turned = check_mag_at_current_pose(&sim, 20.0);
    assert!((home - turned).norm() > 20e-6, "{home:?} {turned:?}");
}

#[test]
fn temperature_follows_the_schedule_and_moves_the_bias() {
    let mut cfg = SimRigConfig::with_exls3_fleet(1, 200.0);
    cfg.imus[0].streaming_at_start = true;
    cfg.imus[0].bias_drift = false;
    cfg.imus[0].thermal = ThermalConfig {
        enabled: true,
        ..ThermalConfig::default()
    };
    cfg.temperature = TemperatureProfile {
        schedule: vec![[0.0, 0.0], [10.0, 0.0], [20.0, 40.0], [40.0, 40.0]],
        ..TemperatureProfile::default()
    };
    let sim = SimHandle::new(cfg, 5).unwrap();
    let truth = sim.truth().unwrap();
    let th = truth.imus[0].thermal.unwrap();
    let a = &truth.imus[0].accel[0];
    let window = |from_s: f64, to_s: f64| {
        sim.advance_to((from_s * 1e9) as u64).unwrap();
        drain_frames(&sim, "imu0");
        sim.advance_to((to_s * 1e9) as u64).unwrap();
        let f = drain_frames(&sim, "imu0");
        let temps: Vec<f64> = f
            .iter()
            .map(|x| f64::from(x.temperature_centi_c) / 100.0)
            .collect();
        let acc: Vec<[f64; 3]> = f.iter().map(ImuFrame::accel_mps2).collect();
        (temps, mean(&acc))
    };
    let (cold_t, cold) = window(2.0, 10.0);
    let (hot_t, hot) = window(25.0, 40.0);
    assert!(cold_t.iter().all(|&t| t == 0.0), "{:?}", &cold_t[..3]);
    assert!(hot_t.iter().all(|&t| t == 40.0));
    // at rest gravity is the same in both windows: the difference is the thermal model
    let f = sim
        .lock()
        .unwrap()
        .expected_raw(0, &Pose::default())
        .unwrap();
    let fref = Vector3::from(f.accel_ref_mps2);
    let (s0, b0) = (rows(&a.s), Vector3::from(a.b));
    let predict = |t: f64| {
        let (s, b) = th.accel.apply(&s0, &b0, t - th.reference_c);
        s * fref + b
    };
    let (dp, dm) = (predict(40.0) - predict(0.0), hot - cold);
    assert!(dp.amax() > 0.01, "thermal effect too small to test: {dp:?}");
    assert!(
        (dm - dp).amax() < 0.15 * dp.amax(),
        "measured {dm:?} predicted {dp:?}"
    );
}
