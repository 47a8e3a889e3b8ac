//! The denoiser for sampling without candle: [`PackedDenoiser`] holds the weights of a
//! [`Denoiser`] in flat f32 arrays and evaluates exactly its forward pass (spec §1.2, see
//! [`crate::model::denoiser`]) with fused loops and one `gemm` call per matrix product.
//!
//! Sampling calls the network on one small scene many times (100 joint samples of a few
//! agents, 36 tokens each), where candle spends most of its time in per-operation overhead
//! (allocations, broadcasts, transposes, its thread pool) rather than arithmetic. Here one
//! call makes:
//!
//! ```text
//! h   = (x W_inᵀ + b_in) ⊙ g_in[a] + s_in[a] + PE_t          input CSL, gate/shift per agent
//! per layer:  [Q K V] = h W_qkvᵀ + b_qkv
//!             per sequence and head: P = softmax(Q Kᵀ / √d_h), O = P V
//!             h = LN₁(h + O W_oᵀ + b_o)
//!             h = LN₂(h + ReLU(h W₁ᵀ + b₁) W₂ᵀ + b₂)
//! head:       h = (h Wᵀ + b) ⊙ g[a] + s[a]                    for each CSL, down to 2
//! ```
//!
//! with `g = σ(W_g e + b_g)`, `s = W_s e` computed once per agent from the conditioning
//! `e = [β, sin β, cos β, c]`. Sequences are one sample's `A · 12` tokens (JMID) or one
//! agent's 12 (iMID). No padding mask and no dropout: this is the sampling network only
//! (training keeps candle's differentiable path). The values agree with
//! [`Denoiser::forward`] to f32 rounding (tested on both kinds and several sizes).

use candle_core::Tensor;
use candle_nn::Linear;

use crate::error::JmidError;
use crate::model::config::ModelKind;
use crate::model::denoiser::Denoiser;
use crate::model::gemm::{matmul, View};
use crate::model::layers::{ConcatSquashLinear, EncoderLayer, LayerNorm, LAYER_NORM_EPS};
use crate::model::vector_ops;
use crate::FUTURE_STEPS;

/// A fully connected layer `y = x Wᵀ + b` with `W (out × in)` row-major.
#[derive(Clone, Debug)]
struct PackedLinear {
    w: Vec<f32>,
    b: Option<Vec<f32>>,
    input: usize,
    output: usize,
}

fn values(t: &Tensor) -> candle_core::Result<Vec<f32>> {
    t.flatten_all()?.to_vec1::<f32>()
}

impl PackedLinear {
    fn of(l: &Linear) -> candle_core::Result<Self> {
        let (output, input) = l.weight().dims2()?;
        Ok(PackedLinear {
            w: values(l.weight())?,
            b: l.bias().map(values).transpose()?,
            input,
            output,
        })
    }

    /// `y (rows × out) = x (rows × in, row stride x_rs) Wᵀ + b`.
    #[inline(always)]
    fn apply(&self, rows: usize, x: &[f32], x_rs: usize, y: &mut [f32]) {
        let y = &mut y[..rows * self.output];
        match &self.b {
            Some(b) => y
                .chunks_exact_mut(self.output)
                .for_each(|r| r.copy_from_slice(b)),
            None => y.fill(0.0),
        }
        matmul(
            rows,
            self.output,
            self.input,
            y,
            self.output,
            View::rows(x, x_rs),
            View::rows(&self.w, self.input).t(),
            1.0,
            true,
        );
    }

    /// `W e + b` for one vector `e`.
    fn apply_one(&self, e: &[f32]) -> Vec<f32> {
        (0..self.output)
            .map(|o| {
                let row = &self.w[o * self.input..(o + 1) * self.input];
                let dot: f32 = row.iter().zip(e).map(|(w, x)| w * x).sum();
                dot + self.b.as_ref().map_or(0.0, |b| b[o])
            })
            .collect()
    }
}

