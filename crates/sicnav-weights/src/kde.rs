//! KDE initialisation of the sample weights and top-k selection (spec §4.3,
//! `mid_sim_wrapper.py` L14-169, `get_most_likely_samples`).
//!
//! For each predicted step t (all T of them), every sample is a point x_s: in R^{2H}
//! (joint: the positions of all humans at t, ordered human-major `[x_0, y_0, x_1, …]`)
//! or in R² (individual: one human). With n samples and dimension d:
//!
//! ```text
//! C_t = Σ_s (x_s − x̄)(x_s − x̄)ᵀ / (n − 1)              (0 when n = 1)
//! A_t = (C_t / b_t² + 1e-6·I)⁻¹,   L_t = chol(A_t)       (A_t = L_t L_tᵀ)
//! z_ij = ((x_i − x_j)ᵀ · L_t⁻¹) / b_t                     (row vector times L⁻¹, literally)
//! log p_t(i) = LSE_j(−½‖z_ij‖²) − [½ d ln 2π + ½ ln det A_t + ln n]
//! q_t(i) = log p_t(i) − LSE_i log p_t(i)                  (log-softmax over samples)
//! score(i) = Σ_t q_t(i)
//! ```
//!
//! Bandwidth: joint b_t = exp(linspace(ln 0.01, ln 0.1, T))_t (geometric 0.01 → 0.1 m
//! over the horizon); individual b = 0.05 m. Top-k keeps the k highest scores and
//! renormalises them with a log-sum-exp; these are the initial log-weights (§1.2).
//!
//! Note that z uses L⁻¹ from the right, so ‖z‖² = dᵀ(LᵀL)⁻¹d/b², which is not the
//! Mahalanobis form dᵀA⁻¹d/b² = dᵀ(LLᵀ)⁻¹d/b² unless L is diagonal; this is the
//! reference's arithmetic and is reproduced as is. In the diagonal case it makes the
//! kernel precision A⁻¹/b² = C/b⁴ + 1e-6/b²: the kernel is *narrow* along directions in
//! which the samples spread widely and wide where they agree (a textbook KDE would use
//! the kernel covariance b²·C). Identical samples (C = 0) therefore get a very wide kernel
//! and uniform scores. The bracket is a constant per t and
//! cancels in q_t; it is computed for fidelity with d = 2H (joint) or 2 (individual;
//! the reference uses 2H there too, which makes no difference after normalisation).
//!
//! The reference runs in float32 (torch); this is f64, so scores agree to ~1e-5 relative,
//! and near-ties may order differently.

use serde::{Deserialize, Serialize};

use crate::error::WeightsError;
use crate::lse::normalise_log_weights;
use crate::matrix::{cholesky, lower_inverse, spd_inverse, Matrix};
use crate::samples::{SampleShape, Samples, WeightForm};

/// KDE bandwidth b_t (m) per predicted step.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Bandwidth {
    /// b_t = exp(linspace(ln first, ln last, T))_t; T = 1 gives `first`.
    Geometric {
        /// Bandwidth at step 0 (m). Reference (joint): 0.01.
        first: f64,
        /// Bandwidth at step T − 1 (m). Reference (joint): 0.1.
        last: f64,
    },
    /// The same bandwidth at every step (m). Reference (individual): 0.05.
    Fixed(f64),
}

/// KDE settings (§4.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct KdeConfig {
    /// Bandwidth schedule.
    pub bandwidth: Bandwidth,
    /// Diagonal regulariser added to C_t/b_t² before inversion (reference 1e-6).
    pub jitter: f64,
}

impl KdeConfig {
    /// Reference joint (JMID) settings: geometric bandwidth 0.01 → 0.1 m, jitter 1e-6.
    pub const fn joint_reference() -> Self {
        KdeConfig {
            bandwidth: Bandwidth::Geometric {
                first: 0.01,
                last: 0.1,
            },
            jitter: 1e-6,
        }
    }

    /// Reference individual (iMID) settings: fixed bandwidth 0.05 m, jitter 1e-6.
    pub const fn individual_reference() -> Self {
        KdeConfig {
            bandwidth: Bandwidth::Fixed(0.05),
            jitter: 1e-6,
        }
    }

