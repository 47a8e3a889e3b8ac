//! The diffusion predictor [`DiffusionModel`]: encoder + denoiser + schedule, the
//! noise-MSE training loss (spec §1.4) and joint sampling (spec §1.5, §7).
//!
//! The target is the 12 raw future velocities `x₀ (m/s)`; for every agent
//! `x_t = √ᾱ_t x₀ + √(1 − ᾱ_t) ε` and `L = mean ‖ε_θ(x_t, β_t, c) − ε‖²` over the real
//! agents' 12 × 2 entries. JMID draws one t per scene (the scene is one joint sample),
//! iMID one t per agent. Sampling runs one reverse chain per joint sample k for all agents
//! at once (tensor `(S, A, 12, 2)`), and positions are `p_k = p_t + Δt Σ_{j≤k} v_j`.

use candle_core::{DType, Device, Tensor, Var, D};
use candle_nn::{VarBuilder, VarMap};
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::error::JmidError;
use crate::model::config::{ModelConfig, ModelKind};
use crate::model::denoiser::{Denoiser, TIME_EMBED};
use crate::model::encoder::Encoder;
use crate::model::features::FeatureBatch;
use crate::model::init::{seeded_init, sorted_names};
use crate::model::layers::Dropout;
use crate::model::noise::{gaussian, gaussian_tensor};
use crate::model::packed::{PackedDenoiser, Scratch};
use crate::model::schedule::{Sampler, Schedule};
use crate::FUTURE_STEPS;

/// A JMID or iMID model with its parameters.
pub struct DiffusionModel {
    /// Sizes.
    pub config: ModelConfig,
    /// iMID or JMID.
    pub kind: ModelKind,
    /// β, α, ᾱ.
    pub schedule: Schedule,
    varmap: VarMap,
    encoder: Encoder,
    denoiser: Denoiser,
    device: Device,
}

/// A training batch of B scenes padded to A agents.
#[derive(Clone, Debug)]
pub struct TrainBatch {
    /// Encoder inputs of the B·A agent slots (padding slots hold zeros), scene-major.
    pub features: FeatureBatch,
    /// Future velocities `(B, A, 12, 2)` (m/s, zero for padding).
    pub target: Tensor,
    /// `(B, A)`: 1 for real agents.
    pub mask: Tensor,
    /// B.
    pub scenes: usize,
    /// A.
    pub agents: usize,
}

impl std::fmt::Debug for DiffusionModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DiffusionModel")
            .field("kind", &self.kind)
            .field("config", &self.config)
            .field("parameters", &self.parameter_count())
            .finish()
    }
}

impl DiffusionModel {
    /// A model with seeded initial weights (see [`crate::model::init`]).
    ///
    /// # Errors
    /// [`JmidError::Config`] (invalid sizes), candle errors.
    pub fn new(config: ModelConfig, kind: ModelKind, seed: u64) -> Result<Self, JmidError> {
        config.validate("model")?;
        let device = Device::Cpu;
        let varmap = VarMap::new();
        let vb = VarBuilder::from_varmap(&varmap, DType::F32, &device);
        let encoder = Encoder::new(config.history_hidden, config.edge_hidden, vb.pp("encoder"))?;
        let denoiser = Denoiser::new(&config, kind, &device, vb.pp("denoiser"))?;
        seeded_init(&varmap, seed)?;
        Ok(DiffusionModel {
            config,
            kind,
            schedule: Schedule::default(),
            varmap,
            encoder,
            denoiser,
            device,
        })
    }

    /// The device (CPU).
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The parameters, sorted by name.
    pub fn named_vars(&self) -> Vec<(String, Var)> {
        let data = self
            .varmap
            .data()
            .lock()
            .map_or_else(|e| e.into_inner().clone(), |d| d.clone());
        sorted_names(&self.varmap)
            .into_iter()
            .filter_map(|n| data.get(&n).map(|v| (n, v.clone())))
            .collect()
    }

    /// Total number of parameters.
    pub fn parameter_count(&self) -> usize {
        self.named_vars().iter().map(|(_, v)| v.elem_count()).sum()
    }

