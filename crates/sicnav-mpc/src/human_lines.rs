//! The half-planes of one human's lower-level ORCA problem (sicnav-controller spec §1.4,
//! §1.5) as generic functions of their inputs `θ`, and their exact jets (value, gradient,
//! Hessian of the normal `n` and offset `b = n·p_line`) obtained by running the same generic
//! code on [`Dual2`].
//!
//! Inputs `θ` of a line of human A (all at the same stage):
//! * against another human B: `[p_A, v_A, p_B, v_B]` (8);
//! * against the robot: `[p_A, v_A, x, y, sinθ, cosθ, v_prev]` (9), the robot's velocity being
//!   `v_prev·(cosθ, sinθ)`;
//! * against a wall segment: `[p_A, v_A]` (4).

use sicnav_orca::{
    agent_line, AgentLineKind, AgentPair, CollisionBranch, Dual2, Line, OrcaOptions, Real, Vector2,
};

use crate::config::OrcaModel;
use crate::static_line::static_segment_line;

/// The largest number of inputs of a line.
pub(crate) const MAX_THETA: usize = 9;

/// What induces a line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum LineKind {
    /// Another human (reciprocal, relaxed by ξ).
    Human,
    /// The robot (reciprocal, relaxed by ξ).
    Robot,
    /// A wall segment `(a, b)` (full responsibility, hard).
    Wall([f64; 2], [f64; 2]),
}

impl LineKind {
    /// Number of inputs `θ`.
    #[cfg(test)]
    pub(crate) fn arity(&self) -> usize {
        match self {
            LineKind::Human => 8,
            LineKind::Robot => 9,
            LineKind::Wall(..) => 4,
        }
    }

    /// Whether the line is relaxed by `σξ` (agent lines).
    pub(crate) fn is_agent(&self) -> bool {
        !matches!(self, LineKind::Wall(..))
    }
}

/// Constants of the human ORCA model used by the lines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LineParams {
    pub(crate) inv_tau: f64,
    pub(crate) dt: f64,
    pub(crate) human_human_radius: f64,
    pub(crate) human_robot_radius: f64,
    pub(crate) human_radius: f64,
    pub(crate) inv_tau_obst: f64,
    pub(crate) invalidation_radius: f64,
}

impl LineParams {
    pub(crate) fn new(m: &OrcaModel, dt: f64) -> Self {
        LineParams {
            inv_tau: 1.0 / m.time_horizon,
            dt,
            human_human_radius: 2.0 * m.human_radius,
            human_robot_radius: m.human_radius + m.robot_radius,
            human_radius: m.human_radius,
            inv_tau_obst: 1.0 / m.time_horizon_obst,
            invalidation_radius: m.invalidation_radius,
        }
    }
}

/// The line of `kind` at inputs `θ` (length [`LineKind::arity`]), generic over the scalar.
pub(crate) fn line_of<T: Real>(kind: LineKind, th: &[T], p: &LineParams) -> Line<T> {
    let pa = Vector2::new(th[0], th[1]);
    let va = Vector2::new(th[2], th[3]);
    let agent = |pb: Vector2<T>, vb: Vector2<T>, radius: f64| {
        let pair = AgentPair {
            relative_position: pb - pa,
            relative_velocity: va - vb,
            velocity: va,
            combined_radius: T::from_f64(radius),
        };
        let options = OrcaOptions::<T>::sicnav_reference()
            .with_line_invalidation_radius(Some(T::from_f64(p.invalidation_radius)));
        agent_line(
            &pair,
            T::from_f64(p.inv_tau),
            T::from_f64(p.dt),
            T::from_f64(1.0 / p.dt),
            &options,
        )
        .0
    };
    match kind {
        LineKind::Human => agent(
            Vector2::new(th[4], th[5]),
            Vector2::new(th[6], th[7]),
            p.human_human_radius,
        ),
        LineKind::Robot => {
            let (s, c, v) = (th[6], th[7], th[8]);
            agent(
                Vector2::new(th[4], th[5]),
                Vector2::new(v * c, v * s),
                p.human_robot_radius,
            )
        }
        LineKind::Wall(a, b) => static_segment_line(pa, va, a, b, p.human_radius, p.inv_tau_obst),
    }
}

