//! Row kernels of the packed sampling network written so that the compiler vectorises
//! them: reductions over 8 independent lanes (a sequential f32 sum cannot be reordered by
//! the compiler, so it would stay scalar), and an `exp` made of arithmetic only. They are
//! `#[inline(always)]` so that [`crate::model::packed`] can compile them a second time for
//! AVX2 (same operations in the same order, so the same values, 8 lanes per instruction).

/// Lanes of the reductions.
const LANES: usize = 8;

/// `Σ v` over 8 lanes (then the lanes and the tail in order).
#[inline(always)]
pub fn sum(v: &[f32]) -> f32 {
    let mut acc = [0f32; LANES];
    let chunks = v.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x;
        }
    }
    acc.iter().sum::<f32>() + tail.iter().sum::<f32>()
}

/// `Σ (v − m)²` over 8 lanes.
#[inline(always)]
pub fn sum_sq_dev(v: &[f32], m: f32) -> f32 {
    let mut acc = [0f32; LANES];
    let chunks = v.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += (x - m) * (x - m);
        }
    }
    acc.iter().sum::<f32>() + tail.iter().map(|x| (x - m) * (x - m)).sum::<f32>()
}

/// `max v` (−∞ for an empty slice; NaN entries are skipped, as by `f32::max`).
#[inline(always)]
pub fn max(v: &[f32]) -> f32 {
    let mut acc = [f32::NEG_INFINITY; LANES];
    let chunks = v.chunks_exact(LANES);
    let tail = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a = a.max(*x);
        }
    }
    acc.iter()
        .chain(tail)
        .copied()
        .fold(f32::NEG_INFINITY, f32::max)
}

/// `eˣ` for `x ≤ 0` with a relative error below 3e-7 down to `x = −87` (Cephes' `expf`:
/// `x = n ln 2 + r`, |r| ≤ ln 2 / 2, a degree-7 polynomial in r, then the exponent bits
/// of 2ⁿ); below −87 it returns about `e⁻⁸⁷` (1.6e-38) instead of smaller numbers or 0,
/// which a softmax sum ≥ 1 does not notice. NaN gives NaN, +∞ is not accepted (use it
/// only after subtracting the maximum).
#[inline(always)]
pub fn exp_nonpositive(x: f32) -> f32 {
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const C1: f32 = 0.693_359_4;
    const C2: f32 = -2.121_944_4e-4;
    // 1.5 · 2²³: adding it rounds to an integer held in the low mantissa bits.
    const MAGIC: f32 = 12_582_912.0;
    // A comparison, not `f32::max`, so that NaN stays NaN.
    let x = if x < -87.0 { -87.0 } else { x };
    let t = x * LOG2E + MAGIC;
    let n = t - MAGIC;
    let r = x - n * C1 - n * C2;
    let p = 1.987_569_1e-4_f32;
    let p = p * r + 1.398_199_9e-3;
    let p = p * r + 8.333_452e-3;
    let p = p * r + 4.166_579_6e-2;
    let p = p * r + 0.166_666_65;
    let p = p * r + 0.5;
    let y = p * r * r + r + 1.0;
    // n ∈ [−126, 0]: the biased exponent n + 127 ∈ [1, 127].
    let n_int = (t.to_bits() as i32).wrapping_sub(MAGIC.to_bits() as i32);
    let scale = f32::from_bits(((n_int + 127) as u32) << 23);
    y * scale
}

/// Softmax of each row of the row-major `block` (rows of `width`, shifted by their
/// maxima), with the exponentials taken over the whole block in one loop.
#[inline(always)]
pub fn softmax_rows(block: &mut [f32], width: usize) {
    if width == 0 {
        return;
    }
    for row in block.chunks_exact_mut(width) {
        let m = max(row);
        row.iter_mut().for_each(|x| *x -= m);
    }
    block.iter_mut().for_each(|x| *x = exp_nonpositive(*x));
    for row in block.chunks_exact_mut(width) {
        let inv = 1.0 / sum(row);
        row.iter_mut().for_each(|x| *x *= inv);
    }
}

/// `h ← LN(h + r)` on one row: `(y − μ)/√(σ² + ε) · γ + β` with `y = h + r` and μ, σ² the
/// mean and biased variance of `y`.
#[inline(always)]
pub fn add_layer_norm(h: &mut [f32], r: &[f32], gamma: &[f32], beta: &[f32], eps: f32) {
    h.iter_mut().zip(r).for_each(|(x, y)| *x += y);
    let d = h.len() as f32;
    let mean = sum(h) / d;
    let inv = 1.0 / (sum_sq_dev(h, mean) / d + eps).sqrt();
    for ((x, g), b) in h.iter_mut().zip(gamma).zip(beta) {
        *x = (*x - mean) * inv * g + b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_matches_the_library_exp() {
        let mut worst = 0f64;
        for i in 0..=870_000 {
            let x = -(i as f32) * 1e-4;
            let want = f64::from(x).exp();
            let got = f64::from(exp_nonpositive(x));
            worst = worst.max((got - want).abs() / want);
        }
        assert!(worst < 3e-7, "relative error {worst}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e4) > 0.0 && exp_nonpositive(-1e4) < 2e-38);
        assert!(exp_nonpositive(f32::NAN).is_nan());
    }

    #[test]
    fn reductions_and_rows_match_the_plain_formulas() {
        let v: Vec<f32> = (0..37)
            .map(|i| ((i * 7) as f32 * 0.3).sin() * 3.0)
            .collect();
        let plain_sum: f32 = v.iter().sum();
        assert!((sum(&v) - plain_sum).abs() < 1e-5);
        assert_eq!(max(&v), v.iter().copied().fold(f32::NEG_INFINITY, f32::max));
        assert_eq!(max(&[]), f32::NEG_INFINITY);
        let mut s = v.clone();
        softmax_rows(&mut s, 37);
        let m = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let z: f32 = v.iter().map(|x| (x - m).exp()).sum();
        for (a, x) in s.iter().zip(&v) {
            assert!((a - (x - m).exp() / z).abs() < 1e-6);
        }
        let mut rows = [v.clone(), v.iter().map(|x| -2.0 * x).collect()].concat();
        softmax_rows(&mut rows, 37);
        assert_eq!(rows[..37], s[..]);
        assert!((rows[37..].iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let gamma: Vec<f32> = (0..37).map(|i| 1.0 + i as f32 * 0.01).collect();
        let beta: Vec<f32> = (0..37).map(|i| i as f32 * -0.02).collect();
        let r = vec![0.5f32; 37];
        let mut h = v.clone();
        add_layer_norm(&mut h, &r, &gamma, &beta, 1e-5);
        let y: Vec<f32> = v.iter().map(|x| x + 0.5).collect();
        let mean = y.iter().sum::<f32>() / 37.0;
        let var = y.iter().map(|x| (x - mean).powi(2)).sum::<f32>() / 37.0;
        for k in 0..37 {
            let want = (y[k] - mean) / (var + 1e-5).sqrt() * gamma[k] + beta[k];
            assert!((h[k] - want).abs() < 1e-5, "{k}: {} {want}", h[k]);
        }
    }
}
