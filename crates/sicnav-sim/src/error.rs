//! Errors of the simulator crate.

use thiserror::Error;

/// Errors of scenario loading, validation and episode set-up.
#[derive(Debug, Error)]
pub enum SimError {
    /// A scenario file could not be read.
    #[error("cannot read scenario file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A scenario file could not be parsed; `message` names the field.
    #[error("invalid scenario {path}: {message}")]
    Parse {
        /// The file (or `<string>`).
        path: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A scenario value is out of range; names the field.
    #[error("invalid scenario: {field} {reason}")]
    InvalidField {
        /// Dotted path of the field (e.g. `humans.radius`).
        field: String,
        /// Why it is invalid (e.g. `must be > 0 (got 0)`).
        reason: String,
    },
    /// Spawning could not place the agents without overlap.
    #[error("could not spawn human {human} after {attempts} attempts")]
    Spawn {
        /// Index of the human.
        human: usize,
        /// Attempts made.
        attempts: usize,
    },
    /// An error of the ORCA crate (bad agent or obstacle data).
    #[error(transparent)]
    Orca(#[from] sicnav_orca::OrcaError),
    /// An error of the dynamics crate.
    #[error(transparent)]
    Dynamics(#[from] sicnav_dynamics::DynamicsError),
    /// An episodes CSV file could not be parsed.
    #[error("episodes CSV line {line}: {message}")]
    Csv {
        /// 1-based line number (1 = header).
        line: usize,
        /// What is wrong, naming the column.
        message: String,
    },
    /// Writing or reading a result stream failed.
    #[error("I/O error on {what}: {source}")]
    Stream {
        /// What was being read or written.
        what: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A known planner could not be built (e.g. its model failed to load).
    #[error("planner `{name}` could not be built: {message}")]
    Planner {
        /// The planner name.
        name: String,
        /// Why.
        message: String,
    },
    /// An unknown planner name.
    #[error("unknown planner `{0}` (known: {1})")]
    UnknownPlanner(String, String),
}
