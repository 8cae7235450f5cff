//! `import` on the real third-party logs in `datasets/`: values converted to SI exactly,
//! sequence numbers, labelled windows as session events, whitespace ASCII without a header.

#![allow(clippy::unwrap_used, clippy::float_cmp)] // tests: panics are failures; conversions are exact

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use imurig_pipeline::import::units::{AccelUnit, DEG_TO_RAD, GyroUnit, STANDARD_GRAVITY_MPS2};
use imurig_pipeline::import::{
    Column, Delimiter, IMPORT_RECORD, IMPORT_SUMMARY_RECORD, ImportOptions, import_file,
    import_keys,
};
use imurig_schemas::{EventKind, SessionEvent, SessionReader, Source, topics};

fn dataset(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("datasets")
        .join(rel)
}

struct ImuMsg {
    log_ns: u64,
    seq: u32,
    stamp_ns: i64,
    accel: [f64; 3],
    gyro: [f64; 3],
}

struct Read {
    imu: Vec<ImuMsg>,
    events: Vec<(u64, SessionEvent)>,
    reader: SessionReader,
}

fn read(path: &std::path::Path, sensor: &str) -> Read {
    let mut reader = SessionReader::open(path).unwrap();
    assert!(reader.truncated().is_none());
    let mut imu = Vec::new();
    let mut events = Vec::new();
    let topic = topics::imu(sensor);
    let mut last_log = 0;
    while let Some(m) = reader.next_message().unwrap() {
        assert!(m.log_time_ns >= last_log, "log time order");
        last_log = m.log_time_ns;
        if m.topic() == topic {
            let s = m.imu_sample().unwrap();
            assert_eq!(s.frame_id, sensor);
            imu.push(ImuMsg {
                log_ns: m.log_time_ns,
                seq: m.sequence,
                stamp_ns: s.stamp_ns(),
                accel: s.accel_mps2,
                gyro: s.gyro_radps,
            });
        } else if m.topic() == topics::SESSION_EVENTS {
            events.push((m.log_time_ns, m.decode::<SessionEvent>().unwrap()));
        }
    }
    Read {
        imu,
        events,
        reader,
    }
}

/// The CSV's rows as numbers (first line = header).
fn csv_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    r.records()
        .map(|rec| rec.unwrap().iter().map(str::to_owned).collect())
        .collect()
}

#[test]
fn example_ferraris_session_from_header_mapping() {
    let src = dataset("imucal_ferraris/example_ferraris_session.csv");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("s.mcap");
    let opts = ImportOptions {
        rate_hz: Some(102.4),
        gyro_unit: GyroUnit::Dps,
        accel_unit: AccelUnit::Mps2,
        gravity_mps2: Some(9.81),
        ..ImportOptions::default()
    };
    let report = import_file(&src, &opts, &out).unwrap();
    println!("{report}");
    assert_eq!(report.rows_read, 10376);
    assert_eq!(report.rows_skipped, 0);
    assert_eq!(report.samples_written, 10376);
    assert_eq!(report.segments_written, 0);
    assert_eq!(report.delimiter, Delimiter::Char(b','));
    assert!(report.delimiter_detected);
    assert_eq!(
        report.header_mapping.as_deref(),
        Some("n_samples->n,gyr_x->gx,gyr_y->gy,gyr_z->gz,acc_x->ax,acc_y->ay,acc_z->az")
    );
    assert_eq!(report.columns, "n,gx,gy,gz,ax,ay,az");
    assert_eq!(report.rate_hz, 102.4);
    assert_eq!(report.index_gaps, 0);
    assert!((report.duration_s - 10375.0 / 102.4).abs() < 1e-9);
    assert!(!report.lost_data());
    assert!(!out.with_extension("mcap.partial").exists());

    let rows = csv_rows(&src);
    let got = read(&out, "imu0");
    assert_eq!(got.imu.len(), 10376);
    assert!(got.events.is_empty());
    for (k, row) in [(0, &rows[0]), (10375, &rows[10375])] {
        let m = &got.imu[k];
        let f = |i: usize| row[i].parse::<f64>().unwrap();
        assert_eq!(
            m.gyro,
            [f(1) * DEG_TO_RAD, f(2) * DEG_TO_RAD, f(3) * DEG_TO_RAD]
        );
        assert_eq!(m.accel, [f(4), f(5), f(6)]);
        let n: u64 = row[0].parse().unwrap();
        assert_eq!(m.seq as u64, n);
        assert_eq!(m.stamp_ns, (n as f64 * 1e9 / 102.4).round() as i64);
    }
    assert_eq!(got.imu[0].gyro[0], -0.610_351_562_5 * DEG_TO_RAD);
    assert!(got.imu.iter().enumerate().all(|(i, m)| m.seq as usize == i));
    assert_eq!(got.imu[0].log_ns, 0);
    assert_eq!(
        got.imu[10375].log_ns,
        (10375.0f64 * 1e9 / 102.4).round() as u64
    );

    let r = &got.reader;
    let session = r.session().unwrap();
    assert_eq!(session.source, Source::Import);
    assert_eq!(session.plan, "import");
    assert_eq!(session.session_id, "example_ferraris_session");
    assert_eq!(session.software, "imurig-analyze");
    assert_eq!(r.site().unwrap().gravity_mps2, 9.81);
    assert!(r.site().unwrap().latitude_deg.is_nan());
    let imus = r.imu_records().unwrap();
    let rec = &imus["imu0"];
    assert_eq!(rec.model, "imported");
    assert!((rec.sample_rate_hz - 102.4).abs() < 1e-9);
    let imp = r.metadata(IMPORT_RECORD).unwrap();
    assert_eq!(imp[import_keys::DELIMITER], ",");
    assert_eq!(imp[import_keys::COLUMNS], "n,gx,gy,gz,ax,ay,az");
    assert_eq!(imp[import_keys::UNITS], "time=none,accel=mps2,gyro=dps");
    assert!(imp[import_keys::SOURCE_FILE].ends_with("example_ferraris_session.csv"));
    let sum = r.metadata(IMPORT_SUMMARY_RECORD).unwrap();
    assert_eq!(sum[import_keys::SAMPLES_WRITTEN], "10376");
    assert_eq!(sum[import_keys::ROWS_SKIPPED], "0");
}