/// Normal `n` and offset `b` of the line at `θ` (the half-plane is `n·v ≥ b`).
pub(crate) fn line_value(kind: LineKind, th: &[f64], p: &LineParams) -> ([f64; 2], f64) {
    let line = line_of(kind, th, p);
    let n = line.normal();
    ([n.x, n.y], line.offset())
}

/// Normal and the first and second derivatives of the normal and the offset with respect to
/// `θ` (entries past the arity are zero from `line_jet`; [`line_jet_into`] leaves them as they
/// were). The group Jacobian reads `n`, `dn`, `db`; the group Hessian `dn` and the lower
/// triangles (`[t][s]`, `s ≤ t`) of `hn`, `hb`, the only ones an agent line's jet writes (a
/// wall line's writes both).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LineJet {
    /// The normal `n`.
    pub(crate) n: [f64; 2],
    pub(crate) dn: [[f64; MAX_THETA]; 2],
    pub(crate) db: [f64; MAX_THETA],
    pub(crate) hn: [[[f64; MAX_THETA]; MAX_THETA]; 2],
    pub(crate) hb: [[f64; MAX_THETA]; MAX_THETA],
}

/// Jet of a wall line: its four inputs `θ = [p_A, v_A]` seeded directly (entries `[..4]`).
fn wall_jet_into(kind: LineKind, th: &[f64], p: &LineParams, jet: &mut LineJet) {
    let vars: [Dual2<4>; 4] = std::array::from_fn(|i| Dual2::variable(th[i], i));
    let line = line_of(kind, &vars, p);
    let n = line.normal();
    let b = line.offset();
    jet.n = [n.x.re, n.y.re];
    for i in 0..4 {
        jet.dn[0][i] = n.x.du[i];
        jet.dn[1][i] = n.y.du[i];
        jet.db[i] = b.du[i];
        for j in 0..4 {
            jet.hn[0][i][j] = n.x.hess[i][j];
            jet.hn[1][i][j] = n.y.hess[i][j];
            jet.hb[i][j] = b.hess[i][j];
        }
    }
}

/// An agent line through its reduced coordinates.
///
/// [`agent_line`] reads `θ` only through `q = (r, w)`, `r = p_B − p_A`, `w = v_A − v_B` (the
/// direction `d(q)` and the correction `u(q)`), and through `v_A` in the point
/// `P = v_A + ½u(q)`. So the normal `n(q)` has four inputs, and the offset is
/// `b = n(q)·(v_A + ½u(q))`, or the constant `−1.15ρ` where the line is invalidated
/// ([`sicnav_orca::invalidate_if_outside`]: `P = −1.15ρ n`, `|n| = 1`). The jets are computed
/// in `q` (a [`Dual2<4>`] instead of one over the 8 or 9 inputs `θ`) and carried to `θ` by the
/// chain rule through `φ = (q, v_A)`:
/// `∇_θ F = Dᵀ∇_φ F`, `∇²_θ F = Dᵀ∇²_φ F D + Σ_k ∂F/∂φ_k ∇²_θ φ_k`, `D = ∂φ/∂θ`.
/// The only nonzero `∇²_θ φ_k` are those of the robot's velocity `v_prev (cosθ, sinθ)`.
struct AgentCoordinates {
    /// Values `(r, w)`, computed as [`line_of`] computes them (so the values are identical).
    q: [f64; 4],
    /// `v_A`.
    va: [f64; 2],
    /// Combined radius.
    radius: f64,
    /// Per input `θ_t`: its entries `(k, ∂φ_k/∂θ_t)` (at most two, a single one padded with
    /// `(0, 0.0)`), `φ = (r, w, v_A)`.
    cols: [[(usize, f64); 2]; MAX_THETA],
    /// Number of inputs `θ`.
    arity: usize,
    /// `(k, t, s, ∂²φ_k/∂θ_t∂θ_s)` with `t ≠ s` (each unordered pair once).
    second: [(usize, usize, usize, f64); 2],
    /// Number of entries of `second`.
    n_second: usize,
}

