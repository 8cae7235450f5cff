//! `import` on small generated text logs: delimiter detection, comments and skipped lines,
//! header mapping, errors naming line and column, `--skip-bad-rows`, time checks, optional
//! magnetometer / temperature topics, label windows, and the clap front end.

#![allow(clippy::unwrap_used, clippy::float_cmp)] // tests: panics are failures; conversions are exact

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Parser;
use imurig_analyze::cli::import::{ImportArgs, run_import};
use imurig_pipeline::import::columns::parse_column_list;
use imurig_pipeline::import::units::{DEG_TO_RAD, GyroUnit, STANDARD_GRAVITY_MPS2, TimeUnit};
use imurig_pipeline::import::{Delimiter, HeaderMode, ImportError, ImportOptions, import_file};
use imurig_schemas::{EventKind, MagneticField, SessionEvent, SessionReader, Temperature, topics};

struct Dir(tempfile::TempDir);

impl Dir {
    fn new() -> Self {
        Self(tempfile::tempdir().unwrap())
    }
    fn file(&self, name: &str, text: &str) -> PathBuf {
        let p = self.0.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }
    fn out(&self) -> PathBuf {
        self.0.path().join("out.mcap")
    }
}

fn body(sep: &str) -> String {
    let mut s = format!("t{sep}ax{sep}ay{sep}az{sep}gx{sep}gy{sep}gz\n");
    for i in 0..20 {
        let row = [
            format!("{:.2}", f64::from(i) * 0.01),
            "0.1".into(),
            "-0.2".into(),
            "9.8".into(),
            format!("{i}"),
            "0".into(),
            "-1.5".into(),
        ];
        s.push_str(&row.join(sep));
        s.push('\n');
    }
    s
}

/// (log ns, sequence, accel, gyro) of every IMU message.
fn imu(path: &Path) -> Vec<(u64, u32, [f64; 3], [f64; 3])> {
    let mut r = SessionReader::open(path).unwrap();
    let mut v = Vec::new();
    while let Some(m) = r.next_message().unwrap() {
        if m.topic() == topics::imu("imu0") {
            let s = m.imu_sample().unwrap();
            v.push((m.log_time_ns, m.sequence, s.accel_mps2, s.gyro_radps));
        }
    }
    v
}

fn import_err(e: imurig_pipeline::Error) -> ImportError {
    match e {
        imurig_pipeline::Error::Import(e) => e,
        other => panic!("expected an import error, got {other}"),
    }
}

#[test]
fn detects_each_delimiter() {
    let d = Dir::new();
    for (sep, want) in [
        (",", Delimiter::Char(b',')),
        (";", Delimiter::Char(b';')),
        ("\t", Delimiter::Char(b'\t')),
        ("|", Delimiter::Char(b'|')),
        ("   ", Delimiter::Whitespace),
        (", ", Delimiter::Char(b',')),
    ] {
        let f = d.file("log.txt", &body(sep));
        let r = import_file(&f, &ImportOptions::default(), d.out()).unwrap();
        assert_eq!(r.delimiter, want, "separator {sep:?}");
        assert!(r.delimiter_detected);
        assert_eq!(r.samples_written, 20, "separator {sep:?}");
        assert_eq!(r.columns, "t,ax,ay,az,gx,gy,gz");
        let got = imu(&d.out());
        assert_eq!(got.len(), 20);
        assert_eq!(got[3].0, 30_000_000);
        assert_eq!(got[3].2, [0.1, -0.2, 9.8]);
        assert_eq!(got[3].3, [3.0, 0.0, -1.5]);
        assert!((r.rate_hz - 100.0).abs() < 1e-6);
    }
}

#[test]
fn explicit_delimiter_overrides_sniffing() {
    let d = Dir::new();
    let f = d.file("log.txt", &body(";"));
    let opts = ImportOptions {
        delimiter: Some(Delimiter::Char(b',')),
        ..ImportOptions::default()
    };
    // With the wrong delimiter every row is one field: no header is found, and the error
    // says how many columns it saw.
    let e = import_err(import_file(&f, &opts, d.out()).unwrap_err());
    assert_eq!(e.exit_code(), 2);
    assert!(matches!(e, ImportError::Usage { .. }), "{e}");
    assert!(e.to_string().contains("file's 1 columns"), "{e}");
}

