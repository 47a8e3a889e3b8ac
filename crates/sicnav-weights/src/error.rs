//! The crate's single error type, [`WeightsError`].

use thiserror::Error;

use crate::samples::WeightForm;

/// Every failure reported by `sicnav-weights`.
///
/// Errors are raised for bad input only (shapes, non-finite numbers, invalid
/// parameters); the numerical routines themselves are total on valid input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum WeightsError {
    /// A sample set with S = 0 samples was requested or supplied.
    #[error("at least one prediction sample is required (S = 0)")]
    NoSamples,
    /// A prediction with T = 0 future steps was requested or supplied.
    #[error("at least one predicted step is required (T = 0)")]
    NoSteps,
    /// A buffer had the wrong length for the declared shape.
    #[error("{what}: expected length {expected}, got {got}")]
    ShapeMismatch {
        /// Which buffer (e.g. `"positions"`, `"log_weights"`).
        what: &'static str,
        /// The length implied by the shape.
        expected: usize,
        /// The length supplied.
        got: usize,
    },
    /// A position, log-weight, velocity or time held NaN or ±∞.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which quantity was non-finite.
        what: &'static str,
    },
    /// The time step Δt (s) was zero, negative or non-finite.
    #[error("time step must be finite and > 0 s, got {dt} s")]
    InvalidTimeStep {
        /// The rejected time step (s).
        dt: f64,
    },
    /// A step index was outside `0..n_steps`.
    #[error("step index {step} out of range for T = {n_steps} predicted steps")]
    StepOutOfRange {
        /// The requested step index.
        step: usize,
        /// The number of predicted steps T.
        n_steps: usize,
    },
    /// A joint-form operation was applied to individual-form samples or vice versa.
    #[error("samples carry {got:?} weights, this operation needs {expected:?} weights")]
    WrongWeightForm {
        /// The form the operation needs.
        expected: WeightForm,
        /// The form the samples carry.
        got: WeightForm,
    },
    /// A configuration parameter was out of its domain.
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// Top-k selection with k = 0.
    #[error("top-k selection needs k >= 1")]
    ZeroK,
    /// A human's history held no position.
    #[error("history of human {human} is empty")]
    EmptyHistory {
        /// Index of the human.
        human: usize,
    },
    /// A matrix that must be symmetric positive definite was not (KDE covariance).
    #[error("matrix in {what} is not numerically positive definite")]
    NotPositiveDefinite {
        /// Where it happened.
        what: &'static str,
    },
    /// A [`Predictor`](crate::Predictor) implemented elsewhere (e.g. a learned model) failed;
    /// its own error, as text.
    #[error("predictor {name} failed: {message}")]
    Predictor {
        /// The predictor.
        name: &'static str,
        /// Its error message.
        message: String,
    },
}
