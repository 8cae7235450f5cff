//! Fleets on a cluster engine: a manifest of sessions, a shard of it per task, and one result
//! per session written atomically and skipped when already present for the same input and
//! software version (so an interrupted or repeated array job resumes).
//!
//! - A manifest is a text file, one session path per line; `#` starts a comment, blank lines
//!   are skipped, relative paths are relative to the manifest's directory.
//! - `--shard I/N` takes the sessions whose manifest index `k` (0-based, comments not counted)
//!   has `k mod N == I`; `env/N` reads `I` from the array engine: Slurm's
//!   `SLURM_ARRAY_TASK_ID` (minus `SLURM_ARRAY_TASK_MIN`) or Kubernetes' `JOB_COMPLETION_INDEX`.
//! - The result of session `k` lives in `OUT/sessions/<key>/` (`key` = `k` zero-padded, then
//!   the file stem) with `result.json` ([`ResultMarker`]: the input path, its SHA-256 and size,
//!   the software version) written last; the directory is built under a temporary name and
//!   renamed into place, so a crash leaves either nothing or a whole result.

use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};

/// The sessions a manifest lists, in order.
pub fn load_manifest(path: &Path) -> Result<Vec<PathBuf>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::invalid(
            "--manifest",
            "a readable text file, one session path per line",
            format!("{}: {e}", path.display()),
        )
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut out: Vec<PathBuf> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let p = Path::new(line);
        let p = if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        };
        if out.contains(&p) {
            return Err(Error::invalid(
                &format!("{} line {}", path.display(), n + 1),
                "each session once",
                format!("{} again", p.display()),
            ));
        }
        out.push(p);
    }
    if out.is_empty() {
        return Err(Error::invalid(
            "--manifest",
            "at least one session path",
            format!("{}: none", path.display()),
        ));
    }
    Ok(out)
}

/// One task's part of a manifest.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This task, `0..count`.
    pub index: usize,
    /// Tasks in all.
    pub count: usize,
}

fn env_index() -> Option<std::result::Result<usize, String>> {
    let get = |k: &str| std::env::var(k).ok();
    let parse = |k: &str, v: String| {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("{k}={v:?} is not an index"))
    };
    if let Some(id) = get("SLURM_ARRAY_TASK_ID") {
        let min = match get("SLURM_ARRAY_TASK_MIN").map(|v| parse("SLURM_ARRAY_TASK_MIN", v)) {
            Some(Ok(m)) => m,
            Some(Err(e)) => return Some(Err(e)),
            None => 0,
        };
        return Some(parse("SLURM_ARRAY_TASK_ID", id).and_then(|i| {
            i.checked_sub(min)
                .ok_or_else(|| format!("SLURM_ARRAY_TASK_ID {i} below SLURM_ARRAY_TASK_MIN {min}"))
        }));
    }
    get("JOB_COMPLETION_INDEX").map(|v| parse("JOB_COMPLETION_INDEX", v))
}

impl Shard {
    /// Parses `I/N` or `env/N`.
    pub fn parse(text: &str) -> Result<Self> {
        let bad = |why: String| Error::invalid("--shard", "I/N with 0 <= I < N, or env/N", why);
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad(format!("{text:?}")))?;
        let count: usize = n
            .trim()
            .parse()
            .ok()
            .filter(|&c| c > 0)
            .ok_or_else(|| bad(format!("{text:?}: N must be a positive integer")))?;
        let index = if i.trim() == "env" {
            env_index()
                .ok_or_else(|| {
                    bad(format!(
                        "{text:?}, but neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set"
                    ))
                })?
                .map_err(bad)?
        } else {
            i.trim()
                .parse()
                .map_err(|_| bad(format!("{text:?}: I must be an integer or env")))?
        };
        if index >= count {
            return Err(bad(format!("{text:?}: index {index} is not below {count}")));
        }
        Ok(Self { index, count })
    }

    /// The manifest entries of this shard, with their manifest indices.
    pub fn select(self, paths: &[PathBuf]) -> Vec<(usize, PathBuf)> {
        paths
            .iter()
            .enumerate()
            .filter(|(k, _)| k % self.count == self.index)
            .map(|(k, p)| (k, p.clone()))
            .collect()
    }
}

