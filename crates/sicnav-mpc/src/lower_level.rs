//! Direct solution of one human's lower-level ORCA QP (sicnav-controller spec §1.4) with
//! Clarabel, for the warm start (§1.10: the reference initialises the KKT variables from each
//! human's own solve) and for the independent verification of MPC solutions.
//!
//! Variables `(v, ξ, ξ2)`; cost `‖v − v_pref‖² + 100(σξ)² + 50(σξ2)²`; the line rows as a
//! nonnegative cone, `‖v‖ ≤ v_max` as a second-order cone and `‖v − v_A‖² ≤ (Δt a_max)² + σξ2`
//! as a rotated second-order cone `(t + 1, 2(v − v_A), t − 1) ∈ SOC(4)`, `t = (Δt a_max)² + σξ2`.
//! The multipliers `λ` of the KKT transcription are recovered from Clarabel's duals.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

use crate::human_lines::pref_velocity;
use crate::kkt::{KktGroup, KktParams, PA, VA};
use sicnav_orca::Vector2;

/// A lower-level solution: velocity, relaxations and KKT multipliers (order of
/// [`crate::kkt`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LowerLevelSolution {
    pub(crate) v: [f64; 2],
    pub(crate) xi: f64,
    pub(crate) xi2: f64,
    pub(crate) lambda: Vec<f64>,
}

/// The current velocity `v_A` and the preferred velocity `v_pref` of the human of `group` at
/// the local inputs `z` (§1.4).
pub(crate) fn velocities(group: &KktGroup, z: &[f64], p: &KktParams) -> ([f64; 2], Vector2<f64>) {
    let va = [z[VA], z[VA + 1]];
    let vp = pref_velocity(Vector2::new(z[PA], z[PA + 1]), group.goal(z), p.dt, p.v_max);
    (va, vp)
}