/// A ConcatSquashLinear `y = (W x + b) ⊙ σ(W_g e + b_g) + W_s e`.
#[derive(Clone, Debug)]
struct PackedCsl {
    layer: PackedLinear,
    gate: PackedLinear,
    shift: PackedLinear,
}

impl PackedCsl {
    fn of(c: &ConcatSquashLinear) -> candle_core::Result<Self> {
        let (layer, gate, shift) = c.linears();
        Ok(PackedCsl {
            layer: PackedLinear::of(layer)?,
            gate: PackedLinear::of(gate)?,
            shift: PackedLinear::of(shift)?,
        })
    }

    /// Gate and shift `(A, out)` each, for the conditioning rows `e (A, ctx)`.
    fn condition(&self, e: &[f32], agents: usize) -> (Vec<f32>, Vec<f32>) {
        let ctx = self.gate.input;
        let mut gate = Vec::with_capacity(agents * self.layer.output);
        let mut shift = Vec::with_capacity(agents * self.layer.output);
        for a in 0..agents {
            let ea = &e[a * ctx..(a + 1) * ctx];
            gate.extend(self.gate.apply_one(ea).into_iter().map(sigmoid));
            shift.extend(self.shift.apply_one(ea));
        }
        (gate, shift)
    }

    /// `y = (x Wᵀ + b) ⊙ gate[a] + shift[a]` for `x (S·A·12 × in)`.
    #[inline(always)]
    fn apply(&self, x: &[f32], samples: usize, agents: usize, e: &[f32], y: &mut [f32]) {
        let out = self.layer.output;
        let rows = samples * agents * FUTURE_STEPS;
        self.layer.apply(rows, x, self.layer.input, y);
        let (gate, shift) = self.condition(e, agents);
        for (r, row) in y[..rows * out].chunks_exact_mut(out).enumerate() {
            let a = (r / FUTURE_STEPS) % agents;
            let (g, s) = (
                &gate[a * out..(a + 1) * out],
                &shift[a * out..(a + 1) * out],
            );
            for ((v, g), s) in row.iter_mut().zip(g).zip(s) {
                *v = *v * g + s;
            }
        }
    }
}