impl AgentCoordinates {
    /// The reduced coordinates of an agent line (`kind` `Human` or `Robot`).
    fn new(kind: LineKind, th: &[f64], p: &LineParams) -> Self {
        let (pa, va) = ([th[0], th[1]], [th[2], th[3]]);
        let mut c = AgentCoordinates {
            q: [0.0; 4],
            va,
            radius: 0.0,
            cols: [[(0, 0.0); 2]; MAX_THETA],
            arity: 0,
            second: [(0, 0, 0, 0.0); 2],
            n_second: 0,
        };
        let mut counts = [0usize; MAX_THETA];
        let mut col = |t: usize, k: usize, v: f64| {
            c.cols[t][counts[t]] = (k, v);
            counts[t] += 1;
        };
        // p_A, v_A.
        col(0, 0, -1.0);
        col(1, 1, -1.0);
        col(2, 2, 1.0);
        col(2, 4, 1.0);
        col(3, 3, 1.0);
        col(3, 5, 1.0);
        let (pb, vb) = match kind {
            LineKind::Robot => {
                let (s, cs, v) = (th[6], th[7], th[8]);
                col(4, 0, 1.0);
                col(5, 1, 1.0);
                col(6, 3, -v);
                col(7, 2, -v);
                col(8, 2, -cs);
                col(8, 3, -s);
                c.second = [(2, 7, 8, -1.0), (3, 6, 8, -1.0)];
                c.n_second = 2;
                c.arity = 9;
                c.radius = p.human_robot_radius;
                ([th[4], th[5]], [v * cs, v * s])
            }
            _ => {
                col(4, 0, 1.0);
                col(5, 1, 1.0);
                col(6, 2, -1.0);
                col(7, 3, -1.0);
                c.arity = 8;
                c.radius = p.human_human_radius;
                ([th[4], th[5]], [th[6], th[7]])
            }
        };
        c.q = [pb[0] - pa[0], pb[1] - pa[1], va[0] - vb[0], va[1] - vb[1]];
        c
    }

    /// The line in `q` on the scalar `T` (the `q` seeded by the caller), not invalidated,
    /// whether [`sicnav_orca::invalidate_if_outside`] would move it, and its branch.
    fn line<T: Real>(&self, q: [T; 4], p: &LineParams) -> (Line<T>, bool, AgentLineKind) {
        let va = Vector2::new(T::from_f64(self.va[0]), T::from_f64(self.va[1]));
        let pair = AgentPair {
            relative_position: Vector2::new(q[0], q[1]),
            relative_velocity: Vector2::new(q[2], q[3]),
            velocity: va,
            combined_radius: T::from_f64(self.radius),
        };
        let options = Self::options::<T>();
        let (line, kind) = agent_line(
            &pair,
            T::from_f64(p.inv_tau),
            T::from_f64(p.dt),
            T::from_f64(1.0 / p.dt),
            &options,
        );
        // The test of `invalidate_if_outside`, on the values.
        let (d, pt) = (line.direction, line.point);
        let rho = p.invalidation_radius;
        let dot = d.x.to_f64() * pt.x.to_f64() + d.y.to_f64() * pt.y.to_f64();
        let pt_sq = pt.x.to_f64() * pt.x.to_f64() + pt.y.to_f64() * pt.y.to_f64();
        let invalid = dot * dot + rho * rho - pt_sq < 0.0;
        (line, invalid, kind)
    }

    /// The reference's ORCA options without the invalidation (tested on the values by
    /// [`AgentCoordinates::line`]).
    fn options<T: Real>() -> OrcaOptions<T> {
        OrcaOptions::<T>::sicnav_reference().with_line_invalidation_radius(None)
    }

    /// `∇_θ F = Dᵀ g` for a φ-gradient `g`.
    fn gradient(&self, g: &[f64; 6], out: &mut [f64; MAX_THETA]) {
        for (o, &[(a0, c0), (a1, c1)]) in out.iter_mut().zip(&self.cols).take(self.arity) {
            *o = c0 * g[a0] + c1 * g[a1];
        }
    }

