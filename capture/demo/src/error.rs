//! The demo's error: the recorder's and the report's errors it passes on (sources kept),
//! and its own refusals, one variant each.

/// Result alias for the demo.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can stop a demo.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Recording (or the recorder's quick fit) failed.
    #[error(transparent)]
    Capture(#[from] imurig_capture::Error),
    /// The report on the recorded sessions failed.
    #[error("analysis: {0}")]
    Report(#[from] imurig_report::Error),
    /// `--runs 0`.
    #[error("--runs: expected at least 1, got 0")]
    NoRuns,
    /// A run whose simulated sensors are not those of run 1 (the truth seed not applied).
    #[error("run {run}: the simulated sensors differ from run 1 (truth seed not applied)")]
    TruthNotRepeated {
        /// The run, from 1.
        run: usize,
    },
    /// No run was recorded (only with `runs` = 0, which [`Error::NoRuns`] refuses first).
    #[error("no run recorded")]
    NoRunRecorded,
    /// The verification run stopped early.
    #[error("verification run: {fault}")]
    VerificationFault {
        /// The run's fault.
        fault: String,
    },
}

impl Error {
    /// True for bad input (exit code 2, docs/CONTRACTS.md), as the recorder decides for its
    /// own errors ([`imurig_capture::cli::is_bad_input`]).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::Capture(e) => imurig_capture::cli::is_bad_input(e),
            // Kept as they were when these were the recorder's `Invalid` strings.
            Self::NoRuns
            | Self::TruthNotRepeated { .. }
            | Self::NoRunRecorded
            | Self::VerificationFault { .. } => true,
            Self::Report(_) => false,
        }
    }
}

/// Errors of the crates below the recorder pass through the recorder's error, as they did
/// (the analyzer's read `analysis: ...`; the rig file's and the simulator's unchanged).
macro_rules! through_capture {
    ($($t:ty),*) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Self::Capture(e.into())
            }
        }
    )*};
}

through_capture!(
    imurig_pipeline::Error,
    imurig_capture::sim::Error,
    imurig_capture::config::Error
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_are_bad_input_and_keep_their_text() {
        assert!(Error::NoRuns.is_bad_input());
        assert_eq!(
            Error::NoRuns.to_string(),
            "--runs: expected at least 1, got 0"
        );
        let f = Error::VerificationFault {
            fault: "axis z stalled".into(),
        };
        assert_eq!(f.to_string(), "verification run: axis z stalled");
        // A session that cannot be written is a failure, not bad input.
        let io = Error::from(imurig_capture::Error::Io {
            context: "writing".into(),
            source: std::io::Error::other("disk full"),
        });
        assert!(!io.is_bad_input());
    }
}
