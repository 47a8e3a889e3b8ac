//! Building blocks of the denoiser, written with differentiable candle ops only (candle's
//! fused `layer_norm` / `softmax_last_dim` have no backward pass, spec §5.3):
//! [`linear`], [`LayerNorm`], [`ConcatSquashLinear`], [`SelfAttention`],
//! [`EncoderLayer`] (PyTorch 1.7's post-LN `TransformerEncoderLayer`), the sinusoidal
//! [`positional_encoding`] and a seeded [`Dropout`].
//!
//! Parameters come from a [`VarBuilder`]; their values are overwritten by
//! [`crate::model::init::seeded_init`] so that a seed fixes them.

use candle_core::{DType, Device, Module, Tensor, D};
use candle_nn::{Linear, VarBuilder};
use rand::rngs::StdRng;
use rand::RngExt;

/// A fully connected layer `y = x Wᵀ + b` with `W` named `weight` (out × in) and `b`
/// named `bias` (out).
///
/// # Errors
/// candle errors (e.g. a shape clash with an existing variable).
pub fn linear(in_dim: usize, out_dim: usize, vb: VarBuilder) -> candle_core::Result<Linear> {
    let w = vb.get((out_dim, in_dim), "weight")?;
    let b = vb.get(out_dim, "bias")?;
    Ok(Linear::new(w, Some(b)))
}

/// A fully connected layer without bias (`weight` only).
///
/// # Errors
/// candle errors.
pub fn linear_no_bias(
    in_dim: usize,
    out_dim: usize,
    vb: VarBuilder,
) -> candle_core::Result<Linear> {
    Ok(Linear::new(vb.get((out_dim, in_dim), "weight")?, None))
}

/// Dropout with masks drawn from our seeded generator (candle's CPU generator cannot be
/// seeded): each entry is kept with probability `1 − p` and scaled by `1/(1 − p)`.
#[derive(Debug)]
pub struct Dropout {
    /// The generator of the masks.
    pub rng: StdRng,
    /// Drop probability in [0, 1).
    pub p: f64,
}

impl Dropout {
    /// Applies dropout to `x` (identity when `p = 0`).
    ///
    /// # Errors
    /// candle errors.
    pub fn apply(&mut self, x: &Tensor) -> candle_core::Result<Tensor> {
        if self.p <= 0.0 {
            return Ok(x.clone());
        }
        let keep = 1.0 - self.p;
        let scale = (1.0 / keep) as f32;
        let n = x.elem_count();
        let mask: Vec<f32> = (0..n)
            .map(|_| {
                if self.rng.random::<f64>() < keep {
                    scale
                } else {
                    0.0
                }
            })
            .collect();
        let mask = Tensor::from_vec(mask, x.shape(), x.device())?.to_dtype(x.dtype())?;
        x.mul(&mask)
    }
}

/// Applies `drop` to `x` if given, else returns `x`.
///
/// # Errors
/// candle errors.
pub fn maybe_drop(x: Tensor, drop: Option<&mut Dropout>) -> candle_core::Result<Tensor> {
    match drop {
        Some(d) => d.apply(&x),
        None => Ok(x),
    }
}

/// Layer normalisation over the last dimension, written with mean/variance tensor ops so
/// that it has a backward pass:
/// `y = (x − μ) / √(σ² + ε) · γ + β` with μ, σ² the mean and (biased) variance of the
/// last dimension, ε = 1e-5, parameters `gamma` (init 1) and `beta` (init 0).
#[derive(Clone, Debug)]
pub struct LayerNorm {
    gamma: Tensor,
    beta: Tensor,
}

/// ε of [`LayerNorm`] (PyTorch's default).
pub const LAYER_NORM_EPS: f64 = 1e-5;

impl LayerNorm {
    /// A layer norm over `dim` features.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(dim: usize, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(LayerNorm {
            gamma: vb.get(dim, "gamma")?,
            beta: vb.get(dim, "beta")?,
        })
    }
}

impl LayerNorm {
    /// `(γ, β)`.
    pub(crate) fn parameters(&self) -> (&Tensor, &Tensor) {
        (&self.gamma, &self.beta)
    }

    /// The same normalisation through candle's fused kernel, which has **no backward
    /// pass**: for sampling only (about 3× fewer passes over the data).
    ///
    /// # Errors
    /// candle errors.
    pub fn forward_fused(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        candle_nn::ops::layer_norm(x, &self.gamma, &self.beta, LAYER_NORM_EPS as f32)
    }
}

impl Module for LayerNorm {
    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let mean = x.mean_keepdim(D::Minus1)?;
        let centred = x.broadcast_sub(&mean)?;
        let var = centred.sqr()?.mean_keepdim(D::Minus1)?;
        let normed = centred.broadcast_div(&(var + LAYER_NORM_EPS)?.sqrt()?)?;
        normed.broadcast_mul(&self.gamma)?.broadcast_add(&self.beta)
    }
}

