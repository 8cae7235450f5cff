//! Unit plausibility of `import`: raw counts imported with the default unit (m/s^2 or rad/s)
//! are refused with the likely unit; values in g stated as m/s^2, and a gyro beyond 2000
//! deg/s, import with a note naming the likely unit.
// Tests: a panic is a failure.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fmt::Write as _;

use imurig_pipeline::import::{ImportError, ImportOptions, import_file};

fn log(rows: usize, accel: [f64; 3], gyro: [f64; 3]) -> String {
    let mut s = String::from("t,ax,ay,az,gx,gy,gz\n");
    for i in 0..rows {
        let _ = writeln!(
            s,
            "{:.3},{},{},{},{},{},{}",
            i as f64 * 0.01,
            accel[0],
            accel[1],
            accel[2],
            gyro[0],
            gyro[1],
            gyro[2]
        );
    }
    s
}

#[test]
fn raw_counts_with_the_default_unit_fail_with_the_hint() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("counts.csv");
    std::fs::write(&src, log(1200, [12.0, -40.0, 16384.0], [3.0, -2.0, 1.0])).unwrap();
    let out = dir.path().join("s.mcap");
    let e = import_file(&src, &ImportOptions::default(), &out).unwrap_err();
    // A File error: the user's to fix, exit code 2.
    assert!(
        matches!(&e, imurig_pipeline::Error::Import(ie @ ImportError::File { .. }) if ie.exit_code() == 2),
        "{e}"
    );
    let m = e.to_string();
    assert!(
        m.contains("counts.csv")
            && m.contains("looks like raw counts (about 16384 per g)")
            && m.contains("use --accel-unit counts:LSB_PER_G"),
        "{m}"
    );
    assert!(!out.exists(), "no session is left behind");
}

#[test]
fn values_in_g_stated_as_mps2_are_noted() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("g.csv");
    std::fs::write(&src, log(50, [0.0, 0.0, 1.0], [0.0; 3])).unwrap();
    let r = import_file(&src, &ImportOptions::default(), dir.path().join("s.mcap")).unwrap();
    assert!(
        r.notes.iter().any(|n| n.contains("use --accel-unit g")),
        "{:?}",
        r.notes
    );
    let gyro = dir.path().join("dps.csv");
    // a 100 deg/s spin stated as rad/s: 5700 deg/s, beyond any full scale but not beyond
    // reach (GYRO_REFUSE_RADPS): a note
    std::fs::write(&gyro, log(50, [0.0, 0.0, 9.8], [0.0, 0.0, 100.0])).unwrap();
    let r = import_file(&gyro, &ImportOptions::default(), dir.path().join("d.mcap")).unwrap();
    assert!(
        r.notes.iter().any(|n| n.contains("--gyro-unit dps")),
        "{:?}",
        r.notes
    );
}

#[test]
fn raw_gyroscope_codes_stated_as_rad_s_are_refused() {
    // an unsigned 16-bit ADC at rest reads about 32768 counts per axis: no gyroscope turns at
    // 56,000 rad/s, so the import stops (exit 2) naming the likely unit
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("codes.csv");
    std::fs::write(&src, log(50, [0.0, 0.0, 9.8], [32786.0, 32429.0, 32499.0])).unwrap();
    let out = dir.path().join("c.mcap");
    let err = import_file(&src, &ImportOptions::default(), &out).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("--gyro-unit counts:LSB_PER_DPS") && text.contains("codes.csv"),
        "{text}"
    );
    assert!(!out.exists(), "nothing written on a refused import");
}
