//! The read-ahead of `SessionReader` (chunks decompressed on rayon's pool, records merged in
//! file order) changes nothing: a simulated session recorded with the real recorder, fitted
//! on a 1-thread pool (every chunk decoded by the reading thread) and on a 4-thread pool,
//! writes byte-identical outputs (fit JSON, calibration files, window tables).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use imurig_capture::cli::SIM_RIG_TOML;
use imurig_capture::config::RigConfig;
use imurig_capture::plan::builtin::builtin;
use imurig_pipeline::output::write_outputs;
use imurig_pipeline::pipeline::{FitOptions, fit_sessions};
use imurig_tests::sim_session::record_seeded;

fn record_session(path: &Path) {
    let rig = RigConfig::from_toml_str(SIM_RIG_TOML, "sim.toml").unwrap();
    record_seeded(&rig, 5, &builtin("six-position").unwrap(), path);
}

fn fit_on(threads: usize, session: &Path, out: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let report = pool
        .install(|| fit_sessions(&[session.to_owned()], &FitOptions::default()))
        .unwrap();
    assert!(!report.fits.is_empty());
    write_outputs(&report, out)
        .unwrap()
        .into_iter()
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p.strip_prefix(out).unwrap().to_owned(), bytes)
        })
        .collect()
}

#[test]
fn one_thread_and_four_threads_write_the_same_fit() {
    let dir = tempfile::tempdir().unwrap();
    let session = dir.path().join("s.mcap");
    record_session(&session);
    let chunks = imurig_schemas::SessionReader::open(&session)
        .unwrap()
        .chunk_count();
    assert!(chunks > 8, "{chunks} chunks: too few to read ahead");
    let one = fit_on(1, &session, &dir.path().join("one"));
    let four = fit_on(4, &session, &dir.path().join("four"));
    assert!(
        one.keys()
            .any(|p| p.extension().is_some_and(|e| e == "json")),
        "{:?}",
        one.keys()
    );
    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        four.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &one {
        assert!(four[name] == *bytes, "{} differs", name.display());
    }
}
