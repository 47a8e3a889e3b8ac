//! One human's lower-level ORCA problem at one stage through its KKT conditions
//! (sicnav-controller spec §1.4, `mpc_env_new.py` L1273-1307), as a block of rows with exact
//! first and second derivatives over a dynamic-size set of local inputs.
//!
//! # The relaxations are eliminated
//! The lower level (spec §1.4) is
//! `min ‖v − v_pref‖² + 100(σξ)² + 50(σξ2)²` over `(v, ξ, ξ2)` subject to the agent lines
//! `−n_j·v + b_j − σξ ≤ 0`, the wall lines `−n_j·v + b_j ≤ 0`, `‖v‖² ≤ v_max²`,
//! `‖v − v_A‖² − (Δt a_max)² − σξ2 ≤ 0` and `−σξ ≤ 0`, `−σξ2 ≤ 0`. Its stationarity in
//! `ξ` and `ξ2` (divided by `σ`) reads `200σξ = Σ_{agent j} λ_j + λ_ξ` and
//! `100σξ2 = λ_acc + λ_ξ2`. Because every `λ ≥ 0`, `ξ = 0` would force
//! `Σ_{agent j} λ_j = 0 = λ_ξ`, and `ξ > 0` forces `λ_ξ = 0` by complementarity: at every KKT
//! point `λ_ξ = λ_ξ2 = 0`,
//!
//! ```text
//! σξ = Σ_{agent j} λ_j / 200,   σξ2 = λ_acc / 100,
//! ```
//!
//! and `ξ, ξ2 ≥ 0` hold by themselves. The transcription therefore substitutes them: the
//! KKT points of the lower level are exactly those of the reduced rows below (with the
//! `(ξ, ξ2, λ_ξ, λ_ξ2)` given by the formulas), which no longer depend on `σ` (the
//! `orca_ksi_scaling` only scales `ξ`). This drops 4 variables, 2 rows and 2
//! complementarity pairs per human and stage. [`relaxations`] recovers `(ξ, ξ2)`.
//!
//! # Local inputs (see [`GroupShape`])
//! `[p_A (2), v_A (2) | p_B, v_B of each other human (4 each) | x, y, sinθ, cosθ, v_prev of
//! the robot (5) | v (2) | λ (n_λ) | p_A' (2) | g_A (2)]`, everything at stage `k`
//! except the lower-level solution `(v, λ)` and the next position `p_A'`. The goal
//! `g_A` of the preferred velocity `v_pref = sat((g_A − p_A)/Δt)` is a constant for CVG and a
//! variable of the weight update for the sample-based models (§1.8).
//!
//! # Rows
//! 0–1. dynamics `p_A' − p_A − Δt v = 0`;
//! 2–3. stationarity in `v`: `2(v − v_pref(g_A − p_A)) − Σ_j λ_j n_j + 2λ_vmax v + 2λ_acc (v − v_A) = 0`;
//! 4+j. primal line rows `−n_j·v + b_j − Σ_{agent a} λ_a / 200 ≤ 0` (agents; walls without
//!      the relaxation);
//! then `‖v‖² − v_max² ≤ 0` and `‖v − v_A‖² − (Δt a_max)² − λ_acc / 100 ≤ 0`.
//!
//! The multipliers are `λ = [agent lines (other humans, robot), wall lines, vmax, acc]`
//! (`n_λ = H + W + 2`), all `≥ 0`. Complementarity `λ_j ⊥ g_j` is left to the solver
//! (pairs).

use std::collections::BTreeSet;

use crate::human_lines::{
    line_jet_into, line_value, pref_velocity_jet, LineJet, LineKind, LineParams, MAX_THETA,
};

/// Weight of `(σξ)²` in the lower-level cost (spec §1.4).
pub(crate) const XI_WEIGHT: f64 = 100.0;
/// Weight of `(σξ2)²` in the lower-level cost (spec §1.4).
pub(crate) const XI2_WEIGHT: f64 = 50.0;
/// The agent-line multipliers per unit of relaxation: `σξ = Σ_agent λ_j / AGENT_LAMBDA_PER_RELAX`
/// (the stationarity in ξ, divided by σ).
const AGENT_LAMBDA_PER_RELAX: f64 = 2.0 * XI_WEIGHT;
/// The acceleration multiplier per unit of relaxation: `σξ2 = λ_acc / ACC_LAMBDA_PER_RELAX`.
const ACC_LAMBDA_PER_RELAX: f64 = 2.0 * XI2_WEIGHT;

