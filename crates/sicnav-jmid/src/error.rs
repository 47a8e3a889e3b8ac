//! The crate's single error type, [`JmidError`].

use std::path::PathBuf;

use sicnav_weights::WeightsError;
use thiserror::Error;

/// Every failure reported by `sicnav-jmid`.
///
/// File errors name the file and the 1-based line; bad input never panics.
#[derive(Debug, Error)]
pub enum JmidError {
    /// A file or folder could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A data line did not have the 4 columns `frame ped_id x y`.
    #[error("{path}:{line}: expected 4 columns (frame ped_id x y), found {found}")]
    ColumnCount {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Number of columns found.
        found: usize,
    },
    /// A field was not a finite number.
    #[error("{path}:{line}: column {column} ({name}) is not a finite number: {text:?}")]
    NotNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based column number.
        column: usize,
        /// Column name (`frame`, `ped_id`, `x`, `y`).
        name: &'static str,
        /// The offending text.
        text: String,
    },
    /// A frame id or pedestrian id was not a non-negative integer, or the frame id was not
    /// a multiple of 10 (one step = 10 frame ids = 0.4 s).
    #[error("{path}:{line}: {name} {value} is not a valid id{hint}")]
    BadId {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// `frame` or `ped_id`.
        name: &'static str,
        /// The value read.
        value: f64,
        /// Extra explanation.
        hint: &'static str,
    },
    /// Consecutive rows of one pedestrian were not exactly one step (10 frame ids) apart:
    /// a gap, a duplicate or a step back in time.
    #[error(
        "{path}:{line}: pedestrian {ped_id} jumps from frame {previous} to frame {frame} \
         (tracks must advance by exactly 10 frame ids)"
    )]
    FrameGap {
        /// The file.
        path: PathBuf,
        /// 1-based line number of the later row.
        line: usize,
        /// The pedestrian id.
        ped_id: u64,
        /// Previous frame id of this pedestrian.
        previous: u64,
        /// This row's frame id.
        frame: u64,
    },
    /// Something that needs agents had none: a file without any track of at least two
    /// rows, a folder without files, a scene or prediction input without agents.
    #[error("no agents: {what}")]
    NoAgents {
        /// What was empty.
        what: String,
    },
    /// An agent's observed history was shorter than required.
    #[error("{what}: history of {got} steps, at least {needed} required")]
    HistoryTooShort {
        /// Which agent.
        what: String,
        /// Required number of observed steps.
        needed: usize,
        /// Available number of observed steps.
        got: usize,
    },
    /// An unknown split name.
    #[error("unknown split {0:?} (expected eth, hotel, univ, zara1 or zara2)")]
    UnknownSplit(String),
    /// A parameter was out of its domain.
    #[error("invalid parameter {name} = {value}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// No weights of this model and split are embedded in the library
    /// (`model::pretrained::available`).
    #[error("no embedded {kind} weights for split {split}")]
    NoPretrained {
        /// The split.
        split: String,
        /// The model kind.
        kind: String,
    },
    /// A predictor returned samples of the wrong shape.
    #[error("predictor output: {what}: expected {expected}, got {got}")]
    ShapeMismatch {
        /// Which dimension.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Returned size.
        got: usize,
    },
    /// An input array of the wrong size.
    #[error("input {what}: expected {expected} values, got {got}")]
    InputShape {
        /// Which input.
        what: &'static str,
        /// Expected number of values.
        expected: usize,
        /// Given number.
        got: usize,
    },
    /// A model configuration could not be parsed or is invalid.
    #[error("model config {source_name}: {message}")]
    Config {
        /// The file or preset.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint tensor has another shape than the model's parameter.
    #[error(
        "checkpoint {path}: tensor {tensor} has shape {got:?}, the model expects {expected:?}"
    )]
    CheckpointShape {
        /// The checkpoint file.
        path: PathBuf,
        /// The tensor name.
        tensor: String,
        /// The model's shape.
        expected: Vec<usize>,
        /// The checkpoint's shape.
        got: Vec<usize>,
    },
    /// A checkpoint lacks a tensor the model needs, or holds one it does not know.
    #[error("checkpoint {path}: tensor {tensor} {problem}")]
    CheckpointTensor {
        /// The checkpoint file.
        path: PathBuf,
        /// The tensor name.
        tensor: String,
        /// `is missing` or `is not a parameter of the model`.
        problem: &'static str,
    },
    /// An error of the candle tensor library.
    #[error("candle: {0}")]
    Candle(#[from] candle_core::Error),
    /// The loss or a sample became NaN or infinite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Where.
        what: String,
    },
    /// An error from the sample type of `sicnav-weights`.
    #[error(transparent)]
    Samples(#[from] WeightsError),
}