    /// Contexts `(N, ctx)` of the agents in `f`.
    ///
    /// # Errors
    /// candle errors.
    pub fn context(
        &self,
        f: &FeatureBatch,
        drop: Option<&mut Dropout>,
    ) -> Result<Tensor, JmidError> {
        Ok(self.encoder.forward(f, drop)?)
    }

    /// `e = [β, sin β, cos β, c]` from `beta (…, 1)` and contexts `(…, ctx)`.
    fn conditioning(beta: &Tensor, ctx: &Tensor) -> candle_core::Result<Tensor> {
        Tensor::cat(&[beta, &beta.sin()?, &beta.cos()?, ctx], D::Minus1)
    }

    /// The predicted noise for `x (B, A, 12, 2)` at per-agent noise levels
    /// `beta (B or 1, A, 1)`, contexts `ctx (B or 1, A, ctx)`; `fused` = candle's fused
    /// layer norm and softmax (same values to ~1e-6, no backward pass: sampling only).
    ///
    /// # Errors
    /// candle errors.
    pub fn predict_noise(
        &self,
        x: &Tensor,
        beta: &Tensor,
        ctx: &Tensor,
        mask: Option<&Tensor>,
        drop: Option<&mut Dropout>,
        fused: bool,
    ) -> Result<Tensor, JmidError> {
        let e = Self::conditioning(beta, ctx)?;
        Ok(self.denoiser.forward(x, &e, mask, drop, fused)?)
    }

    /// The noise-MSE loss of `batch` (scalar tensor), with diffusion times, noise and
    /// dropout masks from `rng`.
    ///
    /// # Errors
    /// candle errors.
    pub fn loss(&self, batch: &TrainBatch, rng: &mut StdRng) -> Result<Tensor, JmidError> {
        use rand::RngExt;
        let (b, a) = (batch.scenes, batch.agents);
        let big_t = self.schedule.steps();
        let mut times = Vec::with_capacity(b * a);
        for _ in 0..b {
            let scene_t = rng.random_range(1..=big_t);
            for _ in 0..a {
                times.push(match self.kind {
                    ModelKind::Jmid => scene_t,
                    ModelKind::Imid => rng.random_range(1..=big_t),
                });
            }
        }
        let ab = &self.schedule.alpha_bar;
        let col = |f: &dyn Fn(usize) -> f64| -> candle_core::Result<Tensor> {
            let v: Vec<f32> = times.iter().map(|&t| f(t) as f32).collect();
            Tensor::from_vec(v, (b, a, 1), &self.device)
        };
        let beta = col(&|t| self.schedule.beta[t])?;
        let c0 = col(&|t| ab[t].sqrt())?.unsqueeze(3)?;
        let c1 = col(&|t| (1.0 - ab[t]).sqrt())?.unsqueeze(3)?;
        let eps = gaussian_tensor(rng, (b, a, FUTURE_STEPS, 2), &self.device)?;
        let xt = (batch.target.broadcast_mul(&c0)? + eps.broadcast_mul(&c1)?)?;
        let mut drop = Dropout {
            rng: StdRng::from_rng(rng),
            p: self.config.dropout,
        };
        let use_drop = self.config.dropout > 0.0;
        let ctx = self.context(&batch.features, use_drop.then_some(&mut drop))?;
        let ctx = ctx.reshape((b, a, self.config.context_dim()))?;
        let eps_hat = self.predict_noise(
            &xt,
            &beta,
            &ctx,
            Some(&batch.mask),
            use_drop.then_some(&mut drop),
            false,
        )?;
        let m = batch.mask.unsqueeze(2)?.unsqueeze(3)?;
        let sq = (eps_hat - eps)?.sqr()?.broadcast_mul(&m)?;
        let denom =
            (batch.mask.sum_all()?.to_scalar::<f32>()? as f64 * (FUTURE_STEPS * 2) as f64).max(1.0);
        Ok((sq.sum_all()? / denom)?)
    }

    /// The denoiser's current weights packed for candle-free evaluation
    /// ([`PackedDenoiser`], what sampling runs on).
    ///
    /// # Errors
    /// candle errors.
    pub fn packed_denoiser(&self) -> Result<PackedDenoiser, JmidError> {
        Ok(PackedDenoiser::of(&self.denoiser)?)
    }

