//! `import` edge cases (issue 12): a line of any length is read with bounded memory and
//! refused with its line number; sensor ids are limited to a safe character set.

#![allow(clippy::unwrap_used)] // tests: panics are failures

use std::io::Write as _;
use std::path::PathBuf;

use imurig_pipeline::import::rows::MAX_LINE_BYTES;
use imurig_pipeline::import::{ImportError, ImportOptions, import_file};

fn log(dir: &std::path::Path, name: &str, long_line_at: Option<(usize, usize)>) -> PathBuf {
    let p = dir.join(name);
    let mut f = std::io::BufWriter::new(std::fs::File::create(&p).unwrap());
    writeln!(f, "t,ax,ay,az,gx,gy,gz").unwrap();
    for i in 0..20 {
        let t = f64::from(i) * 0.01;
        match long_line_at {
            // A valid row padded with blanks (trimmed away): only its length is wrong.
            Some((row, len)) if row == i as usize => {
                write!(f, "{t:.2},").unwrap();
                let pad = vec![b' '; len];
                f.write_all(&pad).unwrap();
                writeln!(f, "0.1,-0.2,9.8,0,0,0").unwrap();
            }
            _ => writeln!(f, "{t:.2},0.1,-0.2,9.8,0,0,0").unwrap(),
        }
    }
    f.flush().unwrap();
    p
}

fn import_err(e: imurig_pipeline::Error) -> ImportError {
    match e {
        imurig_pipeline::Error::Import(e) => e,
        other => panic!("expected an import error, got {other}"),
    }
}

#[test]
fn a_line_longer_than_the_limit_is_refused_with_its_line_number() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.mcap");
    // Just under the limit: imported (the padding is trimmed).
    let ok = log(dir.path(), "ok.csv", Some((5, MAX_LINE_BYTES - 100)));
    let r = import_file(&ok, &ImportOptions::default(), &out).unwrap();
    assert_eq!(r.samples_written, 20);
    // Row 5 is line 7 (header is line 1, row 0 line 2) and four times the limit: refused.
    let long = log(dir.path(), "long.csv", Some((5, 4 * MAX_LINE_BYTES)));
    let e = import_err(import_file(&long, &ImportOptions::default(), &out).unwrap_err());
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("{}: line 7", long.display())),
        "{msg}"
    );
    assert!(
        msg.contains(&format!("longer than {MAX_LINE_BYTES} bytes")),
        "{msg}"
    );
    // A long line among the first lines (delimiter sniffing, header) is refused the same way.
    let first = log(dir.path(), "first.csv", Some((0, 2 * MAX_LINE_BYTES)));
    let e = import_err(import_file(&first, &ImportOptions::default(), &out).unwrap_err());
    assert!(e.to_string().contains("line 2: line longer than"), "{e}");
    // And inside skipped lines.
    let opts = ImportOptions {
        skip_lines: 3,
        ..ImportOptions::default()
    };
    let e = import_err(import_file(&first, &opts, &out).unwrap_err());
    assert!(e.to_string().contains("line 2: line longer than"), "{e}");
}

#[test]
fn sensor_ids_outside_the_safe_set_are_refused_naming_the_id() {
    let dir = tempfile::tempdir().unwrap();
    let f = log(dir.path(), "log.csv", None);
    let out = dir.path().join("out.mcap");
    for (id, why) in [
        ("", "empty"),
        ("a/b", "a slash"),
        ("imu\n0", "white space"),
        ("imu\t0", "white space"),
        ("imu\u{1b}[31m", "a control character"),
        ("imu.0", "outside the set"),
        (&"x".repeat(65), "too long"),
    ] {
        let opts = ImportOptions {
            sensor_id: id.to_owned(),
            ..ImportOptions::default()
        };
        let e = import_err(import_file(&f, &opts, &out).unwrap_err());
        assert_eq!(e.exit_code(), 2);
        let msg = e.to_string();
        assert!(msg.contains("--sensor-id") && msg.contains(why), "{msg}");
        assert!(
            msg.contains(&format!("{id:?}")),
            "names the id (escaped): {msg}"
        );
        assert!(
            !msg.contains('\n') && !msg.contains('\t') && !msg.contains('\u{1b}'),
            "{msg:?}"
        );
        assert!(!out.exists(), "nothing written for {id:?}");
    }
    for id in ["imu0", "Phone_A-2"] {
        let opts = ImportOptions {
            sensor_id: id.to_owned(),
            ..ImportOptions::default()
        };
        import_file(&f, &opts, &out).unwrap();
    }
}

#[test]
fn a_session_that_cannot_be_written_names_the_file_once() {
    let dir = tempfile::tempdir().unwrap();
    let f = log(dir.path(), "log.csv", None);
    let out = dir.path().join("no_such_dir").join("x.mcap");
    let e = import_err(import_file(&f, &ImportOptions::default(), &out).unwrap_err());
    assert_eq!(e.exit_code(), 1);
    assert!(matches!(e, ImportError::Write(_)), "{e:?}");
    let msg = e.to_string();
    assert_eq!(msg.matches("x.mcap").count(), 1, "{msg}");
    assert!(
        msg.starts_with("creating ") && msg.contains("x.mcap.partial"),
        "{msg}"
    );
}