    /// `∇²_θ F = Dᵀ h D + Σ_k g_k ∇²_θ φ_k` for a φ-gradient `g` and φ-Hessian `h`, for the
    /// three outputs `n_x`, `n_y`, `b` at once (they share `D`), into the lower triangles
    /// (`[t][s]`, `s ≤ t`) of `out`. Columns with a single entry are padded with a zero
    /// coefficient, so every entry is the same four products.
    fn hessians(
        &self,
        g: [&[f64; 6]; 3],
        h: [&[[f64; 6]; 6]; 3],
        out: [&mut [[f64; MAX_THETA]; MAX_THETA]; 3],
    ) {
        let [o0, o1, o2] = out;
        for t in 0..self.arity {
            let [(a0, c0), (a1, c1)] = self.cols[t];
            for s in 0..=t {
                let [(b0, d0), (b1, d1)] = self.cols[s];
                let (w00, w01, w10, w11) = (c0 * d0, c0 * d1, c1 * d0, c1 * d1);
                let entry = |m: &[[f64; 6]; 6]| {
                    w00 * m[a0][b0] + w01 * m[a0][b1] + w10 * m[a1][b0] + w11 * m[a1][b1]
                };
                let (v0, v1, v2) = (entry(h[0]), entry(h[1]), entry(h[2]));
                o0[t][s] = v0;
                o1[t][s] = v1;
                o2[t][s] = v2;
            }
        }
        for &(k, t, s, d) in &self.second[..self.n_second] {
            let (t, s) = (t.max(s), t.min(s));
            for (o, gi) in [&mut *o0, &mut *o1, &mut *o2].into_iter().zip(g) {
                o[t][s] += gi[k] * d;
            }
        }
    }
}

/// Jet of an agent line (see [`AgentCoordinates`]), entries `[..arity]`.
///
/// Every branch that the reference's options take depends on two of the four coordinates
/// `q = (r, w)` only, so the φ-jets come from the line on a [`Dual2<2>`] (a third of the work
/// of [`Dual2<4>`]) and closed-form terms ([`agent_phi_jets_2`]); a degenerate point (a
/// non-finite jet: coincident agents, `w = r/τ`) takes the four-variable jets
/// ([`agent_phi_jets_4`]).
fn agent_jet_into(kind: LineKind, th: &[f64], p: &LineParams, jet: &mut LineJet) {
    let c = AgentCoordinates::new(kind, th, p);
    let (n, g, h) = agent_phi_jets_2(&c, p).unwrap_or_else(|| agent_phi_jets_4(&c, p));
    jet.n = n;
    let LineJet { dn, db, hn, hb, .. } = jet;
    let [dn0, dn1] = dn;
    c.gradient(&g[0], dn0);
    c.gradient(&g[1], dn1);
    c.gradient(&g[2], db);
    let [hn0, hn1] = hn;
    c.hessians([&g[0], &g[1], &g[2]], [&h[0], &h[1], &h[2]], [hn0, hn1, hb]);
}

/// The normal, and the φ-gradients and φ-Hessians of `n_x`, `n_y` and `b` (`φ = (q, v_A)`,
/// six entries) of an agent line.
type PhiJets = ([f64; 2], [[f64; 6]; 3], [[[f64; 6]; 6]; 3]);

