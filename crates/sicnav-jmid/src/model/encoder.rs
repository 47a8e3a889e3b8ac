//! The Trajectron++ encoder as MID uses it (spec §1.1): a node-history LSTM (6 → h₁) and
//! an edge LSTM (12 → h₂), each run over the observed part of the 8-step history and read
//! at t; the edge encoding is multiplied by `min(1, Σ w)`. With a single edge type
//! (pedestrian–pedestrian) the additive attention over edge types is a softmax over one
//! element, the identity, so it is left out (its weights would never get a gradient).
//! Context `c = [edge (h₂), history (h₁)]`.

use candle_core::{Module, Tensor, D};
use candle_nn::{Linear, VarBuilder};

use crate::model::features::FeatureBatch;
use crate::model::layers::{linear, maybe_drop, Dropout};

/// A single-layer LSTM with PyTorch's gate order (i, f, g, o) and weight names
/// (`ih.weight` 4h × in, `ih.bias`, `hh.weight` 4h × h, `hh.bias`):
///
/// ```text
/// [i f g o] = W_ih x_k + b_ih + W_hh h + b_hh
/// c' = σ(f) ⊙ c + σ(i) ⊙ tanh(g),   h' = σ(o) ⊙ tanh(c')
/// ```
///
/// Steps with mask 0 keep the previous state (`h ← m h' + (1 − m) h`), which is the
/// packed-sequence run from `first_valid` starting from zeros.
#[derive(Clone, Debug)]
pub struct MaskedLstm {
    ih: Linear,
    hh: Linear,
    hidden: usize,
}

impl MaskedLstm {
    /// An LSTM from `input` to `hidden`.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(input: usize, hidden: usize, vb: VarBuilder) -> candle_core::Result<Self> {
        Ok(MaskedLstm {
            ih: linear(input, 4 * hidden, vb.pp("ih"))?,
            hh: linear(hidden, 4 * hidden, vb.pp("hh"))?,
            hidden,
        })
    }

    /// The hidden state after the last step: `x (N, 8, in)`, `mask (N, 8, 1)` → `(N, h)`.
    ///
    /// # Errors
    /// candle errors.
    pub fn last_hidden(&self, x: &Tensor, mask: &Tensor) -> candle_core::Result<Tensor> {
        let (n, steps, _) = x.dims3()?;
        let xw = self.ih.forward(x)?;
        let mut h = Tensor::zeros((n, self.hidden), x.dtype(), x.device())?;
        let mut c = h.clone();
        let hd = self.hidden;
        for k in 0..steps {
            let gates = (xw.narrow(1, k, 1)?.squeeze(1)? + self.hh.forward(&h)?)?;
            let i = candle_nn::ops::sigmoid(&gates.narrow(D::Minus1, 0, hd)?)?;
            let f = candle_nn::ops::sigmoid(&gates.narrow(D::Minus1, hd, hd)?)?;
            let g = gates.narrow(D::Minus1, 2 * hd, hd)?.tanh()?;
            let o = candle_nn::ops::sigmoid(&gates.narrow(D::Minus1, 3 * hd, hd)?)?;
            let c_new = ((f * &c)? + (i * g)?)?;
            let h_new = (o * c_new.tanh()?)?;
            let m = mask.narrow(1, k, 1)?.squeeze(1)?;
            let keep = m.affine(-1.0, 1.0)?;
            c = (c_new.broadcast_mul(&m)? + c.broadcast_mul(&keep)?)?;
            h = (h_new.broadcast_mul(&m)? + h.broadcast_mul(&keep)?)?;
        }
        Ok(h)
    }
}

/// History and edge LSTMs producing the context `c` (size h₁ + h₂).
#[derive(Clone, Debug)]
pub struct Encoder {
    history: MaskedLstm,
    edge: MaskedLstm,
}

impl Encoder {
    /// The encoder with hidden sizes `history_hidden` and `edge_hidden`.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(
        history_hidden: usize,
        edge_hidden: usize,
        vb: VarBuilder,
    ) -> candle_core::Result<Self> {
        Ok(Encoder {
            history: MaskedLstm::new(6, history_hidden, vb.pp("history"))?,
            edge: MaskedLstm::new(12, edge_hidden, vb.pp("edge"))?,
        })
    }

    /// The contexts `(N, h₁ + h₂)` of a feature batch; `drop` is MID's dropout on the
    /// three encodings (training only).
    ///
    /// # Errors
    /// candle errors.
    pub fn forward(
        &self,
        f: &FeatureBatch,
        mut drop: Option<&mut Dropout>,
    ) -> candle_core::Result<Tensor> {
        let h = maybe_drop(
            self.history.last_hidden(&f.node, &f.mask)?,
            drop.as_deref_mut(),
        )?;
        let e = self.edge.last_hidden(&f.edge, &f.mask)?;
        let e = maybe_drop(e.broadcast_mul(&f.factor)?, drop)?;
        Tensor::cat(&[&e, &h], D::Minus1)
    }
}
