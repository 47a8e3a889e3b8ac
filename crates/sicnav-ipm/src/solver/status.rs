//! Termination status, statistics and the solution returned by a solve.

use std::time::Duration;

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Status {
    /// Not solved yet.
    #[default]
    Unsolved,
    /// The optimality error is below `tol` and the unscaled tolerances hold.
    Solved,
    /// Stopped at an iterate satisfying the acceptable tolerances.
    SolvedToAcceptableLevel,
    /// The restoration phase converged to a point of (locally) minimal, nonzero infeasibility.
    LocallyInfeasible,
    /// The iterates diverge (`|x|` or `-f` beyond 1e20 while feasible): the problem looks
    /// unbounded.
    Unbounded,
    /// Iteration limit reached; the returned point is the best iterate.
    MaxIterations,
    /// Wall-clock deadline reached; the returned point is the best iterate.
    MaxTime,
    /// The line search and the restoration phase both failed to make progress.
    RestorationFailed,
    /// The step became too small to make progress (search direction negligible, not
    /// converged).
    StepTooSmall,
    /// A function evaluation returned NaN or ±∞ at the starting point (or at every trial point).
    InvalidNumber,
    /// The KKT matrix could not be factored even with maximal regularisation.
    NumericalError,
    /// Complementarity pairs could not be driven to zero within the outer iteration limit.
    ComplementarityNotSatisfied,
}

impl Status {
    /// `Solved` or `SolvedToAcceptableLevel`.
    pub fn is_solved(self) -> bool {
        matches!(self, Status::Solved | Status::SolvedToAcceptableLevel)
    }

    /// `LocallyInfeasible`.
    pub fn is_infeasible(self) -> bool {
        self == Status::LocallyInfeasible
    }

    /// A failure other than a limit (iterations, time).
    pub fn is_errored(self) -> bool {
        matches!(
            self,
            Status::RestorationFailed
                | Status::StepTooSmall
                | Status::InvalidNumber
                | Status::NumericalError
                | Status::ComplementarityNotSatisfied
        )
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self {
            Status::Unsolved => "unsolved",
            Status::Solved => "solved",
            Status::SolvedToAcceptableLevel => "solved (acceptable)",
            Status::LocallyInfeasible => "infeasible",
            Status::Unbounded => "unbounded",
            Status::MaxIterations => "iteration limit",
            Status::MaxTime => "time limit",
            Status::RestorationFailed => "restoration failed",
            Status::StepTooSmall => "step too small",
            Status::InvalidNumber => "invalid number",
            Status::NumericalError => "numerical error",
            Status::ComplementarityNotSatisfied => "complementarity not satisfied",
        };
        f.write_str(s)
    }
}

/// Time spent in each phase of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Whole solve.
    pub total: Duration,
    /// Objective, gradient, constraint and Jacobian evaluations.
    pub function_evals: Duration,
    /// Hessian evaluations.
    pub hessian_evals: Duration,
    /// KKT factorisations (all inertia-correction attempts).
    pub factorization: Duration,
    /// KKT back-solves.
    pub linear_solves: Duration,
    /// Evaluations at the line search's trial points (objective, constraints, `θ` and the
    /// barrier function; the second-order corrections' trial points included); the objective
    /// and constraint evaluations in it are also counted in `function_evals`.
    pub line_search: Duration,
}

/// Statistics of a solve.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Info {
    /// The termination status.
    pub status: Status,
    /// Interior-point iterations (including restoration-phase iterations).
    pub iterations: usize,
    /// Iterations spent in the restoration phase.
    pub restoration_iterations: usize,
    /// Outer complementarity solves (0 without complementarity pairs; the branch polish's
    /// runs count too).
    pub mpcc_outer: usize,
    /// Pair sides the branch polish held at their bounds in the run that produced this
    /// solution ([`Settings::mpcc_polish_after`](crate::Settings::mpcc_polish_after); 0
    /// when that run was not a polish run, or a polish run that found no pair clearly on a
    /// branch).
    pub mpcc_polish_fixed: usize,
    /// Final objective value (as the problem states it, before scaling).
    pub objective: f64,
    /// Final unscaled constraint violation `max_i dist(c_i(x), [c_L, c_U])`.
    pub constraint_violation: f64,
    /// Final unscaled dual infeasibility `‖∇f + Jᵀy − z_L + z_U‖∞` (for a maximisation
    /// `‖∇f + Jᵀy + z_L − z_U‖∞`; with complementarity pairs, of the last smoothed problem).
    pub dual_infeasibility: f64,
    /// Final unscaled complementarity (`μ = 0`).
    pub complementarity: f64,
    /// Final scaled overall optimality error.
    pub kkt_error: f64,
    /// Final complementarity-pair violation `max_k min(a_k, b_k)` (0 without pairs).
    pub complementarity_pairs: f64,
    /// Final barrier parameter.
    pub mu: f64,
    /// Number of KKT factorisations.
    pub factorizations: usize,
    /// Number of objective evaluations.
    pub objective_evals: usize,
    /// Trial points evaluated by the line search and the second-order corrections.
    pub trial_points: usize,
    /// Name of the KKT backend used.
    pub linear_solver: &'static str,
    /// Phase timings.
    pub timings: Timings,
}

/// One line of the optional iteration log.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IterationRecord {
    /// Iteration number.
    pub iter: usize,
    /// Objective (unscaled).
    pub objective: f64,
    /// Scaled constraint violation (max norm).
    pub inf_pr: f64,
    /// Scaled dual infeasibility (max norm).
    pub inf_du: f64,
    /// Barrier parameter.
    pub mu: f64,
    /// Max norm of the primal step.
    pub step_norm: f64,
    /// Inertia-correction regularisation `δ_w` used.
    pub regularization: f64,
    /// Dual step length.
    pub alpha_dual: f64,
    /// Primal step length.
    pub alpha_primal: f64,
    /// Backtracking steps in the line search.
    pub line_search_trials: usize,
    /// Whether this iteration was in the restoration phase.
    pub restoration: bool,
}

/// The result of a solve: status and statistics, primal and dual values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Solution {
    /// Status and statistics.
    pub info: Info,
    /// Primal variables `x` (length `n`).
    pub x: Vec<f64>,
    /// Constraint multipliers `y` (length `m`), sign convention of `L = f + yᵀc` (also for a
    /// maximisation, with or without complementarity pairs; then `∇f + Jᵀy + z_L − z_U = 0`).
    pub y: Vec<f64>,
    /// Lower-bound multipliers `z_L ≥ 0` (0 where no finite lower bound).
    pub z_lower: Vec<f64>,
    /// Upper-bound multipliers `z_U ≥ 0` (0 where no finite upper bound).
    pub z_upper: Vec<f64>,
    /// Constraint values `c(x)`.
    pub constraints: Vec<f64>,
    /// The iteration log (empty unless requested with
    /// [`Solver::set_record_iterations`](crate::solver::Solver::set_record_iterations)).
    pub log: Vec<IterationRecord>,
}

impl Solution {
    /// The status.
    pub fn status(&self) -> Status {
        self.info.status
    }
}