#[test]
fn comments_and_skipped_lines() {
    let d = Dir::new();
    let text = format!(
        "Exported by SomeTool v1.2\nDevice: IMU 42\n# a comment\n{}# trailing comment\n",
        body(",").replacen("\n0.05,", "\n# interleaved comment\n0.05,", 1)
    );
    let f = d.file("log.csv", &text);
    let opts = ImportOptions {
        skip_lines: 2,
        comment: Some(b'#'),
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    assert_eq!(r.samples_written, 20);
    assert_eq!(r.rows_read, 20);
    // Without --comment the comment line is a bad row: the error names its line.
    let opts = ImportOptions {
        skip_lines: 2,
        ..ImportOptions::default()
    };
    let e = import_file(&f, &opts, d.out()).unwrap_err().to_string();
    assert!(
        e.contains("line 3") && e.contains("pass --comment '#'"),
        "{e}"
    );

    // Line numbers count skipped and comment lines: a bad number after them.
    let text = "preamble\n# c\nt,ax,ay,az\n0,1,2,3\n# c\n0.01,1,abc,3\n";
    let f = d.file("bad.csv", text);
    let opts = ImportOptions {
        skip_lines: 1,
        comment: Some(b'#'),
        ..ImportOptions::default()
    };
    let e = import_file(&f, &opts, d.out()).unwrap_err().to_string();
    assert!(
        e.ends_with("line 6, column 3 (\"ay\"): expected a number, got \"abc\""),
        "{e}"
    );
    // CRLF line ends and blank lines count too.
    let f = d.file(
        "crlf.csv",
        "t,ax,ay,az\r\n\r\n0,1,2,3\r\n\r\n\r\n0.01,1,2,x\r\n",
    );
    let e = import_file(&f, &ImportOptions::default(), d.out())
        .unwrap_err()
        .to_string();
    assert!(
        e.ends_with("line 6, column 4 (\"az\"): expected a number, got \"x\""),
        "{e}"
    );
}

#[test]
fn bad_number_names_line_and_column() {
    let d = Dir::new();
    let mut text = body(",");
    text = text.replacen("\n0.10,0.1,", "\n0.10,oops,", 1);
    let f = d.file("log.csv", &text);
    let e = import_err(import_file(&f, &ImportOptions::default(), d.out()).unwrap_err());
    let msg = e.to_string();
    // Header is line 1, time 0.10 is data row 11 -> line 12; ax is field 2.
    assert!(
        msg.ends_with("log.csv: line 12, column 2 (\"ax\"): expected a number, got \"oops\""),
        "{msg}"
    );
    assert_eq!(e.exit_code(), 2);
    assert!(!d.out().exists(), "no session after a failed import");
    assert!(!d.0.path().join("out.mcap.partial").exists());
}

#[test]
fn short_row_errors_or_is_skipped() {
    let d = Dir::new();
    let text = body("\t").replacen(
        "\n0.04\t0.1\t-0.2\t9.8\t4\t0\t-1.5\n",
        "\n0.04\t0.1\t-0.2\n",
        1,
    );
    let f = d.file("log.tsv", &text);
    let e = import_file(&f, &ImportOptions::default(), d.out())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 6: expected 7 fields (t,ax,ay,az,gx,gy,gz), got 3"),
        "{e}"
    );

    let opts = ImportOptions {
        skip_bad_rows: true,
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    assert_eq!(r.rows_read, 20);
    assert_eq!(r.rows_skipped, 1);
    assert_eq!(r.samples_written, 19);
    // The rate is the median step, so the gap does not bias it.
    assert!((r.rate_hz - 100.0).abs() < 1e-6, "{}", r.rate_hz);
    assert_eq!(r.skipped.len(), 1);
    assert_eq!(r.skipped[0].line, 6);
    assert!(
        r.skipped[0].reason.contains("got 3"),
        "{}",
        r.skipped[0].reason
    );
    assert!(r.lost_data());
    assert!(r.to_string().contains("skipped line 6"));
    // The skipped row shows as a sequence gap.
    let seqs: Vec<u32> = imu(&d.out()).iter().map(|m| m.1).collect();
    assert_eq!(&seqs[..5], &[0, 1, 2, 3, 5]);
}

#[test]
fn skipped_rows_listed_up_to_ten() {
    let d = Dir::new();
    let mut text = String::from("t,ax,ay,az\n");
    for i in 0..40 {
        if i % 2 == 1 && i < 31 {
            writeln!(text, "{i}.0,1,nan,3").unwrap();
        } else {
            writeln!(text, "{i}.0,1,2,3").unwrap();
        }
    }
    let f = d.file("many.csv", &text);
    let opts = ImportOptions {
        skip_bad_rows: true,
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    assert_eq!(
        (r.rows_read, r.rows_skipped, r.samples_written),
        (40, 15, 25)
    );
    assert_eq!(r.skipped.len(), 10);
    assert_eq!(r.skipped[0].line, 3);
    assert_eq!(
        r.skipped[0].reason,
        "column 3 (\"ay\"): expected a finite number, got \"nan\""
    );
    assert!(r.to_string().contains("... and 5 more"), "{r}");
    let rd = SessionReader::open(d.out()).unwrap();
    let sum = rd
        .metadata(imurig_pipeline::import::IMPORT_SUMMARY_RECORD)
        .unwrap();
    assert_eq!(
        sum[imurig_pipeline::import::import_keys::ROWS_SKIPPED],
        "15"
    );
}

#[test]
fn time_rules() {
    let d = Dir::new();
    // No time column and no --rate: usage error.
    let f = d.file("norate.csv", "ax,ay,az\n0,0,1\n0,0,1\n");
    let e = import_err(import_file(&f, &ImportOptions::default(), d.out()).unwrap_err());
    assert!(matches!(e, ImportError::Usage { .. }), "{e}");
    assert!(e.to_string().contains("--rate"), "{e}");
    // With --rate: t = row / rate.
    let opts = ImportOptions {
        rate_hz: Some(50.0),
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    assert_eq!(r.time_source, "row number at 50 Hz");
    assert_eq!(imu(&d.out())[1].0, 20_000_000);
    // A time column plus --rate is ambiguous.
    let f = d.file("both.csv", &body(","));
    let e = import_file(&f, &opts, d.out()).unwrap_err().to_string();
    assert!(e.contains("--rate conflicts"), "{e}");
    // Time going backwards is an error naming the line.
    let f = d.file("back.csv", "t,ax,ay,az\n1.0,0,0,1\n1.1,0,0,1\n1.05,0,0,1\n");
    let e = import_file(&f, &ImportOptions::default(), d.out())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 4, column 1 (\"t\"): time goes backwards: 1.05 s after 1.1 s"),
        "{e}"
    );
    // Header suffix gives the unit; --time-unit overrides it.
    let f = d.file("ms.csv", "time_ms,ax,ay,az\n1000,0,0,1\n1010,0,0,1\n");
    let r = import_file(&f, &ImportOptions::default(), d.out()).unwrap();
    assert_eq!(r.time_source, "column t (ms)");
    assert!((r.rate_hz - 100.0).abs() < 1e-9);
    let opts = ImportOptions {
        time_unit: Some(TimeUnit::Us),
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    assert!((r.rate_hz - 100_000.0).abs() < 1e-6);
    // An index column with gaps: sequence = index, gaps counted.
    let f = d.file("idx.csv", "n,ax,ay,az\n10,0,0,1\n11,0,0,1\n14,0,0,1\n");
    let opts = ImportOptions {
        rate_hz: Some(100.0),
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    assert_eq!(r.index_gaps, 2);
    assert!(r.lost_data());
    let got = imu(&d.out());
    assert_eq!(got.iter().map(|m| m.1).collect::<Vec<_>>(), [10, 11, 14]);
    assert_eq!(
        got.iter().map(|m| m.0).collect::<Vec<_>>(),
        [0, 10_000_000, 40_000_000]
    );
}

#[test]
fn start_time_from_epoch_column() {
    let d = Dir::new();
    let f = d.file(
        "epoch.csv",
        "timestamp_ns,ax,ay,az\n1700000000000000000,0,0,1\n1700000000010000000,0,0,1\n",
    );
    let r = import_file(&f, &ImportOptions::default(), d.out()).unwrap();
    assert_eq!(r.time_source, "column t (ns)");
    let rd = SessionReader::open(d.out()).unwrap();
    assert_eq!(rd.session().unwrap().start_time, "2023-11-14T22:13:20Z");
    let first = imu(&d.out())[1].0;
    assert_eq!(first, 10_000_000, "log time starts at 0");
    assert_eq!(
        imurig_pipeline::import::rfc3339_from_unix_ns(951_782_400_000_000_000),
        "2000-02-29T00:00:00Z"
    );
    assert_eq!(
        imurig_pipeline::import::rfc3339_from_unix_ns(0),
        "1970-01-01T00:00:00Z"
    );
    // A relative clock says nothing about the date; --start-time sets it.
    let f = d.file("rel.csv", "t,ax,ay,az\n0,0,0,1\n0.01,0,0,1\n");
    let opts = ImportOptions {
        start_time: Some("2021-06-01T12:00:00Z".into()),
        ..ImportOptions::default()
    };
    import_file(&f, &opts, d.out()).unwrap();
    let rd = SessionReader::open(d.out()).unwrap();
    assert_eq!(rd.session().unwrap().start_time, "2021-06-01T12:00:00Z");
}

#[test]
fn header_rules() {
    let d = Dir::new();
    // No header and no --columns: usage error naming the field count.
    let f = d.file("nohdr.csv", "0,0,0,1\n0.01,0,0,1\n");
    let e = import_file(&f, &ImportOptions::default(), d.out())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no header row") && e.contains("4 columns"),
        "{e}"
    );
    let opts = ImportOptions {
        columns: Some(parse_column_list("t,ax,ay,az").unwrap()),
        ..ImportOptions::default()
    };
    assert_eq!(import_file(&f, &opts, d.out()).unwrap().samples_written, 2);
    // --columns with a header: the header is skipped, its field count checked.
    let f = d.file("hdr.csv", "a,b,c,d\n0,0,0,1\n0.01,0,0,1\n");
    assert_eq!(import_file(&f, &opts, d.out()).unwrap().samples_written, 2);
    let opts3 = ImportOptions {
        columns: Some(parse_column_list("t,ax,ay,az,_").unwrap()),
        ..ImportOptions::default()
    };
    let e = import_file(&f, &opts3, d.out()).unwrap_err().to_string();
    assert!(e.contains("--columns names 5 columns"), "{e}");
    // --no-header with a names row: the names are data, and fail as numbers.
    let opts = ImportOptions {
        header: HeaderMode::No,
        columns: Some(parse_column_list("t,ax,ay,az").unwrap()),
        ..ImportOptions::default()
    };
    let e = import_file(&f, &opts, d.out()).unwrap_err().to_string();
    assert!(e.contains("line 1, column 1 (\"t\")"), "{e}");
    // Unknown header names are ignored and reported.
    let f = d.file(
        "extra.csv",
        "Time,Acc X [g],Acc Y [g],Acc Z [g],battery\n0,0,0,1,3.7\n0.01,0,0,1,3.7\n",
    );
    let r = import_file(&f, &ImportOptions::default(), d.out()).unwrap();
    assert_eq!(r.columns, "t,ax,ay,az,_");
    assert!(
        r.notes.iter().any(|n| n.contains("battery")),
        "{:?}",
        r.notes
    );
    // An incomplete axis triple does not map cleanly.
    let f = d.file("partial.csv", "t,acc_x,acc_y\n0,0,0\n");
    let e = import_file(&f, &ImportOptions::default(), d.out())
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing az"), "{e}");
}

#[test]
fn mag_temp_and_label_windows() {
    let d = Dir::new();
    let mut text = String::from("t,ax,ay,az,gx,gy,gz,mx,my,mz,temp,pose\n");
    let labels = ["", "up", "up", "up", "spin_z", "spin_z", "", "down", "down"];
    for (i, l) in labels.iter().enumerate() {
        writeln!(text, "{i},0,0,1,0,0,90,20,-5,40,25.5,{l}").unwrap();
    }
    let f = d.file("labels.csv", &text);
    let opts = ImportOptions {
        accel_unit: "g".parse().unwrap(),
        gyro_unit: GyroUnit::Dps,
        spin_labels: Some(vec!["spin_z".into()]),
        ..ImportOptions::default()
    };
    let r = import_file(&f, &opts, d.out()).unwrap();
    let w: Vec<(&str, bool, u64)> = r
        .windows
        .iter()
        .map(|w| (w.label.as_str(), w.spin, w.samples))
        .collect();
    assert_eq!(
        w,
        [("up", false, 3), ("spin_z", true, 2), ("down", false, 2)]
    );

    let mut rd = SessionReader::open(d.out()).unwrap();
    let (mut mags, mut temps, mut events) = (Vec::new(), Vec::new(), Vec::new());
    let mut imu0 = None;
    while let Some(m) = rd.next_message().unwrap() {
        if m.topic() == topics::imu_mag("imu0") {
            mags.push(m.decode::<MagneticField>().unwrap());
        } else if m.topic() == topics::imu_temperature("imu0") {
            temps.push(m.decode::<Temperature>().unwrap());
        } else if m.topic() == topics::SESSION_EVENTS {
            events.push(m.decode::<SessionEvent>().unwrap());
        } else if m.topic() == topics::imu("imu0") && imu0.is_none() {
            let s = m.imu_sample().unwrap();
            imu0 = Some((s.accel_mps2, s.gyro_radps));
        }
    }
    assert_eq!(
        imu0,
        Some((
            [0.0, 0.0, STANDARD_GRAVITY_MPS2],
            [0.0, 0.0, 90.0 * DEG_TO_RAD]
        ))
    );
    assert_eq!(mags.len(), 9);
    // microtesla to tesla: v * 1e-6, exactly.
    assert_eq!(
        mags[0].magnetic_field.to_array(),
        [20.0 * 1e-6, -5.0 * 1e-6, 40.0 * 1e-6]
    );
    assert_eq!(temps.len(), 9);
    assert_eq!(temps[0].temperature, 25.5);
    let kinds: Vec<(EventKind, &str)> = events
        .iter()
        .map(|e| (e.kind, e.pose_name.as_str()))
        .collect();
    assert_eq!(
        kinds,
        [
            (EventKind::StaticBegin, "up"),
            (EventKind::StaticEnd, "up"),
            (EventKind::SpinBegin, "spin_z"),
            (EventKind::SpinEnd, "spin_z"),
            (EventKind::StaticBegin, "down"),
            (EventKind::StaticEnd, "down"),
        ]
    );
    // Stamps: "up" is rows 1..=3 (t = 1 s .. 3 s on the session clock, first row t = 0).
    assert_eq!(events[0].stamp.as_ns(), 1_000_000_000);
    assert_eq!(events[1].stamp.as_ns(), 3_000_000_000);
    // Default spin rule: only labels ending in `rot` spin.
    let r = import_file(&f, &ImportOptions::default(), d.out()).unwrap();
    assert!(r.windows.iter().all(|w| !w.spin));
}

#[test]
fn clap_front_end_runs_an_import() {
    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: ImportArgs,
    }
    let d = Dir::new();
    let f = d.file("log.txt", &body(";"));
    let out = d.out();
    let cli = Cli::try_parse_from([
        "imurig-analyze".as_ref(),
        f.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--gyro-unit".as_ref(),
        "dps".as_ref(),
        "--sensor-id".as_ref(),
        "imu0".as_ref(),
        "--gravity".as_ref(),
        "9.8".as_ref(),
    ])
    .unwrap();
    let r = run_import(&cli.args, false).unwrap();
    assert_eq!(r.samples_written, 20);
    let rd = SessionReader::open(&out).unwrap();
    let cmd = &rd.metadata(imurig_pipeline::import::IMPORT_RECORD).unwrap()
        [imurig_pipeline::import::import_keys::COMMAND_LINE];
    assert!(
        cmd.contains("--gyro-unit dps") && cmd.contains("--gravity 9.8"),
        "{cmd}"
    );
    assert_eq!(imu(&out)[2].3[0], 2.0 * DEG_TO_RAD);
    // Bad option values are refused by clap with the reason.
    let e = Cli::try_parse_from(["x", "f", "--out", "o", "--accel-unit", "counts:-1"])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("positive number"), "{e}");
}

#[test]
fn empty_and_missing_files() {
    let d = Dir::new();
    let f = d.file("empty.csv", "");
    let e = import_err(import_file(&f, &ImportOptions::default(), d.out()).unwrap_err());
    assert!(e.to_string().contains("got none"), "{e}");
    assert_eq!(e.exit_code(), 2);
    let e = import_file(
        d.0.path().join("nope.csv"),
        &ImportOptions::default(),
        d.out(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("nope.csv: cannot open"), "{e}");
    let f = d.file("hdronly.csv", "t,ax,ay,az\n");
    let e = import_file(&f, &ImportOptions::default(), d.out())
        .unwrap_err()
        .to_string();
    assert!(e.contains("valid data row"), "{e}");
}
