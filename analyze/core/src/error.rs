//! The numeric core's one error type. Every message says what was expected and what was found.

use thiserror::Error;

/// Everything that can go wrong in segmentation, statistics and fitting.
///
/// The fitting variants are the method's way of saying "the data cannot determine the
/// parameters" instead of returning numbers.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// Too few usable windows (or samples) for the requested fit.
    #[error("{what}: expected at least {expected} usable observations, got {got}")]
    TooFewObservations {
        /// What was being fitted or computed.
        what: String,
        /// Minimum needed.
        expected: usize,
        /// Number available after flagged windows were left out.
        got: usize,
    },
    /// The design matrix does not determine every parameter.
    #[error(
        "{what}: the data do not determine {undetermined:?} (expected condition number <= {max_condition:e}, got {condition:e}); add poses that excite these parameters"
    )]
    Undetermined {
        /// What was being fitted.
        what: String,
        /// Names of the parameters in the weakly determined directions.
        undetermined: Vec<String>,
        /// Condition number of the column-equilibrated design matrix (infinite if rank-deficient).
        condition: f64,
        /// The configured limit.
        max_condition: f64,
    },
    /// A window covariance that should be positive definite is not.
    #[error(
        "window '{window}': expected a positive definite covariance of the mean, got one that is not (zero-variance data? set a variance floor)"
    )]
    NonPositiveCovariance {
        /// Label of the offending window.
        window: String,
    },
    /// A fitted matrix that must be invertible is singular.
    #[error("{what}: expected an invertible 3x3 matrix, got a singular one")]
    Singular {
        /// Which matrix.
        what: String,
    },
    /// An iterative solver did not converge.
    #[error(
        "{what}: expected convergence within {max_iterations} iterations, got none (last cost {cost:e})"
    )]
    NoConvergence {
        /// What was being fitted.
        what: String,
        /// Iteration limit.
        max_iterations: usize,
        /// Cost at the last iterate.
        cost: f64,
    },
    /// An input value is outside its valid domain (non-finite, non-positive, wrong order).
    #[error("invalid input {name}: expected {expected}, got {got}")]
    InvalidInput {
        /// Name of the argument or field.
        name: String,
        /// What is valid.
        expected: String,
        /// What was given.
        got: String,
    },
    /// A required labelled window is absent.
    #[error("missing window: expected a usable window labelled '{label}', got none")]
    MissingWindow {
        /// The label that was required (e.g. `x_p`).
        label: String,
    },
}

/// Result alias for this crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(name: &str, expected: &str, got: impl std::fmt::Display) -> Self {
        Error::InvalidInput {
            name: name.to_owned(),
            expected: expected.to_owned(),
            got: got.to_string(),
        }
    }
}