fn sigmoid(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// Layer-norm parameters `(γ, β)`.
#[derive(Clone, Debug)]
struct PackedNorm {
    gamma: Vec<f32>,
    beta: Vec<f32>,
}

impl PackedNorm {
    fn of(ln: &LayerNorm) -> candle_core::Result<Self> {
        let (gamma, beta) = ln.parameters();
        Ok(PackedNorm {
            gamma: values(gamma)?,
            beta: values(beta)?,
        })
    }

    /// `h ← LN(h + r)` row by row (rows of width d = γ's length).
    #[inline(always)]
    fn add_and_normalise(&self, h: &mut [f32], r: &[f32]) {
        let d = self.gamma.len();
        for (hr, rr) in h.chunks_exact_mut(d).zip(r.chunks_exact(d)) {
            vector_ops::add_layer_norm(hr, rr, &self.gamma, &self.beta, LAYER_NORM_EPS as f32);
        }
    }
}

/// One post-LN transformer encoder layer.
#[derive(Clone, Debug)]
struct PackedLayer {
    in_proj: PackedLinear,
    out_proj: PackedLinear,
    ff1: PackedLinear,
    ff2: PackedLinear,
    ln1: PackedNorm,
    ln2: PackedNorm,
    heads: usize,
}

impl PackedLayer {
    fn of(l: &EncoderLayer) -> candle_core::Result<Self> {
        let p = l.parts();
        let (in_proj, out_proj) = p.attn.projections();
        Ok(PackedLayer {
            in_proj: PackedLinear::of(in_proj)?,
            out_proj: PackedLinear::of(out_proj)?,
            ff1: PackedLinear::of(p.ff1)?,
            ff2: PackedLinear::of(p.ff2)?,
            ln1: PackedNorm::of(p.ln1)?,
            ln2: PackedNorm::of(p.ln2)?,
            heads: p.attn.heads(),
        })
    }

    /// `h ← layer(h)` for `rows` tokens in sequences of `seq` tokens.
    #[inline(always)]
    fn apply(&self, h: &mut [f32], rows: usize, seq: usize, s: &mut Scratch) {
        let d = self.in_proj.input;
        let dh = d / self.heads;
        let scale = 1.0 / (dh as f32).sqrt();
        s.qkv.resize(rows * 3 * d, 0.0);
        s.attn.resize(rows * d, 0.0);
        s.scores.resize(seq * seq, 0.0);
        s.tmp.resize(rows * d, 0.0);
        s.ff.resize(rows * self.ff1.output, 0.0);
        self.in_proj.apply(rows, h, d, &mut s.qkv);
        for q0 in (0..rows).step_by(seq) {
            for hd in 0..self.heads {
                let at = |block: usize| &s.qkv[q0 * 3 * d + block * d + hd * dh..];
                matmul(
                    seq,
                    seq,
                    dh,
                    &mut s.scores,
                    seq,
                    View::rows(at(0), 3 * d),
                    View::rows(at(1), 3 * d).t(),
                    scale,
                    false,
                );
                vector_ops::softmax_rows(&mut s.scores, seq);
                matmul(
                    seq,
                    dh,
                    seq,
                    &mut s.attn[q0 * d + hd * dh..],
                    d,
                    View::rows(&s.scores, seq),
                    View::rows(at(2), 3 * d),
                    1.0,
                    false,
                );
            }
        }
        self.out_proj.apply(rows, &s.attn, d, &mut s.tmp);
        self.ln1.add_and_normalise(&mut h[..rows * d], &s.tmp);
        self.ff1.apply(rows, h, d, &mut s.ff);
        s.ff.iter_mut().for_each(|x| *x = x.max(0.0));
        self.ff2.apply(rows, &s.ff, self.ff1.output, &mut s.tmp);
        self.ln2.add_and_normalise(&mut h[..rows * d], &s.tmp);
    }
}

/// Reusable buffers of [`PackedDenoiser::forward`] (sized on first use).
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    h: Vec<f32>,
    qkv: Vec<f32>,
    attn: Vec<f32>,
    scores: Vec<f32>,
    tmp: Vec<f32>,
    ff: Vec<f32>,
    head: Vec<f32>,
}

/// A [`Denoiser`]'s weights in flat arrays, evaluated without candle (see the module
/// docs). Built by [`PackedDenoiser::of`]; it does not follow later changes of the
/// model's variables.
#[derive(Clone, Debug)]
pub struct PackedDenoiser {
    kind: ModelKind,
    d: usize,
    input: PackedCsl,
    layers: Vec<PackedLayer>,
    head: Vec<PackedCsl>,
    pe: Vec<f32>,
}

impl PackedDenoiser {
    /// Copies the weights of `den`.
    ///
    /// # Errors
    /// candle errors (reading the variables).
    pub fn of(den: &Denoiser) -> candle_core::Result<Self> {
        let p = den.parts();
        Ok(PackedDenoiser {
            kind: den.kind(),
            d: p.d,
            input: PackedCsl::of(p.input)?,
            layers: p
                .layers
                .iter()
                .map(PackedLayer::of)
                .collect::<candle_core::Result<_>>()?,
            head: p
                .head
                .iter()
                .map(PackedCsl::of)
                .collect::<candle_core::Result<_>>()?,
            pe: values(p.pe)?,
        })
    }

    /// Size of the conditioning vector `e = [β, sin β, cos β, c]`.
    pub fn conditioning_dim(&self) -> usize {
        self.input.gate.input
    }

