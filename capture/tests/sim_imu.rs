//! Simulated IMUs: protocol, and static/spinning window means against `S * ref + b` within
//! the noise the model predicts.
// Tests: exact float values are set, not computed; scenario tests read top to bottom.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::float_cmp,
    clippy::too_many_lines,
    clippy::field_reassign_with_default
)]

mod sim_common;

use imurig_capture::protocol::irf1::{FLAG_GYRO_SAT, FLAG_MAG, decode_frame};
use imurig_capture::sim::{FrameDecoder, ImuFrame, Pose, SimHandle, SimRigConfig};
use sim_common::{ask, move_to, setup_xy};

const CPD: f64 = 1357.2;

fn drain_frames(sim: &SimHandle, line: &str) -> (Vec<ImuFrame>, u64) {
    let mut rig = sim.lock().unwrap();
    let i = rig.line_index(line).unwrap();
    let bytes = rig.drain_host_bytes(i);
    let mut d = FrameDecoder::new();
    d.push(&bytes);
    let mut v = Vec::new();
    while let Some(f) = d.next_frame() {
        v.push(f);
    }
    (v, d.bad_frames)
}

fn mean(frames: &[ImuFrame], f: impl Fn(&ImuFrame) -> [f64; 3]) -> [f64; 3] {
    let mut m = [0.0; 3];
    for fr in frames {
        let v = f(fr);
        for k in 0..3 {
            m[k] += v[k] / frames.len() as f64;
        }
    }
    m
}

/// Largest bias of the mean of rounded Gaussian samples (sigma in counts).
fn quantization_bias(sigma_counts: f64) -> f64 {
    let s = (1..=8)
        .map(|k| {
            let k = f64::from(k);
            (-2.0 * std::f64::consts::PI.powi(2) * k * k * sigma_counts * sigma_counts).exp() / k
        })
        .sum::<f64>()
        / std::f64::consts::PI;
    s.min(0.5)
}

/// 4-sigma tolerance of a window mean, in SI.
fn tolerance(sigma: f64, lsb: f64, n: usize, drift: f64) -> f64 {
    let sd = ((sigma * sigma + lsb * lsb / 12.0) / n as f64).sqrt();
    4.0 * sd + quantization_bias(sigma / lsb) * lsb + drift
}

#[test]
fn protocol_ranges_id_and_streaming() {
    let sim = SimHandle::new(SimRigConfig::default(), 5).unwrap();
    let mut p = sim.port("exls3").unwrap();
    assert_eq!(ask(&mut p, "ID"), "ID=EXEL EXLs3 (MPU-9150),EXL-0001");
    assert_eq!(ask(&mut p, "RA3"), "ERR");
    assert_eq!(ask(&mut p, "RG1000"), "OK");
    assert_eq!(ask(&mut p, "RA8"), "OK");
    assert_eq!(ask(&mut p, "XX"), "ERR");
    assert_eq!(ask(&mut p, "GO"), "OK");
    sim.advance_to(sim.now_ns().unwrap() + 1_000_000_000)
        .unwrap();
    let (frames, bad) = drain_frames(&sim, "exls3");
    assert_eq!(bad, 0);
    assert!(
        (195..=205).contains(&frames.len()),
        "{} frames at 200 Hz",
        frames.len()
    );
    let f = frames[0];
    assert_eq!(
        (f.accel_range_g, f.gyro_range_dps, f.adc_bits),
        (8, 1000, 16)
    );
    assert_ne!(f.flags & FLAG_MAG, 0);
    for w in frames.windows(2) {
        assert_eq!(w[1].seq, w[0].seq + 1);
        let dt = w[1].device_time_us as i64 - w[0].device_time_us as i64;
        assert!((4800..5200).contains(&dt), "timestamp step {dt} us");
    }
    // while streaming, ID is refused; stop gives OK after the last whole frame
    let mut rig = sim.lock().unwrap();
    let i = rig.line_index("exls3").unwrap();
    rig.drain_host_bytes(i);
    rig.host_write(i, b"ID\r");
    let bytes = rig.drain_host_bytes(i);
    assert!(bytes.starts_with(b"ERR\r\n"), "ID refused while streaming");
    rig.host_write(i, b"ST\r");
    let now = rig.now_ns();
    rig.advance_to(now + 10_000_000);
    let bytes = rig.drain_host_bytes(i);
    assert!(
        bytes.ends_with(b"OK\r\n"),
        "{:?}",
        &bytes[bytes.len().saturating_sub(8)..]
    );
    let body = &bytes[..bytes.len() - 4];
    // everything before the OK is whole frames (possibly preceded by the ERR of ID)
    let frames_part = body.strip_prefix(b"ERR\r\n".as_slice()).unwrap_or(body);
    let frames_part = &frames_part[frames_part.iter().position(|&b| b == 0xA5).unwrap_or(0)..];
    assert_eq!(frames_part.len() % 46, 0);
    for c in frames_part.chunks(46) {
        decode_frame(c).unwrap();
    }
}

