//! [`DiffusionPredictor`]: a trained [`DiffusionModel`] behind
//! [`TrajectoryPredictor`], and [`scene_from_positions`] to build its input from raw
//! position histories (the planner's view: H humans, positions every 0.4 s).
//!
//! Per scene: the encoder runs once per agent, then `S` reverse chains run jointly over all
//! agents; sample k of every agent belongs to joint draw k (for iMID the agents are
//! independent but still paired by index). Positions `p_{t+k} = p_t + Δt Σ_{j≤k} v_j`.

use std::path::Path;

use rand::rngs::StdRng;
use rand::SeedableRng;
use sicnav_weights::{History, SampleShape, Samples, Timing, WeightForm};

use crate::derivative::Derivative;
use crate::error::JmidError;
use crate::model::diffusion::DiffusionModel;
use crate::model::features::{AgentFeatures, FeatureBatch};
use crate::model::schedule::Sampler;
use crate::parse::{RawFile, RawTrack};
use crate::predictor::TrajectoryPredictor;
use crate::recording::Recording;
use crate::sample::agent_input;
use crate::scene::SceneInput;
use crate::{DT, FUTURE_STEPS, HISTORY_STEPS};

/// A diffusion model with its sampling settings and its own seeded generator.
#[derive(Debug)]
pub struct DiffusionPredictor {
    /// The model.
    pub model: DiffusionModel,
    /// Joint samples S per scene.
    pub samples: usize,
    /// DDPM or DDIM.
    pub sampler: Sampler,
    noise_scale: f64,
    rng: StdRng,
}

impl DiffusionPredictor {
    /// Wraps `model`; noise comes from `StdRng::seed_from_u64(seed)`, so the same seed
    /// and scene sequence give the same samples.
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] (no sample, bad sampler).
    pub fn new(
        model: DiffusionModel,
        samples: usize,
        sampler: Sampler,
        seed: u64,
    ) -> Result<Self, JmidError> {
        if samples == 0 {
            return Err(JmidError::InvalidParameter {
                name: "samples",
                value: 0.0,
            });
        }
        sampler.validate(&model.schedule)?;
        Ok(DiffusionPredictor {
            model,
            samples,
            sampler,
            noise_scale: 1.0,
            rng: StdRng::seed_from_u64(seed),
        })
    }

    /// The same predictor sampling with every Gaussian draw scaled by `noise_scale`
    /// (see [`DiffusionModel::sample_velocities_scaled`]; 1 = the model's distribution).
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] unless `noise_scale` is finite and positive.
    pub fn with_noise_scale(mut self, noise_scale: f64) -> Result<Self, JmidError> {
        crate::model::diffusion::validate_noise_scale(noise_scale)?;
        self.noise_scale = noise_scale;
        Ok(self)
    }

    /// The scale of the Gaussian draws (1 unless set by [`Self::with_noise_scale`]).
    pub fn noise_scale(&self) -> f64 {
        self.noise_scale
    }

    /// Loads the model from a checkpoint (see [`DiffusionModel::load`]).
    ///
    /// # Errors
    /// Checkpoint errors and those of [`DiffusionPredictor::new`].
    pub fn load(
        path: &Path,
        samples: usize,
        sampler: Sampler,
        seed: u64,
    ) -> Result<Self, JmidError> {
        Self::new(DiffusionModel::load(path)?, samples, sampler, seed)
    }
}

impl TrajectoryPredictor for DiffusionPredictor {
    fn name(&self) -> String {
        let s = match self.sampler {
            Sampler::Ddpm => "ddpm".to_string(),
            Sampler::Ddim { steps, eta: 0.0 } => format!("ddim{steps}"),
            Sampler::Ddim { steps, eta } => format!("ddim{steps}-eta{eta}"),
        };
        if self.noise_scale == 1.0 {
            format!("{}-{s}", self.model.kind)
        } else {
            format!("{}-{s}-ns{}", self.model.kind, self.noise_scale)
        }
    }

    fn predict(&mut self, scene: &SceneInput) -> Result<Samples, JmidError> {
        let h = scene.n_agents();
        let pos = self.sample_positions(scene)?;
        Ok(Samples::new(
            SampleShape::new(self.samples, h, FUTURE_STEPS),
            pos,
            WeightForm::Joint,
            None,
            Timing::after(scene.time(), scene.dt),
        )?)
    }
}

