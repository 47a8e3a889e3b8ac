//! Safetensors checkpoints. One file holds
//!
//! * every model parameter under its variable name (`encoder.history.ih.weight`, …);
//! * `meta.model`: the JSON of [`ModelMeta`] (kind and sizes) as a `u8` tensor, so a
//!   weights file is self-describing;
//! * optionally the training state: `adam.m.<name>`, `adam.v.<name>`, `adam.step` and
//!   `train.progress` (f64: epochs done, batches done).
//!
//! Loading checks every parameter's presence and shape and names the offending tensor.
//! Files are written to `<path>.tmp` and renamed, so an interrupted save leaves the old
//! checkpoint intact.

use std::collections::HashMap;
use std::path::Path;

use candle_core::{Device, Tensor};
use serde::{Deserialize, Serialize};

use crate::error::JmidError;
use crate::model::config::{ModelConfig, ModelKind};
use crate::model::diffusion::DiffusionModel;

/// The model description stored in `meta.model`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMeta {
    /// iMID or JMID.
    pub kind: ModelKind,
    /// Sizes.
    pub config: ModelConfig,
}

/// Name of the model-description tensor.
pub const META_MODEL: &str = "meta.model";

/// Writes the model parameters plus `extra` tensors to `path`.
///
/// # Errors
/// [`JmidError::Io`] (folder missing, rename failed), candle errors.
pub fn save(
    path: &Path,
    model: &DiffusionModel,
    extra: HashMap<String, Tensor>,
) -> Result<(), JmidError> {
    let mut tensors = extra;
    for (name, var) in model.named_vars() {
        tensors.insert(name, var.as_tensor().clone());
    }
    let meta = ModelMeta {
        kind: model.kind,
        config: model.config.clone(),
    };
    let json = serde_json::to_vec(&meta).map_err(|e| JmidError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e),
    })?;
    let n = json.len();
    tensors.insert(META_MODEL.into(), Tensor::from_vec(json, n, &Device::Cpu)?);
    let tmp = path.with_extension("safetensors.tmp");
    candle_core::safetensors::save(&tensors, &tmp)?;
    std::fs::rename(&tmp, path).map_err(|source| JmidError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads every tensor of `path`.
///
/// # Errors
/// [`JmidError::Io`] (missing file), candle errors (not a safetensors file).
pub fn read(path: &Path) -> Result<HashMap<String, Tensor>, JmidError> {
    if !path.is_file() {
        return Err(JmidError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    Ok(candle_core::safetensors::load(path, &Device::Cpu)?)
}

/// The model description of a checkpoint.
///
/// # Errors
/// [`JmidError::CheckpointTensor`] (no `meta.model`), [`JmidError::Config`] (bad JSON).
pub fn meta_of(tensors: &HashMap<String, Tensor>, path: &Path) -> Result<ModelMeta, JmidError> {
    let t = tensors
        .get(META_MODEL)
        .ok_or_else(|| JmidError::CheckpointTensor {
            path: path.to_path_buf(),
            tensor: META_MODEL.into(),
            problem: "is missing",
        })?;
    let bytes = t.to_vec1::<u8>()?;
    let meta: ModelMeta = serde_json::from_slice(&bytes).map_err(|e| JmidError::Config {
        source_name: format!("{} ({META_MODEL})", path.display()),
        message: e.to_string(),
    })?;
    meta.config.validate(&path.display().to_string())?;
    Ok(meta)
}

/// Whether `name` is checkpoint bookkeeping rather than a model parameter.
fn is_bookkeeping(name: &str) -> bool {
    name.starts_with("meta.") || name.starts_with("adam.") || name.starts_with("train.")
}

impl DiffusionModel {
    /// Loads a model from a checkpoint written by [`save`] (kind and sizes from
    /// `meta.model`).
    ///
    /// # Errors
    /// See [`read`], [`meta_of`] and [`DiffusionModel::set_parameters`].
    pub fn load(path: &Path) -> Result<Self, JmidError> {
        Self::from_tensors(&read(path)?, path)
    }

    /// Loads a model from the bytes of a safetensors checkpoint (for example embedded with
    /// `include_bytes!`); `name` labels the source in errors.
    ///
    /// # Errors
    /// Candle errors (not a safetensors buffer), then as [`DiffusionModel::load`].
    pub fn from_safetensors_bytes(bytes: &[u8], name: &Path) -> Result<Self, JmidError> {
        let tensors = candle_core::safetensors::load_buffer(bytes, &Device::Cpu)?;
        Self::from_tensors(&tensors, name)
    }

    /// Builds the model that `meta.model` describes and copies the parameters in.
    fn from_tensors(tensors: &HashMap<String, Tensor>, path: &Path) -> Result<Self, JmidError> {
        let meta = meta_of(tensors, path)?;
        let model = DiffusionModel::new(meta.config, meta.kind, 0)?;
        model.set_parameters(tensors, path)?;
        Ok(model)
    }

    /// Copies the checkpoint tensors into this model's parameters, checking shapes.
    ///
    /// # Errors
    /// [`JmidError::CheckpointTensor`] (a parameter missing, or a tensor that is no
    /// parameter), [`JmidError::CheckpointShape`] (shape mismatch), both naming the
    /// tensor; candle errors.
    pub fn set_parameters(
        &self,
        tensors: &HashMap<String, Tensor>,
        path: &Path,
    ) -> Result<(), JmidError> {
        let vars = self.named_vars();
        let mut unknown: Vec<&String> = tensors
            .keys()
            .filter(|k| !is_bookkeeping(k) && !vars.iter().any(|(n, _)| n == *k))
            .collect();
        unknown.sort();
        if let Some(name) = unknown.first() {
            return Err(JmidError::CheckpointTensor {
                path: path.to_path_buf(),
                tensor: (*name).clone(),
                problem: "is not a parameter of the model",
            });
        }
        for (name, var) in &vars {
            let t = tensors
                .get(name)
                .ok_or_else(|| JmidError::CheckpointTensor {
                    path: path.to_path_buf(),
                    tensor: name.clone(),
                    problem: "is missing",
                })?;
            if t.dims() != var.dims() {
                return Err(JmidError::CheckpointShape {
                    path: path.to_path_buf(),
                    tensor: name.clone(),
                    expected: var.dims().to_vec(),
                    got: t.dims().to_vec(),
                });
            }
            var.set(&t.to_dtype(var.dtype())?)?;
        }
        Ok(())
    }
}
