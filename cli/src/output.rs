//! Output targets: `-` means stdout where a command writes a single file
//! ([`write_or_stdout`]); commands that write a directory or a seekable container refuse it
//! clearly ([`refuse_stdout`]) instead of creating a file named `-`. `--json` prints one
//! document on stdout and nothing else ([`print_json`]).

use std::io::Write as _;
use std::path::Path;

use crate::Error;

/// The spelling of stdout as an output path.
pub const STDOUT: &str = "-";

/// True when `path` is `-` (stdout).
pub fn is_stdout(path: &Path) -> bool {
    path.as_os_str() == STDOUT
}

/// `Err` (bad input) when `path` is `-`: `what` the command writes, `why` it cannot be
/// streamed, `instead` what to give.
pub fn refuse_stdout(path: &Path, what: &str, why: &str, instead: &str) -> Result<(), Error> {
    if is_stdout(path) {
        return Err(Error::StdoutRefused {
            what: what.to_owned(),
            why: why.to_owned(),
            instead: instead.to_owned(),
        });
    }
    Ok(())
}

fn write_stdout(bytes: &[u8]) -> Result<(), Error> {
    let mut o = std::io::stdout().lock();
    o.write_all(bytes)
        .and_then(|()| o.flush())
        .map_err(|source| Error::Write {
            what: "stdout".to_owned(),
            source,
        })
}

/// Writes `bytes` to `path`, or to stdout when `path` is `-`.
pub fn write_or_stdout(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    if is_stdout(path) {
        return write_stdout(bytes);
    }
    std::fs::write(path, bytes).map_err(|source| Error::Write {
        what: path.display().to_string(),
        source,
    })
}

/// The `--json` output: `value` as one pretty-printed JSON document on stdout, with a final
/// newline.
pub fn print_json<T: serde::Serialize + ?Sized>(value: &T) -> Result<(), Error> {
    let mut s = serde_json::to_string_pretty(value)?;
    s.push('\n');
    write_stdout(s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dash_is_stdout_and_refused_where_it_cannot_be() {
        assert!(is_stdout(Path::new("-")));
        assert!(!is_stdout(Path::new("./-")));
        let e = refuse_stdout(Path::new("-"), "an MCAP session", "it seeks", "file path")
            .unwrap_err()
            .to_string();
        assert!(e.contains("--out -") && e.contains("file path"), "{e}");
        assert!(refuse_stdout(Path::new("s.mcap"), "x", "y", "z").is_ok());
    }

    #[test]
    fn a_file_target_is_written() {
        let dir = std::env::temp_dir().join(format!("imurig-cli-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.txt");
        write_or_stdout(&p, b"hi").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"hi");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