impl DiffusionPredictor {
    /// Positions `(S, H, 12)` (m, sample-major) of the scene's agents.
    fn sample_positions(&mut self, scene: &SceneInput) -> Result<Vec<[f64; 2]>, JmidError> {
        if scene.agents.is_empty() {
            return Err(JmidError::NoAgents {
                what: format!("scene {} step {}", scene.recording, scene.step),
            });
        }
        let feats = scene
            .agents
            .iter()
            .map(AgentFeatures::of)
            .collect::<Result<Vec<_>, _>>()?;
        let refs: Vec<&AgentFeatures> = feats.iter().collect();
        let batch = FeatureBatch::new(&refs, self.model.device())?;
        let ctx = self.model.context(&batch, None)?;
        let v = self.model.sample_velocities_scaled(
            &ctx,
            self.samples,
            self.sampler,
            self.noise_scale,
            &mut self.rng,
        )?;
        let v: Vec<f32> = v.flatten_all()?.to_vec1()?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(JmidError::NonFinite {
                what: "sampled velocities".into(),
            });
        }
        let h = scene.n_agents();
        let mut pos = Vec::with_capacity(self.samples * h * FUTURE_STEPS);
        for k in 0..self.samples {
            for (i, a) in scene.agents.iter().enumerate() {
                let mut p = a.current_position();
                for t in 0..FUTURE_STEPS {
                    let o = ((k * h + i) * FUTURE_STEPS + t) * 2;
                    p[0] += scene.dt * f64::from(v[o]);
                    p[1] += scene.dt * f64::from(v[o + 1]);
                    pos.push(p);
                }
            }
        }
        Ok(pos)
    }

    /// The planner's entry point: S joint samples of the 12 future positions (m) of the H
    /// humans of `history` (positions spaced Δt = 0.4 s, the model's step; states by
    /// backward differences, neighbours among the humans). With `robot_as_agent` and a
    /// robot history present, the robot joins the scene as one more agent (it conditions
    /// the humans' samples; its own samples are dropped).
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] (history spacing other than 0.4 s), and those of
    /// [`scene_from_positions`] and sampling.
    pub fn predict_history(
        &mut self,
        history: &History,
        robot_as_agent: bool,
    ) -> Result<Samples, JmidError> {
        if (history.dt() - DT).abs() > 1e-9 {
            return Err(JmidError::InvalidParameter {
                name: "history dt (s; the model is trained at 0.4 s)",
                value: history.dt(),
            });
        }
        let humans = history.humans().len();
        let mut rows: Vec<Vec<[f64; 2]>> = history.humans().to_vec();
        if robot_as_agent {
            if let Some(r) = history.robot() {
                rows.push(r.to_vec());
            }
        }
        let scene = scene_from_positions(&rows, 0)?;
        let pos = self.sample_positions(&scene)?;
        let all = rows.len();
        let shape = SampleShape::new(self.samples, humans, FUTURE_STEPS);
        Ok(Samples::from_fn(
            shape,
            WeightForm::Joint,
            Timing::after(history.time(), DT),
            |k, i, t| pos[(k * all + i) * FUTURE_STEPS + t],
        )?)
    }
}

/// The planner's interface ([`sicnav_weights::Predictor`]): [`DiffusionPredictor::predict_history`]
/// without the robot as an agent. The history must be spaced 0.4 s (wrap the predictor in
/// [`sicnav_weights::Retimed`] for another step); errors are reported as
/// [`sicnav_weights::WeightsError::Predictor`] with the model's message.
impl sicnav_weights::Predictor for DiffusionPredictor {
    fn predict(&mut self, history: &History) -> Result<Samples, sicnav_weights::WeightsError> {
        self.predict_history(history, false)
            .map_err(|e| sicnav_weights::WeightsError::Predictor {
                name: "diffusion",
                message: e.to_string(),
            })
    }
}

/// A [`SceneInput`] from raw position histories (m, spaced Δt = 0.4 s, oldest first, the
/// last at step `step`), one per human, with leak-free (backward-difference) states and
/// neighbours among these humans (3 m, edge-weight ramp). Histories longer than 8 steps
/// are cut to the last 8.
///
/// # Errors
/// [`JmidError::NoAgents`] (no human), [`JmidError::HistoryTooShort`] (a history with
/// fewer than 2 positions, naming the human), [`JmidError::InvalidParameter`]
/// (non-finite positions).
pub fn scene_from_positions(
    histories: &[Vec<[f64; 2]>],
    step: i64,
) -> Result<SceneInput, JmidError> {
    if histories.is_empty() {
        return Err(JmidError::NoAgents {
            what: "scene_from_positions got no human".into(),
        });
    }
    let mut tracks = Vec::with_capacity(histories.len());
    for (i, h) in histories.iter().enumerate() {
        if h.len() < 2 {
            return Err(JmidError::HistoryTooShort {
                what: format!("human {i}"),
                needed: 2,
                got: h.len(),
            });
        }
        if h.iter().flatten().any(|x| !x.is_finite()) {
            return Err(JmidError::InvalidParameter {
                name: "history position (not finite) of human",
                value: i as f64,
            });
        }
        let keep = h.len().min(HISTORY_STEPS);
        let positions = h[h.len() - keep..].to_vec();
        tracks.push(RawTrack {
            ped_id: i as u64,
            first_step: step - keep as i64 + 1,
            positions,
        });
    }
    let raw = RawFile {
        tracks,
        mean: [0.0, 0.0],
        rows: 0,
    };
    let rec = Recording::from_raw(Path::new("history"), raw, Derivative::Backward, 1.0)?;
    let agents = (0..rec.tracks.len())
        .map(|i| agent_input(&rec, i, step, 2))
        .collect::<Result<Vec<_>, _>>()?;
    let mut scene = SceneInput::new("history".into(), step, agents)?;
    scene.dt = DT;
    Ok(scene)
}
