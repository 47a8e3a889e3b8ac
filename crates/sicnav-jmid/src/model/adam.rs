//! Adam (Kingma & Ba) as MID trains with it (torch defaults, no weight decay), with a
//! state that can be saved to and restored from a checkpoint:
//!
//! ```text
//! m ← β₁ m + (1 − β₁) g,   v ← β₂ v + (1 − β₂) g²,
//! θ ← θ − lr · (m / (1 − β₁ᵏ)) / (√(v / (1 − β₂ᵏ)) + ε)      (k = step count)
//! ```

use std::collections::HashMap;

use candle_core::backprop::GradStore;
use candle_core::{Tensor, Var};

use crate::error::JmidError;

/// β₁.
pub const BETA1: f64 = 0.9;
/// β₂.
pub const BETA2: f64 = 0.999;
/// ε.
pub const EPS: f64 = 1e-8;

/// Adam over named variables.
#[derive(Debug)]
pub struct Adam {
    vars: Vec<(String, Var)>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    /// Learning rate.
    pub lr: f64,
    /// Number of updates done (k).
    pub step: u64,
}

impl Adam {
    /// Adam over `vars` (name, variable) with zero moments.
    ///
    /// # Errors
    /// candle errors.
    pub fn new(vars: Vec<(String, Var)>, lr: f64) -> Result<Self, JmidError> {
        let m = vars
            .iter()
            .map(|(_, v)| v.as_tensor().zeros_like())
            .collect::<candle_core::Result<Vec<_>>>()?;
        let v = m.clone();
        Ok(Adam {
            vars,
            m,
            v,
            lr,
            step: 0,
        })
    }

    /// One update from `grads` (variables without a gradient are left unchanged).
    ///
    /// # Errors
    /// candle errors.
    pub fn update(&mut self, grads: &GradStore) -> Result<(), JmidError> {
        self.step += 1;
        let k = self.step as i32;
        let c1 = 1.0 - BETA1.powi(k);
        let c2 = 1.0 - BETA2.powi(k);
        for (i, (_, var)) in self.vars.iter().enumerate() {
            let Some(g) = grads.get(var.as_tensor()) else {
                continue;
            };
            let m = ((&self.m[i] * BETA1)? + (g * (1.0 - BETA1))?)?;
            let v = ((&self.v[i] * BETA2)? + (g.sqr()? * (1.0 - BETA2))?)?;
            let denom = ((&v * (1.0 / c2))?.sqrt()? + EPS)?;
            let delta = ((&m * (self.lr / c1))? / denom)?;
            var.set(&var.as_tensor().sub(&delta)?)?;
            self.m[i] = m;
            self.v[i] = v;
        }
        Ok(())
    }

    /// The moments as named tensors (`adam.m.<name>`, `adam.v.<name>`) and the step
    /// count (`adam.step`, f64).
    ///
    /// # Errors
    /// candle errors.
    pub fn state(&self) -> Result<HashMap<String, Tensor>, JmidError> {
        let mut out = HashMap::new();
        for (i, (name, _)) in self.vars.iter().enumerate() {
            out.insert(format!("adam.m.{name}"), self.m[i].clone());
            out.insert(format!("adam.v.{name}"), self.v[i].clone());
        }
        out.insert(
            "adam.step".into(),
            Tensor::new(&[self.step as f64], &candle_core::Device::Cpu)?,
        );
        Ok(out)
    }

    /// Restores moments and step count from tensors written by [`Adam::state`].
    ///
    /// # Errors
    /// [`JmidError::CheckpointTensor`] / [`JmidError::CheckpointShape`] naming the tensor.
    pub fn restore(
        &mut self,
        tensors: &HashMap<String, Tensor>,
        path: &std::path::Path,
    ) -> Result<(), JmidError> {
        let get = |name: String, like: &Tensor| -> Result<Tensor, JmidError> {
            let t = tensors
                .get(&name)
                .ok_or_else(|| JmidError::CheckpointTensor {
                    path: path.to_path_buf(),
                    tensor: name.clone(),
                    problem: "is missing",
                })?;
            if t.dims() != like.dims() {
                return Err(JmidError::CheckpointShape {
                    path: path.to_path_buf(),
                    tensor: name,
                    expected: like.dims().to_vec(),
                    got: t.dims().to_vec(),
                });
            }
            Ok(t.clone())
        };
        for i in 0..self.vars.len() {
            let name = self.vars[i].0.clone();
            self.m[i] = get(format!("adam.m.{name}"), &self.m[i])?;
            self.v[i] = get(format!("adam.v.{name}"), &self.v[i])?;
        }
        let step = tensors
            .get("adam.step")
            .ok_or_else(|| JmidError::CheckpointTensor {
                path: path.to_path_buf(),
                tensor: "adam.step".into(),
                problem: "is missing",
            })?
            .to_vec1::<f64>()?;
        self.step = step.first().copied().unwrap_or(0.0) as u64;
        Ok(())
    }
}