/// MID's ConcatSquashLinear: `y = (W x + b) ⊙ σ(W_g e + b_g) + W_b e` for a token `x`
/// and a conditioning vector `e` (W_b has no bias). The gate and shift depend on `e`
/// only, so [`ConcatSquashLinear::condition`] computes them once per agent and
/// [`ConcatSquashLinear::forward`] broadcasts them over samples and time steps.
#[derive(Clone, Debug)]
pub struct ConcatSquashLinear {
    layer: Linear,
    gate: Linear,
    shift: Linear,
}

/// The gate `σ(W_g e + b_g)` and shift `W_b e` of a [`ConcatSquashLinear`].
#[derive(Clone, Debug)]
pub struct Condition {
    /// σ(W_g e + b_g), shape `(…, out)`.
    pub gate: Tensor,
    /// W_b e, shape `(…, out)`.
    pub shift: Tensor,
}

impl ConcatSquashLinear {
    /// A CSL from `in_dim` to `out_dim` with conditioning size `ctx_dim`.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(
        in_dim: usize,
        out_dim: usize,
        ctx_dim: usize,
        vb: VarBuilder,
    ) -> candle_core::Result<Self> {
        Ok(ConcatSquashLinear {
            layer: linear(in_dim, out_dim, vb.pp("layer"))?,
            gate: linear(ctx_dim, out_dim, vb.pp("gate"))?,
            shift: linear_no_bias(ctx_dim, out_dim, vb.pp("shift"))?,
        })
    }

    /// The layer, gate and shift linears `(W, b)`, `(W_g, b_g)`, `W_s`.
    pub(crate) fn linears(&self) -> (&Linear, &Linear, &Linear) {
        (&self.layer, &self.gate, &self.shift)
    }

    /// Gate and shift for conditioning vectors `e` of shape `(B or 1, A, 1, ctx)`, expanded
    /// to `(B or 1, A, steps, out)` and made contiguous: multiplying them into
    /// `(B, A, steps, out)` then broadcasts over the leading dimension only, which candle
    /// does without per-element index arithmetic (a broadcast over the steps in the middle
    /// took most of the sampling time).
    ///
    /// # Errors
    /// candle errors.
    pub fn condition(&self, e: &Tensor, steps: usize) -> candle_core::Result<Condition> {
        let expand = |t: Tensor| -> candle_core::Result<Tensor> {
            let (b, a, _, o) = t.dims4()?;
            t.broadcast_as((b, a, steps, o))?.contiguous()
        };
        Ok(Condition {
            gate: expand(candle_nn::ops::sigmoid(&self.gate.forward(e)?)?)?,
            shift: expand(self.shift.forward(e)?)?,
        })
    }

    /// `(W x + b) ⊙ gate + shift`, with `gate`/`shift` broadcast to the shape of `W x`.
    ///
    /// # Errors
    /// candle errors (shapes that do not broadcast).
    pub fn forward(&self, x: &Tensor, c: &Condition) -> candle_core::Result<Tensor> {
        self.layer
            .forward(x)?
            .broadcast_mul(&c.gate)?
            .broadcast_add(&c.shift)
    }
}

/// Multi-head self-attention (PyTorch's `nn.MultiheadAttention` without masks other than
/// key padding): `softmax(Q Kᵀ / √d_h + M) V` per head, with Q, K, V from one `in_proj`
/// (d → 3d) and an `out_proj` (d → d); `M` is 0 for valid keys and −10⁹ for padding.
#[derive(Clone, Debug)]
pub struct SelfAttention {
    in_proj: Linear,
    out_proj: Linear,
    heads: usize,
}

impl SelfAttention {
    /// Attention of width `d` with `heads` heads (`d` a multiple of `heads`).
    ///
    /// # Errors
    /// candle errors.
    pub fn new(d: usize, heads: usize, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(SelfAttention {
            in_proj: linear(d, 3 * d, vb.pp("in_proj"))?,
            out_proj: linear(d, d, vb.pp("out_proj"))?,
            heads,
        })
    }

    /// The `in_proj` (d → 3d) and `out_proj` (d → d) linears.
    pub(crate) fn projections(&self) -> (&Linear, &Linear) {
        (&self.in_proj, &self.out_proj)
    }

    /// The number of heads.
    pub(crate) fn heads(&self) -> usize {
        self.heads
    }

