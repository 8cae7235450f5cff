//! The simulator's error: what the simulator refuses to build or serve, with the underlying
//! error kept as the source where there is one.

use std::path::PathBuf;

/// Result alias for the simulator.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong while building, running or serving the simulated rig.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A pseudo-terminal or thread could not be set up.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A simulator configuration is inconsistent; the message names the field, what was
    /// expected and what was got.
    #[error("{0}")]
    Config(String),
    /// Simulator configuration text is not TOML or not its shape.
    #[error("<sim rig config>: {0}")]
    ConfigToml(#[source] toml::de::Error),
    /// A rig file describes something the simulator cannot model (or its `[sim]` table is
    /// wrong); the message names the field.
    #[error("{}: {message}", path.display())]
    RigFile {
        /// The rig file.
        path: PathBuf,
        /// The field, what the simulator has and what the file asks.
        message: String,
    },
    /// The rig file's `[sim]` table does not parse.
    #[error("{}: [sim]: {source}", path.display())]
    SimTable {
        /// The rig file.
        path: PathBuf,
        /// The TOML/serde error.
        #[source]
        source: toml::de::Error,
    },
    /// A line name the simulator does not have.
    #[error("no simulated line {name:?}; expected one of {expected:?}")]
    UnknownLine {
        /// The name asked for.
        name: String,
        /// The simulator's line names.
        expected: Vec<String>,
    },
    /// A device of a rig file maps to no simulated line.
    #[error("device {device}: no simulated line {line:?}")]
    NoLineFor {
        /// The rig file's device name.
        device: String,
        /// The simulator line it maps to.
        line: String,
    },
    /// The rig file with its ports on pseudo-terminals could not be written as TOML.
    #[error("rig TOML: {0}")]
    RigToml(#[source] toml::ser::Error),
    /// The ground truth could not be written as JSON.
    #[error("ground truth to JSON: {0}")]
    TruthToJson(#[source] serde_json::Error),
    /// Ground-truth JSON could not be read.
    #[error("ground truth JSON: {0}")]
    TruthFromJson(#[source] serde_json::Error),
    /// A thread panicked while holding the shared rig.
    #[error("simulated rig lock poisoned")]
    LockPoisoned,
}
