//! `imurig-analyze fit --manifest FILE [--shard I/N]`: one array task's share of a fleet
//! ([`imurig_pipeline::fleet`]). Each session of the shard is replayed and fitted on its own;
//! its result directory holds the fit files and the report input (window means with their
//! covariances, references and labels: everything `report` needs, exactly), so that
//! `imurig-analyze report OUT/report-inputs --out REPORT` reduces over the whole fleet
//! without reading a session again. Results already present for the same input bytes and
//! software version are skipped.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use imurig_pipeline::fleet::{
    ResultMarker, Shard, commit_result, is_done, load_manifest, result_key, sha256_file,
    write_atomically,
};
use imurig_pipeline::output::write_outputs;
use imurig_pipeline::pipeline::{FitOptions, fit_replays};
use imurig_pipeline::replay::replay_session;
use imurig_report::from_replay::{from_replays, rig_options};
use imurig_report::{Error, Result};
use imurig_schemas::exit;

/// What happened to one session of the shard.
enum Outcome {
    Fitted { problems: Vec<String> },
    Skipped,
}

fn one(k: usize, path: &Path, out: &Path, opts: &FitOptions) -> Result<Outcome> {
    let key = result_key(k, path);
    let dir = out.join("sessions").join(&key);
    let bytes = std::fs::metadata(path)
        .map_err(|e| imurig_pipeline::Error::BadSession {
            path: path.display().to_string(),
            message: e.to_string(),
        })?
        .len();
    let marker = ResultMarker {
        input: path.to_path_buf(),
        sha256: sha256_file(path)?,
        bytes,
        software_version: env!("CARGO_PKG_VERSION").to_string(),
    };
    let inputs = out.join("report-inputs");
    let input_json = inputs.join(format!("{key}.json"));
    if is_done(&dir, &marker) && input_json.exists() {
        return Ok(Outcome::Skipped);
    }
    let replay = replay_session(path, &opts.replay)?;
    let mut input = from_replays(std::slice::from_ref(&replay));
    input.rig_options = Some(rig_options(std::slice::from_ref(&replay)));
    let report = fit_replays(vec![replay], opts);
    let problems = report.problems();
    let text = serde_json::to_vec(&input).map_err(|e| Error::output(&input_json, e))?;
    commit_result(&dir, &marker, |tmp| {
        write_outputs(&report, tmp)?;
        write_atomically(&tmp.join("report_input.json"), &text)
    })?;
    std::fs::create_dir_all(&inputs).map_err(|e| Error::output(&inputs, e))?;
    write_atomically(&input_json, &text)?;
    Ok(Outcome::Fitted { problems })
}

/// Runs one shard of a manifest into `out`.
pub fn run_shard(
    manifest: &Path,
    shard: Option<&str>,
    out: &Path,
    opts: &FitOptions,
    console: &imurig_cli::Console,
) -> Result<u8> {
    let all = load_manifest(manifest)?;
    let shard = match shard {
        Some(s) => Shard::parse(s)?,
        None => Shard { index: 0, count: 1 },
    };
    let mine: Vec<(usize, PathBuf)> = shard.select(&all);
    tracing::info!(
        "shard {}/{}: {} of {} session(s) in {}",
        shard.index,
        shard.count,
        mine.len(),
        all.len(),
        manifest.display()
    );
    let results: Vec<Result<Outcome>> = mine
        .par_iter()
        .map(|(k, p)| one(*k, p, out, opts))
        .collect();
    let (mut fitted, mut skipped, mut problems) = (0, 0, Vec::new());
    for ((_, p), r) in mine.iter().zip(results) {
        match r? {
            Outcome::Fitted { problems: pr } => {
                fitted += 1;
                problems.extend(pr.into_iter().map(|x| format!("{}: {x}", p.display())));
            }
            Outcome::Skipped => skipped += 1,
        }
    }
    console.out(&format!(
        "shard {}/{}: {fitted} session(s) fitted, {skipped} already done (same input and version); results in {}\n",
        shard.index,
        shard.count,
        out.join("sessions").display()
    ));
    for p in &problems {
        console.problem(p);
    }
    Ok(if problems.is_empty() {
        exit::OK
    } else {
        exit::DATA_LOST
    })
}
