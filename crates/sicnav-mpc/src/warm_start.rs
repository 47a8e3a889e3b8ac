//! Warm start of the lower-level variables (sicnav-controller spec §1.10): along a given robot
//! trajectory the humans are rolled forward stage by stage, each with its own lower-level
//! ORCA QP solved directly ([`crate::lower_level`]), so that the KKT rows hold at the start;
//! `λ` come from the QP's duals, `ξ, ξ2` from its solution. With prediction samples the
//! weights and goals of each stage are updated from the rolled-out positions before the next
//! stage's QPs (§1.8), and the near rows' slacks start at their violations.

use crate::kkt::PA;
use crate::lower_level::solve_lower_level;
use crate::lower_level_ipm::solve_lower_level_ipm;
use crate::problem::{Layout, MpcProblem, NX};

/// Starting multipliers for the next solve from the previous solution's `y` (all rows, the
/// reported sign), shifted by one stage like its controls: the robot rows of stage `k`
/// (dynamics, speed changes, separations, walls: [`Layout::rows_per_stage`] each) take those
/// of stage `k + 1`, and the last stage keeps its own. Every other row (lower levels, weight
/// updates, near rows) starts at zero, as without a shift. `None` if `y` is not of `layout`.
pub(crate) fn shifted_robot_duals(layout: &Layout, y: &[f64]) -> Option<Vec<f64>> {
    if y.len() != layout.num_rows() || layout.horizon == 0 {
        return None;
    }
    let per = layout.rows_per_stage();
    let mut out = vec![0.0; y.len()];
    for k in 0..layout.horizon {
        let from = (k + 1).min(layout.horizon - 1);
        out[k * per..(k + 1) * per].copy_from_slice(&y[from * per..(from + 1) * per]);
    }
    Some(out)
}

/// A full start vector from controls: states by the exact dynamics, humans by their own
/// lower-level QPs (ORCA-KKT model), slacks at the rows' violations. Returns the vector
/// and the number of failed lower-level QPs.
pub(crate) fn start_from_controls(
    problem: &MpcProblem,
    controls: &[[f64; 2]],
) -> (Vec<f64>, usize) {
    let l = problem.layout();
    let dt = problem.config().dt;
    let mut z = vec![0.0; l.num_vars()];
    let mut x = problem.data().initial;
    for (k, u) in controls.iter().enumerate() {
        let (v, w) = (u[0], u[1]);
        let (sn, cs) = (w * dt).sin_cos();
        let s1 = x[2] * cs + x[3] * sn;
        let c1 = x[3] * cs - x[2] * sn;
        let next = [
            x[0] + dt * v * c1,
            x[1] + dt * v * s1,
            s1,
            c1,
            v,
            w,
            (v - x[4]) / dt,
            (w - x[5]) / dt,
        ];
        z[l.control(k)] = v;
        z[l.control(k) + 1] = w;
        z[l.state_after(k)..l.state_after(k) + NX].copy_from_slice(&next);
        x = next;
    }
    let failed = roll_out_humans(problem, &mut z);
    // Slacks: the row values (without slack) where positive, plus a margin.
    let h = problem.row_values_without_slacks(&z);
    let per = l.rows_per_stage();
    for k in 0..l.horizon {
        for i in 0..2 + l.humans + l.walls {
            z[l.slacks(k) + i] = h[k * per + NX + i].max(0.0) + 1e-3;
        }
    }
    (z, failed)
}

/// Fills `p_{i,k+1}, v_i, ξ_i, ξ2_i, λ_i` of every stage of `z` (whose robot states must
/// already be set). Returns the number of QPs that failed (their human keeps its velocity,
/// clipped to the speed limit, with zero multipliers).
pub(crate) fn roll_out_humans(problem: &MpcProblem, z: &mut [f64]) -> usize {
    let l = problem.layout();
    if !l.lower_level {
        return 0;
    }
    let p = *problem.kkt_params();
    let mut failed = 0;
    for (g, (group, inputs)) in problem.groups().iter().enumerate() {
        let (k, i) = (g / l.humans, g % l.humans);
        if i == 0 && k > 0 {
            // The goals of stage k follow from the humans' positions after stage k − 1.
            problem.fill_update(k, z);
        }
        let zl = problem.group_local(inputs, z);
        // The dense interior point first; Clarabel where it does not converge.
        let sol = solve_lower_level_ipm(group, &zl, &p)
            .or_else(|| solve_lower_level(group, &zl, &p))
            .unwrap_or_else(|| {
                failed += 1;
                let (vx, vy) = (zl[PA + 2], zl[PA + 3]);
                let speed = (vx * vx + vy * vy).sqrt();
                let f = if speed > p.v_max {
                    p.v_max / speed
                } else {
                    1.0
                };
                crate::lower_level::LowerLevelSolution {
                    v: [vx * f, vy * f],
                    xi: 0.0,
                    xi2: 0.0,
                    lambda: vec![0.0; l.shape().qp_lambdas()],
                }
            });
        let h = l.human(k, i);
        z[h] = zl[PA] + p.dt * sol.v[0];
        z[h + 1] = zl[PA + 1] + p.dt * sol.v[1];
        z[h + 2] = sol.v[0];
        z[h + 3] = sol.v[1];
        // The QP's (ξ, ξ2, λ_ξ, λ_ξ2) are eliminated from the transcription (crate::kkt).
        z[h + 4..h + 4 + l.lambdas()].copy_from_slice(&sol.lambda[..l.lambdas()]);
    }
    problem.fill_near_slacks(z);
    failed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::MpcConfig;
    use crate::test_support::{corridor_data, Rng};

    /// Row r of stage k gets the previous row r of stage k + 1 (the last stage its own),
    /// every row after the robot rows zero; another layout's vector gives none.
    #[test]
    fn robot_duals_shift_by_one_stage() {
        let config = MpcConfig::sicnav_cvg();
        let data = corridor_data(config.horizon, &mut Rng(3));
        let layout = Layout::of(&config, &data);
        let per = layout.rows_per_stage();
        let n = layout.num_rows();
        assert!(layout.lower_level && n > layout.horizon * per);
        let y: Vec<f64> = (0..n).map(|i| i as f64 + 1.0).collect();
        let out = shifted_robot_duals(&layout, &y).expect("same layout");
        for k in 0..layout.horizon {
            let from = (k + 1).min(layout.horizon - 1);
            for r in 0..per {
                assert_eq!(out[k * per + r], y[from * per + r], "stage {k} row {r}");
            }
        }
        assert!(out[layout.horizon * per..].iter().all(|&v| v == 0.0));
        assert!(shifted_robot_duals(&layout, &y[1..]).is_none());
    }
}