    /// The bandwidths b_0..b_{T−1} (m).
    pub fn bandwidths(&self, n_steps: usize) -> Vec<f64> {
        match self.bandwidth {
            Bandwidth::Fixed(b) => vec![b; n_steps],
            Bandwidth::Geometric { first, last } => {
                let (l0, l1) = (first.ln(), last.ln());
                (0..n_steps)
                    .map(|t| {
                        if n_steps == 1 {
                            first
                        } else {
                            (l0 + (l1 - l0) * t as f64 / (n_steps - 1) as f64).exp()
                        }
                    })
                    .collect()
            }
        }
    }

    /// Checks the bandwidths (finite, > 0) and the jitter (finite, > 0).
    ///
    /// # Errors
    /// [`WeightsError::InvalidParameter`].
    pub fn validate(&self) -> Result<(), WeightsError> {
        let bad = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(WeightsError::InvalidParameter { name, value })
            }
        };
        match self.bandwidth {
            Bandwidth::Fixed(b) => bad("bandwidth", b)?,
            Bandwidth::Geometric { first, last } => {
                bad("bandwidth.first", first)?;
                bad("bandwidth.last", last)?;
            }
        }
        bad("jitter", self.jitter)
    }
}

/// The `n` rows of a row-major `n × dim` array (also for `dim = 0`, an empty crowd, where
/// `chunks_exact` would panic).
fn rows(v: &[f64], n: usize, dim: usize) -> impl Iterator<Item = &[f64]> {
    (0..n).map(move |i| &v[i * dim..(i + 1) * dim])
}

/// A point dimension: a compile-time constant for the common crowd sizes, so that the
/// per-point loops of [`step_scores`] unroll, or a run-time value. The arithmetic (every
/// operation and its order) is the same either way.
trait Dim: Copy {
    fn get(self) -> usize;
}

/// A dimension known at compile time.
#[derive(Clone, Copy)]
struct Fixed<const D: usize>;

impl<const D: usize> Dim for Fixed<D> {
    #[inline(always)]
    fn get(self) -> usize {
        D
    }
}

/// A dimension known at run time.
#[derive(Clone, Copy)]
struct Runtime(usize);

impl Dim for Runtime {
    #[inline(always)]
    fn get(self) -> usize {
        self.0
    }
}

/// Per-step normalised log-density q_t(i) of `n` points of dimension `dim`, row-major in
/// `points` (`points[i·dim..(i + 1)·dim]` is point i).
///
/// q_i = LSE_j(−½‖z_ij‖² − z_const); the largest term is j = i (‖z_ii‖ = 0), so
/// q_i = −z_const + ln Σ_j exp(−½‖z_ij‖²) with every sum ≥ 1. The kernel is symmetric, so
/// each pair is evaluated once and added to both rows, and a term exp(−½‖z‖²) < 2⁻⁵⁴
/// (½‖z‖² > 38) is below half an ulp of any sum ≥ 1: adding it cannot change the sum in
/// double precision, so such pairs are skipped ([`kernel_sums`], which at the reference
/// bandwidths 0.01–0.1 m visits few pairs: the kernel precision is `C/b⁴`, far narrower
/// than the sample spread). The test `step_scores_are_bitwise_those_of_the_pair_loop`
/// keeps the plain pair loop as the reference for these bits.
fn step_scores(
    points: &[f64],
    n: usize,
    dim: usize,
    b: f64,
    jitter: f64,
) -> Result<Vec<f64>, WeightsError> {
    debug_assert_eq!(points.len(), n * dim);
    // Joint crowds of 1–5 humans and the individual form (2) get unrolled loops.
    match dim {
        2 => step_scores_in(points, n, Fixed::<2>, b, jitter),
        4 => step_scores_in(points, n, Fixed::<4>, b, jitter),
        6 => step_scores_in(points, n, Fixed::<6>, b, jitter),
        8 => step_scores_in(points, n, Fixed::<8>, b, jitter),
        10 => step_scores_in(points, n, Fixed::<10>, b, jitter),
        _ => step_scores_in(points, n, Runtime(dim), b, jitter),
    }
}

