//! Warm start of the lower-level variables (sicnav-controller spec §1.10): along a given robot
//! trajectory the humans are rolled forward stage by stage, each with its own lower-level
//! ORCA QP solved directly ([`crate::lower_level`]), so that the KKT rows hold at the start;
//! `λ` come from the QP's duals, `ξ, ξ2` from its solution. With prediction samples the
//! weights and goals of each stage are updated from the rolled-out positions before the next
//! stage's QPs (§1.8), and the near rows' slacks start at their violations.

use crate::kkt::PA;
use crate::lower_level::solve_lower_level;
use crate::lower_level_ipm::solve_lower_level_ipm;
use crate::problem::MpcProblem;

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
