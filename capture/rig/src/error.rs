//! The rig crate's error: which file, and the underlying error or the failed check.

use std::path::PathBuf;

/// Result alias for the rig crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A rig file that could not be read, parsed or accepted.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file could not be read.
    #[error("reading rig file {}: {source}", path.display())]
    Read {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The text is not TOML, or not the rig file's shape (unknown key, wrong type).
    #[error("{}: {source}", path.display())]
    Parse {
        /// The file concerned.
        path: PathBuf,
        /// The TOML/serde error (line, column, key).
        #[source]
        source: toml::de::Error,
    },
    /// The file parsed but a value is inconsistent or out of range.
    #[error("{}: {problem}", path.display())]
    Invalid {
        /// The file concerned.
        path: PathBuf,
        /// The check that failed: the field, what was expected and what was got.
        #[source]
        problem: crate::check::Problem,
    },
}
