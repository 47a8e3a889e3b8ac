//! The sample-based goal model of SICNav-JMID / SICNav-iMID inside the NLP (sicnav-controller
//! spec §1.8 "JMID", §4.2; SICNav-Diffusion eqs. 5–6), as dense row blocks with exact first and
//! second derivatives.
//!
//! # Weight and goal update ([`UpdateBlock`], one per update `m = 1..N−1` and sample set)
//! Local inputs `[logw (S) | p'_j (2 per human of the set) | logw' (S) | g'_j (2 per human) |
//! L]`, where `logw` are the set's log-weights after update `m − 1` (the predictor's initial
//! weights for `m = 1`, data), `p'_j = p_{j,m}` the humans' predicted positions after stage
//! `m − 1`, and `logw'`, `g'` and the log-normaliser `L` the new variables. With the sample
//! slices `ŝ(t)` = slice `m − 1` and `ŝ(t+1)` = slice `m` (§4.2):
//!
//! ```text
//! d_q = (1/h)·Σ_j ‖ŝ_{q,j}(t) − p'_j‖²            (h humans in the set: H joint, 1 individual)
//! ℓ_q = max(−κ d_q, ℓ_min),   u_q = [stateful]·logw_q + ℓ_q
//! row s:          logw'_s − u_s + L = 0                                              (eq. 5)
//! row S:          Σ_s exp(logw'_s) − 1 = 0
//! row S + 1 + 2j + c: g'_{j,c} − Σ_s max(exp(logw'_s), ε)·ŝ_{s,j,c}(t+1) = 0         (eq. 6)
//! ```
//!
//! The first two groups say `L = LSE(u)` and `logw' = u − LSE(u)`, the reference's two
//! normalisations `normalise(logw + normalise(ℓ))` (equal for any `logw`), without the dense
//! coupling of every weight to every other that eliminating `L` would give: each row's
//! Hessian is diagonal (`(2κ/h)·a_q` on the positions of row q, `a_q` = 1 on the data branch;
//! `exp(logw'_s)` on the weights of the normalisation and goal rows), and the block's
//! Jacobian in `(logw', L)` is nonsingular (Schur complement `−Σ_s exp(logw'_s) = −1`). The
//! kinks of `max` take the derivative of the active branch with CasADi's `fmax` tie rule, as
//! [`sicnav_weights::update`] does.
//!
//! # Stay near the predictions ([`NearBlock`], one per stage `k` and human `i`, §1.7)
//! Local inputs `[p_{i,k+1} (2) | slack]`, one row
//! `min_s ‖p_{i,k+1} − ŝ_{s,i}(t_k)‖² − r²_{k,i} − slack ≤ 0`, with the data radius
//! `r² = ½·max_s min_{s'≠s} ‖ŝ_{s,i} − ŝ_{s',i}‖²` (10 m² when the samples coincide, max <
//! 1e-3). The `min` takes the active (nearest) sample's derivative.

use sicnav_weights::{Samples, UpdateConfig};

/// One weight-and-goal update of one sample set.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct UpdateBlock {
    /// Samples `S`.
    pub(crate) samples: usize,
    /// Humans of the set `h`.
    pub(crate) humans: usize,
    /// `ŝ_{q,j}(t)`, index `q·h + j`.
    pub(crate) current: Vec<[f64; 2]>,
    /// `ŝ_{q,j}(t+1)`, index `q·h + j`.
    pub(crate) next: Vec<[f64; 2]>,
    /// κ, ℓ_min, stateful, ε.
    pub(crate) config: UpdateConfig,
    /// The slice `ŝ(t)` compared with the positions (`m − 1` for update `m`).
    pub(crate) slice: usize,
}

impl UpdateBlock {
    /// The block of human set `set` (all humans for joint samples, human `set` for individual
    /// ones) for the update from slice `j_t` to slice `j_t + 1`.
    pub(crate) fn new(
        samples: &Samples,
        humans: &[usize],
        j_t: usize,
        config: UpdateConfig,
    ) -> Self {
        let s_n = samples.n_samples();
        let mut current = Vec::with_capacity(s_n * humans.len());
        let mut next = Vec::with_capacity(s_n * humans.len());
        for q in 0..s_n {
            for &j in humans {
                current.push(samples.position(q, j, j_t));
                next.push(samples.position(q, j, j_t + 1));
            }
        }
        UpdateBlock {
            samples: s_n,
            humans: humans.len(),
            current,
            next,
            config,
            slice: j_t,
        }
    }