    /// The predicted noise `(S, A, 12, 2)` (sample-major) for noisy future velocities
    /// `x (S, A, 12, 2)` and per-agent conditioning rows `e (A, ctx + 3)` shared by every
    /// sample (one noise level per call, as in sampling).
    ///
    /// # Errors
    /// [`JmidError::InputShape`] when `x` or `e` do not hold `S·A·12·2` and
    /// `A·(ctx + 3)` values.
    pub fn forward(
        &self,
        x: &[f32],
        e: &[f32],
        samples: usize,
        agents: usize,
        s: &mut Scratch,
    ) -> Result<Vec<f32>, JmidError> {
        let rows = samples * agents * FUTURE_STEPS;
        let shape = |what: &'static str, expected: usize, got: usize| {
            if expected == got {
                Ok(())
            } else {
                Err(JmidError::InputShape {
                    what,
                    expected,
                    got,
                })
            }
        };
        shape("noisy velocities x (S, A, 12, 2)", rows * 2, x.len())?;
        shape(
            "conditioning e (A, ctx + 3)",
            agents * self.conditioning_dim(),
            e.len(),
        )?;
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked on the line above).
            return Ok(unsafe { self.forward_avx2(x, e, samples, agents, s) });
        }
        Ok(self.forward_body(x, e, samples, agents, s))
    }

    /// [`Self::forward_body`] compiled for AVX2: the inlined row kernels run on 8 lanes.
    /// The operations and their order are those of the baseline build (no fused
    /// multiply-adds are formed), so the values are the same (tested).
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn forward_avx2(
        &self,
        x: &[f32],
        e: &[f32],
        samples: usize,
        agents: usize,
        s: &mut Scratch,
    ) -> Vec<f32> {
        self.forward_body(x, e, samples, agents, s)
    }

    /// The network on checked shapes (see [`Self::forward`]).
    #[inline(always)]
    fn forward_body(
        &self,
        x: &[f32],
        e: &[f32],
        samples: usize,
        agents: usize,
        s: &mut Scratch,
    ) -> Vec<f32> {
        let rows = samples * agents * FUTURE_STEPS;
        let d = self.d;
        let mut h = std::mem::take(&mut s.h);
        h.resize(rows * d, 0.0);
        self.input.apply(x, samples, agents, e, &mut h);
        for (r, row) in h.chunks_exact_mut(d).enumerate() {
            let t = r % FUTURE_STEPS;
            row.iter_mut()
                .zip(&self.pe[t * d..(t + 1) * d])
                .for_each(|(v, p)| *v += p);
        }
        let seq = match self.kind {
            ModelKind::Jmid => agents * FUTURE_STEPS,
            ModelKind::Imid => FUTURE_STEPS,
        };
        if rows > 0 {
            for layer in &self.layers {
                layer.apply(&mut h, rows, seq, s);
            }
        }
        let mut next = std::mem::take(&mut s.head);
        for csl in &self.head {
            next.resize(rows * csl.layer.output, 0.0);
            csl.apply(&h, samples, agents, e, &mut next);
            std::mem::swap(&mut h, &mut next);
        }
        let eps = h[..rows * 2].to_vec();
        s.h = h;
        s.head = next;
        eps
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    use super::*;
    use crate::model::noise::gaussian;
    use crate::model::{DiffusionModel, ModelConfig};

    #[test]
    fn the_avx2_build_gives_the_baseline_values() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            for kind in [ModelKind::Imid, ModelKind::Jmid] {
                let cfg = ModelConfig::preset("compact").unwrap();
                let model = DiffusionModel::new(cfg, kind, 5).unwrap();
                let packed = model.packed_denoiser().unwrap();
                let mut rng = StdRng::seed_from_u64(1);
                let (samples, agents) = (7, 3);
                let x = gaussian(&mut rng, samples * agents * FUTURE_STEPS * 2);
                let e = gaussian(&mut rng, agents * packed.conditioning_dim());
                let base = packed.forward_body(&x, &e, samples, agents, &mut Scratch::default());
                // SAFETY: AVX2 detected above.
                let wide = unsafe {
                    packed.forward_avx2(&x, &e, samples, agents, &mut Scratch::default())
                };
                assert_eq!(base, wide, "{kind}");
            }
        }
    }
}