/// Hex SHA-256 of a file's bytes.
pub fn sha256_file(path: &Path) -> Result<String> {
    let mut f = std::fs::File::open(path).map_err(|e| Error::BadSession {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let mut h = Sha256::new();
    std::io::copy(&mut f, &mut h).map_err(|e| Error::BadSession {
        path: path.display().to_string(),
        message: format!("reading: {e}"),
    })?;
    Ok(format!("{:x}", h.finalize()))
}

/// What a finished per-session result says about its input.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ResultMarker {
    /// The session file as the manifest gave it.
    pub input: PathBuf,
    /// SHA-256 of its bytes.
    pub sha256: String,
    /// Its size, bytes.
    pub bytes: u64,
    /// The software that made the result.
    pub software_version: String,
}

/// The marker's file name inside a result directory.
pub const MARKER: &str = "result.json";

/// `00007-run3` for manifest index 7 and `run3.mcap`.
pub fn result_key(index: usize, path: &Path) -> String {
    let stem = path
        .file_stem()
        .map_or_else(|| "session".into(), |s| s.to_string_lossy().into_owned());
    let stem: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{index:05}-{stem}")
}

/// True when `dir` holds a finished result for exactly `marker`'s input and version.
pub fn is_done(dir: &Path, marker: &ResultMarker) -> bool {
    std::fs::read_to_string(dir.join(MARKER))
        .ok()
        .and_then(|t| serde_json::from_str::<ResultMarker>(&t).ok())
        .is_some_and(|m| m.sha256 == marker.sha256 && m.software_version == marker.software_version)
}

fn out_err(path: &Path, e: impl std::error::Error + Send + Sync + 'static) -> Error {
    Error::output(path, e)
}

/// Builds a result in a temporary sibling of `dir` with `fill`, writes the marker last, and
/// renames it into place (replacing a stale result).
pub fn commit_result(
    dir: &Path,
    marker: &ResultMarker,
    fill: impl FnOnce(&Path) -> Result<()>,
) -> Result<()> {
    let parent = dir.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| out_err(parent, e))?;
    let name = dir
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| out_err(&tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| out_err(&tmp, e))?;
    if let Err(e) = fill(&tmp) {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    let text = serde_json::to_string_pretty(marker).map_err(|e| out_err(&tmp, e))?;
    write_synced(&tmp.join(MARKER), text.as_bytes())?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(|e| out_err(dir, e))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| out_err(dir, e))
}

/// Writes `bytes` to `path` through a temporary file and a rename (never a half file).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    write_synced(&tmp, bytes)?;
    std::fs::rename(&tmp, path).map_err(|e| out_err(path, e))
}

fn write_synced(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = std::fs::File::create(path).map_err(|e| out_err(path, e))?;
    f.write_all(bytes).map_err(|e| out_err(path, e))?;
    f.sync_all().map_err(|e| out_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_manifest() {
        let paths: Vec<PathBuf> = (0..10)
            .map(|i| PathBuf::from(format!("s{i}.mcap")))
            .collect();
        let mut seen = Vec::new();
        for i in 0..4 {
            let s = Shard::parse(&format!("{i}/4")).unwrap();
            seen.extend(s.select(&paths).into_iter().map(|(k, _)| k));
        }
        seen.sort_unstable();
        assert_eq!(seen, (0..10).collect::<Vec<_>>());
        for bad in ["4/4", "1/0", "x/3", "3", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_manifest_resolves_relative_paths_and_refuses_repeats() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.txt");
        std::fs::write(&m, "# fleet\na.mcap\n\n/abs/b.mcap  # comment\n").unwrap();
        let p = load_manifest(&m).unwrap();
        assert_eq!(
            p,
            vec![dir.path().join("a.mcap"), PathBuf::from("/abs/b.mcap")]
        );
        std::fs::write(&m, "a.mcap\na.mcap\n").unwrap();
        assert!(
            load_manifest(&m)
                .unwrap_err()
                .to_string()
                .contains("line 2")
        );
        std::fs::write(&m, "# nothing\n").unwrap();
        assert!(load_manifest(&m).is_err());
    }

    #[test]
    fn a_result_is_done_only_for_the_same_input_and_version() {
        let dir = tempfile::tempdir().unwrap();
        let r = dir.path().join("sessions").join("00000-a");
        let marker = ResultMarker {
            input: "a.mcap".into(),
            sha256: "ab".into(),
            bytes: 1,
            software_version: "0.1.0".into(),
        };
        assert!(!is_done(&r, &marker));
        commit_result(&r, &marker, |tmp| {
            write_atomically(&tmp.join("x.json"), b"{}")
        })
        .unwrap();
        assert!(is_done(&r, &marker));
        assert!(r.join("x.json").exists());
        let other = ResultMarker {
            sha256: "cd".into(),
            ..marker.clone()
        };
        assert!(!is_done(&r, &other));
        // A failing fill leaves the old result in place and no temporary directory behind.
        let e = commit_result(&r, &other, |_| Err(Error::invalid("x", "y", "z")));
        assert!(e.is_err());
        assert!(is_done(&r, &marker));
        let names: Vec<_> = std::fs::read_dir(dir.path().join("sessions"))
            .unwrap()
            .collect();
        assert_eq!(names.len(), 1);
    }
}