    /// Local index of `logw_q`.
    pub(crate) fn prev(&self, q: usize) -> usize {
        q
    }
    /// Local index of `p'_{j,c}`.
    pub(crate) fn position(&self, j: usize, c: usize) -> usize {
        self.samples + 2 * j + c
    }
    /// Local index of `logw'_s`.
    pub(crate) fn new_weight(&self, s: usize) -> usize {
        self.samples + 2 * self.humans + s
    }
    /// Local index of `g'_{j,c}`.
    pub(crate) fn goal(&self, j: usize, c: usize) -> usize {
        2 * self.samples + 2 * self.humans + 2 * j + c
    }
    /// Local index of the log-normaliser `L`.
    pub(crate) fn normaliser(&self) -> usize {
        2 * self.samples + 4 * self.humans
    }
    /// Number of local inputs.
    pub(crate) fn len(&self) -> usize {
        self.normaliser() + 1
    }
    /// Number of rows.
    pub(crate) fn rows(&self) -> usize {
        self.samples + 1 + 2 * self.humans
    }
    /// Row of goal component `g'_{j,c}`.
    fn goal_row(&self, j: usize, c: usize) -> usize {
        self.samples + 1 + 2 * j + c
    }

    fn stateful(&self) -> f64 {
        if self.config.stateful {
            1.0
        } else {
            0.0
        }
    }

    /// `(2/h)·κ`, the curvature factor of `−κ d_q`.
    fn curvature(&self) -> f64 {
        2.0 * self.config.likelihood_scale / self.humans.max(1) as f64
    }

    /// `ℓ_q` and whether its data branch is active.
    fn log_likelihood(&self, z: &[f64], q: usize) -> (f64, bool) {
        let h = self.humans;
        let mut d = 0.0;
        for j in 0..h {
            let c = self.current[q * h + j];
            let dx = z[self.position(j, 0)] - c[0];
            let dy = z[self.position(j, 1)] - c[1];
            d += dx * dx + dy * dy;
        }
        if h > 0 {
            d /= h as f64;
        }
        let data = -self.config.likelihood_scale * d;
        match self.config.log_floor {
            Some(f) if data < f => (f, false),
            _ => (data, true),
        }
    }

    /// `u_q = [stateful]·logw_q + ℓ_q` and whether `ℓ_q` is on its data branch.
    fn u(&self, z: &[f64], q: usize) -> (f64, bool) {
        let (l, a) = self.log_likelihood(z, q);
        (self.stateful() * z[self.prev(q)] + l, a)
    }

    /// The update itself at local inputs `z` (only `logw` and `p'` are read): the new
    /// log-weights `u − LSE(u)`, the goals and `L = LSE(u)`, which satisfy the block's rows.
    pub(crate) fn apply(&self, z: &[f64]) -> (Vec<f64>, Vec<[f64; 2]>, f64) {
        let u: Vec<f64> = (0..self.samples).map(|q| self.u(z, q).0).collect();
        let max = u.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lse = max + u.iter().map(|v| (v - max).exp()).sum::<f64>().ln();
        let logw: Vec<f64> = u.iter().map(|v| v - lse).collect();
        let weights = self.goal_weights(&logw);
        let goals = (0..self.humans)
            .map(|j| [self.goal_sum(&weights, j, 0), self.goal_sum(&weights, j, 1)])
            .collect();
        (logw, goals, lse)
    }

    /// The goal-sum weights `max(exp(logw'_s), ε)` of the new log-weights `logw`, each with
    /// whether its data branch is active.
    fn goal_weights(&self, logw: &[f64]) -> Vec<(f64, bool)> {
        logw.iter()
            .map(|l| {
                let w = l.exp();
                match self.config.goal_weight_floor {
                    Some(eps) if w < eps => (eps, false),
                    _ => (w, true),
                }
            })
            .collect()
    }

    /// `Σ_s w_s·ŝ_{s,j,c}(t+1)` for goal weights `weights`.
    fn goal_sum(&self, weights: &[(f64, bool)], j: usize, c: usize) -> f64 {
        weights
            .iter()
            .enumerate()
            .map(|(s, (w, _))| w * self.next[s * self.humans + j][c])
            .sum()
    }

    /// The new log-weights `logw'` in the local inputs `z`.
    fn new_weights(&self, z: &[f64]) -> Vec<f64> {
        (0..self.samples).map(|s| z[self.new_weight(s)]).collect()
    }

