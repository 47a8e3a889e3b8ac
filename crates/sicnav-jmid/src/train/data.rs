//! Training scenes for the diffusion models: one scene per (recording, step t) holding
//! every agent present at t with at least one step before t and 12 steps after it (MID's
//! training index, spec §2.6, grouped by frame as in spec §7), precomputed as
//! [`AgentFeatures`] and future velocities, and batches of them
//! ([`build_batch`]: random rotation per scene, at most `max_agents` agents per scene,
//! padding to the largest scene of the batch).

use candle_core::{Device, Tensor};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;

use crate::augment::Rotation;
use crate::error::JmidError;
use crate::model::diffusion::TrainBatch;
use crate::model::features::{AgentFeatures, FeatureBatch};
use crate::recording::Recording;
use crate::sample::{agent_input, future_of};
use crate::{FUTURE_STEPS, HISTORY_STEPS};

/// One training agent: encoder features and its 12 future velocities (m/s).
#[derive(Clone, Debug, PartialEq)]
pub struct TrainAgent {
    /// Encoder inputs.
    pub features: AgentFeatures,
    /// Future velocities at t+1..t+12.
    pub future: [[f32; 2]; FUTURE_STEPS],
}

/// The agents of one training scene (at least one).
#[derive(Clone, Debug, PartialEq)]
pub struct TrainScene {
    /// Agents in ascending track order.
    pub agents: Vec<TrainAgent>,
}

/// All training scenes of `recs` (see the module doc), in recording and step order.
///
/// # Errors
/// [`JmidError::NoAgents`] when no recording yields a scene; feature errors.
pub fn training_scenes(recs: &[Recording]) -> Result<Vec<TrainScene>, JmidError> {
    let mut out = Vec::new();
    for rec in recs {
        for step in rec.first_step()..=rec.last_step() {
            let mut agents = Vec::new();
            for &i in rec.present_at(step) {
                if rec.tracks[i].state(step - 1).is_none() {
                    continue;
                }
                let Some((v, _)) = future_of(rec, i, step) else {
                    continue;
                };
                let input = agent_input(rec, i, step, 2)?;
                let features = AgentFeatures::of(&input)?;
                let future = v.map(|q| [q[0] as f32, q[1] as f32]);
                agents.push(TrainAgent { features, future });
            }
            if !agents.is_empty() {
                out.push(TrainScene { agents });
            }
        }
    }
    if out.is_empty() {
        return Err(JmidError::NoAgents {
            what: "no training scene (agents with 2 observed and 12 future steps)".into(),
        });
    }
    Ok(out)
}

/// Number of agents over all scenes.
pub fn agent_count(scenes: &[TrainScene]) -> usize {
    scenes.iter().map(|s| s.agents.len()).sum()
}

/// Splits the scene order `order` into batches of about `batch_agents` agents (counting
/// at most `max_agents` per scene): scenes are added until the count reaches
/// `batch_agents`.
pub fn batches(
    scenes: &[TrainScene],
    order: &[usize],
    batch_agents: usize,
    max_agents: usize,
) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    let mut count = 0;
    for &s in order {
        cur.push(s);
        count += scenes[s].agents.len().min(max_agents);
        if count >= batch_agents {
            out.push(std::mem::take(&mut cur));
            count = 0;
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The padding slot: no history, no neighbours.
fn padding() -> AgentFeatures {
    AgentFeatures {
        node: [[0.0; 6]; HISTORY_STEPS],
        edge: [[0.0; 12]; HISTORY_STEPS],
        first_valid: HISTORY_STEPS - 1,
        edge_factor: 0.0,
    }
}

/// The batch of scenes `ids`: each scene rotated by one of MID's 24 angles and cut to a
/// random subset of at most `max_agents` agents (both from `rng`), padded to the largest.
///
/// # Errors
/// [`JmidError::NoAgents`] (no scene), candle errors.
pub fn build_batch(
    scenes: &[TrainScene],
    ids: &[usize],
    max_agents: usize,
    rng: &mut StdRng,
    dev: &Device,
) -> Result<TrainBatch, JmidError> {
    let mut chosen: Vec<Vec<(AgentFeatures, [[f32; 2]; FUTURE_STEPS])>> = Vec::new();
    for &id in ids {
        let scene = &scenes[id];
        let rot = Rotation::random(rng);
        let mut idx: Vec<usize> = (0..scene.agents.len()).collect();
        if idx.len() > max_agents {
            idx.shuffle(rng);
            idx.truncate(max_agents.max(1));
            idx.sort_unstable();
        }
        let (s, c) = rot.angle.sin_cos();
        let (s, c) = (s as f32, c as f32);
        chosen.push(
            idx.iter()
                .map(|&i| {
                    let a = &scene.agents[i];
                    let fut = a.future.map(|v| [c * v[0] - s * v[1], s * v[0] + c * v[1]]);
                    (a.features.rotated(rot), fut)
                })
                .collect(),
        );
    }
    let b = chosen.len();
    let a = chosen.iter().map(Vec::len).max().unwrap_or(0);
    if b == 0 || a == 0 {
        return Err(JmidError::NoAgents {
            what: "empty training batch".into(),
        });
    }
    let pad = padding();
    let mut feats: Vec<&AgentFeatures> = Vec::with_capacity(b * a);
    let mut target = vec![0f32; b * a * FUTURE_STEPS * 2];
    let mut mask = vec![0f32; b * a];
    for (bi, scene) in chosen.iter().enumerate() {
        for ai in 0..a {
            match scene.get(ai) {
                Some((f, fut)) => {
                    feats.push(f);
                    mask[bi * a + ai] = 1.0;
                    let o = (bi * a + ai) * FUTURE_STEPS * 2;
                    for (t, v) in fut.iter().enumerate() {
                        target[o + 2 * t] = v[0];
                        target[o + 2 * t + 1] = v[1];
                    }
                }
                None => feats.push(&pad),
            }
        }
    }
    Ok(TrainBatch {
        features: FeatureBatch::new(&feats, dev)?,
        target: Tensor::from_vec(target, (b, a, FUTURE_STEPS, 2), dev)?,
        mask: Tensor::from_vec(mask, (b, a), dev)?,
        scenes: b,
        agents: a,
    })
}
