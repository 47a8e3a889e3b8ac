//! Seeded parameter initialisation. Candle's CPU generator cannot be seeded, so after the
//! modules are built from a [`VarMap`] every variable is overwritten from our generator:
//!
//! * `…gamma` (layer-norm scale): 1; `…beta` (layer-norm shift) and `…bias`: 0;
//! * every other (2-D, out × in) weight: `U(−1/√in, 1/√in)` (PyTorch's default bound for
//!   `nn.Linear` and, with in = hidden, close to its LSTM init).
//!
//! Each variable gets its own generator seeded from the run seed and the FNV-1a hash of
//! its name, so the values do not depend on the order in which variables are created.

use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::error::JmidError;

/// FNV-1a 64-bit hash (stable across runs and platforms).
pub fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A generator for stream `name` of run `seed`.
pub fn stream(seed: u64, name: &str) -> StdRng {
    StdRng::seed_from_u64(seed ^ fnv1a(name).rotate_left(17))
}

/// The names of `varmap`'s variables, sorted.
pub fn sorted_names(varmap: &VarMap) -> Vec<String> {
    let data = varmap
        .data()
        .lock()
        .map_or_else(|e| e.into_inner().clone(), |d| d.clone());
    let mut names: Vec<String> = data.keys().cloned().collect();
    names.sort();
    names
}

/// Overwrites every variable of `varmap` with seeded values (module doc).
///
/// # Errors
/// candle errors.
pub fn seeded_init(varmap: &VarMap, seed: u64) -> Result<(), JmidError> {
    let data = varmap
        .data()
        .lock()
        .map_or_else(|e| e.into_inner().clone(), |d| d.clone());
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    for name in names {
        let var = &data[name];
        let shape = var.shape().clone();
        let n = shape.elem_count();
        let values: Vec<f32> = if name.ends_with("gamma") {
            vec![1.0; n]
        } else if name.ends_with("beta") || name.ends_with("bias") || shape.rank() < 2 {
            vec![0.0; n]
        } else {
            let fan_in = shape.dims()[shape.rank() - 1].max(1);
            let bound = 1.0 / (fan_in as f64).sqrt();
            let mut rng = stream(seed, name);
            (0..n)
                .map(|_| rng.random_range(-bound..bound) as f32)
                .collect()
        };
        var.set(&Tensor::from_vec(values, shape, &Device::Cpu)?)?;
    }
    Ok(())
}