    /// Local inputs each row depends on.
    pub(crate) fn supports(&self) -> Vec<Vec<usize>> {
        let mut out = Vec::with_capacity(self.rows());
        for s in 0..self.samples {
            let mut r = Vec::with_capacity(3 + 2 * self.humans);
            if self.config.stateful {
                r.push(self.prev(s));
            }
            for j in 0..self.humans {
                r.extend([self.position(j, 0), self.position(j, 1)]);
            }
            r.extend([self.new_weight(s), self.normaliser()]);
            out.push(r);
        }
        out.push((0..self.samples).map(|s| self.new_weight(s)).collect());
        for j in 0..self.humans {
            for c in 0..2 {
                let mut r: Vec<usize> = (0..self.samples).map(|s| self.new_weight(s)).collect();
                r.push(self.goal(j, c));
                out.push(r);
            }
        }
        out
    }

    /// Local Hessian pattern `(i, j)`, `i ≥ j`: diagonal on the positions and new weights.
    pub(crate) fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        let mut out: Vec<(usize, usize)> = (0..self.humans)
            .flat_map(|j| [self.position(j, 0), self.position(j, 1)])
            .map(|i| (i, i))
            .collect();
        out.extend((0..self.samples).map(|s| (self.new_weight(s), self.new_weight(s))));
        out
    }

    /// Row values.
    pub(crate) fn values(&self, z: &[f64], out: &mut [f64]) {
        let l = z[self.normaliser()];
        let mut norm = -1.0;
        for s in 0..self.samples {
            out[s] = z[self.new_weight(s)] - self.u(z, s).0 + l;
            norm += z[self.new_weight(s)].exp();
        }
        out[self.samples] = norm;
        let weights = self.goal_weights(&self.new_weights(z));
        for j in 0..self.humans {
            for c in 0..2 {
                out[self.goal_row(j, c)] = z[self.goal(j, c)] - self.goal_sum(&weights, j, c);
            }
        }
    }

    /// Dense row-major `rows × len` Jacobian.
    pub(crate) fn jacobian(&self, z: &[f64], jac: &mut Vec<f64>) {
        let len = self.len();
        jac.clear();
        jac.resize(self.rows() * len, 0.0);
        let curv = self.curvature();
        for s in 0..self.samples {
            let row = &mut jac[s * len..(s + 1) * len];
            row[self.new_weight(s)] = 1.0;
            row[self.normaliser()] = 1.0;
            if self.config.stateful {
                row[self.prev(s)] = -1.0;
            }
            // −∂ℓ_s/∂p = (2κ/h)(p − ŝ) on the data branch.
            if self.log_likelihood(z, s).1 {
                for j in 0..self.humans {
                    let c = self.current[s * self.humans + j];
                    for (k, ck) in c.iter().enumerate() {
                        let i = self.position(j, k);
                        row[i] = curv * (z[i] - ck);
                    }
                }
            }
        }
        for s in 0..self.samples {
            jac[self.samples * len + self.new_weight(s)] = z[self.new_weight(s)].exp();
        }
        let weights = self.goal_weights(&self.new_weights(z));
        for j in 0..self.humans {
            for c in 0..2 {
                let r = self.goal_row(j, c);
                let row = &mut jac[r * len..(r + 1) * len];
                row[self.goal(j, c)] = 1.0;
                for (s, &(w, active)) in weights.iter().enumerate() {
                    if active {
                        row[self.new_weight(s)] = -w * self.next[s * self.humans + j][c];
                    }
                }
            }
        }
    }

    /// Dense row-major `len × len` Hessian of `Σ_r mu[r]·row_r` (diagonal).
    pub(crate) fn hessian(&self, z: &[f64], mu: &[f64], hess: &mut Vec<f64>) {
        let len = self.len();
        hess.clear();
        hess.resize(len * len, 0.0);
        let curv = self.curvature();
        let mut diag_p = 0.0;
        for s in 0..self.samples {
            if self.log_likelihood(z, s).1 {
                diag_p += mu[s] * curv;
            }
        }
        for j in 0..self.humans {
            for c in 0..2 {
                let i = self.position(j, c);
                hess[i * len + i] = diag_p;
            }
        }
        let weights = self.goal_weights(&self.new_weights(z));
        for (s, &(w, active)) in weights.iter().enumerate() {
            let lw = z[self.new_weight(s)];
            let mut acc = mu[self.samples] * lw.exp();
            if active {
                for j in 0..self.humans {
                    for c in 0..2 {
                        acc -= mu[self.goal_row(j, c)] * w * self.next[s * self.humans + j][c];
                    }
                }
            }
            let i = self.new_weight(s);
            hess[i * len + i] = acc;
        }
    }
}