/// [`step_scores`] for the dimension `d`.
fn step_scores_in<D: Dim>(
    points: &[f64],
    n: usize,
    d: D,
    b: f64,
    jitter: f64,
) -> Result<Vec<f64>, WeightsError> {
    let dim = d.get();
    let mut mean = vec![0.0; dim];
    for x in rows(points, n, dim) {
        for (m, v) in mean.iter_mut().zip(x) {
            *m += v / n as f64;
        }
    }
    // C/b² (summed over the points in order), then the jitter. Only the upper triangle is
    // summed and then mirrored: `dr·dc·scale` and `dc·dr·scale` are the same number (the
    // product commutes exactly), so every entry has the bits of the full double loop.
    let mut upper = vec![0.0; dim * dim];
    if n > 1 {
        let scale = 1.0 / ((n - 1) as f64 * b * b);
        let mut dev = vec![0.0; dim];
        for x in rows(points, n, dim) {
            for ((d, xr), mr) in dev.iter_mut().zip(x).zip(&mean) {
                *d = xr - mr;
            }
            // (`max(1)`: an empty crowd has no coordinates and no chunks.)
            for (r, (row, &dr)) in upper.chunks_mut(dim.max(1)).zip(&dev).enumerate() {
                for (entry, &dc) in row[r..].iter_mut().zip(&dev[r..]) {
                    *entry += dr * dc * scale;
                }
            }
        }
    }
    let mut m = Matrix::zeros(dim, dim);
    for r in 0..dim {
        for c in r..dim {
            let v = upper[r * dim + c];
            m.set(r, c, v);
            m.set(c, r, v);
        }
        m.add(r, r, jitter);
    }
    let a = spd_inverse(&m, "KDE C/b² + jitter·I")?;
    let l = cholesky(&a, "KDE A = (C/b² + jitter·I)⁻¹")?;
    let li = lower_inverse(&l);
    // y_i = x_iᵀ L⁻¹ / b (row-major n × dim), so z_ij = y_i − y_j. `li_cols` holds the
    // columns of L⁻¹, column k at `k·dim..(k + 1)·dim`.
    let mut li_cols = vec![0.0; dim * dim];
    for (k, col) in li_cols.chunks_exact_mut(dim.max(1)).enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = li.get(r, k);
        }
    }
    let mut y = vec![0.0; n * dim];
    for (x, yi) in rows(points, n, dim).zip(y.chunks_exact_mut(dim.max(1))) {
        for (yk, col) in yi.iter_mut().zip(li_cols.chunks_exact(dim.max(1))) {
            let dot: f64 = x.iter().zip(col).map(|(xr, lrk)| xr * lrk).sum();
            *yk = dot / b;
        }
    }
    let log_det: f64 = 2.0 * (0..dim).map(|k| l.get(k, k).ln()).sum::<f64>();
    let z_const =
        0.5 * dim as f64 * (2.0 * std::f64::consts::PI).ln() + 0.5 * log_det + (n as f64).ln();
    let sums = kernel_sums(&y, n, d);
    let mut q: Vec<f64> = sums.iter().map(|s| s.ln() - z_const).collect();
    normalise_log_weights(&mut q);
    Ok(q)
}

