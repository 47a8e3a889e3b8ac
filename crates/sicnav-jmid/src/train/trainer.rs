//! The training loop: Adam on the noise-MSE loss over shuffled scene batches, with
//! resumable checkpoints.
//!
//! Every random draw is reproducible from the run seed: the scene order of epoch e comes
//! from the stream `epoch<e>`, the augmentation, diffusion times and noise of global
//! batch n from the stream `batch<n>` (see [`crate::model::init::stream`]). A checkpoint
//! stores the weights, Adam's moments and the position (epoch, batch within the epoch,
//! global batch), so resuming continues exactly the run that was interrupted.
//!
//! Learning rate: `lr(n) = lr₀ (lr_end/lr₀)^{n/N}` over the N batches of the run
//! (constant when `lr_end = lr₀`, MID's setting).

use std::collections::HashMap;
use std::path::Path;

use candle_core::Tensor;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use crate::error::JmidError;
use crate::model::adam::Adam;
use crate::model::checkpoint::{self, meta_of};
use crate::model::diffusion::DiffusionModel;
use crate::model::init::stream;
use crate::train::data::{batches, build_batch, TrainScene};

/// Training settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainOptions {
    /// Epochs (passes over the training scenes).
    pub epochs: usize,
    /// Agents per batch (about; whole scenes are added until reached). MID: 256.
    pub batch_agents: usize,
    /// At most this many agents per training scene (a random subset beyond).
    pub max_agents: usize,
    /// Initial learning rate lr₀ (MID: 10⁻³).
    pub lr: f64,
    /// Final learning rate.
    pub lr_end: f64,
    /// Run seed (weights, order, augmentation, noise).
    pub seed: u64,
}

impl TrainOptions {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<(), JmidError> {
        for (name, v, ok) in [
            ("epochs", self.epochs as f64, self.epochs > 0),
            (
                "batch_agents",
                self.batch_agents as f64,
                self.batch_agents > 0,
            ),
            ("max_agents", self.max_agents as f64, self.max_agents > 0),
            ("lr", self.lr, self.lr.is_finite() && self.lr > 0.0),
            (
                "lr_end",
                self.lr_end,
                self.lr_end.is_finite() && self.lr_end > 0.0,
            ),
        ] {
            if !ok {
                return Err(JmidError::InvalidParameter { name, value: v });
            }
        }
        Ok(())
    }
}

/// Where a run stands.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Progress {
    /// Current epoch (0-based).
    pub epoch: usize,
    /// Batches done within the current epoch.
    pub batch: usize,
    /// Batches done in total.
    pub global: usize,
}

/// What one training batch did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// Position after the batch.
    pub progress: Progress,
    /// Batches per epoch.
    pub batches_per_epoch: usize,
    /// The batch's loss.
    pub loss: f64,
    /// The learning rate used.
    pub lr: f64,
}

/// A model, its optimiser and the position in the run.
#[derive(Debug)]
pub struct Trainer {
    /// The model being trained.
    pub model: DiffusionModel,
    /// Settings.
    pub options: TrainOptions,
    /// Position.
    pub progress: Progress,
    adam: Adam,
}

const PROGRESS: &str = "train.progress";

impl Trainer {
    /// A fresh run.
    ///
    /// # Errors
    /// [`JmidError::InvalidParameter`] (options), candle errors.
    pub fn new(model: DiffusionModel, options: TrainOptions) -> Result<Self, JmidError> {
        options.validate()?;
        let adam = Adam::new(model.named_vars(), options.lr)?;
        Ok(Trainer {
            model,
            options,
            progress: Progress::default(),
            adam,
        })
    }