/// The lower level's relaxations `(ξ, ξ2)` of the multipliers `λ` of the transcription (in
/// [`GroupShape::lambda`] order) with `orca_ksi_scaling` `σ`: `σξ = Σ_{agent j} λ_j / 200`,
/// `σξ2 = λ_acc / 100` (module docs).
pub(crate) fn relaxations(shape: GroupShape, lambda: &[f64], sigma: f64) -> (f64, f64) {
    let agent: f64 = lambda[..shape.agent_lines()].iter().sum();
    (
        agent / (AGENT_LAMBDA_PER_RELAX * sigma),
        lambda[shape.lines() + 1] / (ACC_LAMBDA_PER_RELAX * sigma),
    )
}

/// Index arithmetic of one group (human `i`, stage `k`) with `H` humans and `W` walls.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct GroupShape {
    pub(crate) humans: usize,
    pub(crate) walls: usize,
}

/// First local index of `p_A`.
pub(crate) const PA: usize = 0;
/// First local index of `v_A`.
pub(crate) const VA: usize = 2;

impl GroupShape {
    /// Lines: `H − 1` other humans, the robot, `W` walls.
    pub(crate) fn lines(&self) -> usize {
        self.humans + self.walls
    }
    /// Agent lines (relaxed by ξ).
    pub(crate) fn agent_lines(&self) -> usize {
        self.humans
    }
    /// Multipliers `n_λ` of the transcription (lines, vmax, acc).
    pub(crate) fn lambdas(&self) -> usize {
        self.lines() + 2
    }
    /// Multipliers of the lower-level QP itself: the transcription's, then those of
    /// `ξ ≥ 0` and `ξ2 ≥ 0` (zero at every KKT point; module docs).
    pub(crate) fn qp_lambdas(&self) -> usize {
        self.lines() + 4
    }
    /// Local index of the other human in slot `s` (`0..H−1`).
    pub(crate) fn other(&self, s: usize) -> usize {
        4 + 4 * s
    }
    /// Local index of the robot's `x`.
    pub(crate) fn robot(&self) -> usize {
        4 + 4 * (self.humans - 1)
    }
    /// Local index of `v`.
    pub(crate) fn v(&self) -> usize {
        self.robot() + 5
    }
    /// Local index of `λ_j`.
    pub(crate) fn lambda(&self, j: usize) -> usize {
        self.v() + 2 + j
    }
    /// Local index of `p_A'`.
    pub(crate) fn p_next(&self) -> usize {
        self.lambda(self.lambdas())
    }
    /// Local index of the goal `g_A`.
    pub(crate) fn goal(&self) -> usize {
        self.p_next() + 2
    }
    /// Number of local inputs.
    pub(crate) fn len(&self) -> usize {
        self.goal() + 2
    }
    /// Rows of the group.
    pub(crate) fn rows(&self) -> usize {
        4 + self.lambdas()
    }
    /// Row of the primal constraint of `λ_j` (`j < n_λ`).
    pub(crate) fn primal_row(&self, j: usize) -> usize {
        4 + j
    }
    /// Variables of a human per stage: `p (2), v (2), λ`.
    pub(crate) fn vars_per_human(&self) -> usize {
        4 + self.lambdas()
    }
    /// Local indices `θ` of line `j` (see [`crate::human_lines`]).
    pub(crate) fn theta(&self, j: usize) -> Vec<usize> {
        let (idx, len) = self.theta_indices(j);
        idx[..len].to_vec()
    }
    /// [`GroupShape::theta`] without allocating: the indices and how many there are.
    pub(crate) fn theta_indices(&self, j: usize) -> ([usize; MAX_THETA], usize) {
        let mut t = [0; MAX_THETA];
        t[..4].copy_from_slice(&[PA, PA + 1, VA, VA + 1]);
        let mut len = 4;
        let extra = if j + 1 < self.humans {
            Some((self.other(j), 4))
        } else if j + 1 == self.humans {
            Some((self.robot(), 5))
        } else {
            None
        };
        if let Some((first, count)) = extra {
            for (k, slot) in t[4..4 + count].iter_mut().enumerate() {
                *slot = first + k;
            }
            len += count;
        }
        (t, len)
    }
}

