//! Prediction samples and their weights for SICNav-Diffusion (Samavi et al.,
//! "SICNav-Diffusion: Safe and Interactive Crowd Navigation with Diffusion Trajectory
//! Predictions", IEEE Robotics and Automation Letters, 2025).
//!
//! This crate owns the prediction-sample type [`Samples`] and the [`Predictor`] trait
//! (architecture.md), and implements the sample side of the bilevel MPC
//! (sicnav-controller spec §1.8 and §4):
//!
//! * [`Samples`]: S samples × H humans × T steps × 2 (m), with normalised log-weights in
//!   joint (JMID, S shared) or individual (iMID, H × S) form, Δt and the time of step 0
//!   (§4.1–4.2). [`Samples::stage_slices`] gives the MPC's stage/slice alignment (§4.2).
//! * [`kde`]: KDE scores and top-k selection of the initial weights (§4.3): bandwidth
//!   geometric 0.01 → 0.1 m over the horizon (joint) or 0.05 m (individual), 100 → 15.
//! * [`update`]: the weight update inside the horizon and the next human goals (§1.8;
//!   paper eqs. 5–6), with exact derivatives for the NLP:
//!
//! ```text
//! d_s   = (1/H) Σ_i ‖ŝ_{s,i}(t_k) − p_i'‖²               (m²)
//! ℓ_s   = max(−κ d_s, −20),  κ = 2^10 = 1/(2σ²)         (eq. 5, σ² = 1/2048 m²)
//! logw' = normalise(logw(prev) + normalise(ℓ))          (stateful, log-sum-exp)
//! g_i'  = Σ_s max(exp(logw'_s), 1e-6)·ŝ_{s,i}(t_{k+1})   (eq. 6, not renormalised)
//! ```
//!
//! * [`ConstantVelocity`] / [`NoisyConstantVelocity`] (CVMM predictors) and
//!   [`ConstantVelocityGoal`] (CVG, g = p + 3.0·v) behind [`Predictor`] / [`GoalProvider`].
//!
//! Units: SI throughout: positions and goals in m, velocities in m/s, times in s,
//! κ in 1/m², σ in m. Log-weights are natural logarithms. Randomness only through an
//! explicit RNG. Bad input is a [`WeightsError`]; no routine panics on valid input.
//!
//! # Example
//! ```
//! use sicnav_weights::{
//!     update::{joint_update, UpdateConfig},
//!     SampleShape, Samples, Timing, WeightForm,
//! };
//! // Two joint samples of one human over two steps: moving +x or +y at 1 m/s.
//! let s = Samples::from_fn(SampleShape::new(2, 1, 2), WeightForm::Joint, Timing::after(0.0, 0.25),
//!     |s, _, t| { let d = 0.25 * (t + 1) as f64; if s == 0 { [d, 0.0] } else { [0.0, d] } })?;
//! let pair = s.stage_pair(0, 1)?;
//! // The human was observed (predicted) at (0.25, 0): sample 0 gains weight.
//! let out = joint_update(&pair, &[[0.25, 0.0]], s.log_weights_raw(), &UpdateConfig::reference())?;
//! assert!(out.log_weights[0] > out.log_weights[1]);
//! # Ok::<(), sicnav_weights::WeightsError>(())
//! ```

#![warn(missing_docs)]

mod cv;
mod error;
pub mod kde;
mod lse;
mod matrix;
mod predictor;
mod retime;
mod samples;
mod stage;
pub mod update;
mod validate;

pub use cv::{ConstantVelocity, ConstantVelocityGoal, NoisyConstantVelocity};
pub use error::WeightsError;
pub use kde::{top_k_individual, top_k_joint, Bandwidth, KdeConfig, TopK};
pub use lse::{log_sum_exp, normalise_log_weights};
pub use matrix::Matrix;
pub use predictor::{GoalProvider, History, Predictor};
pub use retime::Retimed;
pub use samples::{SampleShape, Samples, Timing, WeightForm};
pub use stage::StagePair;
pub use update::{UpdateConfig, UpdateDerivatives, UpdateOutput};
