//! MID's `TransformerConcatLinear` denoiser (spec §1.2), for one agent per sequence (iMID)
//! or all agents of a scene in one sequence (JMID).
//!
//! Input: noisy future velocities `x_t (B, A, 12, 2)` (B joint samples or batch entries,
//! A agents) and per-agent conditioning `e = [β, sin β, cos β, c] (B or 1, A, ctx + 3)`.
//!
//! ```text
//! h   = CSL_in(x_t, e) + PE_t                  (B, A, 12, d), PE over the 12 steps only
//! iMID: sequences (B·A, 12, d);  JMID: sequences (B, A·12, d)
//! h   = TransformerEncoder(h)                   post-LN layers, padding keys masked
//! ε̂   = CSL_k(…CSL_1(h, e)…, e)                 (B, A, 12, 2), no nonlinearity between
//! ```
//!
//! The positional encoding depends on the time step alone and attention is permutation
//! equivariant, so permuting the agents of a JMID scene permutes its output (tested).

use candle_core::{Device, Tensor};
use candle_nn::VarBuilder;

use crate::model::config::{ModelConfig, ModelKind};
use crate::model::layers::{
    maybe_drop, positional_encoding, ConcatSquashLinear, Dropout, EncoderLayer,
};
use crate::FUTURE_STEPS;

/// Size of the time embedding `[β, sin β, cos β]`.
pub const TIME_EMBED: usize = 3;

/// The layers of a [`Denoiser`], borrowed.
pub(crate) struct DenoiserParts<'a> {
    pub(crate) input: &'a ConcatSquashLinear,
    pub(crate) layers: &'a [EncoderLayer],
    pub(crate) head: &'a [ConcatSquashLinear],
    pub(crate) pe: &'a Tensor,
    pub(crate) d: usize,
}

/// The denoiser network ε_θ(x_t, β_t, c).
#[derive(Clone, Debug)]
pub struct Denoiser {
    kind: ModelKind,
    input: ConcatSquashLinear,
    layers: Vec<EncoderLayer>,
    head: Vec<ConcatSquashLinear>,
    pe: Tensor,
    d: usize,
}

impl Denoiser {
    /// The denoiser of `cfg` for `kind`.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(
        cfg: &ModelConfig,
        kind: ModelKind,
        dev: &Device,
        vb: VarBuilder,
    ) -> candle_core::Result<Self> {
        let ctx = cfg.context_dim() + TIME_EMBED;
        let d = cfg.d_model;
        let input = ConcatSquashLinear::new(2, d, ctx, vb.pp("input"))?;
        let layers = (0..cfg.layers)
            .map(|l| EncoderLayer::new(d, cfg.heads, cfg.ff_dim, vb.pp(format!("layer{l}"))))
            .collect::<candle_core::Result<Vec<_>>>()?;
        let mut dims = vec![d];
        dims.extend(&cfg.head_dims);
        dims.push(2);
        let head = dims
            .windows(2)
            .enumerate()
            .map(|(k, w)| ConcatSquashLinear::new(w[0], w[1], ctx, vb.pp(format!("head{k}"))))
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Denoiser {
            kind,
            input,
            layers,
            head,
            pe: positional_encoding(FUTURE_STEPS, d, dev)?,
            d,
        })
    }

    /// Its layers, borrowed (for [`crate::model::packed`]).
    pub(crate) fn parts(&self) -> DenoiserParts<'_> {
        DenoiserParts {
            input: &self.input,
            layers: &self.layers,
            head: &self.head,
            pe: &self.pe,
            d: self.d,
        }
    }

    /// The model kind.
    pub fn kind(&self) -> ModelKind {
        self.kind
    }

    /// Predicted noise `(B, A, 12, 2)`.
    ///
    /// * `x`: `(B, A, 12, 2)` noisy future velocities;
    /// * `e`: `(B, A, ctx + 3)` or `(1, A, ctx + 3)` conditioning;
    /// * `agent_mask`: `(B, A)` with 1 for real agents and 0 for padding (JMID batches of
    ///   scenes with different agent counts; padded agents are hidden from attention);
    /// * `drop`: training dropout;
    /// * `fused`: candle's fused layer norm / softmax (faster, **no gradient**: sampling).
    ///
    /// # Errors
    /// candle errors (shape clashes).
    pub fn forward(
        &self,
        x: &Tensor,
        e: &Tensor,
        agent_mask: Option<&Tensor>,
        mut drop: Option<&mut Dropout>,
        fused: bool,
    ) -> candle_core::Result<Tensor> {
        let (b, a, t, _) = x.dims4()?;
        let e = e.unsqueeze(2)?;
        let c_in = self.input.condition(&e, t)?;
        let h = self.input.forward(x, &c_in)?.broadcast_add(&self.pe)?;
        let h = maybe_drop(h, drop.as_deref_mut())?;
        let (mut h, key_mask) = match self.kind {
            ModelKind::Imid => (h.reshape((b * a, t, self.d))?, None),
            ModelKind::Jmid => {
                let mask = match agent_mask {
                    Some(m) => Some(
                        m.affine(1e9, -1e9)?
                            .unsqueeze(2)?
                            .broadcast_as((b, a, t))?
                            .reshape((b, 1, 1, a * t))?,
                    ),
                    None => None,
                };
                (h.reshape((b, a * t, self.d))?, mask)
            }
        };
        for layer in &self.layers {
            h = layer.forward(&h, key_mask.as_ref(), drop.as_deref_mut(), fused)?;
        }
        let mut h = h.reshape((b, a, t, self.d))?;
        for csl in &self.head {
            h = csl.forward(&h, &csl.condition(&e, t)?)?;
        }
        Ok(h)
    }
}