/// Numbers of the lower level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct KktParams {
    pub(crate) line: LineParams,
    pub(crate) dt: f64,
    /// `orca_ksi_scaling` σ: the rows do not depend on it (module docs); the warm start's
    /// QP solvers and [`relaxations`] convert `σξ` back to `ξ` with it.
    pub(crate) sigma: f64,
    pub(crate) v_max: f64,
    /// `(Δt a_max)²`.
    pub(crate) acc2: f64,
}

/// The rows of one group with their line kinds (the goal is a local input).
#[derive(Debug, Clone)]
pub(crate) struct KktGroup {
    pub(crate) shape: GroupShape,
    pub(crate) kinds: Vec<LineKind>,
}

/// Dense scratch of one group evaluation.
#[derive(Debug, Clone, Default)]
pub(crate) struct GroupScratch {
    /// Row-major `rows × len` Jacobian.
    pub(crate) jac: Vec<f64>,
    /// Row-major `len × len` Hessian (full, symmetric).
    pub(crate) hess: Vec<f64>,
}

/// The line jets of one group cached with the line inputs they were computed at: the
/// interior point evaluates the Jacobian and then the Hessian at the same point, and both
/// need the same jets (the Jacobian their first-order part). The lines read only the local
/// inputs before `v` ([`GroupShape::theta_indices`]: the human's position and velocity, the
/// other humans', the robot's state), so the cache is keyed on those alone: at the first
/// stage they are data (the observation), and its jets are computed once per solve instead of
/// at every iterate.
#[derive(Debug, Clone, Default)]
pub(crate) struct CachedJets {
    /// Line inputs `z[..v]` of the jets (bitwise; empty: none yet).
    at: Vec<f64>,
    /// One jet per line.
    pub(crate) jets: Vec<LineJet>,
}

impl CachedJets {
    /// Makes the jets those of `group` at `z`, computing them unless they already are.
    pub(crate) fn refresh(&mut self, group: &KktGroup, z: &[f64], p: &KktParams) {
        let inputs = &z[..group.shape.v().min(z.len())];
        let same = !self.at.is_empty()
            && self.at.len() == inputs.len()
            && self
                .at
                .iter()
                .zip(inputs)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            group.line_jets(z, p, &mut self.jets);
            self.at.clear();
            self.at.extend_from_slice(inputs);
        }
    }
}

impl KktGroup {
    /// The group of a human among `humans` humans with walls `walls`.
    pub(crate) fn new(humans: usize, walls: &[([f64; 2], [f64; 2])]) -> Self {
        let shape = GroupShape {
            humans,
            walls: walls.len(),
        };
        let mut kinds = vec![LineKind::Human; humans.saturating_sub(1)];
        kinds.push(LineKind::Robot);
        kinds.extend(walls.iter().map(|&(a, b)| LineKind::Wall(a, b)));
        KktGroup { shape, kinds }
    }

    /// The goal `g_A` in the local inputs `z`.
    pub(crate) fn goal(&self, z: &[f64]) -> [f64; 2] {
        let g = self.shape.goal();
        [z[g], z[g + 1]]
    }

    /// The indices `θ` of line `j` and their values in `z` (first `len` entries).
    fn theta_values(&self, j: usize, z: &[f64]) -> ([usize; MAX_THETA], [f64; MAX_THETA], usize) {
        let (idx, len) = self.shape.theta_indices(j);
        let mut val = [0.0; MAX_THETA];
        for (v, &i) in val.iter_mut().zip(&idx[..len]) {
            *v = z[i];
        }
        (idx, val, len)
    }

    /// The ORCA line of line `j` at the local inputs `z`: normal `n` and offset `b` of the
    /// half-plane `n·v ≥ b` (relaxed by `σξ` where [`LineKind::is_agent`]; module docs).
    pub(crate) fn line_at(&self, j: usize, z: &[f64], p: &KktParams) -> ([f64; 2], f64) {
        let (_, th, len) = self.theta_values(j, z);
        line_value(self.kinds[j], &th[..len], &p.line)
    }