#[test]
fn annotated_session_labels_become_windows() {
    let src = dataset("imucal_ferraris/annotated_session.csv");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.mcap");
    let cols =
        imurig_pipeline::import::columns::parse_column_list("label,_,ax,ay,az,gx,gy,gz").unwrap();
    assert_eq!(cols[1], Column::Ignore);
    let opts = ImportOptions {
        columns: Some(cols),
        rate_hz: Some(204.8),
        accel_unit: AccelUnit::Counts { lsb_per_g: 2048.0 },
        gyro_unit: GyroUnit::Counts {
            lsb_per_dps: 16.384,
        },
        sensor_id: "imucal".into(),
        ..ImportOptions::default()
    };
    let report = import_file(&src, &opts, &out).unwrap();
    println!("{report}");

    // The truth, from the CSV itself: runs of equal `part` values, in file order.
    let rows = csv_rows(&src);
    let mut runs: Vec<(String, u64)> = Vec::new();
    for row in &rows {
        match runs.last_mut() {
            Some((l, n)) if *l == row[0] => *n += 1,
            _ => runs.push((row[0].clone(), 1)),
        }
    }
    assert_eq!(runs.len(), 9);
    assert_eq!(report.samples_written, rows.len() as u64);
    assert_eq!(report.segments_written, 9);
    let got_runs: Vec<(String, u64)> = report
        .windows
        .iter()
        .map(|w| (w.label.clone(), w.samples))
        .collect();
    assert_eq!(got_runs, runs);
    for w in &report.windows {
        assert_eq!(w.spin, w.label.ends_with("_rot"), "{}", w.label);
    }

    let got = read(&out, "imucal");
    assert_eq!(got.imu.len(), rows.len());
    // First and last values: counts / LSB, then g and deg/s to SI.
    for (k, row) in [(0, &rows[0]), (rows.len() - 1, rows.last().unwrap())] {
        let f = |i: usize| row[i].parse::<f64>().unwrap();
        let m = &got.imu[k];
        assert_eq!(
            m.accel,
            [
                f(2) / 2048.0 * STANDARD_GRAVITY_MPS2,
                f(3) / 2048.0 * STANDARD_GRAVITY_MPS2,
                f(4) / 2048.0 * STANDARD_GRAVITY_MPS2
            ]
        );
        let g = |i: usize| f(i) / 16.384 * DEG_TO_RAD;
        assert_eq!(m.gyro, [g(5), g(6), g(7)]);
        assert_eq!(m.seq as usize, k);
    }
    // Events: BEGIN/END pairs of the right kind, the label as pose name, and exactly the
    // window's samples between their stamps.
    assert_eq!(got.events.len(), 18);
    for (i, pair) in got.events.chunks(2).enumerate() {
        let (b_ns, b) = &pair[0];
        let (e_ns, e) = &pair[1];
        let (label, count) = &runs[i];
        let spin = label.ends_with("_rot");
        let (kb, ke) = if spin {
            (EventKind::SpinBegin, EventKind::SpinEnd)
        } else {
            (EventKind::StaticBegin, EventKind::StaticEnd)
        };
        assert_eq!((b.kind, e.kind), (kb, ke), "{label}");
        assert_eq!(&b.pose_name, label);
        assert_eq!(&e.pose_name, label);
        assert_eq!(b.step_index as usize, i);
        assert_eq!(b.stamp.as_ns() as u64, *b_ns);
        let inside = got
            .imu
            .iter()
            .filter(|m| m.log_ns >= *b_ns && m.log_ns <= *e_ns)
            .count() as u64;
        assert_eq!(inside, *count, "{label}");
    }
    let labels: BTreeMap<&str, u64> = runs.iter().map(|(l, n)| (l.as_str(), *n)).collect();
    assert_eq!(labels["x_p"], 1028);
    assert_eq!(labels["z_rot"], 1420);
    let rec = &got.reader.imu_records().unwrap()["imucal"];
    assert_eq!(rec.accel_lsb_per_g, 2048.0);
    assert_eq!(rec.gyro_lsb_per_dps, 16.384);
    assert_eq!(rec.sample_rate_hz, 204.8);
}