#[test]
fn device_clock_drifts_by_the_true_ppm() {
    let mut cfg = SimRigConfig::with_exls3_fleet(1, 1000.0);
    cfg.imus[0].clock_drift_ppm = Some(80.0);
    cfg.imus[0].streaming_at_start = true;
    let sim = SimHandle::new(cfg, 3).unwrap();
    sim.advance_to(20_000_000_000).unwrap();
    let (frames, _) = drain_frames(&sim, "imu0");
    let (a, b) = (frames[10], frames[frames.len() - 1]);
    let dev = (b.device_time_us - a.device_time_us) as f64;
    let n = f64::from(b.seq - a.seq);
    let true_us = n * 1000.0 / (1.0 + 80e-6);
    let ppm = (dev / true_us - 1.0) * 1e6;
    assert!((ppm - 80.0).abs() < 5.0, "measured {ppm} ppm");
    assert_eq!(sim.truth().unwrap().imus[0].clock_drift_ppm, 80.0);
}

// Long: one simulated rig, its static windows and then a spin checked on it in turn.
#[test]
fn static_and_spinning_window_means_match_the_model() {
    // slow bias processes off: the window means must match S * ref + b to white noise
    let mut cfg = SimRigConfig::default();
    for imu in &mut cfg.imus {
        imu.bias_drift = false;
    }
    let ids: Vec<String> = cfg.imus.iter().map(|i| i.id.clone()).collect();
    let sim = SimHandle::new(cfg, 2024).unwrap();
    let mut xy = sim.port("xy").unwrap();
    setup_xy(&mut xy, 30, 3000);
    let mut ports: Vec<_> = ids.iter().map(|id| sim.port(id).unwrap()).collect();
    let window_s = 8.0;
    let poses = [
        (0.0, 0.0),
        (90.0, 0.0),
        (0.0, 180.0),
        (-90.0, 0.0),
        (0.0, -90.0),
        (45.0, 45.0),
    ];
    let mut checked = 0;
    for (x, y) in poses {
        move_to(&mut xy, 2, (x * CPD).round() as i64);
        move_to(&mut xy, 1, (y * CPD).round() as i64);
        sim.advance_to(sim.now_ns().unwrap() + 300_000_000).unwrap();
        for p in &mut ports {
            assert_eq!(ask(p, "GO"), "OK");
        }
        for id in &ids {
            drain_frames(&sim, id);
        }
        sim.advance_to(sim.now_ns().unwrap() + (window_s * 1e9) as u64)
            .unwrap();
        let rig = sim.lock().unwrap();
        let [jx, jy, jz] = rig.joint_angles_deg();
        assert!(
            (jx - x).abs() < 0.05 && (jy - y).abs() < 0.05,
            "pose {x},{y} reached {jx},{jy}"
        );
        let t_total = rig.now_ns() as f64 * 1e-9;
        drop(rig);
        for (i, id) in ids.iter().enumerate() {
            let (frames, bad) = drain_frames(&sim, id);
            assert_eq!(bad, 0);
            let rig = sim.lock().unwrap();
            let e = rig
                .expected_raw(
                    i,
                    &Pose {
                        x_deg: jx,
                        y_deg: jy,
                        z_deg: jz,
                        z_rate_dps: 0.0,
                    },
                )
                .unwrap();
            let truth = rig.truth().imus[i].clone();
            drop(rig);
            let rate = truth.sample_rate_hz;
            assert!(
                (frames.len() as f64 - rate * window_s).abs() < 3.0,
                "{id}: {} frames",
                frames.len()
            );
            let at = truth.accel_range(frames[0].accel_range_g).unwrap();
            let gt = truth.gyro_range(frames[0].gyro_range_dps).unwrap();
            let drift = |bi: f64, rw: f64| {
                4.0 * (bi * (2.0 * t_total / 100.0).min(1.0).sqrt() + rw * t_total.sqrt())
            };
            let ma = mean(&frames, ImuFrame::accel_mps2);
            let mg = mean(&frames, ImuFrame::gyro_radps);
            let ta = tolerance(
                e.accel_sigma_mps2,
                e.accel_lsb_mps2,
                frames.len(),
                drift(at.bias_instability, at.random_walk),
            );
            let tg = tolerance(
                e.gyro_sigma_radps,
                e.gyro_lsb_radps,
                frames.len(),
                drift(gt.bias_instability, gt.random_walk),
            );
            for k in 0..3 {
                assert!(
                    (ma[k] - e.accel_mps2[k]).abs() < ta,
                    "{id} pose {x},{y} accel[{k}]: mean {} vs {} (tol {ta})",
                    ma[k],
                    e.accel_mps2[k]
                );
                assert!(
                    (mg[k] - e.gyro_radps[k]).abs() < tg,
                    "{id} pose {x},{y} gyro[{k}]: mean {} vs {} (tol {tg})",
                    mg[k],
                    e.gyro_radps[k]
                );
                checked += 2;
            }
            // the raw reading is not the reference: S and b are visible
            let diff: f64 = (0..3)
                .map(|k| (e.accel_mps2[k] - e.accel_ref_mps2[k]).abs())
                .sum();
            assert!(diff > 0.01, "{id}: raw should differ from the reference");
            // the reference itself is gravity in the sensor frame: norm g
            let norm = e.accel_ref_mps2.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((norm - 9.8036).abs() < 1e-9);
        }
        for p in &mut ports {
            ask(p, "ST");
        }
    }
    assert_eq!(checked, poses.len() * ids.len() * 6);

    // spinning at about 250 deg/s at the home pose: gyro sees the rate, accel sees w^2 r
    move_to(&mut xy, 2, 0);
    move_to(&mut xy, 1, 0);
    let mut z = sim.port("z").unwrap();
    for c in ["ANSW2", "EN", "AC50", "DEC50", "V583"] {
        assert_eq!(ask(&mut z, &format!("3{c}")), "OK");
    }
    sim.advance_to(sim.now_ns().unwrap() + 2_000_000_000)
        .unwrap();
    for p in &mut ports {
        assert_eq!(ask(p, "RG500"), "OK");
        assert_eq!(ask(p, "GO"), "OK");
    }
    for id in &ids {
        drain_frames(&sim, id);
    }
    // whole turns: 249.86 deg/s, 36.02 s = 25 turns (+ a sample)
    let turns_s = 25.0 * 360.0 / (583.0 / 60.0 / 14.0 * 360.0);
    sim.advance_to(sim.now_ns().unwrap() + (turns_s * 1e9) as u64)
        .unwrap();
    let rig = sim.lock().unwrap();
    let [jx, jy, _] = rig.joint_angles_deg();
    let rate = rig.joint_rates_dps()[2];
    drop(rig);
    for (i, id) in ids.iter().enumerate() {
        let (frames, _) = drain_frames(&sim, id);
        let rig = sim.lock().unwrap();
        // average the expectation over a turn (Earth rate and wobble depend on the Z angle)
        let n_az = 72;
        let mut ea = [0.0; 3];
        let mut eg = [0.0; 3];
        let mut e0 = None;
        for a in 0..n_az {
            let e = rig
                .expected_raw(
                    i,
                    &Pose {
                        x_deg: jx,
                        y_deg: jy,
                        z_deg: f64::from(a) * 5.0,
                        z_rate_dps: rate,
                    },
                )
                .unwrap();
            for k in 0..3 {
                ea[k] += e.accel_mps2[k] / f64::from(n_az);
                eg[k] += e.gyro_radps[k] / f64::from(n_az);
            }
            e0 = Some(e);
        }
        let e = e0.unwrap();
        drop(rig);
        let ma = mean(&frames, ImuFrame::accel_mps2);
        let mg = mean(&frames, ImuFrame::gyro_radps);
        let sat = frames.iter().filter(|f| f.flags & 6 != 0).count();
        let tg = tolerance(e.gyro_sigma_radps, e.gyro_lsb_radps, frames.len(), 0.0);
        let ta = tolerance(e.accel_sigma_mps2, e.accel_lsb_mps2, frames.len(), 0.0);
        // the vertical sensor axis sees about 250 deg/s
        let vertical = eg.iter().map(|v| v.abs()).fold(0.0, f64::max).to_degrees();
        assert!(
            vertical > 235.0 && vertical < 275.0,
            "{id}: {vertical} deg/s"
        );
        assert_eq!(sat, 0, "{id}: no saturation at 500 deg/s full scale");
        {
            for k in 0..3 {
                assert!(
                    (mg[k] - eg[k]).abs() < tg,
                    "{id} spin gyro[{k}]: {} vs {} (tol {tg})",
                    mg[k],
                    eg[k]
                );
                assert!(
                    (ma[k] - ea[k]).abs() < ta,
                    "{id} spin accel[{k}]: {} vs {} (tol {ta})",
                    ma[k],
                    ea[k]
                );
            }
        }
        // centripetal: |f_ref| differs from g by the w^2 r effect of the lever arm
        let lever = rig_lever(&sim, i);
        let r = (lever[0] * lever[0] + lever[1] * lever[1]).sqrt();
        let w = rate.to_radians();
        let fr = e.accel_ref_mps2;
        let horiz = ((fr.iter().map(|v| v * v).sum::<f64>()) - 9.8036f64.powi(2))
            .max(0.0)
            .sqrt();
        assert!(
            (horiz - w * w * r).abs() < 0.05 * w * w * r,
            "{id}: centripetal {horiz} vs {}",
            w * w * r
        );
    }
}

