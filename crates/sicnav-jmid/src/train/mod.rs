//! Training of the diffusion models on a split's `train/` recordings: scene data and
//! batches ([`data`]) and the resumable loop ([`trainer`]).

pub mod data;
pub mod trainer;

pub use data::{training_scenes, TrainAgent, TrainScene};
pub use trainer::{Progress, StepInfo, TrainOptions, Trainer};
