//! What the analyzer reads: an imurig session, any other ROS 2 MCAP file with
//! `sensor_msgs/msg/Imu` topics, or a rosbag2 directory (`metadata.yaml` + its MCAP file).
//!
//! A rosbag2 directory is resolved to its MCAP file through `metadata.yaml`
//! (`storage_identifier: mcap`, the one entry of `relative_file_paths`); a bag split into
//! several files is refused with the files named (pass one of them). Reading the file is
//! [`SessionReader::open_any`]: no imurig metadata is needed, `--topic` picks IMU topics.

use std::path::{Path, PathBuf};

use imurig_schemas::{ReadOptions, SessionReader};

use crate::error::{Error, Result};

/// The rosbag2 metadata file of a bag directory.
pub const ROSBAG2_METADATA: &str = "metadata.yaml";

fn bad(path: &Path, message: impl Into<String>) -> Error {
    Error::BadSession {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// The MCAP file to read for `path`: the file itself, or the one file a rosbag2 directory's
/// `metadata.yaml` lists.
pub fn resolve_input(path: &Path) -> Result<PathBuf> {
    if !path.exists() {
        return Err(bad(path, "no such file"));
    }
    if !path.is_dir() {
        return Ok(path.to_owned());
    }
    let meta = path.join(ROSBAG2_METADATA);
    let text = std::fs::read_to_string(&meta).map_err(|e| {
        bad(
            path,
            format!("a directory is read as a rosbag2 bag, but {ROSBAG2_METADATA}: {e}"),
        )
    })?;
    let bag = parse_metadata(&text);
    match bag.storage.as_deref() {
        Some("mcap") => {}
        other => {
            return Err(bad(
                &meta,
                format!(
                    "expected storage_identifier: mcap, got {}",
                    other.unwrap_or("none")
                ),
            ));
        }
    }
    match bag.files.as_slice() {
        [one] => {
            // rosbag2 lists paths relative to the bag directory (older versions prefixed
            // the directory name): the file name is what counts.
            let name = Path::new(one).file_name().unwrap_or_default();
            Ok(path.join(name))
        }
        [] => Err(bad(&meta, "relative_file_paths lists no file")),
        many => Err(bad(
            &meta,
            format!(
                "the bag is split into {} files ({}): pass one of them",
                many.len(),
                many.join(", ")
            ),
        )),
    }
}

/// Opens `path` (file or rosbag2 directory) for the analyzer; `imu_topics` picks IMU topics
/// (empty: all).
pub fn open_input(path: &Path, imu_topics: &[String]) -> Result<SessionReader> {
    let file = resolve_input(path)?;
    SessionReader::open_any(
        &file,
        ReadOptions {
            imu_topics: imu_topics.to_vec(),
        },
    )
    .map_err(Error::from)
}

#[derive(Debug, Default, PartialEq)]
struct BagMetadata {
    storage: Option<String>,
    files: Vec<String>,
}

/// The two keys this module needs from a rosbag2 `metadata.yaml` (block style, as rosbag2
/// and rosbags write it): `storage_identifier` and the `relative_file_paths` list.
fn parse_metadata(text: &str) -> BagMetadata {
    let mut out = BagMetadata::default();
    let mut list_indent: Option<usize> = None;
    for line in text.lines() {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim();
        if let Some(ind) = list_indent {
            if let Some(item) = t.strip_prefix("- ")
                && indent >= ind
            {
                out.files.push(unquote(item));
                continue;
            }
            list_indent = None;
        }
        if let Some(v) = t.strip_prefix("storage_identifier:") {
            out.storage = Some(unquote(v));
        } else if let Some(v) = t.strip_prefix("relative_file_paths:") {
            let v = v.trim();
            if let Some(inner) = v.strip_prefix('[').and_then(|v| v.strip_suffix(']')) {
                out.files
                    .extend(inner.split(',').map(unquote).filter(|s| !s.is_empty()));
            } else {
                list_indent = Some(indent);
            }
        }
    }
    out
}

fn unquote(s: &str) -> String {
    s.trim().trim_matches(|c| c == '"' || c == '\'').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_what_rosbag2_writes() {
        let text = "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  \
                    relative_file_paths:\n  - bag_0.mcap\n  starting_time:\n    \
                    nanoseconds_since_epoch: 1\n  files:\n  - path: bag_0.mcap\n";
        assert_eq!(
            parse_metadata(text),
            BagMetadata {
                storage: Some("mcap".into()),
                files: vec!["bag_0.mcap".into()],
            }
        );
        let flow = "  storage_identifier: 'sqlite3'\n  relative_file_paths: [a.db3, \"b.db3\"]\n";
        assert_eq!(
            parse_metadata(flow),
            BagMetadata {
                storage: Some("sqlite3".into()),
                files: vec!["a.db3".into(), "b.db3".into()],
            }
        );
    }

    #[test]
    fn directories_resolve_to_their_one_mcap() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path();
        assert!(resolve_input(bag).is_err(), "no metadata.yaml");
        std::fs::write(
            bag.join(ROSBAG2_METADATA),
            "x:\n  storage_identifier: mcap\n  relative_file_paths:\n  - d/b_0.mcap\n",
        )
        .unwrap();
        assert_eq!(resolve_input(bag).unwrap(), bag.join("b_0.mcap"));
        std::fs::write(
            bag.join(ROSBAG2_METADATA),
            "x:\n  storage_identifier: mcap\n  relative_file_paths:\n  - a.mcap\n  - b.mcap\n",
        )
        .unwrap();
        let e = resolve_input(bag).unwrap_err().to_string();
        assert!(e.contains("split into 2 files (a.mcap, b.mcap)"), "{e}");
        std::fs::write(
            bag.join(ROSBAG2_METADATA),
            "x:\n  storage_identifier: sqlite3\n  relative_file_paths:\n  - a.db3\n",
        )
        .unwrap();
        let e = resolve_input(bag).unwrap_err().to_string();
        assert!(
            e.contains("expected storage_identifier: mcap, got sqlite3"),
            "{e}"
        );
    }
}
