//! [`SessionError`]: the session reader's error in a form [`crate::Error`] and
//! [`crate::import::ImportError`] can both hold and clone.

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
