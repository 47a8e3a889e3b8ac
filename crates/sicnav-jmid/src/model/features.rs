//! The encoder's view of an agent ([`AgentFeatures`]): MID's standardised node history
//! (8 × 6), edge-encoder input (8 × 12), history mask and edge factor, in f32, plus the
//! helpers that stack them into tensors. Standardisation commutes with rotations (each
//! (x, y) pair has one standard deviation), so augmentation rotates the pairs directly.

use candle_core::{Device, Tensor};

use crate::augment::Rotation;
use crate::error::JmidError;
use crate::sample::AgentInput;
use crate::standardize::{edge_input, node_history};
use crate::HISTORY_STEPS;

/// Encoder inputs of one agent at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentFeatures {
    /// Standardised node history (see [`node_history`]), oldest first.
    pub node: [[f32; 6]; HISTORY_STEPS],
    /// Edge-encoder input `[Σ neighbours (6), node (6)]` per step (see [`edge_input`]).
    pub edge: [[f32; 12]; HISTORY_STEPS],
    /// Index of the first observed history step; the LSTMs skip the steps before it.
    pub first_valid: usize,
    /// `min(1, Σ edge weights)`, the factor on the edge encoding.
    pub edge_factor: f32,
}

/// Rotates consecutive (x, y) pairs of `v` by (cos, sin).
fn rotate_pairs(v: &mut [f32], c: f32, s: f32) {
    for p in v.chunks_exact_mut(2) {
        let (x, y) = (p[0], p[1]);
        p[0] = c * x - s * y;
        p[1] = s * x + c * y;
    }
}

impl AgentFeatures {
    /// The features of `agent`.
    ///
    /// # Errors
    /// [`JmidError::HistoryTooShort`] when fewer than 2 steps are observed (the models
    /// are trained with at least one step before t), [`JmidError::InvalidParameter`] for
    /// non-finite states.
    pub fn of(agent: &AgentInput) -> Result<Self, JmidError> {
        if agent.first_valid + 2 > HISTORY_STEPS {
            return Err(JmidError::HistoryTooShort {
                what: format!("pedestrian {} at step {}", agent.ped_id, agent.step),
                needed: 2,
                got: agent.observed_steps(),
            });
        }
        let nh = node_history(agent);
        let (eh, w) = edge_input(agent);
        let mut node = [[0f32; 6]; HISTORY_STEPS];
        let mut edge = [[0f32; 12]; HISTORY_STEPS];
        for k in 0..HISTORY_STEPS {
            for d in 0..6 {
                node[k][d] = nh[k][d] as f32;
            }
            for d in 0..12 {
                edge[k][d] = eh[k][d] as f32;
            }
        }
        let finite = node
            .iter()
            .flatten()
            .chain(edge.iter().flatten())
            .all(|x| x.is_finite());
        if !finite || !w.is_finite() {
            return Err(JmidError::InvalidParameter {
                name: "agent state (not finite)",
                value: agent.ped_id as f64,
            });
        }
        Ok(AgentFeatures {
            node,
            edge,
            first_valid: agent.first_valid,
            edge_factor: w as f32,
        })
    }

    /// The features of the rotated agent (every (x, y) pair rotated; the edge factor is
    /// rotation invariant).
    pub fn rotated(&self, r: Rotation) -> Self {
        let (s, c) = r.angle.sin_cos();
        let (s, c) = (s as f32, c as f32);
        let mut out = self.clone();
        for row in out.node.iter_mut() {
            rotate_pairs(row, c, s);
        }
        for row in out.edge.iter_mut() {
            rotate_pairs(row, c, s);
        }
        out
    }
}

/// Stacked encoder inputs of N agents: `node (N, 8, 6)`, `edge (N, 8, 12)`, `mask (N, 8, 1)`
/// (1 from `first_valid` on), `factor (N, 1)`.
#[derive(Clone, Debug)]
pub struct FeatureBatch {
    /// Node histories.
    pub node: Tensor,
    /// Edge inputs.
    pub edge: Tensor,
    /// History masks.
    pub mask: Tensor,
    /// Edge factors.
    pub factor: Tensor,
}

impl FeatureBatch {
    /// Stacks `agents` (at least one).
    ///
    /// # Errors
    /// [`JmidError::NoAgents`] for an empty slice; candle errors.
    pub fn new(agents: &[&AgentFeatures], dev: &Device) -> Result<Self, JmidError> {
        let n = agents.len();
        if n == 0 {
            return Err(JmidError::NoAgents {
                what: "encoder batch".into(),
            });
        }
        let mut node: Vec<f32> = Vec::with_capacity(n * HISTORY_STEPS * 6);
        let mut edge: Vec<f32> = Vec::with_capacity(n * HISTORY_STEPS * 12);
        let mut mask: Vec<f32> = Vec::with_capacity(n * HISTORY_STEPS);
        for a in agents {
            node.extend(a.node.iter().flatten());
            edge.extend(a.edge.iter().flatten());
            mask.extend((0..HISTORY_STEPS).map(|k| f32::from(u8::from(k >= a.first_valid))));
        }
        let factor: Vec<f32> = agents.iter().map(|a| a.edge_factor).collect();
        Ok(FeatureBatch {
            node: Tensor::from_vec(node, (n, HISTORY_STEPS, 6), dev)?,
            edge: Tensor::from_vec(edge, (n, HISTORY_STEPS, 12), dev)?,
            mask: Tensor::from_vec(mask, (n, HISTORY_STEPS, 1), dev)?,
            factor: Tensor::from_vec(factor, (n, 1), dev)?,
        })
    }
}
