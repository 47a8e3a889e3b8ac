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

/// Per-step normalised log-density q_t(i) of n points of dimension d (`points[i]`).
fn step_scores(
    points: &[Vec<f64>],
    dim: usize,
    b: f64,
    jitter: f64,
) -> Result<Vec<f64>, WeightsError> {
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
    let a = spd_inverse(&m, "KDE C/b² + jitter·I")?;
    let l = cholesky(&a, "KDE A = (C/b² + jitter·I)⁻¹")?;
    let li = lower_inverse(&l);
    // y_i = x_iᵀ L⁻¹ / b, so z_ij = y_i − y_j.
    // Row-major n × dim (one allocation, contiguous rows for the pair loop).
    let li = &li;
    let y: Vec<f64> = points
        .iter()
        .flat_map(|x| (0..dim).map(move |k| (0..dim).map(|r| x[r] * li.get(r, k)).sum::<f64>() / b))
        .collect();
    let log_det: f64 = 2.0 * (0..dim).map(|k| l.get(k, k).ln()).sum::<f64>();
    let z_const =
        0.5 * dim as f64 * (2.0 * std::f64::consts::PI).ln() + 0.5 * log_det + (n as f64).ln();
    // q_i = LSE_j(−½‖z_ij‖² − z_const): the largest term is j = i (‖z_ii‖ = 0), so
    // q_i = −z_const + ln Σ_j exp(−½‖z_ij‖²) with every sum ≥ 1, and the kernel is
    // symmetric: each pair is evaluated once and added to both rows.
    //
    // A term exp(−½‖z‖²) < 2⁻⁵⁴ (½‖z‖² > 38) is below half an ulp of any sum ≥ 1, so adding
    // it cannot change the sum in double precision: such pairs (most of them at the reference
    // bandwidths 0.01–0.1) are skipped without evaluating the exponential, and the result is
    // bitwise the same.
    const NEGLIGIBLE: f64 = 38.0;
    let mut sums = vec![1.0f64; n];
    for i in 0..n {
        let yi = &y[i * dim..(i + 1) * dim];
        for j in i + 1..n {
            let yj = &y[j * dim..(j + 1) * dim];
            let d2: f64 = yi.iter().zip(yj).map(|(a, b)| (a - b) * (a - b)).sum();
            let half = 0.5 * d2;
            if half < NEGLIGIBLE {
                let e = (-half).exp();
                sums[i] += e;
                sums[j] += e;
            }
        }
    }
    let mut q: Vec<f64> = sums.iter().map(|s| s.ln() - z_const).collect();
    normalise_log_weights(&mut q);
    Ok(q)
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
    for (t, b) in config.bandwidths(steps).into_iter().enumerate() {
        let points: Vec<Vec<f64>> = (0..n)
            .map(|s| (0..h).flat_map(|i| samples.position(s, i, t)).collect())
            .collect();
        for (sc, q) in score
            .iter_mut()
            .zip(step_scores(&points, 2 * h, b, config.jitter)?)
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
            let points: Vec<Vec<f64>> =
                (0..n).map(|s| samples.position(s, i, t).to_vec()).collect();
            let q = step_scores(&points, 2, b, config.jitter)?;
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
            let fast = step_scores(&points, dim, b, 1e-6).unwrap();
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
}