/// [`PhiJets`] from a [`Dual2<2>`] line, by the branch the values take (`None` for another
/// branch or a non-finite jet):
/// - legs and the collision branch (`ProtrusionSquared`): the direction depends on `r` alone,
///   and `u = d(d·w) − w` (legs) or `c(r) + d(d·(w − c(r))) − w` (collision), so with
///   `n = d^⊥` (`n·d = 0`) the offset is `b = n(r)·v_A + ½k(r) − ½n(r)·w` (`k = 0` or `n·c`).
///   The line on `r` seeded (`w` held) gives `n` and `b` in `r`; then `∂b/∂w = −½n`,
///   `∂²b/∂r∂w = −½∂n/∂r`, `∂²b/∂w² = 0`;
/// - the cut-off circle: `d` and `u` are functions of `w − r/τ` alone, so the line on `w`
///   seeded (`r` held) gives the derivatives in `w`, and `∂/∂r = −(1/τ)∂/∂w`.
///
/// In both cases `∂b/∂v_A = n` and `∂²b/∂v_A∂q = ∂n/∂q`. Test:
/// `two_variable_jets_match_the_four_variable_ones`.
#[allow(clippy::needless_range_loop)] // `a`, `b` index the q blocks of several matrices
fn agent_phi_jets_2(c: &AgentCoordinates, p: &LineParams) -> Option<PhiJets> {
    let (_, invalid, kind) = c.line(c.q, p);
    let seed_position = match kind {
        AgentLineKind::LeftLeg | AgentLineKind::RightLeg => true,
        AgentLineKind::Collision
            if AgentCoordinates::options::<f64>().collision_branch
                == CollisionBranch::ProtrusionSquared =>
        {
            true
        }
        AgentLineKind::CutoffCircle => false,
        AgentLineKind::Collision => return None,
    };
    let off = if seed_position { 0 } else { 2 };
    let q: [Dual2<2>; 4] = std::array::from_fn(|i| {
        if (off..off + 2).contains(&i) {
            Dual2::variable(c.q[i], i - off)
        } else {
            Dual2::constant(c.q[i])
        }
    });
    // The branch is decided on the values, which the seeding does not change. (Classifying
    // on `f64` first and seeding once measured cheaper than seeding `r` or `w` first and
    // seeding again for the other branch: +1.1 % and +0.3 % instructions on SICNav-CVG.)
    let (line, _, seeded_kind) = c.line(q, p);
    debug_assert_eq!(seeded_kind, kind);
    let n = line.normal();
    let b = n.dot(line.point);
    let nv = [n.x, n.y];
    if !(nv.iter().all(|d| d.is_finite()) && (invalid || b.is_finite())) {
        return None;
    }
    let mut g = [[0.0; 6]; 3];
    let mut h = [[[0.0; 6]; 6]; 3];
    // The jets in the two seeded coordinates, carried to q (`r` = q[0..2], `w` = q[2..4]).
    let put = |out: usize, f: &Dual2<2>, g: &mut [[f64; 6]; 3], h: &mut [[[f64; 6]; 6]; 3]| {
        if seed_position {
            for a in 0..2 {
                g[out][a] = f.du[a];
                for b in 0..2 {
                    h[out][a][b] = f.hess[a][b];
                }
            }
        } else {
            let s = p.inv_tau;
            for a in 0..2 {
                g[out][a] = -s * f.du[a];
                g[out][2 + a] = f.du[a];
                for b in 0..2 {
                    let fab = f.hess[a][b];
                    h[out][a][b] = s * s * fab;
                    h[out][a][2 + b] = -s * fab;
                    h[out][2 + a][b] = -s * fab;
                    h[out][2 + a][2 + b] = fab;
                }
            }
        }
    };
    put(0, &n.x, &mut g, &mut h);
    put(1, &n.y, &mut g, &mut h);
    if !invalid {
        put(2, &b, &mut g, &mut h);
        if seed_position {
            // The w-terms of b = n(r)·v_A + ½k(r) − ½n(r)·w.
            for (cc, nc) in nv.iter().enumerate() {
                g[2][2 + cc] = -0.5 * nc.re;
                for a in 0..2 {
                    h[2][a][2 + cc] = -0.5 * nc.du[a];
                    h[2][2 + cc][a] = -0.5 * nc.du[a];
                }
            }
        }
        // The v_A terms: ∂b/∂v_A = n, ∂²b/∂v_A∂q = ∂n/∂q.
        for cc in 0..2 {
            g[2][4 + cc] = nv[cc].re;
            for a in 0..4 {
                h[2][4 + cc][a] = g[cc][a];
                h[2][a][4 + cc] = g[cc][a];
            }
        }
    }
    Some(([n.x.re, n.y.re], g, h))
}

/// [`PhiJets`] from the line on a [`Dual2<4>`] in `q` (every branch; the reference for
/// [`agent_phi_jets_2`]).
#[allow(clippy::needless_range_loop)] // `a` indexes the q block of several matrices
fn agent_phi_jets_4(c: &AgentCoordinates, p: &LineParams) -> PhiJets {
    let q: [Dual2<4>; 4] = std::array::from_fn(|i| Dual2::variable(c.q[i], i));
    let (line, invalid, _) = c.line(q, p);
    let n = line.normal();
    // φ-gradients and φ-Hessians of n_x, n_y (functions of q alone) and b.
    let mut g = [[0.0; 6]; 3];
    let mut h = [[[0.0; 6]; 6]; 3];
    for (comp, nc) in [n.x, n.y].iter().enumerate() {
        g[comp][..4].copy_from_slice(&nc.du);
        for a in 0..4 {
            h[comp][a][..4].copy_from_slice(&nc.hess[a]);
        }
    }
    if !invalid {
        // b = n(q)·P(q) with v_A held constant, plus the v_A terms: ∂b/∂v_A = n,
        // ∂²b/∂v_A∂q = ∂n/∂q, ∂²b/∂v_A² = 0. (Invalidated: b = −1.15ρ, derivatives zero.)
        let b = n.dot(line.point);
        g[2][..4].copy_from_slice(&b.du);
        g[2][4] = n.x.re;
        g[2][5] = n.y.re;
        for a in 0..4 {
            h[2][a][..4].copy_from_slice(&b.hess[a]);
            h[2][4][a] = n.x.du[a];
            h[2][a][4] = n.x.du[a];
            h[2][5][a] = n.y.du[a];
            h[2][a][5] = n.y.du[a];
        }
    }
    ([n.x.re, n.y.re], g, h)
}