#[test]
fn annotated_session_header_mapping_refuses_out_of_order_index() {
    // `samples` maps to the sample index, and the file's parts are not in sample order: the
    // import must stop and say so (naming line and column), not write a scrambled clock.
    let src = dataset("imucal_ferraris/annotated_session.csv");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a.mcap");
    let opts = ImportOptions {
        rate_hz: Some(204.8),
        ..ImportOptions::default()
    };
    let e = import_file(&src, &opts, &out).unwrap_err().to_string();
    // Row 1062 of data (line 1063) goes from sample 2088 back to 0.
    assert!(e.contains("line 1063, column 2 (\"n\")"), "{e}");
    assert!(e.contains("does not increase: 0 after 2088"), "{e}");
    assert!(!out.exists());
    assert!(!dir.path().join("a.mcap.partial").exists());
}

#[test]
fn xsens_whitespace_ascii_without_header() {
    let src = dataset("imu_tk_xsens/xsens_acc.mat");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let opts = ImportOptions {
        columns: Some(imurig_pipeline::import::columns::parse_column_list("t,ax,ay,az").unwrap()),
        accel_unit: AccelUnit::Counts { lsb_per_g: 4060.0 },
        gravity_mps2: Some(9.81744),
        latitude_deg: Some(45.4),
        sensor_id: "xsens".into(),
        ..ImportOptions::default()
    };
    let report = import_file(&src, &opts, &out).unwrap();
    println!("{report}");
    assert_eq!(report.delimiter, Delimiter::Whitespace);
    assert_eq!(report.header_mapping, None);
    assert_eq!(report.samples_written, 51175);
    assert_eq!(report.time_source, "column t (s)");
    assert!((report.rate_hz - 100.0).abs() < 0.1, "{}", report.rate_hz);

    let text = std::fs::read_to_string(&src).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let fields =
        |l: &str| -> Vec<f64> { l.split_whitespace().map(|f| f.parse().unwrap()).collect() };
    let first = fields(lines[0]);
    let last = fields(lines[lines.len() - 1]);
    let got = read(&out, "xsens");
    assert_eq!(got.imu.len(), 51175);
    let conv = |v: f64| v / 4060.0 * STANDARD_GRAVITY_MPS2;
    let m0 = &got.imu[0];
    assert_eq!(m0.accel, [conv(first[1]), conv(first[2]), conv(first[3])]);
    assert_eq!(m0.stamp_ns, (first[0] * 1e9).round() as i64);
    assert_eq!(m0.log_ns, 0);
    assert!(m0.gyro.iter().all(|g| g.is_nan()), "no gyro columns: NaN");
    let ml = got.imu.last().unwrap();
    assert_eq!(ml.accel, [conv(last[1]), conv(last[2]), conv(last[3])]);
    assert_eq!(ml.stamp_ns, (last[0] * 1e9).round() as i64);
    assert_eq!(ml.seq, 51174);
    let site = got.reader.site().unwrap();
    assert_eq!((site.gravity_mps2, site.latitude_deg), (9.81744, 45.4));
    let imp = got.reader.metadata(IMPORT_RECORD).unwrap();
    assert_eq!(imp[import_keys::DELIMITER], "whitespace");
    assert_eq!(imp[import_keys::UNITS], "time=s,accel=counts:4060");
}

