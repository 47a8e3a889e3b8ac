//! A dense primal–dual interior-point method for one human's lower-level ORCA problem
//! (sicnav-controller spec §1.4), the fast path of the warm start (§1.10).
//!
//! The problem has four variables `x = (v, r, r2)`, with the relaxations in the
//! constraints' units `r = σξ`, `r2 = σξ2` (so it does not depend on `σ`; `ξ = r/σ` is
//! returned), and is convex:
//!
//! ```text
//! min  ‖v − v_pref‖² + 100r² + 50r2²
//! s.t. g_j(x) = n_j·v + r − b_j ≥ 0         (agent lines; walls without r)
//!      r ≥ 0,  r2 ≥ 0
//!      v_max² − ‖v‖² ≥ 0
//!      (Δt a_max)² + r2 − ‖v − v_A‖² ≥ 0
//! ```
//!
//! Its constraints are those of the KKT transcription ([`crate::kkt`]), so the multipliers
//! come out in its order and scaling with no conversion (the last two, of `r ≥ 0` and
//! `r2 ≥ 0`, are the ones the transcription eliminates). Every constraint is
//! `g_i(x) = a_iᵀx − b_i − ρ_i‖v − c_i‖²` with `ρ_i ∈ {0, 1}`.
//!
//! Method: slacks `g(x) − s = 0, s > 0`, multipliers `λ > 0`, Mehrotra's predictor–corrector
//! on the perturbed KKT conditions `∇f − Jᵀλ = 0`, `g − s = 0`, `SΛe = σμe`; the Newton
//! system is reduced to the 4 × 4 positive definite `(∇²f − Σλ_i∇²g_i + JᵀS⁻¹ΛJ)Δx = r`
//! and solved by Cholesky; one step length for all variables (fraction to the boundary
//! 0.99). It stops when the dual residual is below 1e-10
//! relative to its largest term, the primal one below 1e-10 and every product `s_i λ_i`
//! below 1e-12,
//! or fails (`None`) after 60 iterations, on a non-finite value or a singular system; the
//! caller then falls back to Clarabel ([`crate::lower_level`]), which also certifies
//! infeasibility. Clarabel remains the independent reference of [`crate::verify`].

use crate::kkt::{KktGroup, KktParams, XI2_WEIGHT, XI_WEIGHT};
use crate::lower_level::{velocities, LowerLevelSolution};

/// Iteration limit.
const MAX_ITER: usize = 60;
/// Tolerance on the dual residual `‖∇f − Jᵀλ‖∞` (relative to its largest term, at least 1)
/// and on the primal one `‖g − s‖∞`.
const TOL: f64 = 1e-10;
/// Tolerance on the complementarity `max_i s_i λ_i`.
const TOL_MU: f64 = 1e-12;
/// Fraction to the boundary.
const TAU: f64 = 0.99;

/// One constraint `g(x) = aᵀx − b − ρ‖v − c‖² ≥ 0`.
#[derive(Debug, Clone, Copy)]
struct Row {
    a: [f64; 4],
    b: f64,
    rho: f64,
    c: [f64; 2],
}

impl Row {
    fn linear(a: [f64; 4], b: f64) -> Self {
        Row {
            a,
            b,
            rho: 0.0,
            c: [0.0; 2],
        }
    }
    fn value(&self, x: &[f64; 4]) -> f64 {
        let (dx, dy) = (x[0] - self.c[0], x[1] - self.c[1]);
        dot(&self.a, x) - self.b - self.rho * (dx * dx + dy * dy)
    }
    fn gradient(&self, x: &[f64; 4]) -> [f64; 4] {
        let mut g = self.a;
        g[0] -= 2.0 * self.rho * (x[0] - self.c[0]);
        g[1] -= 2.0 * self.rho * (x[1] - self.c[1]);
        g
    }
}