    /// Resumes from a checkpoint written by [`Trainer::save`]; the model kind and sizes
    /// must equal those in the checkpoint.
    ///
    /// # Errors
    /// Checkpoint errors (naming the tensor), [`JmidError::Config`] when the checkpoint's
    /// model differs from `model`.
    pub fn resume(
        model: DiffusionModel,
        options: TrainOptions,
        path: &Path,
    ) -> Result<Self, JmidError> {
        let tensors = checkpoint::read(path)?;
        let meta = meta_of(&tensors, path)?;
        if meta.kind != model.kind || meta.config != model.config {
            return Err(JmidError::Config {
                source_name: path.display().to_string(),
                message: format!(
                    "checkpoint holds {} {:?}, the run asks for {} {:?}",
                    meta.kind, meta.config, model.kind, model.config
                ),
            });
        }
        model.set_parameters(&tensors, path)?;
        let mut t = Trainer::new(model, options)?;
        t.adam.restore(&tensors, path)?;
        let p = tensors
            .get(PROGRESS)
            .ok_or_else(|| JmidError::CheckpointTensor {
                path: path.to_path_buf(),
                tensor: PROGRESS.into(),
                problem: "is missing",
            })?
            .to_vec1::<f64>()?;
        if p.len() != 3 {
            return Err(JmidError::CheckpointShape {
                path: path.to_path_buf(),
                tensor: PROGRESS.into(),
                expected: vec![3],
                got: vec![p.len()],
            });
        }
        t.progress = Progress {
            epoch: p[0] as usize,
            batch: p[1] as usize,
            global: p[2] as usize,
        };
        Ok(t)
    }

    /// Writes weights, optimiser state and position to `path`.
    ///
    /// # Errors
    /// See [`checkpoint::save`].
    pub fn save(&self, path: &Path) -> Result<(), JmidError> {
        let mut extra: HashMap<String, Tensor> = self.adam.state()?;
        let p = self.progress;
        extra.insert(
            PROGRESS.into(),
            Tensor::new(
                &[p.epoch as f64, p.batch as f64, p.global as f64],
                self.model.device(),
            )?,
        );
        checkpoint::save(path, &self.model, extra)
    }

    /// Whether every epoch is done.
    pub fn finished(&self) -> bool {
        self.progress.epoch >= self.options.epochs
    }

    /// The batches of epoch `epoch` (scene ids), shuffled by the stream `epoch<e>`.
    pub fn epoch_batches(&self, scenes: &[TrainScene], epoch: usize) -> Vec<Vec<usize>> {
        let mut order: Vec<usize> = (0..scenes.len()).collect();
        order.shuffle(&mut stream(self.options.seed, &format!("epoch{epoch}")));
        batches(
            scenes,
            &order,
            self.options.batch_agents,
            self.options.max_agents,
        )
    }

    /// Trains until all epochs are done or `budget` batches have run, calling
    /// `on_step` after every batch; it returns `false` to stop early (e.g. to save).
    ///
    /// # Errors
    /// [`JmidError::NonFinite`] (loss NaN or infinite), candle errors.
    pub fn run(
        &mut self,
        scenes: &[TrainScene],
        budget: usize,
        mut on_step: impl FnMut(&Trainer, &StepInfo) -> Result<bool, JmidError>,
    ) -> Result<(), JmidError> {
        let mut done = 0;
        while !self.finished() && done < budget {
            let plan = self.epoch_batches(scenes, self.progress.epoch);
            let per_epoch = plan.len();
            let total = (per_epoch * self.options.epochs).max(1);
            while self.progress.batch < per_epoch && done < budget {
                let ids = &plan[self.progress.batch];
                let mut rng = stream(self.options.seed, &format!("batch{}", self.progress.global));
                let batch = build_batch(
                    scenes,
                    ids,
                    self.options.max_agents,
                    &mut rng,
                    self.model.device(),
                )?;
                let frac = self.progress.global as f64 / total as f64;
                let lr = self.options.lr * (self.options.lr_end / self.options.lr).powf(frac);
                self.adam.lr = lr;
                let loss = self.model.loss(&batch, &mut rng)?;
                let value = f64::from(loss.to_scalar::<f32>()?);
                if !value.is_finite() {
                    return Err(JmidError::NonFinite {
                        what: format!("loss at batch {}", self.progress.global),
                    });
                }
                let grads = loss.backward()?;
                self.adam.update(&grads)?;
                self.progress.batch += 1;
                self.progress.global += 1;
                done += 1;
                if self.progress.batch == per_epoch {
                    self.progress.epoch += 1;
                    self.progress.batch = 0;
                }
                let info = StepInfo {
                    progress: self.progress,
                    batches_per_epoch: per_epoch,
                    loss: value,
                    lr,
                };
                if !on_step(self, &info)? {
                    return Ok(());
                }
                if self.progress.batch == 0 {
                    break;
                }
            }
        }
        Ok(())
    }
}