/// `Σ_j exp(−½‖y_i − y_j‖²)` for every point i of `y` (row-major `n × dim`), the term j = i
/// (= 1) included, with the terms below 2⁻⁵⁴ (`½‖·‖² ≥ 38`) left out: bitwise the sums of
/// the plain loop over the pairs `i < j` in index order that adds each counting kernel to
/// both rows (see [`step_scores`]).
///
/// The squared distance is summed coordinate by coordinate in order. Its partial sums never
/// decrease (every term is ≥ 0 and rounding is monotone), so the rounded sum is at least the
/// rounded square of any one term: `|Δy_0| ≥ √76` (a little more, for that rounding) already
/// means the pair does not count. With the points sorted by `y_0` (and copied in that order,
/// so that each window is contiguous), each point needs only the others within that window;
/// the kernels that count are then added in the plain loop's order (pairs by first, then
/// second index), so every sum gets the same terms in the same order. When the windows hold
/// more than a quarter of all pairs (wide kernels), every pair is visited instead,
/// coordinate-major so that the distances from one point to all later ones are computed
/// together.
fn kernel_sums<D: Dim>(y: &[f64], n: usize, d: D) -> Vec<f64> {
    const NEGLIGIBLE: f64 = 38.0;
    const CUTOFF: f64 = 2.0 * NEGLIGIBLE;
    let dim = d.get();
    if dim == 0 {
        // No coordinates (an empty crowd): every pair is at distance 0 and counts with 1, so
        // every sum is n (exact in floating point).
        return vec![n as f64; n];
    }
    let mut sums = vec![1.0f64; n];
    if n < 2 {
        return sums;
    }
    let window = CUTOFF.sqrt() * (1.0 + 1e-9);
    let first = |i: usize| y[i * dim];
    // Points whose first coordinate is not finite never count (their ‖z‖² is ∞ or NaN).
    // Sorted by (y_0, index): the key of `f64::total_cmp` (its documented bit transform)
    // with the index, a total order, so the unstable sort gives the one permutation.
    let total_key = |v: f64| {
        let bits = v.to_bits() as i64;
        bits ^ ((((bits >> 63) as u64) >> 1) as i64)
    };
    let mut keyed: Vec<(i64, usize)> = (0..n)
        .filter(|&i| first(i).is_finite())
        .map(|i| (total_key(first(i)), i))
        .collect();
    keyed.sort_unstable();
    let order: Vec<usize> = keyed.into_iter().map(|(_, i)| i).collect();
    let m = order.len();
    // The points in sorted order, contiguous, and their first coordinates.
    let mut sorted = vec![0.0; m * dim];
    let mut keys = vec![0.0; m];
    for ((row, key), &i) in sorted.chunks_exact_mut(dim).zip(&mut keys).zip(&order) {
        row.copy_from_slice(&y[i * dim..(i + 1) * dim]);
        *key = row[0];
    }
    // Sorted positions r + 1..hi[r] lie within `window` above position r.
    let mut hi = vec![0usize; m];
    let mut end = 0usize;
    for (r, (h, &v)) in hi.iter_mut().zip(&keys).enumerate() {
        end = end.max(r + 1);
        while end < m && keys[end] - v < window {
            end += 1;
        }
        *h = end;
    }
    let candidates: usize = hi.iter().enumerate().map(|(r, &h)| h - r - 1).sum();
    if 4 * candidates > n * (n - 1) / 2 {
        // Wide kernels: every pair, distances coordinate-major.
        let mut yt = vec![0.0; n * dim];
        for (i, yi) in y.chunks_exact(dim).enumerate() {
            for (k, v) in yi.iter().enumerate() {
                yt[k * n + i] = *v;
            }
        }
        let mut d2 = vec![0.0f64; n];
        for i in 0..n {
            let rest = &mut d2[i + 1..];
            rest.iter_mut().for_each(|v| *v = 0.0);
            for col in yt.chunks_exact(n) {
                let c = col[i];
                for (acc, v) in rest.iter_mut().zip(&col[i + 1..]) {
                    let t = c - v;
                    *acc += t * t;
                }
            }
            for (j, &dd) in rest.iter().enumerate() {
                if 0.5 * dd < NEGLIGIBLE {
                    let e = (-(0.5 * dd)).exp();
                    sums[i] += e;
                    sums[i + 1 + j] += e;
                }
            }
        }
        return sums;
    }
    // Narrow kernels: the candidates of each window, then the counting kernels added in the
    // plain loop's order (pairs by first, then second index). `(a − b)²` and `(b − a)²` are
    // the same number, so the sorted order of a pair does not change its distance.
    let mut counting: Vec<(usize, usize, f64)> = Vec::new();
    for (r, (yr, &h)) in sorted.chunks_exact(dim).zip(&hi).enumerate() {
        for (q, yq) in sorted[(r + 1) * dim..h * dim].chunks_exact(dim).enumerate() {
            let d2: f64 = yr.iter().zip(yq).map(|(a, b)| (a - b) * (a - b)).sum();
            if 0.5 * d2 < NEGLIGIBLE {
                let (p, s) = (order[r], order[r + 1 + q]);
                counting.push((p.min(s), p.max(s), d2));
            }
        }
    }
    counting.sort_unstable_by_key(|&(i, j, _)| (i, j));
    for (i, j, d2) in counting {
        let e = (-(0.5 * d2)).exp();
        sums[i] += e;
        sums[j] += e;
    }
    sums
}

