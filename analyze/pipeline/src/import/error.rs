//! [`ImportError`]: what went wrong while importing a text log, with the file, line and column.

use std::fmt;

/// Where in the input file a problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// The input file as given.
    pub path: String,
    /// 1-based line number in the file (header, comments and skipped lines counted).
    pub line: u64,
    /// 1-based field number and the column's name, when one field is at fault.
    pub column: Option<(usize, String)>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: line {}", self.path, self.line)?;
        if let Some((i, name)) = &self.column {
            write!(f, ", column {i} ({name:?})")?;
        }
        Ok(())
    }
}

/// Everything that can go wrong in an import. All but [`ImportError::Output`] and
/// [`ImportError::Write`] are the user's to fix (exit code 2, see [`ImportError::exit_code`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// The options are inconsistent or incomplete (e.g. no time column and no `--rate`).
    #[error("import: {message}")]
    Usage {
        /// What is wrong and how to fix it.
        message: String,
    },
    /// The input file cannot be opened or read.
    #[error("{path}: {message}")]
    Open {
        /// The input file.
        path: String,
        /// The I/O error.
        message: String,
    },
    /// A row or field of the input is wrong.
    #[error("{at}: {message}")]
    Input {
        /// File, line and column.
        at: Location,
        /// Expected versus got.
        message: String,
    },
    /// The input as a whole is unusable (empty, no data rows, no header where one is needed).
    #[error("{path}: {message}")]
    File {
        /// The input file.
        path: String,
        /// Expected versus got.
        message: String,
    },
    /// The session writer failed; its error names the file it writes once (the
    /// `<out>.partial` file renamed into place at the end), so nothing is added here.
    #[error(transparent)]
    Write(#[from] crate::shared::SessionError),
    /// Putting the written session into place failed.
    #[error("{path}: writing the session: {message}")]
    Output {
        /// The session file.
        path: String,
        /// The underlying error.
        message: String,
    },
}

impl ImportError {
    /// Shorthand for [`ImportError::Usage`].
    pub fn usage(message: impl Into<String>) -> Self {
        Self::Usage {
            message: message.into(),
        }
    }

    /// The process exit code this error calls for ([`imurig_schemas::exit`]): bad usage or
    /// bad input (2), or failure (1) when the session could not be written.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Output { .. } | Self::Write(_) => imurig_schemas::exit::FAILURE,
            _ => imurig_schemas::exit::BAD_INPUT,
        }
    }
}

impl From<imurig_schemas::Error> for ImportError {
    fn from(e: imurig_schemas::Error) -> Self {
        Self::Write(crate::shared::SessionError(std::sync::Arc::new(e)))
    }
}
