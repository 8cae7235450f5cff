//! The one error type of the capture library.
//!
//! Variants are grouped by area; each message says what was expected and what was got.

use std::path::PathBuf;

/// Result alias for the capture library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while simulating, driving or recording the rig.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file or device failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A configuration or plan file could not be parsed or is inconsistent.
    #[error("{path}: {message}")]
    Config {
        /// The file concerned.
        path: PathBuf,
        /// Expected versus got.
        message: String,
    },
    /// A device answered something other than the protocol allows.
    #[error("device {device}: {message}")]
    Protocol {
        /// Device name from the rig configuration.
        device: String,
        /// Expected versus got.
        message: String,
    },
    /// A device did not answer in time.
    #[error("device {device}: no answer to {what} within {timeout_ms} ms")]
    Timeout {
        /// Device name from the rig configuration.
        device: String,
        /// The request that went unanswered.
        what: String,
        /// The timeout that expired.
        timeout_ms: u64,
    },
    /// A requested motion is outside the software limits; nothing was sent.
    #[error(
        "axis {axis}: target {target_deg:.3} deg outside the limits [{min_deg}, {max_deg}] deg"
    )]
    Limit {
        /// Axis name.
        axis: String,
        /// Requested target, degrees.
        target_deg: f64,
        /// Lower limit, degrees.
        min_deg: f64,
        /// Upper limit, degrees.
        max_deg: f64,
    },
    /// An invalid argument or state.
    #[error("{0}")]
    Invalid(String),
    /// The operator interrupted the run (Ctrl-C).
    #[error("interrupted by the operator ({0})")]
    Interrupted(String),
    /// A rig file could not be read, parsed or accepted (`imurig-rig`).
    #[error(transparent)]
    Rig(#[from] imurig_rig::Error),
    /// The simulator refused a configuration or failed (`imurig-sim`).
    #[error(transparent)]
    Sim(#[from] imurig_sim::Error),
    /// Writing the session failed.
    #[error(transparent)]
    Session(#[from] imurig_schemas::Error),
    /// The analyzer failed on sessions this crate recorded (`demo`).
    #[error("analysis: {0}")]
    Analyze(#[from] imurig_pipeline::Error),
    /// The report on sessions this crate recorded failed (`imurig-demo`). Boxed so that the
    /// recorder does not link the report crate (and plotters); the source is kept.
    #[error("analysis: {source}")]
    Report {
        /// The report's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}
