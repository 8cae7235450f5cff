//! The pipeline's error type: the numeric core's errors, plus what reading sessions, importing
//! text logs and writing files can add. Every message says what was expected and what was found.

use thiserror::Error;

pub use crate::shared::{SessionError, SourceError};

/// Everything that can go wrong replaying, fitting, writing, exporting or importing.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A fit, the segmenter or the statistics refused the data (the core's message as is).
    #[error(transparent)]
    Core(#[from] imurig_core::Error),
    /// An input value is outside its valid domain (a file that is not a calibration, an
    /// option out of range, two sessions with one id).
    #[error("invalid input {name}: expected {expected}, got {got}")]
    InvalidInput {
        /// Name of the argument, field or file.
        name: String,
        /// What is valid.
        expected: String,
        /// What was given.
        got: String,
    },
    /// Importing a text log failed: bad options, bad input (file, line and column named), or
    /// the session could not be written; see [`crate::import::ImportError::exit_code`].
    #[error(transparent)]
    Import(#[from] crate::import::ImportError),
    /// A session file cannot be read: missing, not an MCAP session, an unsupported format
    /// version, a malformed record or message (the message names the file).
    #[error("{path}: {message}")]
    BadSession {
        /// The file.
        path: String,
        /// What is wrong, expected versus got.
        message: String,
    },
    /// The session reader refused a file; its error names the file once (and the byte
    /// offset, the topic), so nothing is added here.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// A noise file (`--noise`) cannot be read or is not JSON.
    #[error("reading noise file {path}: {source}")]
    NoiseFile {
        /// The file.
        path: String,
        /// The underlying error (I/O, JSON).
        source: SourceError,
    },
    /// Writing an output file failed.
    #[error("writing {path}: {source}")]
    Output {
        /// The file.
        path: String,
        /// The underlying error (I/O, JSON, CSV).
        source: SourceError,
    },
}

impl From<imurig_schemas::Error> for Error {
    fn from(e: imurig_schemas::Error) -> Self {
        Self::Session(SessionError(std::sync::Arc::new(e)))
    }
}

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Writing `path` failed with `e` ([`Error::Output`]).
    pub fn output(
        path: &std::path::Path,
        e: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Error::Output {
            path: path.display().to_string(),
            source: SourceError::new(e),
        }
    }

    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(name: &str, expected: &str, got: impl std::fmt::Display) -> Self {
        Error::InvalidInput {
            name: name.to_owned(),
            expected: expected.to_owned(),
            got: got.to_string(),
        }
    }

    /// True for the errors that mean bad input (an unreadable session, an invalid argument or
    /// value), which the CLI maps to exit code 2.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            Error::BadSession { .. }
                | Error::Session(_)
                | Error::NoiseFile { .. }
                | Error::InvalidInput { .. }
                | Error::Core(imurig_core::Error::InvalidInput { .. })
        )
    }
}
