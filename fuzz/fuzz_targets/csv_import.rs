//! The analyzer's CSV/text import (`imurig_pipeline::import::import_file`) on arbitrary text.
//!
//! Input: byte 0 picks options (header mode, `--skip-bad-rows`, delimiter or sniffing,
//! `--rate`, `#` comments, gyro unit), the rest is the file. The file is written to a
//! per-process temporary directory and imported into a session there. Checks, besides "no
//! panic": a successful import writes a session that `SessionReader` opens completely, with
//! exactly `samples_written` messages on the IMU topic.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use imurig_pipeline::import::units::GyroUnit;
use imurig_pipeline::import::{Delimiter, HeaderMode, ImportOptions, import_file};
use imurig_schemas::{SessionReader, topics};
use libfuzzer_sys::fuzz_target;

fn dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("imurig-fuzz-csv-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("creating {}: {e}", d.display()));
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&o, file)) = data.split_first() else {
        return;
    };
    let mut opts = ImportOptions::default();
    opts.header = match o & 3 {
        1 => HeaderMode::Yes,
        2 => HeaderMode::No,
        _ => HeaderMode::Auto,
    };
    opts.skip_bad_rows = o & 4 != 0;
    opts.delimiter = match (o >> 3) & 7 {
        v @ 3..=7 => Some(Delimiter::CANDIDATES[usize::from(v - 3)]),
        _ => None,
    };
    if o & 64 != 0 {
        opts.rate_hz = Some(100.0);
        opts.gyro_unit = GyroUnit::Dps;
    }
    if o & 128 != 0 {
        opts.comment = Some(b'#');
    }

    let input = dir().join("log.csv");
    let output = dir().join("log.mcap");
    std::fs::write(&input, file).unwrap_or_else(|e| panic!("writing {}: {e}", input.display()));
    let _ = std::fs::remove_file(&output);

    let Ok(report) = import_file(&input, &opts, &output) else {
        return;
    };
    let mut reader = SessionReader::open(&output)
        .unwrap_or_else(|e| panic!("the imported session does not open: {e}"));
    assert!(reader.truncated().is_none(), "{:?}", reader.truncated());
    let topic = topics::imu(&opts.sensor_id);
    let mut imu = 0u64;
    while let Some(m) = reader
        .next_message()
        .unwrap_or_else(|e| panic!("reading the imported session: {e}"))
    {
        if m.topic() == topic {
            imu += 1;
        }
    }
    assert_eq!(imu, report.samples_written, "{report}");
});
