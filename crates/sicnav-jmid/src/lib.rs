//! JMID / iMID trajectory prediction for SICNav-Diffusion: ETH/UCY data, metrics, the
//! predictor trait, constant-velocity baselines, the leave-one-scene-out evaluation, and the
//! candle diffusion models with their training. Conventions follow MID (Gu et al.,
//! CVPR 2022) and Trajectron++ as described in `shared/specs/jmid-predictor.md`.
//!
//! * Data: [`parse`] reads `frame ped_id x y` files with file/line errors; a
//!   [`Recording`] centres (and, for MID's ETH test trick, scales) the positions and
//!   derives `[p, v, a]` states by the [`Protocol`]'s [`Derivative`] (backward =
//!   leak-free by default, central = published). [`split`] loads the five splits.
//! * Model inputs: [`AgentInput`] (8 history states, neighbours within 3 m with the
//!   edge-weight ramp), [`TrainingSample`] (plus 12 future velocities / positions),
//!   [`standardize`] (MID's encoder view) and [`Rotation`] augmentation.
//! * Joint evaluation: [`EvalScene`]s (one per frame, agents present over the whole
//!   20-step window), [`metrics`] (minADE/minFDE, SADE/SFDE), [`TrajectoryPredictor`],
//!   [`cv`] baselines and [`evaluate_split`].
//! * Diffusion models: [`model`] (encoder, transformer denoiser, DDPM / DDIM, seeded
//!   initialisation and noise, checkpoints, [`DiffusionPredictor`]) and [`train`] (training
//!   scenes, the resumable loop); [`model::pretrained`] embeds the weights trained in this
//!   repository, and [`malloc`] is the opt-in allocator tuning for sampling loops.
//!
//! Units: m, s, m/s, m/s². Step Δt = 0.4 s.

#![warn(missing_docs)]

pub mod augment;
pub mod cv;
pub mod derivative;
mod error;
pub mod eval;
pub mod malloc;
pub mod metrics;
pub mod model;
pub mod neighbours;
pub mod parse;
pub mod predictor;
pub mod protocol;
pub mod recording;
pub mod sample;
pub mod scene;
pub mod split;
pub mod standardize;
pub mod train;

pub use augment::Rotation;
pub use derivative::Derivative;
pub use error::JmidError;
pub use eval::{evaluate, evaluate_split, part_scenes, test_scenes, SplitReport};
pub use metrics::{Metrics, SceneErrors};
pub use model::{DiffusionModel, DiffusionPredictor, ModelConfig, ModelKind, Sampler};
pub use predictor::{PlannerPredictor, TrajectoryPredictor};
pub use protocol::Protocol;
pub use recording::{Recording, State, Track};
pub use sample::{AgentInput, NeighbourInput, SampleIndex, TrainingSample};
pub use scene::{EvalScene, SceneInput};
pub use split::{Part, SplitName};

/// Step spacing Δt (s): 10 frame ids at 25 fps.
pub const DT: f64 = 0.4;
/// Observed steps, including the current one (3.2 s).
pub const HISTORY_STEPS: usize = 8;
/// Predicted steps (4.8 s).
pub const FUTURE_STEPS: usize = 12;
/// Pedestrian–pedestrian attention radius (m).
pub const ATTENTION_RADIUS: f64 = 3.0;