    /// Local inputs each row depends on.
    pub(crate) fn supports(&self) -> Vec<Vec<usize>> {
        let s = self.shape;
        let (v, nl) = (s.v(), s.lines());
        let mut out = vec![vec![s.p_next(), PA, v], vec![s.p_next() + 1, PA + 1, v + 1]];
        let mut stat: Vec<usize> = (0..v + 2).collect();
        stat.extend((0..nl + 2).map(|j| s.lambda(j)));
        stat.extend([s.goal(), s.goal() + 1]);
        out.push(stat.clone());
        out.push(stat);
        for j in 0..nl {
            let mut r = s.theta(j);
            r.extend([v, v + 1]);
            if self.kinds[j].is_agent() {
                r.extend((0..s.agent_lines()).map(|a| s.lambda(a)));
            }
            out.push(r);
        }
        out.push(vec![v, v + 1]);
        out.push(vec![v, v + 1, VA, VA + 1, s.lambda(nl + 1)]);
        out
    }

    /// Local Hessian pattern, `(i, j)` with `i ≥ j`.
    pub(crate) fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        let s = self.shape;
        let v = s.v();
        let nl = s.lines();
        let mut set = BTreeSet::new();
        let mut add = |a: usize, b: usize| {
            set.insert((a.max(b), a.min(b)));
        };
        let g = s.goal();
        for a in [PA, PA + 1, g, g + 1] {
            for b in [PA, PA + 1, g, g + 1] {
                add(a, b);
            }
        }
        for j in 0..nl {
            let th = s.theta(j);
            for &a in &th {
                for &b in &th {
                    add(a, b);
                }
                add(a, v);
                add(a, v + 1);
                add(a, s.lambda(j));
            }
        }
        for c in 0..2 {
            add(v + c, v + c);
            add(VA + c, VA + c);
            add(v + c, VA + c);
            add(s.lambda(nl), v + c);
            add(s.lambda(nl + 1), v + c);
            add(s.lambda(nl + 1), VA + c);
        }
        set.into_iter().collect()
    }

    /// Row values at the local inputs `z`.
    pub(crate) fn values(&self, z: &[f64], p: &KktParams, out: &mut [f64]) {
        let s = self.shape;
        let (v, nl) = (s.v(), s.lines());
        let vel = [z[v], z[v + 1]];
        let va = [z[VA], z[VA + 1]];
        let (vp, _, _) = pref_velocity_jet([z[PA], z[PA + 1]], self.goal(z), p.dt, p.v_max);
        let (lvm, lacc) = (z[s.lambda(nl)], z[s.lambda(nl + 1)]);
        let mut stat = [0.0; 2];
        let agent_sum: f64 = (0..s.agent_lines()).map(|j| z[s.lambda(j)]).sum();
        let agent_relax = agent_sum / AGENT_LAMBDA_PER_RELAX;
        for c in 0..2 {
            stat[c] = 2.0 * (vel[c] - vp[c]) + 2.0 * lvm * vel[c] + 2.0 * lacc * (vel[c] - va[c]);
            out[c] = z[s.p_next() + c] - z[PA + c] - p.dt * vel[c];
        }
        for j in 0..nl {
            let (_, th, len) = self.theta_values(j, z);
            let (n, b) = line_value(self.kinds[j], &th[..len], &p.line);
            let lj = z[s.lambda(j)];
            stat[0] -= lj * n[0];
            stat[1] -= lj * n[1];
            let mut g = -n[0] * vel[0] - n[1] * vel[1] + b;
            if self.kinds[j].is_agent() {
                g -= agent_relax;
            }
            out[s.primal_row(j)] = g;
        }
        out[2] = stat[0];
        out[3] = stat[1];
        out[s.primal_row(nl)] = vel[0] * vel[0] + vel[1] * vel[1] - p.v_max * p.v_max;
        let w = [vel[0] - va[0], vel[1] - va[1]];
        out[s.primal_row(nl + 1)] =
            w[0] * w[0] + w[1] * w[1] - p.acc2 - lacc / ACC_LAMBDA_PER_RELAX;
    }

    /// The jets of every line at the local inputs `z` into `jets` (one per line).
    pub(crate) fn line_jets(&self, z: &[f64], p: &KktParams, jets: &mut Vec<LineJet>) {
        jets.resize(self.shape.lines(), LineJet::default());
        for (j, jet) in jets.iter_mut().enumerate() {
            let (_, th, len) = self.theta_values(j, z);
            line_jet_into(self.kinds[j], &th[..len], &p.line, jet);
        }
    }

    /// Dense Jacobian (row-major `rows × len`) into `scratch.jac`, computing the line jets.
    #[cfg(test)]
    pub(crate) fn jacobian(&self, z: &[f64], p: &KktParams, scratch: &mut GroupScratch) {
        let mut jets = Vec::new();
        self.line_jets(z, p, &mut jets);
        self.jacobian_with(z, p, &jets, scratch);
    }

    /// Dense Jacobian (row-major `rows × len`) into `scratch.jac`, with the line jets `jets`
    /// at `z` ([`KktGroup::line_jets`]).
    pub(crate) fn jacobian_with(
        &self,
        z: &[f64],
        p: &KktParams,
        jets: &[LineJet],
        scratch: &mut GroupScratch,
    ) {
        let s = self.shape;
        let (len, v, nl) = (s.len(), s.v(), s.lines());
        let jac = &mut scratch.jac;
        jac.clear();
        jac.resize(s.rows() * len, 0.0);
        let mut at = |r: usize, c: usize, val: f64| jac[r * len + c] += val;
        let vel = [z[v], z[v + 1]];
        let va = [z[VA], z[VA + 1]];
        let (_, dvp, _) = pref_velocity_jet([z[PA], z[PA + 1]], self.goal(z), p.dt, p.v_max);
        let (lvm, lacc) = (z[s.lambda(nl)], z[s.lambda(nl + 1)]);
        for c in 0..2 {
            at(c, s.p_next() + c, 1.0);
            at(c, PA + c, -1.0);
            at(c, v + c, -p.dt);
            let r = 2 + c;
            at(r, v + c, 2.0 + 2.0 * lvm + 2.0 * lacc);
            at(r, VA + c, -2.0 * lacc);
            // v_pref depends on g − p only: ∂v_pref/∂g = −∂v_pref/∂p.
            for (d, dv) in dvp[c].iter().enumerate() {
                at(r, PA + d, -2.0 * dv);
                at(r, s.goal() + d, 2.0 * dv);
            }
            at(r, s.lambda(nl), 2.0 * vel[c]);
            at(r, s.lambda(nl + 1), 2.0 * (vel[c] - va[c]));
        }
        for (j, jet) in jets.iter().enumerate().take(nl) {
            let (idx, len) = s.theta_indices(j);
            let idx = &idx[..len];
            let lj = z[s.lambda(j)];
            let row = s.primal_row(j);
            for (t, &i) in idx.iter().enumerate() {
                at(2, i, -lj * jet.dn[0][t]);
                at(3, i, -lj * jet.dn[1][t]);
                at(
                    row,
                    i,
                    -(jet.dn[0][t] * vel[0] + jet.dn[1][t] * vel[1]) + jet.db[t],
                );
            }
            at(2, s.lambda(j), -jet.n[0]);
            at(3, s.lambda(j), -jet.n[1]);
            at(row, v, -jet.n[0]);
            at(row, v + 1, -jet.n[1]);
            if self.kinds[j].is_agent() {
                for a in 0..s.agent_lines() {
                    at(row, s.lambda(a), -1.0 / AGENT_LAMBDA_PER_RELAX);
                }
            }
        }
        let (rv, ra) = (s.primal_row(nl), s.primal_row(nl + 1));
        for c in 0..2 {
            at(rv, v + c, 2.0 * vel[c]);
            let w = vel[c] - va[c];
            at(ra, v + c, 2.0 * w);
            at(ra, VA + c, -2.0 * w);
        }
        at(ra, s.lambda(nl + 1), -1.0 / ACC_LAMBDA_PER_RELAX);
    }

    /// Dense Hessian of `Σ_r mu[r]·row_r` (row-major `len × len`, its lower triangle; the
    /// entries above the diagonal are zero) into `scratch.hess`, computing the line jets.
    #[cfg(test)]
    pub(crate) fn hessian(&self, z: &[f64], p: &KktParams, mu: &[f64], scratch: &mut GroupScratch) {
        let mut jets = Vec::new();
        self.line_jets(z, p, &mut jets);
        self.hessian_with(z, p, mu, &jets, scratch);
    }

    /// Dense Hessian of `Σ_r mu[r]·row_r` (row-major `len × len`, its lower triangle `(i ≥
    /// j)`, which is all that [`KktGroup::hessian_pattern`] names; the entries above the
    /// diagonal are zero) into `scratch.hess`, with the line jets `jets` at `z`
    /// ([`KktGroup::line_jets`]). Every term goes to `(max, min)` of its two indices in the
    /// same order as it would to both halves of the full matrix, so the lower triangle has the
    /// bits of the full one.
    pub(crate) fn hessian_with(
        &self,
        z: &[f64],
        p: &KktParams,
        mu: &[f64],
        jets: &[LineJet],
        scratch: &mut GroupScratch,
    ) {
        let s = self.shape;
        let (len, v, nl) = (s.len(), s.v(), s.lines());
        let h = &mut scratch.hess;
        h.clear();
        h.resize(len * len, 0.0);
        let mut sym = |a: usize, b: usize, val: f64| {
            h[a.max(b) * len + a.min(b)] += val;
        };
        let vel = [z[v], z[v + 1]];
        let (_, _, hvp) = pref_velocity_jet([z[PA], z[PA + 1]], self.goal(z), p.dt, p.v_max);
        let ms = [mu[2], mu[3]];
        let g = s.goal();
        for c in 0..2 {
            let m = ms[c];
            // v_pref(g − p): the (p, p) and (g, g) blocks are the p-Hessian, (g, p) its negative.
            for (a, b) in [(0, 0), (1, 0), (1, 1)] {
                let hv = -2.0 * m * hvp[c][a][b];
                sym(PA + a, PA + b, hv);
                sym(g + a, g + b, hv);
                sym(g + a, PA + b, -hv);
                if a != b {
                    sym(g + b, PA + a, -hv);
                }
            }
            sym(s.lambda(nl), v + c, 2.0 * m);
            sym(s.lambda(nl + 1), v + c, 2.0 * m);
            sym(s.lambda(nl + 1), VA + c, -2.0 * m);
        }
        for (j, jet) in jets.iter().enumerate().take(nl) {
            let (idx, len) = s.theta_indices(j);
            let idx = &idx[..len];
            let lj = z[s.lambda(j)];
            let mr = mu[s.primal_row(j)];
            for (t, &a) in idx.iter().enumerate() {
                for (u, &b) in idx.iter().enumerate().take(t + 1) {
                    let val = -ms[0] * lj * jet.hn[0][t][u] - ms[1] * lj * jet.hn[1][t][u]
                        + mr * (-vel[0] * jet.hn[0][t][u] - vel[1] * jet.hn[1][t][u]
                            + jet.hb[t][u]);
                    sym(a, b, val);
                }
                sym(s.lambda(j), a, -ms[0] * jet.dn[0][t] - ms[1] * jet.dn[1][t]);
                sym(a, v, -mr * jet.dn[0][t]);
                sym(a, v + 1, -mr * jet.dn[1][t]);
            }
        }
        let (mv, ma) = (mu[s.primal_row(nl)], mu[s.primal_row(nl + 1)]);
        for c in 0..2 {
            sym(v + c, v + c, 2.0 * mv + 2.0 * ma);
            sym(VA + c, VA + c, 2.0 * ma);
            sym(v + c, VA + c, -2.0 * ma);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`CachedJets`] keys the jets on the local inputs before `v`: every line must read
    /// only those (a line reading `v`, a multiplier, `p_A'` or the goal would make the cache
    /// return stale jets).
    #[test]
    fn lines_read_only_the_inputs_before_v() {
        let walls = [
            ([-0.875, -3.0], [-0.875, 3.0]),
            ([0.875, -3.0], [0.875, 3.0]),
        ];
        for humans in 1..=5 {
            for w in 0..=walls.len() {
                let group = KktGroup::new(humans, &walls[..w]);
                let s = group.shape;
                assert_eq!(s.lines(), humans + w);
                for j in 0..s.lines() {
                    let (idx, len) = s.theta_indices(j);
                    assert!(len >= 4, "line {j}");
                    for &i in &idx[..len] {
                        assert!(i < s.v(), "humans {humans} walls {w} line {j}: input {i}");
                    }
                }
            }
        }
    }
}
