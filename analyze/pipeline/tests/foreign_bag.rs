//! Someone else's ROS 2 data: an MCAP written with the plain `mcap` crate as rosbag2 writes
//! it (profile `ros2`, `sensor_msgs/msg/Imu` on `/camera/imu`, epoch log times, no imurig
//! metadata), alone and as a rosbag2 directory. It replays with signal windows, the method
//! follows from the data (gravity-norm), and the fit finds the scale and bias it was made with;
//! `--topic` picks among IMU topics.
// Tests: a panic is a failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::Path;

use imurig_core::fit::Method;
use imurig_pipeline::pipeline::choose::method_for;
use imurig_pipeline::pipeline::{FitOptions, fit_replays};
use imurig_pipeline::replay::{ReplayOptions, replay_session};
use imurig_schemas::{Header, Imu, Message};

const G: f64 = 9.806_65;
const SCALE: [f64; 3] = [1.02, 0.985, 1.01];
const BIAS: [f64; 3] = [0.15, -0.08, 0.2];
const START_NS: u64 = 1_765_000_000_000_000_000;

fn poses() -> Vec<[f64; 3]> {
    let c = G / 3f64.sqrt();
    let mut p = vec![
        [G, 0.0, 0.0],
        [-G, 0.0, 0.0],
        [0.0, G, 0.0],
        [0.0, -G, 0.0],
        [0.0, 0.0, G],
        [0.0, 0.0, -G],
    ];
    for sx in [1.0, -1.0] {
        for sy in [1.0, -1.0] {
            for sz in [1.0, -1.0] {
                p.push([sx * c, sy * c, sz * c]);
            }
        }
    }
    p
}

/// 14 static poses of 3 s at 100 Hz, joined by 1 s of turning, on `topics`.
fn write_bag(path: &Path, topics: &[&str]) {
    write_bag_scaled(path, topics, 1.0);
}

/// [`write_bag`] with every accelerometer value multiplied by `k` (raw counts: `k` LSB per
/// m/s^2).
fn write_bag_scaled(path: &Path, topics: &[&str], k: f64) {
    let ps = poses();
    let mut samples = Vec::new();
    for (i, p) in ps.iter().enumerate() {
        for n in 0..300 {
            // A tiny deterministic dither so that windows have a variance.
            let d = 1e-3 * f64::from(n % 7) - 3e-3;
            let acc = [0, 1, 2].map(|j| SCALE[j] * p[j] + BIAS[j] + d);
            samples.push((acc.map(|x| x * k), [d * 0.1; 3]));
        }
        if let Some(next) = ps.get(i + 1) {
            for n in 0..100 {
                let a = (f64::from(n) + 0.5) / 100.0;
                let v = [0, 1, 2].map(|j| (1.0 - a) * p[j] + a * next[j]);
                let norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                let acc = [0, 1, 2].map(|j| SCALE[j] * v[j] * G / norm + BIAS[j]);
                samples.push((acc.map(|x| x * k), [1.6, -1.2, 0.9]));
            }
        }
    }
    write_imu_bag(path, topics, &samples);
}

/// Writes `samples` (accelerometer m/s^2, gyroscope rad/s) at 100 Hz on every topic of
/// `topics`, as rosbag2 writes a ROS 2 MCAP file.
fn write_imu_bag(path: &Path, topics: &[&str], samples: &[([f64; 3], [f64; 3])]) {
    let f = std::fs::File::create(path).unwrap();
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(std::io::BufWriter::new(f))
        .unwrap();
    let schema = w
        .add_schema(Imu::TYPE_NAME, "ros2msg", Imu::SCHEMA_TEXT.as_bytes())
        .unwrap();
    let mut meta = BTreeMap::new();
    meta.insert("offered_qos_profiles".to_owned(), String::new());
    let channels: Vec<u16> = topics
        .iter()
        .map(|t| w.add_channel(schema, t, "cdr", &meta).unwrap())
        .collect();
    for (seq, (acc, gyr)) in samples.iter().enumerate() {
        let ns = START_NS + seq as u64 * 10_000_000;
        let stamp = i64::try_from(ns).unwrap();
        let msg = Imu::new(Header::new(stamp, "camera_imu_optical_frame"), *acc, *gyr);
        for &ch in &channels {
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: ch,
                    sequence: u32::try_from(seq).unwrap(),
                    log_time: ns,
                    publish_time: ns,
                },
                &msg.to_cdr(),
            )
            .unwrap();
        }
    }
    w.finish().unwrap();
}