/// The jet of the line of `kind` at `θ` (entries past the arity zero; the Hessians' upper
/// triangles mirrored from the lower ones).
#[cfg(test)]
pub(crate) fn line_jet(kind: LineKind, th: &[f64], p: &LineParams) -> LineJet {
    let mut jet = LineJet::default();
    line_jet_into(kind, th, p, &mut jet);
    // The upper triangles from the lower ones.
    for t in 0..MAX_THETA {
        for s in 0..t {
            for c in 0..2 {
                jet.hn[c][s][t] = jet.hn[c][t][s];
            }
            jet.hb[s][t] = jet.hb[t][s];
        }
    }
    jet
}

/// The jet of the line of `kind` at `θ` into `jet`: the entries up to the arity `len(θ)`
/// (and `n`) are overwritten, of `hn` and `hb` at least the lower triangles, the others left
/// as they are (a reused buffer is not zeroed: the group Hessian reads only the arity's
/// entries, and of the Hessians only the lower triangles).
pub(crate) fn line_jet_into(kind: LineKind, th: &[f64], p: &LineParams, jet: &mut LineJet) {
    match kind {
        LineKind::Human | LineKind::Robot => agent_jet_into(kind, th, p, jet),
        LineKind::Wall(..) => wall_jet_into(kind, th, p, jet),
    }
}

/// Preferred velocity `v_pref = (g − p)/Δt`, rescaled to `v_max − 0.01` when
/// `√(‖·‖² + 1e-6) ≥ v_max` (§1.4, `orca_casadi_new.py` L696-727).
pub(crate) fn pref_velocity<T: Real>(
    p: Vector2<T>,
    goal: [f64; 2],
    dt: f64,
    v_max: f64,
) -> Vector2<T> {
    let g = Vector2::new(T::from_f64(goal[0]), T::from_f64(goal[1]));
    let v = (g - p).scale(T::from_f64(1.0 / dt));
    let norm = (v.abs_sq() + T::from_f64(1e-6)).sqrt();
    if norm >= T::from_f64(v_max) {
        v.scale(T::from_f64(v_max - 0.01) / norm)
    } else {
        v
    }
}

/// `(v_pref, ∂v_c/∂p_d, ∂²v_c/∂p_d∂p_e)`.
pub(crate) type PrefJet = ([f64; 2], [[f64; 2]; 2], [[[f64; 2]; 2]; 2]);

