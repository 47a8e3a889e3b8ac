//! The JMID / iMID diffusion predictors in candle (CPU, f32): Trajectron++-style encoder,
//! MID's transformer denoiser, the 100-step linear schedule with DDPM and DDIM samplers,
//! seeded initialisation and noise, Adam, safetensors checkpoints, and the
//! [`crate::TrajectoryPredictor`] implementation [`DiffusionPredictor`].

pub mod adam;
pub mod checkpoint;
pub mod config;
pub mod denoiser;
pub mod diffusion;
pub mod encoder;
pub mod features;
pub mod gemm;
pub mod init;
pub mod layers;
pub mod noise;
pub mod packed;
pub mod predictor;
pub mod pretrained;
pub mod schedule;
pub mod vector_ops;

pub use config::{ModelConfig, ModelKind};
pub use diffusion::{DiffusionModel, TrainBatch};
pub use features::{AgentFeatures, FeatureBatch};
pub use predictor::DiffusionPredictor;
pub use schedule::{Sampler, Schedule};