/// Standard normal draws from a fixed seed (xorshift64* and Box-Muller): test data only.
fn normals(seed: u64) -> impl FnMut() -> f64 {
    let mut x = seed.max(1);
    let mut uniform = move || {
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        ((x.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    move || {
        let (u, v) = (uniform(), uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[test]
fn a_foreign_bag_fits_with_the_method_the_data_calls_for() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    write_bag(&bag.join("bag_0.mcap"), &["/camera/imu"]);
    std::fs::write(
        bag.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  \
         relative_file_paths:\n  - bag_0.mcap\n",
    )
    .unwrap();
    // The directory and the file read the same.
    for input in [bag.clone(), bag.join("bag_0.mcap")] {
        let r = replay_session(&input, &ReplayOptions::default()).unwrap();
        assert!(
            r.notes.iter().any(|n| n.contains("not an imurig session")),
            "{:?}",
            r.notes
        );
        assert!(r.windows.iter().all(|w| w.sensor_id == "camera_imu"));
        let statics = r
            .windows
            .iter()
            .filter(|w| w.kind() == imurig_core::segment::WindowKind::Static)
            .count();
        assert_eq!(statics, 14, "{input:?}");
        // The session clock starts at the first message, not at 1970.
        let span = r.log_span_ns.unwrap();
        assert_eq!(span.0, 0);
        assert!(span.1 < 60_000_000_000, "{span:?}");
        let (method, why) = method_for(std::slice::from_ref(&r));
        assert_eq!(method, Method::GravityNorm, "{why}");
        let report = fit_replays(
            vec![r],
            &FitOptions {
                method,
                ..FitOptions::default()
            },
        );
        let accel = report
            .fits
            .iter()
            .find(|f| f.calibration.instrument == imurig_core::fit::Instrument::Accelerometer)
            .expect("an accelerometer fit");
        for k in 0..3 {
            assert!(
                (accel.calibration.s[k][k] - SCALE[k]).abs() < 2e-3,
                "{:?}",
                accel.calibration.s
            );
            assert!(
                (accel.calibration.b[k] - BIAS[k]).abs() < 2e-2,
                "{:?}",
                accel.calibration.b
            );
        }
    }
}

#[test]
fn topic_picks_among_imu_topics() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("two.mcap");
    write_bag(&file, &["/camera/imu", "/px4/imu"]);
    let all = replay_session(&file, &ReplayOptions::default()).unwrap();
    assert_eq!(all.sensors.len(), 2, "{:?}", all.sensors.keys());
    let one = ReplayOptions {
        imu_topics: vec!["/px4/imu".into()],
        ..ReplayOptions::default()
    };
    let r = replay_session(&file, &one).unwrap();
    assert_eq!(r.sensors.keys().collect::<Vec<_>>(), ["px4_imu"]);
    let missing = ReplayOptions {
        imu_topics: vec!["/nope".into()],
        ..ReplayOptions::default()
    };
    let e = replay_session(&file, &missing).unwrap_err().to_string();
    assert!(
        e.contains("/nope") && e.contains("/camera/imu, /px4/imu"),
        "{e}"
    );
}

#[test]
fn raw_counts_on_a_foreign_topic_are_refused_with_the_likely_unit() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("counts.mcap");
    // 16384 LSB per g, published as if m/s^2.
    write_bag_scaled(&file, &["/camera/imu"], 16384.0 / G);
    let e = replay_session(&file, &ReplayOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("counts.mcap")
            && e.contains("sensor camera_imu")
            && e.contains("looks like raw counts")
            && e.contains("--accel-unit counts:LSB_PER_G"),
        "{e}"
    );
}

#[test]
fn noise_reads_a_foreign_static_bag_by_its_topic() {
    // 10 min of a resting IMU at 100 Hz with white noise, on two topics; --topic picks one
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("static.mcap");
    let (sa, sg) = (0.02, 0.002);
    let mut n = normals(7);
    let samples: Vec<_> = (0..60_000)
        .map(|_| {
            (
                [sa * n(), sa * n(), G + sa * n()],
                [sg * n(), sg * n(), sg * n()],
            )
        })
        .collect();
    write_imu_bag(&path, &["/camera/imu", "/other/imu"], &samples);
    let opts = imurig_pipeline::noise::NoiseOptions {
        imu_topics: vec!["/camera/imu".to_owned()],
        ..Default::default()
    };
    let report = imurig_pipeline::noise::analyze_sessions(&[path], &opts).unwrap();
    let sensors: Vec<&str> = report.results.iter().map(|r| r.sensor.as_str()).collect();
    assert_eq!(sensors, ["camera_imu", "camera_imu"], "{:?}", report.notes);
    for r in &report.results {
        let sigma = match r.instrument {
            imurig_pipeline::noise::NoiseInstrument::Accel => sa,
            imurig_pipeline::noise::NoiseInstrument::Gyro => sg,
        };
        // two-sided density of white noise sampled at 100 Hz: sigma / sqrt(100 Hz)
        let want = sigma / 10.0;
        for a in &r.axes {
            let got = a.n.unwrap().value;
            assert!(
                (got / want - 1.0).abs() < 0.05,
                "{} {got} vs {want}",
                r.sensor
            );
        }
    }
}
