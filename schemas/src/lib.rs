//! imurig session format (work in progress).

/// Placeholder error type, replaced by the session-format work.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Error(pub String);