/// `v_pref` with its derivatives with respect to `p`: value, `∂v_c/∂p_d`, `∂²v_c/∂p_d∂p_e`.
pub(crate) fn pref_velocity_jet(p: [f64; 2], goal: [f64; 2], dt: f64, v_max: f64) -> PrefJet {
    let v = pref_velocity(
        Vector2::new(Dual2::<2>::variable(p[0], 0), Dual2::variable(p[1], 1)),
        goal,
        dt,
        v_max,
    );
    ([v.x.re, v.y.re], [v.x.du, v.y.du], [v.x.hess, v.y.hess])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::Rng;

    fn params() -> LineParams {
        LineParams::new(&OrcaModel::default(), 0.25)
    }

    /// Uniform draws in [−0.5, 0.5) from the crate's seeded test generator.
    fn uniform(seed: u64) -> impl FnMut() -> f64 {
        let mut rng = Rng(seed);
        move || rng.uniform(-0.5, 0.5)
    }

    /// The two-variable jets of every agent-line branch against the four-variable ones (the
    /// same derivatives with a different rounding), and the same normal bit for bit.
    #[test]
    fn two_variable_jets_match_the_four_variable_ones() {
        let p = params();
        let mut rnd = uniform(7);
        let mut hits = std::collections::HashMap::new();
        for kind in [LineKind::Human, LineKind::Robot] {
            // Positions spread for legs and cut-offs, close for collisions; fast velocities
            // for invalidated lines.
            for (spread, speed) in [(3.0, 3.0), (0.8, 3.0), (3.0, 80.0)] {
                for _ in 0..400 {
                    let mut th: Vec<f64> = (0..kind.arity()).map(|_| speed * rnd()).collect();
                    for i in [0, 1, 4, 5] {
                        th[i] = spread * rnd();
                    }
                    if kind == LineKind::Robot {
                        let a: f64 = 6.0 * rnd();
                        th[6] = a.sin();
                        th[7] = a.cos();
                    }
                    let c = AgentCoordinates::new(kind, &th, &p);
                    let (_, invalid, branch) = c.line(c.q, &p);
                    let Some((n2, g2, h2)) = agent_phi_jets_2(&c, &p) else {
                        continue;
                    };
                    *hits.entry((format!("{branch:?}"), invalid)).or_insert(0) += 1;
                    let (n4, g4, h4) = agent_phi_jets_4(&c, &p);
                    assert_eq!(n2.map(f64::to_bits), n4.map(f64::to_bits));
                    let close = |a: f64, b: f64| (a - b).abs() <= 1e-11 * (1.0 + b.abs());
                    for out in 0..3 {
                        for a in 0..6 {
                            assert!(
                                close(g2[out][a], g4[out][a]),
                                "{branch:?} {invalid} g[{out}][{a}]: {} vs {}",
                                g2[out][a],
                                g4[out][a]
                            );
                            for b in 0..6 {
                                assert!(
                                    close(h2[out][a][b], h4[out][a][b]),
                                    "{branch:?} {invalid} h[{out}][{a}][{b}]: {} vs {}",
                                    h2[out][a][b],
                                    h4[out][a][b]
                                );
                            }
                        }
                    }
                }
            }
        }
        for branch in [
            AgentLineKind::LeftLeg,
            AgentLineKind::RightLeg,
            AgentLineKind::CutoffCircle,
            AgentLineKind::Collision,
        ] {
            let count = hits.get(&(format!("{branch:?}"), false)).copied();
            assert!(count.unwrap_or(0) >= 20, "{hits:?}");
        }
        assert!(hits.keys().any(|&(_, invalid)| invalid), "{hits:?}");
    }

    /// The jets' first and second derivatives against central differences of the values.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn jets_match_finite_differences() {
        let p = params();
        let kinds = [
            LineKind::Human,
            LineKind::Robot,
            LineKind::Wall([-0.875, -3.0], [-0.875, 3.0]),
        ];
        let mut rnd = uniform(99);
        let mut checked = 0;
        for kind in kinds {
            for _ in 0..300 {
                let n = kind.arity();
                let mut th: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
                if kind == LineKind::Robot {
                    let a: f64 = 6.0 * rnd();
                    th[6] = a.sin();
                    th[7] = a.cos();
                }
                let jet = line_jet(kind, &th, &p);
                let h = 1e-6;
                let mut ok = true;
                let mut grads = Vec::new();
                for i in 0..n {
                    let (mut a, mut b) = (th.clone(), th.clone());
                    a[i] += h;
                    b[i] -= h;
                    let (ja, jb) = (line_jet(kind, &a, &p), line_jet(kind, &b, &p));
                    let fd = (line_value(kind, &a, &p).1 - line_value(kind, &b, &p).1) / (2.0 * h);
                    // Skip points next to a branch switch.
                    if (fd - jet.db[i]).abs() > 1e-3 * (1.0 + fd.abs()) {
                        ok = false;
                    }
                    grads.push((ja, jb));
                }
                if !ok {
                    continue;
                }
                checked += 1;
                for i in 0..n {
                    let (ja, jb) = &grads[i];
                    for c in 0..2 {
                        let fd = (ja.n[c] - jb.n[c]) / (2.0 * h);
                        assert!((fd - jet.dn[c][i]).abs() < 1e-6 * (1.0 + fd.abs()));
                    }
                    for j in 0..n {
                        let fd = (ja.db[j] - jb.db[j]) / (2.0 * h);
                        assert!(
                            (fd - jet.hb[i][j]).abs() < 1e-5 * (1.0 + fd.abs()),
                            "{kind:?} hb {i} {j}: {fd} vs {}",
                            jet.hb[i][j]
                        );
                        for c in 0..2 {
                            let fd = (ja.dn[c][j] - jb.dn[c][j]) / (2.0 * h);
                            assert!((fd - jet.hn[c][i][j]).abs() < 1e-5 * (1.0 + fd.abs()));
                        }
                    }
                }
            }
        }
        assert!(checked > 500, "{checked}");
    }

    /// The jet seeded directly in all inputs `θ` (the reference for the reduced coordinates).
    fn direct_jet<const N: usize>(kind: LineKind, th: &[f64], p: &LineParams) -> LineJet {
        let vars: [Dual2<N>; N] = std::array::from_fn(|i| Dual2::variable(th[i], i));
        let line = line_of(kind, &vars, p);
        let (n, b) = (line.normal(), line.offset());
        let mut jet = LineJet {
            n: [n.x.re, n.y.re],
            ..LineJet::default()
        };
        for i in 0..N {
            jet.dn[0][i] = n.x.du[i];
            jet.dn[1][i] = n.y.du[i];
            jet.db[i] = b.du[i];
            for j in 0..N {
                jet.hn[0][i][j] = n.x.hess[i][j];
                jet.hn[1][i][j] = n.y.hess[i][j];
                jet.hb[i][j] = b.hess[i][j];
            }
        }
        jet
    }

    /// The agent jets through the reduced coordinates `(r, w, v_A)` equal the jets seeded in
    /// all of `θ` (to rounding), on every branch including invalidated lines; the gradient-only
    /// path gives the same first derivatives.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn reduced_agent_jets_match_direct_seeding() {
        let p = params();
        let mut rnd = uniform(7);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs()));
        let mut invalidated = 0;
        for kind in [LineKind::Human, LineKind::Robot] {
            for trial in 0..2000 {
                let n = kind.arity();
                // Some points far apart and fast (lines pushed out of the 20 m/s disc).
                let scale = if trial % 10 == 0 { 60.0 } else { 3.0 };
                let mut th: Vec<f64> = (0..n).map(|_| scale * rnd()).collect();
                if kind == LineKind::Robot {
                    let a: f64 = 6.0 * rnd();
                    th[6] = a.sin();
                    th[7] = a.cos();
                }
                let reference = if kind == LineKind::Robot {
                    direct_jet::<9>(kind, &th, &p)
                } else {
                    direct_jet::<8>(kind, &th, &p)
                };
                let ours = line_jet(kind, &th, &p);
                if ours.db.iter().all(|&v| v == 0.0) {
                    invalidated += 1;
                }
                for c in 0..2 {
                    assert_eq!(ours.n[c], reference.n[c]);
                }
                for i in 0..n {
                    assert!(close(ours.db[i], reference.db[i]), "{kind:?} db {i}");
                    for c in 0..2 {
                        assert!(close(ours.dn[c][i], reference.dn[c][i]));
                    }
                    for j in 0..n {
                        assert!(
                            close(ours.hb[i][j], reference.hb[i][j]),
                            "{kind:?} hb {i} {j}: {} vs {}",
                            ours.hb[i][j],
                            reference.hb[i][j]
                        );
                        for c in 0..2 {
                            assert!(close(ours.hn[c][i][j], reference.hn[c][i][j]));
                        }
                    }
                }
            }
        }
        assert!(invalidated > 20, "{invalidated}");
    }

    #[test]
    fn pref_velocity_saturates() {
        let v = pref_velocity(Vector2::new(0.0, 0.0), [0.0, 3.0], 0.25, 1.5);
        assert!((v.abs() - 1.49).abs() < 1e-8);
        let v = pref_velocity(Vector2::new(0.0, 0.0), [0.0, 0.1], 0.25, 1.5);
        assert!((v.y - 0.4).abs() < 1e-12);
    }
}