/// Solves the lower level of `group` at the stage-`k` states in the local inputs `z` (only
/// the states are read). `None` if Clarabel fails.
pub(crate) fn solve_lower_level(
    group: &KktGroup,
    z: &[f64],
    p: &KktParams,
) -> Option<LowerLevelSolution> {
    let s = group.shape;
    let nl = s.lines();
    let sigma = p.sigma;
    let (va, vp) = velocities(group, z, p);
    let lines: Vec<([f64; 2], f64)> = (0..nl).map(|j| group.line_at(j, z, p)).collect();
    let pm = CscMatrix::new(
        4,
        4,
        vec![0, 1, 2, 3, 4],
        vec![0, 1, 2, 3],
        vec![2.0, 2.0, 200.0 * sigma * sigma, 100.0 * sigma * sigma],
    );
    let q = [-2.0 * vp.x, -2.0 * vp.y, 0.0, 0.0];
    let (mut rows, mut cols, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut push = |r: usize, c: usize, v: f64| {
        rows.push(r);
        cols.push(c);
        vals.push(v);
    };
    for (j, (n, off)) in lines.iter().enumerate() {
        push(j, 0, -n[0]);
        push(j, 1, -n[1]);
        if group.kinds[j].is_agent() {
            push(j, 2, -sigma);
        }
        b.push(-off);
    }
    push(nl, 2, -1.0);
    push(nl + 1, 3, -1.0);
    b.extend([0.0, 0.0]);
    // ‖v‖ ≤ v_max.
    push(nl + 3, 0, -1.0);
    push(nl + 4, 1, -1.0);
    b.extend([p.v_max, 0.0, 0.0]);
    // (t + 1, 2(v − v_A), t − 1) ∈ SOC(4).
    push(nl + 5, 3, -sigma);
    push(nl + 6, 0, -2.0);
    push(nl + 7, 1, -2.0);
    push(nl + 8, 3, -sigma);
    b.extend([p.acc2 + 1.0, -2.0 * va[0], -2.0 * va[1], p.acc2 - 1.0]);
    let m = nl + 9;
    if !vals.iter().chain(&b).chain(&q).all(|v| v.is_finite()) {
        return None;
    }
    let a = CscMatrix::new_from_triplets(m, 4, rows, cols, vals);
    let cones = [
        SupportedConeT::NonnegativeConeT(nl + 2),
        SupportedConeT::SecondOrderConeT(3),
        SupportedConeT::SecondOrderConeT(4),
    ];
    let settings = DefaultSettings {
        verbose: false,
        tol_gap_abs: 1e-10,
        tol_gap_rel: 1e-10,
        tol_feas: 1e-10,
        ..DefaultSettings::default()
    };
    let (x, zd) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut solver = DefaultSolver::new(&pm, &q, &a, &b, &cones, settings).ok()?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved
                if sol.x.iter().chain(&sol.z).all(|v| v.is_finite()) =>
            {
                Some((sol.x.clone(), sol.z.clone()))
            }
            _ => None,
        }
    }))
    .ok()??;
    let v = [x[0], x[1]];
    let (xi, xi2) = (x[2].max(0.0), x[3].max(0.0));
    let mut lambda = vec![0.0; s.qp_lambdas()];
    for (j, l) in lambda.iter_mut().enumerate().take(nl) {
        *l = zd[j].max(0.0);
    }
    // λ_vmax, λ_acc: least squares on the stationarity in v over the active ones (the
    // cone duals carry the same information, less accurately).
    let w = [v[0] - va[0], v[1] - va[1]];
    let mut r = [2.0 * (v[0] - vp.x), 2.0 * (v[1] - vp.y)];
    for (j, (n, _)) in lines.iter().enumerate() {
        r[0] -= lambda[j] * n[0];
        r[1] -= lambda[j] * n[1];
    }
    let v2 = v[0] * v[0] + v[1] * v[1];
    let w2 = w[0] * w[0] + w[1] * w[1];
    let speed_active = v2 >= p.v_max * p.v_max - 1e-6 && v2 > 1e-12;
    let acc_active = w2 >= p.acc2 + sigma * xi2 - 1e-6 && w2 > 1e-12;
    // Solve a·[2v] + b·[2w] = −r for the active columns.
    let (a, b) = match (speed_active, acc_active) {
        (true, true) => {
            let det = 4.0 * (v[0] * w[1] - v[1] * w[0]);
            if det.abs() > 1e-9 {
                (
                    (-r[0] * 2.0 * w[1] + r[1] * 2.0 * w[0]) / det,
                    (-2.0 * v[0] * r[1] + 2.0 * v[1] * r[0]) / det,
                )
            } else {
                (-(r[0] * v[0] + r[1] * v[1]) / (2.0 * v2), 0.0)
            }
        }
        (true, false) => (-(r[0] * v[0] + r[1] * v[1]) / (2.0 * v2), 0.0),
        (false, true) => (0.0, -(r[0] * w[0] + r[1] * w[1]) / (2.0 * w2)),
        (false, false) => (0.0, 0.0),
    };
    lambda[nl] = a.max(0.0);
    lambda[nl + 1] = b.max(0.0);
    let agent: f64 = lambda[..s.agent_lines()].iter().sum();
    // Where a relaxation is in use, its value from its stationarity (ξ has little curvature,
    // so the QP determines it loosely). Written out here rather than through
    // `kkt::relaxations`: this solve is the independent reference of `verify` and of the
    // tests of that formula.
    let xi = if xi > 1e-6 {
        agent / (200.0 * sigma)
    } else {
        xi
    };
    let xi2 = if xi2 > 1e-6 {
        lambda[nl + 1] / (100.0 * sigma)
    } else {
        xi2
    };
    // λ_ξ ⊥ ξ, λ_ξ2 ⊥ ξ2: zero where the relaxation is in use, else from the stationarity.
    lambda[nl + 2] = if xi > 1e-6 {
        0.0
    } else {
        (200.0 * sigma * xi - agent).max(0.0)
    };
    lambda[nl + 3] = if xi2 > 1e-6 {
        0.0
    } else {
        (100.0 * sigma * xi2 - lambda[nl + 1]).max(0.0)
    };
    Some(LowerLevelSolution { v, xi, xi2, lambda })
}
