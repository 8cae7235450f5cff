//! Underlying errors in a form the crate's errors can hold, clone and compare:
//! [`SessionError`] (the session reader's) and [`SourceError`] (I/O, JSON, CSV, drawing).

/// A session-reader error shared between clones of [`crate::Error`] (the reader's error owns an
/// `std::io::Error`, which cannot be cloned). Two are equal when they read the same.
#[derive(Debug, Clone)]
pub struct SessionError(pub std::sync::Arc<imurig_schemas::Error>);

impl std::fmt::Display for SessionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for SessionError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        std::error::Error::source(&*self.0)
    }
}

impl PartialEq for SessionError {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0) || self.0.to_string() == other.0.to_string()
    }
}

/// The underlying error of a failed write (I/O, JSON, CSV, drawing), kept as the error's
/// `source()` and shared between clones. Two are equal when they read the same.
#[derive(Debug, Clone)]
pub struct SourceError(pub std::sync::Arc<dyn std::error::Error + Send + Sync>);

impl SourceError {
    /// Wraps `e`.
    pub fn new(e: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self(std::sync::Arc::new(e))
    }
}

impl std::fmt::Display for SourceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for SourceError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl PartialEq for SourceError {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0) || self.0.to_string() == other.0.to_string()
    }
}
