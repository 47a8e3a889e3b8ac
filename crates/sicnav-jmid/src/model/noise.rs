//! Standard normal draws from our seeded generator (candle's CPU generator cannot be
//! seeded, spec §5.3): Box–Muller, `z = √(−2 ln u₁) cos(2π u₂)` and `√(−2 ln u₁) sin(2π u₂)`
//! with `u₁ ∈ (0, 1]`, `u₂ ∈ [0, 1)`.

use candle_core::{Device, Shape, Tensor};
use rand::rngs::StdRng;
use rand::RngExt;

/// `n` independent N(0, 1) values.
pub fn gaussian(rng: &mut StdRng, n: usize) -> Vec<f32> {
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        let u1 = 1.0 - rng.random::<f64>();
        let u2 = rng.random::<f64>();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        out.push((r * c) as f32);
        out.push((r * s) as f32);
    }
    out.truncate(n);
    out
}

/// A tensor of N(0, 1) entries of shape `shape`.
///
/// # Errors
/// candle errors.
pub fn gaussian_tensor<S: Into<Shape>>(
    rng: &mut StdRng,
    shape: S,
    dev: &Device,
) -> candle_core::Result<Tensor> {
    let shape = shape.into();
    let v = gaussian(rng, shape.elem_count());
    Tensor::from_vec(v, shape, dev)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn moments_and_seed() {
        let a = gaussian(&mut StdRng::seed_from_u64(3), 20001);
        assert_eq!(a, gaussian(&mut StdRng::seed_from_u64(3), 20001));
        let n = a.len() as f64;
        let mean = a.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
        let var = a
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / n;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
    }
}