    /// `samples` joint samples of future velocities `(S, A, 12, 2)` (m/s) for agents with
    /// contexts `ctx (A, ctx)`, starting from `x_T ~ N(0, I)` drawn from `rng`: for each
    /// update `x ← a·x + b·ε̂(x, β_t, c) [+ σ z]` (spec §1.5), with ε̂ from the
    /// [`PackedDenoiser`] (the same network as [`Self::predict_noise`], without candle's
    /// per-operation overhead). The draws from `rng` are x_T, then one z per update with
    /// σ > 0.
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] (no sample, bad sampler), candle errors.
    pub fn sample_velocities(
        &self,
        ctx: &Tensor,
        samples: usize,
        sampler: Sampler,
        rng: &mut StdRng,
    ) -> Result<Tensor, JmidError> {
        self.sample_velocities_scaled(ctx, samples, sampler, 1.0, rng)
    }

    /// [`Self::sample_velocities`] with every Gaussian draw (x_T and the fresh z of each
    /// update) multiplied by `noise_scale` ("temperature" sampling: below 1 the samples
    /// gather towards the model's modes, trading diversity for accuracy of each sample;
    /// 1 is the model's own distribution, with the same draws as `sample_velocities`).
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] (no sample, bad sampler, `noise_scale` not finite
    /// and positive), [`JmidError::InputShape`] (contexts of another width than the
    /// model's), candle errors.
    pub fn sample_velocities_scaled(
        &self,
        ctx: &Tensor,
        samples: usize,
        sampler: Sampler,
        noise_scale: f64,
        rng: &mut StdRng,
    ) -> Result<Tensor, JmidError> {
        if samples == 0 {
            return Err(JmidError::InvalidParameter {
                name: "samples",
                value: 0.0,
            });
        }
        validate_noise_scale(noise_scale)?;
        let scale = noise_scale as f32;
        let updates = sampler.updates(&self.schedule)?;
        let (a, c) = ctx.dims2()?;
        let ctx_rows = ctx.flatten_all()?.to_vec1::<f32>()?;
        let packed = self.packed_denoiser()?;
        let width = c + TIME_EMBED;
        if width != packed.conditioning_dim() {
            return Err(JmidError::InputShape {
                what: "contexts ctx (A, ctx): values per agent",
                expected: packed.conditioning_dim() - TIME_EMBED,
                got: c,
            });
        }
        let mut e = vec![0f32; a * width];
        let mut scratch = Scratch::default();
        let mut x = gaussian(rng, samples * a * FUTURE_STEPS * 2);
        if noise_scale != 1.0 {
            x.iter_mut().for_each(|xi| *xi *= scale);
        }
        for u in updates {
            let beta = self.schedule.beta[u.t] as f32;
            for (row, ci) in e.chunks_exact_mut(width).zip(ctx_rows.chunks_exact(c)) {
                row[..TIME_EMBED].copy_from_slice(&[beta, beta.sin(), beta.cos()]);
                row[TIME_EMBED..].copy_from_slice(ci);
            }
            let eps = packed.forward(&x, &e, samples, a, &mut scratch)?;
            let (ca, cb) = (u.a as f32, u.b as f32);
            x.iter_mut()
                .zip(&eps)
                .for_each(|(xi, ei)| *xi = *xi * ca + ei * cb);
            if u.sigma > 0.0 {
                let sigma = u.sigma as f32 * scale;
                let z = gaussian(rng, x.len());
                x.iter_mut().zip(&z).for_each(|(xi, zi)| *xi += zi * sigma);
            }
        }
        Ok(Tensor::from_vec(
            x,
            (samples, a, FUTURE_STEPS, 2),
            &self.device,
        )?)
    }

    /// The variable map (for saving).
    pub fn varmap(&self) -> &VarMap {
        &self.varmap
    }
}

/// `noise_scale` must be finite and positive.
///
/// # Errors
/// [`JmidError::InvalidParameter`].
pub fn validate_noise_scale(noise_scale: f64) -> Result<(), JmidError> {
    if noise_scale.is_finite() && noise_scale > 0.0 {
        Ok(())
    } else {
        Err(JmidError::InvalidParameter {
            name: "noise_scale",
            value: noise_scale,
        })
    }
}