#[test]
fn xsens_accelerometer_and_gyroscope_files_merge_by_time() {
    // imu_tk's layout: the same clock in two files; every row pairs with the gyroscope row
    // of the same time stamp, values exact
    let (acc, gyr) = (
        dataset("imu_tk_xsens/xsens_acc.mat"),
        dataset("imu_tk_xsens/xsens_gyro.mat"),
    );
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let cols = imurig_pipeline::import::columns::parse_column_list;
    let opts = ImportOptions {
        columns: Some(cols("t,ax,ay,az").unwrap()),
        gyro_file: Some(gyr.clone()),
        gyro_columns: Some(cols("t,gx,gy,gz").unwrap()),
        accel_unit: AccelUnit::Counts { lsb_per_g: 4060.0 },
        // imu_tk's starting guess for this Xsens: 6258 counts per rad/s = 109.2 per deg/s
        gyro_unit: GyroUnit::Counts { lsb_per_dps: 109.2 },
        sensor_id: "xsens".into(),
        ..ImportOptions::default()
    };
    let report = import_file(&acc, &opts, &out).unwrap();
    println!("{report}");
    assert_eq!(report.samples_written, 51175, "{:?}", report.notes);
    let got = read(&out, "xsens");
    let text = std::fs::read_to_string(&gyr).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .map(|l| l.split_whitespace().map(|f| f.parse().unwrap()).collect())
        .collect();
    assert_eq!(got.imu.len(), rows.len());
    for (m, r) in got.imu.iter().zip(&rows) {
        assert_eq!(m.stamp_ns, (r[0] * 1e9).round() as i64);
        let conv = |v: f64| v / 109.2 * DEG_TO_RAD;
        assert_eq!(m.gyro, [conv(r[1]), conv(r[2]), conv(r[3])]);
    }
    let imp = got.reader.metadata(IMPORT_RECORD).unwrap();
    assert_eq!(
        imp[import_keys::UNITS],
        "time=s,accel=counts:4060,gyro=counts:109.2"
    );
    assert_eq!(
        imp[import_keys::GYRO_SOURCE_FILE],
        gyr.display().to_string()
    );
}

#[test]
fn a_gyroscope_on_its_own_clock_is_interpolated_never_extrapolated() {
    // accelerometer at 100 Hz from t = 0; gyroscope at 100 Hz from t = 5 ms, a ramp, with a
    // 100 ms hole: rows before its first sample, after its last and inside the hole are left
    // out, the others get the ramp at their own time
    let dir = tempfile::tempdir().unwrap();
    let (acc, gyr) = (dir.path().join("acc.csv"), dir.path().join("gyr.csv"));
    let mut a = String::from("t,ax,ay,az\n");
    for i in 0..300 {
        writeln!(a, "{},0,0,9.81", f64::from(i) * 0.01).unwrap();
    }
    let ramp = |t: f64| [0.1 * t, -0.2 * t, 0.05];
    let mut g = String::from("t,gx,gy,gz\n");
    for i in 0..290 {
        let t = 0.005 + f64::from(i) * 0.01;
        if (1.0..1.1).contains(&t) {
            continue;
        }
        let v = ramp(t);
        writeln!(g, "{t},{},{},{}", v[0], v[1], v[2]).unwrap();
    }
    std::fs::write(&acc, a).unwrap();
    std::fs::write(&gyr, g).unwrap();
    let out = dir.path().join("m.mcap");
    let opts = ImportOptions {
        gyro_file: Some(gyr),
        sensor_id: "m".into(),
        ..ImportOptions::default()
    };
    let report = import_file(&acc, &opts, &out).unwrap();
    // t = 0 (before), 2.90 .. 2.99 (after the last gyro sample at 2.895), and the hole
    // 0.995 < t < 1.105: 1.00 .. 1.10 (11 rows)
    assert_eq!(report.samples_written, 300 - 1 - 10 - 11, "{report}");
    assert!(
        report.notes.iter().any(|n| n.contains("22 rows left out")),
        "{:?}",
        report.notes
    );
    for m in &read(&out, "m").imu {
        let t = m.stamp_ns as f64 * 1e-9;
        let want = ramp(t);
        for k in 0..3 {
            assert!(
                (m.gyro[k] - want[k]).abs() < 1e-9,
                "t {t}: {:?} vs {want:?}",
                m.gyro
            );
        }
    }
    // a main file with gyroscope columns of its own is refused
    let both = dir.path().join("both.csv");
    std::fs::write(
        &both,
        "t,ax,ay,az,gx,gy,gz\n0,0,0,9.8,0,0,0\n0.01,0,0,9.8,0,0,0\n",
    )
    .unwrap();
    let err = import_file(&both, &opts, dir.path().join("b.mcap")).unwrap_err();
    assert!(
        err.to_string().contains("gyroscope columns of its own"),
        "{err}"
    );
}