    /// `x`: `(B, L, d)`; `key_mask`: additive `(B, 1, 1, L)` mask or `None`; `fused`
    /// uses candle's fused softmax (no backward pass: sampling only).
    ///
    /// # Errors
    /// candle errors.
    pub fn forward(
        &self,
        x: &Tensor,
        key_mask: Option<&Tensor>,
        fused: bool,
    ) -> candle_core::Result<Tensor> {
        let (b, l, d) = x.dims3()?;
        let dh = d / self.heads;
        let qkv = self.in_proj.forward(x)?;
        let split = |k: usize| -> candle_core::Result<Tensor> {
            qkv.narrow(D::Minus1, k * d, d)?
                .reshape((b, l, self.heads, dh))?
                .transpose(1, 2)?
                .contiguous()
        };
        let (q, k, v) = (split(0)?, split(1)?, split(2)?);
        let scores = (q.matmul(&k.t()?)? * (1.0 / (dh as f64).sqrt()))?;
        let scores = match key_mask {
            Some(m) => scores.broadcast_add(m)?,
            None => scores,
        };
        let attn = if fused {
            candle_nn::ops::softmax_last_dim(&scores)?
        } else {
            candle_nn::ops::softmax(&scores, D::Minus1)?
        };
        let out = attn
            .matmul(&v)?
            .transpose(1, 2)?
            .contiguous()?
            .reshape((b, l, d))?;
        self.out_proj.forward(&out)
    }
}

/// The sublayers of an [`EncoderLayer`], borrowed.
pub(crate) struct EncoderLayerParts<'a> {
    pub(crate) attn: &'a SelfAttention,
    pub(crate) ff1: &'a Linear,
    pub(crate) ff2: &'a Linear,
    pub(crate) ln1: &'a LayerNorm,
    pub(crate) ln2: &'a LayerNorm,
}

/// PyTorch 1.7's `TransformerEncoderLayer` (post-LN, ReLU):
/// `x ← LN₁(x + Drop(Attn(x)))`, `x ← LN₂(x + Drop(W₂ Drop(ReLU(W₁ x))))`.
#[derive(Clone, Debug)]
pub struct EncoderLayer {
    attn: SelfAttention,
    ff1: Linear,
    ff2: Linear,
    ln1: LayerNorm,
    ln2: LayerNorm,
}

impl EncoderLayer {
    /// A layer of width `d`, `heads` heads and feed-forward width `ff`.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(d: usize, heads: usize, ff: usize, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(EncoderLayer {
            attn: SelfAttention::new(d, heads, vb.pp("attn"))?,
            ff1: linear(d, ff, vb.pp("ff1"))?,
            ff2: linear(ff, d, vb.pp("ff2"))?,
            ln1: LayerNorm::new(d, vb.pp("ln1"))?,
            ln2: LayerNorm::new(d, vb.pp("ln2"))?,
        })
    }

    /// Its sublayers.
    pub(crate) fn parts(&self) -> EncoderLayerParts<'_> {
        EncoderLayerParts {
            attn: &self.attn,
            ff1: &self.ff1,
            ff2: &self.ff2,
            ln1: &self.ln1,
            ln2: &self.ln2,
        }
    }

    /// `x`: `(B, L, d)`; `fused` selects candle's fused layer norm and softmax, which
    /// have no backward pass (sampling only).
    ///
    /// # Errors
    /// candle errors.
    pub fn forward(
        &self,
        x: &Tensor,
        key_mask: Option<&Tensor>,
        mut drop: Option<&mut Dropout>,
        fused: bool,
    ) -> candle_core::Result<Tensor> {
        let norm = |ln: &LayerNorm, y: &Tensor| {
            if fused {
                ln.forward_fused(y)
            } else {
                ln.forward(y)
            }
        };
        let a = maybe_drop(self.attn.forward(x, key_mask, fused)?, drop.as_deref_mut())?;
        let x = norm(&self.ln1, &(x + a)?)?;
        let h = maybe_drop(self.ff1.forward(&x)?.relu()?, drop.as_deref_mut())?;
        let f = maybe_drop(self.ff2.forward(&h)?, drop)?;
        norm(&self.ln2, &(x + f)?)
    }
}

/// The sinusoidal table `PE[t, 2i] = sin(t / 10000^{2i/d})`, `PE[t, 2i+1] = cos(…)`,
/// shape `(len, d)`.
///
/// # Errors
/// candle errors.
pub fn positional_encoding(len: usize, d: usize, dev: &Device) -> candle_core::Result<Tensor> {
    let mut v = vec![0f32; len * d];
    for t in 0..len {
        for j in 0..d {
            let i2 = (j / 2 * 2) as f64;
            let angle = t as f64 / 10000f64.powf(i2 / d as f64);
            v[t * d + j] = if j % 2 == 0 { angle.sin() } else { angle.cos() } as f32;
        }
    }
    Tensor::from_vec(v, (len, d), dev)?.to_dtype(DType::F32)
}