/// Joint KDE scores (S entries): each sample is one point in R^{2H} per step (§4.3 "Joint").
/// The weight form of `samples` is not used, only the positions (read as joint scenes).
///
/// # Errors
/// [`WeightsError::InvalidParameter`], [`WeightsError::NotPositiveDefinite`] (numerical
/// breakdown of the covariance algebra).
pub fn kde_scores_joint(samples: &Samples, config: &KdeConfig) -> Result<Vec<f64>, WeightsError> {
    config.validate()?;
    let SampleShape {
        samples: n,
        humans: h,
        steps,
    } = samples.shape();
    let mut score = vec![0.0; n];
    let mut points = Vec::with_capacity(n * 2 * h);
    for (t, b) in config.bandwidths(steps).into_iter().enumerate() {
        points.clear();
        for s in 0..n {
            for i in 0..h {
                points.extend_from_slice(&samples.position(s, i, t));
            }
        }
        for (sc, q) in score
            .iter_mut()
            .zip(step_scores(&points, n, 2 * h, b, config.jitter)?)
        {
            *sc += q;
        }
    }
    Ok(score)
}

/// Individual KDE scores (H × S row-major): human i's samples are points in R² per step
/// (§4.3 "Individual").
///
/// # Errors
/// As [`kde_scores_joint`].
pub fn kde_scores_individual(
    samples: &Samples,
    config: &KdeConfig,
) -> Result<Vec<f64>, WeightsError> {
    config.validate()?;
    let SampleShape {
        samples: n,
        humans: h,
        steps,
    } = samples.shape();
    let bws = config.bandwidths(steps);
    let mut score = vec![0.0; h * n];
    for i in 0..h {
        for (t, &b) in bws.iter().enumerate() {
            let points: Vec<f64> = (0..n).flat_map(|s| samples.position(s, i, t)).collect();
            let q = step_scores(&points, n, 2, b, config.jitter)?;
            for (sc, q) in score[i * n..(i + 1) * n].iter_mut().zip(q) {
                *sc += q;
            }
        }
    }
    Ok(score)
}

/// Indices of the `k` highest `scores`, highest first; ties go to the lower index
/// (deterministic; torch's `argsort` gives no tie guarantee). `k` is capped at the length.
pub fn top_k_indices(scores: &[f64], k: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    idx.truncate(k);
    idx
}

/// The result of a top-k selection.
#[derive(Clone, Debug, PartialEq)]
pub struct TopK {
    /// The k selected samples with their renormalised log-scores as log-weights.
    pub samples: Samples,
    /// Original sample indices: k entries (joint) or H × k row-major (individual),
    /// best first.
    pub indices: Vec<usize>,
}

fn check_k(k: usize) -> Result<(), WeightsError> {
    if k == 0 {
        Err(WeightsError::ZeroK)
    } else {
        Ok(())
    }
}

/// JMID initialisation (§4.3 "Joint", §4.2 item 4): KDE-score the joint samples, keep the
/// top k (reference 100 → 15), renormalise their scores with a log-sum-exp. Output samples
/// are in [`WeightForm::Joint`], best first.
///
/// If k ≥ S, the reference skips the KDE: all samples are kept, in order, with uniform
/// weights ln(1/S) (`predict_ret_best`).
///
/// # Errors
/// [`WeightsError::ZeroK`], [`WeightsError::WrongWeightForm`] for individual-form input
/// (its sample index is not a joint scene), and those of [`kde_scores_joint`].
pub fn top_k_joint(samples: &Samples, k: usize, config: &KdeConfig) -> Result<TopK, WeightsError> {
    check_k(k)?;
    if samples.form() != WeightForm::Joint {
        return Err(WeightsError::WrongWeightForm {
            expected: WeightForm::Joint,
            got: samples.form(),
        });
    }
    let shape = samples.shape();
    if k >= shape.samples {
        let s = Samples::new(
            shape,
            samples.positions().to_vec(),
            WeightForm::Joint,
            None,
            samples.timing(),
        )?;
        return Ok(TopK {
            samples: s,
            indices: (0..shape.samples).collect(),
        });
    }
    let scores = kde_scores_joint(samples, config)?;
    let idx = top_k_indices(&scores, k);
    let mut positions = Vec::with_capacity(k * shape.humans * shape.steps);
    for &s in &idx {
        for h in 0..shape.humans {
            positions.extend_from_slice(samples.trajectory(s, h));
        }
    }
    let logw = idx.iter().map(|&s| scores[s]).collect();
    let out = Samples::joint(
        SampleShape::new(k, shape.humans, shape.steps),
        positions,
        Some(logw),
        samples.timing(),
    )?;
    Ok(TopK {
        samples: out,
        indices: idx,
    })
}

