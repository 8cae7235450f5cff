//! The report's error type: the pipeline's errors (reading sessions and fits), plus what
//! drawing plots, reading report inputs and specs and writing the report can add.

use thiserror::Error;

pub use imurig_pipeline::error::SourceError;

/// Everything that can go wrong building a report.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// Replaying, fitting or reading inputs failed (the pipeline's message as is).
    #[error(transparent)]
    Pipeline(#[from] imurig_pipeline::Error),
    /// Writing a report file or drawing a plot failed.
    #[error("writing {path}: {source}")]
    Output {
        /// The file (or `font` for the bundled font).
        path: String,
        /// The underlying error (I/O, drawing, the font).
        source: SourceError,
    },
}

/// A drawing step failed. plotters' errors are generic over the backend's error type and
/// borrow nothing `'static` in general, so a [`crate::plot::Draw`] implementation keeps
/// their text; the renderer adds the file.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{0}")]
pub struct DrawError(pub String);

impl From<imurig_core::Error> for Error {
    fn from(e: imurig_core::Error) -> Self {
        Self::Pipeline(e.into())
    }
}

impl From<imurig_schemas::Error> for Error {
    fn from(e: imurig_schemas::Error) -> Self {
        Self::Pipeline(e.into())
    }
}

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for an invalid-input error (the pipeline's [`imurig_pipeline::Error::InvalidInput`]).
    pub fn invalid(name: &str, expected: &str, got: impl std::fmt::Display) -> Self {
        Self::Pipeline(imurig_pipeline::Error::invalid(name, expected, got))
    }

    /// Writing `path` failed with `e`.
    pub fn output(
        path: &std::path::Path,
        e: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self::Output {
            path: path.display().to_string(),
            source: SourceError::new(e),
        }
    }
}
