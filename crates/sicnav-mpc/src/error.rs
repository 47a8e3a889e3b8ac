//! Errors of the MPC crate.

/// Errors building or solving the MPC.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MpcError {
    /// A configuration value is out of range.
    #[error("invalid MPC configuration: {0}")]
    Config(&'static str),
    /// The observation has a non-finite value or an impossible geometry.
    #[error("invalid observation: {0}")]
    Observation(String),
    /// The predictor failed or returned samples that do not fit the observation.
    #[error("prediction: {0}")]
    Prediction(String),
    /// The NLP solver rejected the problem.
    #[error("solver: {0}")]
    Solver(String),
}