/// iMID initialisation (§4.3 "Individual"): per human, KDE-score its samples in R², keep
/// its own top k, renormalise. Output samples are in [`WeightForm::Individual`]; sample s
/// of human i is that human's s-th best original sample. Input of either form is read per
/// human.
///
/// If k ≥ S: all samples, in order, with uniform weights (as [`top_k_joint`]).
///
/// # Errors
/// [`WeightsError::ZeroK`] and those of [`kde_scores_individual`].
pub fn top_k_individual(
    samples: &Samples,
    k: usize,
    config: &KdeConfig,
) -> Result<TopK, WeightsError> {
    check_k(k)?;
    let shape = samples.shape();
    if k >= shape.samples {
        let s = Samples::new(
            shape,
            samples.positions().to_vec(),
            WeightForm::Individual,
            None,
            samples.timing(),
        )?;
        let indices = (0..shape.humans).flat_map(|_| 0..shape.samples).collect();
        return Ok(TopK {
            samples: s,
            indices,
        });
    }
    let scores = kde_scores_individual(samples, config)?;
    let n = shape.samples;
    let per_human: Vec<Vec<usize>> = (0..shape.humans)
        .map(|h| top_k_indices(&scores[h * n..(h + 1) * n], k))
        .collect();
    let mut positions = Vec::with_capacity(k * shape.humans * shape.steps);
    for r in 0..k {
        for (h, idx) in per_human.iter().enumerate() {
            positions.extend_from_slice(samples.trajectory(idx[r], h));
        }
    }
    let sc = &scores;
    let logw = per_human
        .iter()
        .enumerate()
        .flat_map(|(h, idx)| idx.iter().map(move |&s| sc[h * n + s]))
        .collect();
    let out = Samples::individual(
        SampleShape::new(k, shape.humans, shape.steps),
        positions,
        Some(logw),
        samples.timing(),
    )?;
    Ok(TopK {
        samples: out,
        indices: per_human.into_iter().flatten().collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log_sum_exp;
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    /// `step_scores` (pairs once, negligible kernels skipped) against the formula of the
    /// module docs evaluated literally: every pair in both orders, every exponential.
    #[test]
    fn step_scores_match_the_literal_formula() {
        let mut rng = StdRng::seed_from_u64(7);
        let mut rnd = || rng.random::<f64>() - 0.5;
        for (n, dim, b) in [(30, 2, 0.05), (40, 6, 0.01), (25, 4, 0.5), (12, 6, 3.0)] {
            let points: Vec<Vec<f64>> = (0..n).map(|_| (0..dim).map(|_| rnd()).collect()).collect();
            let flat: Vec<f64> = points.iter().flatten().copied().collect();
            let fast = step_scores(&flat, n, dim, b, 1e-6).unwrap();
            let mean: Vec<f64> = (0..dim)
                .map(|r| points.iter().map(|x| x[r]).sum::<f64>() / n as f64)
                .collect();
            let mut m = Matrix::zeros(dim, dim);
            for x in &points {
                for r in 0..dim {
                    for c in 0..dim {
                        m.add(
                            r,
                            c,
                            (x[r] - mean[r]) * (x[c] - mean[c]) / ((n - 1) as f64 * b * b),
                        );
                    }
                }
            }
            for r in 0..dim {
                m.add(r, r, 1e-6);
            }
            let li = lower_inverse(&cholesky(&spd_inverse(&m, "m").unwrap(), "a").unwrap());
            let mut q: Vec<f64> = (0..n)
                .map(|i| {
                    let terms: Vec<f64> = (0..n)
                        .map(|j| {
                            let z2: f64 = (0..dim)
                                .map(|k| {
                                    let zk: f64 = (0..dim)
                                        .map(|r| (points[i][r] - points[j][r]) * li.get(r, k))
                                        .sum::<f64>()
                                        / b;
                                    zk * zk
                                })
                                .sum();
                            -0.5 * z2
                        })
                        .collect();
                    log_sum_exp(&terms)
                })
                .collect();
            normalise_log_weights(&mut q);
            for (i, (a, b)) in fast.iter().zip(&q).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "n {n} d {dim} b {b}: {i}: {a} vs {b}"
                );
            }
        }
    }

    /// The implementation of 2026-12-23 (every pair visited in index order, the squared
    /// distance summed over all coordinates, negligible kernels skipped), kept as the
    /// reference for the pruned pair search.
    fn step_scores_pair_loop(points: &[Vec<f64>], dim: usize, b: f64, jitter: f64) -> Vec<f64> {
        let n = points.len();
        let mut mean = vec![0.0; dim];
        for x in points {
            for (m, v) in mean.iter_mut().zip(x) {
                *m += v / n as f64;
            }
        }
        let mut m = Matrix::zeros(dim, dim);
        if n > 1 {
            let scale = 1.0 / ((n - 1) as f64 * b * b);
            for x in points {
                for r in 0..dim {
                    for c in 0..dim {
                        m.add(r, c, (x[r] - mean[r]) * (x[c] - mean[c]) * scale);
                    }
                }
            }
        }
        for r in 0..dim {
            m.add(r, r, jitter);
        }
        let a = spd_inverse(&m, "m").unwrap();
        let l = cholesky(&a, "a").unwrap();
        let li = lower_inverse(&l);
        let y: Vec<f64> = points
            .iter()
            .flat_map(|x| {
                let li = &li;
                (0..dim).map(move |k| (0..dim).map(|r| x[r] * li.get(r, k)).sum::<f64>() / b)
            })
            .collect();
        let log_det: f64 = 2.0 * (0..dim).map(|k| l.get(k, k).ln()).sum::<f64>();
        let z_const =
            0.5 * dim as f64 * (2.0 * std::f64::consts::PI).ln() + 0.5 * log_det + (n as f64).ln();
        let mut sums = vec![1.0f64; n];
        for i in 0..n {
            let yi = &y[i * dim..(i + 1) * dim];
            for j in i + 1..n {
                let yj = &y[j * dim..(j + 1) * dim];
                let d2: f64 = yi.iter().zip(yj).map(|(a, b)| (a - b) * (a - b)).sum();
                let half = 0.5 * d2;
                if half < 38.0 {
                    let e = (-half).exp();
                    sums[i] += e;
                    sums[j] += e;
                }
            }
        }
        let mut q: Vec<f64> = sums.iter().map(|s| s.ln() - z_const).collect();
        normalise_log_weights(&mut q);
        q
    }

    /// The pruned search gives bitwise the scores of the plain pair loop: at the reference
    /// bandwidths (almost no pair counts), at wide ones (most pairs count), with clustered
    /// and duplicated points (ties in the sort key, exact-zero distances).
    #[test]
    fn step_scores_are_bitwise_those_of_the_pair_loop() {
        let mut rng = StdRng::seed_from_u64(11);
        let mut checked_counting = 0;
        for (n, dim, b) in [
            (100, 6, 0.01),
            (100, 6, 0.1),
            (100, 2, 0.05),
            // The other compile-time dimensions and run-time ones.
            (60, 8, 0.05),
            (50, 10, 0.3),
            (50, 3, 0.05),
            (40, 12, 0.5),
            (60, 4, 0.5),
            (40, 6, 3.0),
            (30, 2, 10.0),
            (1, 6, 0.01),
            (2, 2, 0.05),
            (5, 0, 0.01),
        ] {
            for clustered in [false, true] {
                let mut points: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..dim).map(|_| rng.random::<f64>() - 0.5).collect())
                    .collect();
                if clustered && n > 3 {
                    // A few tight clusters and exact duplicates.
                    for (i, point) in points.iter_mut().enumerate() {
                        let c = i % 3;
                        for (k, v) in point.iter_mut().enumerate() {
                            *v = c as f64 + (k as f64) * 0.1 + 1e-4 * *v;
                        }
                    }
                    points[1] = points[4].clone();
                }
                let flat: Vec<f64> = points.iter().flatten().copied().collect();
                let fast = step_scores(&flat, n, dim, b, 1e-6).unwrap();
                let plain = step_scores_pair_loop(&points, dim, b, 1e-6);
                for (i, (a, p)) in fast.iter().zip(&plain).enumerate() {
                    assert_eq!(
                        a.to_bits(),
                        p.to_bits(),
                        "n {n} d {dim} b {b}: {i}: {a} vs {p}"
                    );
                }
                let uniform = -(n as f64).ln();
                if plain.iter().any(|v| (v - uniform).abs() > 1e-12) {
                    checked_counting += 1;
                }
            }
        }
        // The cases must include some whose kernels change the scores.
        assert!(checked_counting >= 6, "{checked_counting}");
    }
}
