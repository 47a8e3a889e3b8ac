//! SICNav-Diffusion as a named planner (feature `diffusion`): the SICNav-JMID MPC of
//! [`sicnav_mpc`] with its joint samples drawn from the compact JMID model trained in this
//! repository ([`sicnav_jmid::model::pretrained::longest_jmid`]: split `eth`, 120 epochs on the
//! hotel, univ, zara1 and zara2 recordings), instead of the built-in noisy constant-velocity
//! samples of `sicnav-jmid`.
//!
//! Per control step: the humans' observed positions (Δt = 0.25 s) are resampled to the
//! model's 0.4 s by [`sicnav_weights::Retimed`]; DDIM with 2 steps and η = 1 draws 100
//! joint samples of 12 steps, interpolated back to the MPC's stages; the planner's KDE keeps
//! the top 15 (spec sicnav-controller.md §4.3). Sampling is seeded (seed 0 at construction),
//! so an episode is reproducible.
//!
//! The weights come from pedestrian data (ETH/UCY), not from the simulator's ORCA crowd the
//! authors trained on; see docs/mpc.md for its closed-loop numbers.

use sicnav_jmid::model::{pretrained, DiffusionPredictor, Sampler};
use sicnav_mpc::{MpcConfig, MpcPlanner};
use sicnav_weights::Retimed;

/// The planner's name on the command line.
pub const SICNAV_DIFFUSION: &str = "sicnav-diffusion";
/// Joint samples drawn per step, before the KDE's top-k.
pub const DRAWN_SAMPLES: usize = 100;
/// The reverse sampler: DDIM with 2 network calls and η = 1 (chosen on the val folders,
/// docs/jmid.md).
pub const SAMPLER: Sampler = Sampler::Ddim { steps: 2, eta: 1.0 };

/// Why [`sicnav_diffusion`] could not build the planner.
#[derive(Debug, thiserror::Error)]
pub enum DiffusionPlannerError {
    /// The embedded model did not load.
    #[error(transparent)]
    Model(#[from] sicnav_jmid::JmidError),
    /// The model's step could not be adapted to the planner's.
    #[error(transparent)]
    Retime(#[from] sicnav_weights::WeightsError),
    /// The MPC refused the predictor or configuration.
    #[error(transparent)]
    Mpc(#[from] sicnav_mpc::MpcError),
}

/// SICNav-JMID ([`MpcConfig::sicnav_jmid`], 50 ms per step) with samples from the embedded
/// compact JMID. The budget includes sampling (9 ms quiet, 12 ms loaded, on one core of the development
/// machine in a release build, docs/jmid.md).
///
/// # Errors
/// [`DiffusionPlannerError`] if the embedded weights or the adapter are rejected.
pub fn sicnav_diffusion() -> Result<MpcPlanner, DiffusionPlannerError> {
    sicnav_diffusion_with(MpcConfig::sicnav_jmid())
}

/// As [`sicnav_diffusion`] with another configuration (which must use sample goals, e.g. a
/// longer [`MpcConfig::time_budget`]).
///
/// It also opts the process into [`sicnav_jmid::malloc::retain_freed_memory`], since the
/// planner samples at every step.
///
/// # Errors
/// [`DiffusionPlannerError`] if the embedded weights, the adapter or the configuration are
/// rejected.
pub fn sicnav_diffusion_with(config: MpcConfig) -> Result<MpcPlanner, DiffusionPlannerError> {
    sicnav_jmid::malloc::retain_freed_memory();
    let model = pretrained::longest_jmid()?;
    let predictor = DiffusionPredictor::new(model, DRAWN_SAMPLES, SAMPLER, 0)?;
    let retimed = Retimed::new(predictor, sicnav_jmid::DT, sicnav_jmid::HISTORY_STEPS)?;
    Ok(MpcPlanner::with_predictor(
        SICNAV_DIFFUSION,
        config,
        Box::new(retimed),
    )?)
}