/// The "stay near the predictions" row of one human at one stage.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct NearBlock {
    /// The human's samples `ŝ_{s,i}(t_k)`.
    pub(crate) points: Vec<[f64; 2]>,
    /// `r²_{k,i}` (m²).
    pub(crate) radius2: f64,
}

/// Squared radius below which the samples count as coincident (m²), and the radius² used then.
const COINCIDENT: f64 = 1e-3;
const COINCIDENT_RADIUS2: f64 = 10.0;

impl NearBlock {
    /// The row of human `i` compared with slice `j_t`.
    pub(crate) fn new(samples: &Samples, i: usize, j_t: usize) -> Self {
        let points: Vec<[f64; 2]> = (0..samples.n_samples())
            .map(|s| samples.position(s, i, j_t))
            .collect();
        let d2 = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2);
        let mut widest = 0.0f64;
        for (s, &a) in points.iter().enumerate() {
            let nearest = points
                .iter()
                .enumerate()
                .filter(|&(t, _)| t != s)
                .map(|(_, &b)| d2(a, b))
                .fold(f64::INFINITY, f64::min);
            if nearest.is_finite() {
                widest = widest.max(nearest);
            }
        }
        let radius2 = if widest < COINCIDENT {
            COINCIDENT_RADIUS2
        } else {
            0.5 * widest
        };
        NearBlock { points, radius2 }
    }

    /// The nearest sample and its squared distance to `p`.
    fn nearest(&self, p: [f64; 2]) -> ([f64; 2], f64) {
        let mut best = ([p[0], p[1]], f64::INFINITY);
        for &q in &self.points {
            let d = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if d < best.1 {
                best = (q, d);
            }
        }
        best
    }

    /// Value, gradient (over `p, slack`) and the Hessian `2I` on `p`, at local inputs `z`.
    pub(crate) fn eval(&self, z: &[f64]) -> (f64, [f64; 3]) {
        let p = [z[0], z[1]];
        let (q, d) = self.nearest(p);
        (
            d - self.radius2 - z[2],
            [2.0 * (p[0] - q[0]), 2.0 * (p[1] - q[1]), -1.0],
        )
    }
}

/// A block of rows of the sample model.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum SampleBlock {
    /// A weight-and-goal update.
    Update(UpdateBlock),
    /// A "stay near the predictions" row.
    Near(NearBlock),
}

impl SampleBlock {
    /// Number of rows.
    pub(crate) fn rows(&self) -> usize {
        match self {
            SampleBlock::Update(b) => b.rows(),
            SampleBlock::Near(_) => 1,
        }
    }
    /// Number of local inputs.
    pub(crate) fn len(&self) -> usize {
        match self {
            SampleBlock::Update(b) => b.len(),
            SampleBlock::Near(_) => 3,
        }
    }
    /// Local inputs of each row.
    pub(crate) fn supports(&self) -> Vec<Vec<usize>> {
        match self {
            SampleBlock::Update(b) => b.supports(),
            SampleBlock::Near(_) => vec![vec![0, 1, 2]],
        }
    }
    /// Local Hessian pattern `(i, j)`, `i ≥ j`.
    pub(crate) fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        match self {
            SampleBlock::Update(b) => b.hessian_pattern(),
            SampleBlock::Near(_) => vec![(0, 0), (1, 1)],
        }
    }
    /// Row values.
    pub(crate) fn values(&self, z: &[f64], out: &mut [f64]) {
        match self {
            SampleBlock::Update(b) => b.values(z, out),
            SampleBlock::Near(b) => out[0] = b.eval(z).0,
        }
    }
    /// Dense row-major `rows × len` Jacobian.
    pub(crate) fn jacobian(&self, z: &[f64], jac: &mut Vec<f64>) {
        match self {
            SampleBlock::Update(b) => b.jacobian(z, jac),
            SampleBlock::Near(b) => {
                jac.clear();
                jac.extend_from_slice(&b.eval(z).1);
            }
        }
    }
    /// Dense `len × len` Hessian of `Σ_r mu[r]·row_r`.
    pub(crate) fn hessian(&self, z: &[f64], mu: &[f64], hess: &mut Vec<f64>) {
        match self {
            SampleBlock::Update(b) => b.hessian(z, mu, hess),
            SampleBlock::Near(_) => {
                hess.clear();
                hess.resize(9, 0.0);
                hess[0] = 2.0 * mu[0];
                hess[4] = 2.0 * mu[0];
            }
        }
    }
}