fn rig_lever(sim: &SimHandle, i: usize) -> [f64; 3] {
    sim.truth().unwrap().imus[i].lever_arm_m
}

#[test]
fn dropped_samples_leave_sequence_gaps() {
    let mut cfg = SimRigConfig::with_exls3_fleet(1, 500.0);
    cfg.imus[0].drop_sample_rate = 0.1;
    cfg.imus[0].streaming_at_start = true;
    let sim = SimHandle::new(cfg, 12).unwrap();
    sim.advance_to(10_000_000_000).unwrap();
    let (frames, bad) = drain_frames(&sim, "imu0");
    assert_eq!(bad, 0);
    let span = frames.last().unwrap().seq - frames[0].seq + 1;
    let lost = span as usize - frames.len();
    let rate = lost as f64 / f64::from(span);
    assert!((0.08..0.12).contains(&rate), "lost {lost} of {span}");
    assert!(frames.windows(2).all(|w| w[1].seq > w[0].seq));
}

#[test]
fn saturation_at_full_scale_follows_the_true_scale_factor() {
    // spin at about 250 deg/s with the 250 deg/s range: a sensor whose vertical gain
    // exceeds 1 clips, one below does not (hence plans stay below full scale)
    let sim = SimHandle::new(SimRigConfig::default(), 31).unwrap();
    let mut z = sim.port("z").unwrap();
    for c in ["ANSW2", "EN", "AC50", "V583"] {
        assert_eq!(ask(&mut z, &format!("3{c}")), "OK");
    }
    sim.advance_to(2_000_000_000).unwrap();
    let n = sim.lock().unwrap().imu_count();
    let ids: Vec<String> = sim
        .truth()
        .unwrap()
        .imus
        .iter()
        .map(|i| i.id.clone())
        .collect();
    for id in &ids {
        let mut p = sim.port(id).unwrap();
        let range = if id == "s4mini" { "RG500" } else { "RG250" };
        assert_eq!(ask(&mut p, range), "OK");
        assert_eq!(ask(&mut p, "GO"), "OK");
    }
    for id in &ids {
        drain_frames(&sim, id);
    }
    sim.advance_to(5_000_000_000).unwrap();
    let rig = sim.lock().unwrap();
    let rate = rig.joint_rates_dps()[2];
    let expected: Vec<_> = (0..n)
        .map(|i| {
            rig.expected_raw(
                i,
                &Pose {
                    z_rate_dps: rate,
                    ..Pose::default()
                },
            )
            .unwrap()
        })
        .collect();
    drop(rig);
    let mut seen = [false; 2];
    for (i, id) in ids.iter().enumerate() {
        let (frames, _) = drain_frames(&sim, id);
        let fs = f64::from(frames[0].gyro_range_dps).to_radians();
        let peak = expected[i]
            .gyro_radps
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        let sat = frames
            .iter()
            .filter(|f| f.flags & FLAG_GYRO_SAT != 0)
            .count();
        let margin = 5.0 * expected[i].gyro_sigma_radps + expected[i].gyro_lsb_radps;
        if peak > fs + margin {
            assert!(
                sat > frames.len() * 9 / 10,
                "{id}: {sat} of {} saturated",
                frames.len()
            );
            seen[0] = true;
        } else if peak < fs - margin {
            assert_eq!(sat, 0, "{id}: peak {peak} below full scale {fs}");
            seen[1] = true;
        }
    }
    assert!(
        seen[0] && seen[1],
        "seed chosen so one sensor clips and one does not: {seen:?}"
    );
}