fn dot(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Solves `M y = r` for a symmetric positive definite 4 × 4 `M` (Cholesky) given by its lower
/// triangle (the entries above the diagonal are not read); `None` if `M` is not numerically
/// positive definite.
fn cholesky_solve(m: &[[f64; 4]; 4], r: &[f64; 4]) -> Option<[f64; 4]> {
    let mut l = [[0.0; 4]; 4];
    for j in 0..4 {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 1e-300 || d.is_infinite() {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..4 {
            let mut v = m[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / d;
        }
    }
    let mut y = *r;
    for i in 0..4 {
        for k in 0..i {
            y[i] -= l[i][k] * y[k];
        }
        y[i] /= l[i][i];
    }
    for i in (0..4).rev() {
        for k in i + 1..4 {
            y[i] -= l[k][i] * y[k];
        }
        y[i] /= l[i][i];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// Largest `α ∈ (0, 1]` with `v + α·d ≥ (1 − τ)v` componentwise.
fn max_step(v: &[f64], d: &[f64]) -> f64 {
    v.iter().zip(d).fold(
        1.0f64,
        |a, (&v, &d)| {
            if d < 0.0 {
                a.min(-TAU * v / d)
            } else {
                a
            }
        },
    )
}

/// The reduced Newton system of one iteration.
struct Newton<'a> {
    /// `∇²f − Σλ_i∇²g_i + JᵀS⁻¹ΛJ` (its lower triangle).
    mat: &'a [[f64; 4]; 4],
    /// Dual residual `∇f − Jᵀλ`.
    rd: &'a [f64; 4],
    jac: &'a [[f64; 4]],
    s: &'a [f64],
    lam: &'a [f64],
    /// Primal residual `g − s`.
    rp: &'a [f64],
}

impl Newton<'_> {
    /// The step `Δx` (returned), `Δs = JΔx + r_p` and `Δλ = −S⁻¹(r_c + ΛΔs)` for the
    /// complementarity residual `r_c` (`SΛe` minus the target), from
    /// `M Δx = −r_d − JᵀS⁻¹(r_c + Λr_p)`.
    fn direction(&self, rc: &[f64], ds: &mut [f64], dl: &mut [f64]) -> Option<[f64; 4]> {
        let mut rhs = self.rd.map(|v| -v);
        for (i, row) in self.jac.iter().enumerate() {
            let t = (rc[i] + self.lam[i] * self.rp[i]) / self.s[i];
            for c in 0..4 {
                rhs[c] -= row[c] * t;
            }
        }
        let dx = cholesky_solve(self.mat, &rhs)?;
        for (i, row) in self.jac.iter().enumerate() {
            ds[i] = dot(row, &dx) + self.rp[i];
            dl[i] = -(rc[i] + self.lam[i] * ds[i]) / self.s[i];
        }
        Some(dx)
    }
}

/// The solution `(x, λ)` of `min ½xᵀdiag(p)x + qᵀx  s.t. rows ≥ 0` (see the module doc),
/// or `None`.
fn solve_dense(
    p: [f64; 4],
    q: [f64; 4],
    rows: &[Row],
    x0: [f64; 4],
) -> Option<([f64; 4], Vec<f64>)> {
    let m = rows.len();
    let mut x = x0;
    let mut s: Vec<f64> = rows.iter().map(|r| r.value(&x).max(1.0)).collect();
    let mut lam = vec![1.0; m];
    let mut jac = vec![[0.0; 4]; m];
    // Primal residual g − s, complementarity residuals, steps of s and λ.
    let (mut rp, mut rc_aff, mut rc) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    let (mut ds, mut dl, mut ds_aff, mut dl_aff) =
        (vec![0.0; m], vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    for _ in 0..MAX_ITER {
        for (i, r) in rows.iter().enumerate() {
            rp[i] = r.value(&x) - s[i];
            jac[i] = r.gradient(&x);
        }
        // Residuals.
        let mut rd = [0.0; 4];
        for c in 0..4 {
            rd[c] = p[c] * x[c] + q[c];
        }
        for i in 0..m {
            for c in 0..4 {
                rd[c] -= lam[i] * jac[i][c];
            }
        }
        let mu = s.iter().zip(&lam).map(|(a, b)| a * b).sum::<f64>() / m.max(1) as f64;
        let compl_max = s.iter().zip(&lam).fold(0.0f64, |a, (s, l)| a.max(s * l));
        let rd_max = rd.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let rp_max = rp.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if !(rd_max.is_finite() && rp_max.is_finite() && mu.is_finite()) {
            return None;
        }
        // The dual residual relative to its largest term (r can be large where the lines
        // conflict, and 200r with it).
        let mut scale = 1.0f64;
        for c in 0..4 {
            scale = scale.max((p[c] * x[c]).abs()).max(q[c].abs());
            let jl: f64 = (0..m).map(|i| (lam[i] * jac[i][c]).abs()).sum();
            scale = scale.max(jl);
        }
        if rd_max <= TOL * scale && rp_max <= TOL && compl_max <= TOL_MU {
            return Some((x, lam));
        }
        // Reduced matrix H + Jᵀ S⁻¹ Λ J, H = diag(p) + 2 Σ λ_i ρ_i diag(1, 1, 0, 0): its lower
        // triangle, all that `cholesky_solve` reads.
        let mut mat = [[0.0; 4]; 4];
        for c in 0..4 {
            mat[c][c] = p[c];
        }
        for i in 0..m {
            let curv = 2.0 * lam[i] * rows[i].rho;
            mat[0][0] += curv;
            mat[1][1] += curv;
            let w = lam[i] / s[i];
            for a in 0..4 {
                for b in 0..=a {
                    mat[a][b] += w * jac[i][a] * jac[i][b];
                }
            }
        }
        let sys = Newton {
            mat: &mat,
            rd: &rd,
            jac: &jac,
            s: &s,
            lam: &lam,
            rp: &rp,
        };
        // Predictor (affine scaling), then Mehrotra's corrector.
        for i in 0..m {
            rc_aff[i] = s[i] * lam[i];
        }
        sys.direction(&rc_aff, &mut ds_aff, &mut dl_aff)?;
        let a_aff = max_step(&s, &ds_aff).min(max_step(&lam, &dl_aff));
        let mu_aff = (0..m)
            .map(|i| (s[i] + a_aff * ds_aff[i]) * (lam[i] + a_aff * dl_aff[i]))
            .sum::<f64>()
            / m.max(1) as f64;
        let sigma = (mu_aff / mu).clamp(0.0, 1.0).powi(3);
        for i in 0..m {
            rc[i] = s[i] * lam[i] + ds_aff[i] * dl_aff[i] - sigma * mu;
        }
        let dx = sys.direction(&rc, &mut ds, &mut dl)?;
        let alpha = max_step(&s, &ds).min(max_step(&lam, &dl));
        for c in 0..4 {
            x[c] += alpha * dx[c];
        }
        for i in 0..m {
            s[i] += alpha * ds[i];
            lam[i] += alpha * dl[i];
        }
    }
    None
}

/// Solves the lower level of `group` at the stage-`k` states in the local inputs `z` (only
/// the states are read), in the transcription's variables and multipliers. `None` when the
/// method does not converge (see the module doc).
pub(crate) fn solve_lower_level_ipm(
    group: &KktGroup,
    z: &[f64],
    p: &KktParams,
) -> Option<LowerLevelSolution> {
    let s = group.shape;
    let nl = s.lines();
    // Variables (v, r, r2) with r = σξ, r2 = σξ2 (module doc); ξ = r/σ on the way out.
    let (va, vp) = velocities(group, z, p);
    let mut rows = Vec::with_capacity(nl + 4);
    for j in 0..nl {
        let (n, off) = group.line_at(j, z, p);
        let relax = if group.kinds[j].is_agent() { 1.0 } else { 0.0 };
        rows.push(Row::linear([n[0], n[1], relax, 0.0], off));
    }
    // In the transcription's order (lines, vmax, acc, then r ≥ 0, r2 ≥ 0), so `λ` is its
    // multipliers.
    rows.push(Row {
        a: [0.0; 4],
        b: -p.v_max * p.v_max,
        rho: 1.0,
        c: [0.0; 2],
    });
    rows.push(Row {
        a: [0.0, 0.0, 0.0, 1.0],
        b: -p.acc2,
        rho: 1.0,
        c: va,
    });
    rows.push(Row::linear([0.0, 0.0, 1.0, 0.0], 0.0));
    rows.push(Row::linear([0.0, 0.0, 0.0, 1.0], 0.0));
    let pd = [2.0, 2.0, 2.0 * XI_WEIGHT, 2.0 * XI2_WEIGHT];
    let q = [-2.0 * vp.x, -2.0 * vp.y, 0.0, 0.0];
    let finite = rows
        .iter()
        .all(|r| r.a.iter().chain(&r.c).chain([&r.b]).all(|v| v.is_finite()))
        && pd.iter().chain(&q).all(|v| v.is_finite());
    if !finite || p.sigma.is_nan() || p.sigma <= 0.0 {
        return None;
    }
    // Start at the current velocity pulled inside the speed disc.
    let speed = (va[0] * va[0] + va[1] * va[1]).sqrt();
    let f = if speed > 0.9 * p.v_max && speed > 0.0 {
        0.9 * p.v_max / speed
    } else {
        1.0
    };
    // λ > 0 throughout (fraction to the boundary); r, r2 only up to the primal tolerance.
    let (x, lambda) = solve_dense(pd, q, &rows, [va[0] * f, va[1] * f, 0.0, 0.0])?;
    Some(LowerLevelSolution {
        v: [x[0], x[1]],
        xi: x[2].max(0.0) / p.sigma,
        xi2: x[3].max(0.0) / p.sigma,
        lambda,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MpcConfig;
    use crate::kkt::{PA, VA};
    use crate::lower_level::solve_lower_level;
    use crate::problem::MpcProblem;
    use crate::test_support::{corridor_data, random_point, Rng};

    /// On random lower-level problems of the corridor (3 humans, 2 walls, random states of
    /// everyone), the dense interior point converges wherever Clarabel does, agrees with it
    /// on the velocity, and its own multipliers satisfy the KKT rows of the transcription
    /// (stationarity, primal feasibility, complementarity).
    #[test]
    fn agrees_with_clarabel_and_satisfies_the_kkt_rows() {
        let config = MpcConfig::sicnav_cvg();
        let mut rng = Rng(77);
        let (mut both, mut clarabel_only, mut ipm_only) = (0, 0, 0);
        let mut worst_v = 0.0f64;
        for _ in 0..150 {
            let p = MpcProblem::new(&config, corridor_data(4, &mut rng));
            let z = random_point(&p, &mut rng);
            let kp = *p.kkt_params();
            for (group, inputs) in p.groups() {
                let mut zl = p.group_local(inputs, &z);
                let reference = solve_lower_level(group, &zl, &kp);
                let ours = solve_lower_level_ipm(group, &zl, &kp);
                let (r, o) = match (reference, ours) {
                    (Some(r), Some(o)) => (r, o),
                    (Some(_), None) => {
                        clarabel_only += 1;
                        continue;
                    }
                    (None, Some(_)) => {
                        ipm_only += 1;
                        continue;
                    }
                    (None, None) => continue,
                };
                both += 1;
                let dv = ((r.v[0] - o.v[0]).powi(2) + (r.v[1] - o.v[1]).powi(2)).sqrt();
                worst_v = worst_v.max(dv);
                // Our solution in the transcription's rows.
                let s = group.shape;
                zl[s.v()] = o.v[0];
                zl[s.v() + 1] = o.v[1];
                for (j, l) in o.lambda.iter().enumerate().take(s.lambdas()) {
                    zl[s.lambda(j)] = *l;
                }
                // The eliminated relaxations are those of the QP.
                let (xi, xi2) = crate::kkt::relaxations(s, &o.lambda, kp.sigma);
                // In the constraints' units (σξ, m/s): the QP's cost curves σξ, not ξ.
                let rscale = 1.0 + o.lambda.iter().fold(0.0f64, |a, l| a.max(*l));
                let sig = kp.sigma;
                assert!(
                    (sig * (xi - o.xi)).abs() < 1e-7 * rscale
                        && (sig * (xi2 - o.xi2)).abs() < 1e-7 * rscale,
                    "relaxations ({xi}, {xi2}) against the QP's ({}, {})",
                    o.xi,
                    o.xi2
                );
                let mut rows = vec![0.0; s.rows()];
                group.values(&zl, &kp, &mut rows);
                let scale = 1.0 + o.lambda.iter().fold(0.0f64, |a, l| a.max(*l));
                for (r, v) in rows[2..4].iter().enumerate() {
                    assert!(v.abs() < 1e-8 * scale, "stationarity row {}: {v}", r + 2);
                }
                // Primal rows are `≤ 0`; their multipliers are the first lines + 2 λ.
                for j in 0..s.lines() + 2 {
                    let g = rows[s.primal_row(j)];
                    assert!(g < 1e-9, "primal row {j}: {g}");
                    assert!(
                        (o.lambda[j] * g).abs() < 1e-9 * scale,
                        "λ_{j}·g = {} ({o:?})",
                        o.lambda[j] * g
                    );
                }
                for (l, x) in [
                    (o.lambda[s.lines() + 2], o.xi),
                    (o.lambda[s.lines() + 3], o.xi2),
                ] {
                    assert!(
                        l >= 0.0 && x >= 0.0 && l * x < 1e-9,
                        "λ {l}, relaxation {x}"
                    );
                }
            }
        }
        assert!(both > 1000, "only {both} problems solved by both");
        // Mehrotra's method has no globalisation: on rare problems its full steps cycle
        // (seen: one of these ~1,800, with the acceleration row active; the warm start then
        // uses Clarabel). More than one in a thousand would be a regression.
        assert!(
            clarabel_only * 1000 <= both,
            "the dense IPM failed on {clarabel_only} of {both} problems where Clarabel converged"
        );
        assert_eq!(ipm_only, 0, "Clarabel failed where the dense IPM converged");
        // Clarabel's own solutions leave stationarity residuals up to ~3e-4 on the problems
        // where the lines conflict (ξ of 20–80), ours below 1e-10: the difference is its.
        assert!(worst_v < 1e-5, "velocities differ by up to {worst_v} m/s");
    }

    /// A NaN anywhere in the states, the goal or the parameters gives `None` (the warm start
    /// then tries Clarabel and falls back to the clipped current velocity).
    #[test]
    fn non_finite_inputs_give_none() {
        let config = MpcConfig::sicnav_cvg();
        let mut rng = Rng(3);
        let p = MpcProblem::new(&config, corridor_data(4, &mut rng));
        let z = random_point(&p, &mut rng);
        let kp = *p.kkt_params();
        let (group, inputs) = &p.groups()[0];
        let zl = p.group_local(inputs, &z);
        assert!(solve_lower_level_ipm(group, &zl, &kp).is_some());
        let s = group.shape;
        for i in [PA, VA + 1, s.other(0), s.robot() + 2, s.goal()] {
            let mut bad = zl.clone();
            bad[i] = f64::NAN;
            assert!(
                solve_lower_level_ipm(group, &bad, &kp).is_none(),
                "NaN at {i}"
            );
        }
        for param in 0..2 {
            let mut bad = kp;
            if param == 0 {
                bad.v_max = f64::NAN;
            } else {
                bad.acc2 = f64::INFINITY;
            }
            assert!(
                solve_lower_level_ipm(group, &zl, &bad).is_none(),
                "parameter {param}"
            );
        }
    }

    #[test]
    fn cholesky_solves_and_rejects_indefinite_matrices() {
        let m = [
            [4.0, 1.0, 0.0, 0.5],
            [1.0, 3.0, 0.2, 0.0],
            [0.0, 0.2, 2.0, 0.1],
            [0.5, 0.0, 0.1, 1.0],
        ];
        let r = [1.0, -2.0, 0.5, 3.0];
        let y = cholesky_solve(&m, &r).unwrap();
        for i in 0..4 {
            let v: f64 = (0..4).map(|j| m[i][j] * y[j]).sum();
            assert!((v - r[i]).abs() < 1e-12);
        }
        let mut bad = m;
        bad[3][3] = -1.0;
        assert!(cholesky_solve(&bad, &r).is_none());
    }

    #[test]
    fn an_infeasible_problem_gives_none() {
        // v ≥ 2 along x (a wall line) with ‖v‖ ≤ 1.
        let rows = [
            Row::linear([1.0, 0.0, 0.0, 0.0], 2.0),
            Row {
                a: [0.0; 4],
                b: -1.0,
                rho: 1.0,
                c: [0.0; 2],
            },
            Row::linear([0.0, 0.0, 1.0, 0.0], 0.0),
            Row::linear([0.0, 0.0, 0.0, 1.0], 0.0),
        ];
        let r = solve_dense([2.0, 2.0, 200.0, 100.0], [0.0; 4], &rows, [0.0; 4]);
        assert!(r.is_none());
    }

    /// The Cholesky solve reads the lower triangle only, which is all the iteration forms:
    /// garbage above the diagonal changes no bit of the solution.
    #[test]
    fn cholesky_solve_reads_the_lower_triangle_only() {
        let m = [
            [4.0, 0.0, 0.0, 0.0],
            [1.0, 3.0, 0.0, 0.0],
            [0.5, 0.2, 2.0, 0.0],
            [0.1, 0.3, 0.4, 5.0],
        ];
        let mut full = m;
        for (a, row) in full.iter_mut().enumerate() {
            for (b, v) in row.iter_mut().enumerate().skip(a + 1) {
                *v = 1e6 * (a + 2 * b) as f64;
            }
        }
        let r = [1.0, -2.0, 0.5, 3.0];
        let y = cholesky_solve(&m, &r).expect("positive definite");
        let z = cholesky_solve(&full, &r).expect("positive definite");
        assert_eq!(y.map(f64::to_bits), z.map(f64::to_bits));
        // And it solves the symmetric system of that triangle.
        for a in 0..4 {
            let row: f64 = (0..4).map(|b| m[a.max(b)][a.min(b)] * y[b]).sum();
            assert!((row - r[a]).abs() < 1e-12, "{a}: {row}");
        }
    }
}
