//! The cold start of the bilevel MPC ([`ColdStart::SingleLevel`](crate::ColdStart)): without a
//! previous plan to shift, the robot's controls come from the single-level MPC of the same
//! horizon, cost and constraints with constant-velocity humans (the MPC-CVMM problem, §1.13),
//! itself started from the ORCA-robot rollout. Its plan already respects the robot's rows and
//! the cost's trade-offs, which the ORCA rollout does not; the humans are then rolled out along
//! it with their own lower-level QPs as for any start ([`crate::warm_start`]).
//!
//! Measured on 2026-12-24 (docs/mpc.md): at `N = 8` the first solve of the SICNav-CVG corridor
//! episodes ends at the iteration limit in 5 of 40 episodes instead of 20.

use sicnav_ipm::{Settings, Solver};

use crate::config::{GoalModel, HumanModel, MpcConfig};
use crate::planner::{prime_solver, usable_status};
use crate::problem::{Layout, MpcData, MpcProblem};
use crate::warm_start::start_from_controls;

/// The single-level problem of a bilevel configuration and its solver (kept between episodes,
/// rebuilt when the layout changes).
#[derive(Debug)]
pub(crate) struct SingleLevelStart {
    config: MpcConfig,
    solver: Option<Solver<MpcProblem>>,
}

/// What one single-level solve gave.
#[derive(Debug, Clone)]
pub(crate) struct SingleLevelPlan {
    /// The plan's controls `(v_k, ω_k)`, `k = 0..N−1`.
    pub controls: Vec<[f64; 2]>,
    /// Its interior-point iterations.
    pub iterations: usize,
}

impl SingleLevelStart {
    /// The single-level version of `config`: constant-velocity humans with CVG goals (no
    /// samples), everything else the same.
    pub(crate) fn new(config: &MpcConfig) -> Self {
        let mut config = config.clone();
        config.human_model = HumanModel::ConstantVelocity;
        config.goals = GoalModel::Cvg;
        SingleLevelStart {
            config,
            solver: None,
        }
    }

    /// Forgets the solver's history (as at a planner reset).
    pub(crate) fn forget_history(&mut self) {
        if let Some(s) = self.solver.as_mut() {
            s.forget_history();
        }
    }

    /// Solves the single-level MPC on `data` (constant-velocity predictions; samples are
    /// ignored) from `rollout`'s controls, with `settings` (the planner's, whose deadline it
    /// shares). Returns the plan if the solve ends solved, acceptable or at a limit with finite
    /// values and its rows violated by at most `max_violation`; `None` otherwise (the caller
    /// keeps `rollout`).
    pub(crate) fn solve(
        &mut self,
        mut data: MpcData,
        rollout: &[[f64; 2]],
        settings: Settings,
        max_violation: f64,
    ) -> Option<SingleLevelPlan> {
        data.samples = None;
        let layout = Layout::of(&self.config, &data);
        if rollout.len() != layout.horizon {
            return None;
        }
        match self.solver.as_mut() {
            Some(s) if s.problem().layout() == layout => s.problem_mut().set_data(data),
            _ => {
                let problem = MpcProblem::new(&self.config, data);
                self.solver = Some(Solver::new(problem, settings.clone()).ok()?);
            }
        }
        let solver = self.solver.as_mut()?;
        let (start, _) = start_from_controls(solver.problem(), rollout);
        prime_solver(solver, start, None, settings, &self.config.solver).ok()?;
        let sol = solver.solve().ok()?;
        let problem = solver.problem();
        if !usable_status(sol.status())
            || !sol.x.iter().all(|v| v.is_finite())
            || problem.max_violation(&sol.x) > max_violation
        {
            return None;
        }
        let controls = (0..layout.horizon)
            .map(|k| [sol.x[layout.control(k)], sol.x[layout.control(k) + 1]])
            .collect();
        Some(SingleLevelPlan {
            controls,
            iterations: sol.info.iterations,
        })
    }
}
