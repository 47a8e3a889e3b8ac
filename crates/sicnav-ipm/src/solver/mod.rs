//! The primal-dual interior-point solver.
//!
//! Problem (see [`Nlp`]):
//!
//! ```text
//! min f(x)   s.t.   c_L ≤ c(x) ≤ c_U,   x_L ≤ x ≤ x_U,   0 ≤ a_k ⊥ b_k ≥ 0
//! ```
//!
//! Method (Wächter & Biegler 2006): inequality rows get slacks `s`, bounds a logarithmic
//! barrier `μ`; each iteration solves the primal-dual Newton system in the reduced form of
//! [`kkt`] (eq. 13), corrects the inertia of the matrix (Algorithm IC), cuts the step by the
//! fraction-to-the-boundary rule (eq. 15) and accepts it with the filter line search (§2.3,
//! with second-order corrections); a feasibility-restoration phase (§3.3) takes over when the
//! line search fails. The barrier parameter follows the monotone rule (eq. 7) or an adaptive
//! one ([`BarrierStrategy`]). Complementarity pairs are handled by an ℓ1 penalty or by
//! Scholtes' relaxation over a short sequence of warm-started solves ([`MpccStrategy`]).
//!
//! ```
//! use sicnav_ipm::solver::{Solver, Settings, Status};
//! use sicnav_ipm::NlProblem;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // hs071 in .nl form is in the shared data; here a tiny problem as text:
//! // min (x0 - 1)² + (x1 - 2)²  s.t.  x0 + x1 ≤ 1
//! let text = "g3 1 1 0\n 2 1 1 0 0\n 0 1\n 0 0\n 0 2 0\n 0 0 0 1\n 0 0 0 0 0\n 2 2\n 0 0\n 0 0 0 0 0\n\
//! C0\nn0\nO0 0\no0\no5\no0\nv0\nn-1\nn2\no5\no0\nv1\nn-2\nn2\nr\n1 1\nb\n3\n3\nk1\n1\nJ0 2\n0 1\n1 1\nG0 2\n0 0\n1 0\n";
//! let problem = NlProblem::parse(text)?;
//! let mut solver = Solver::new(problem, Settings::default())?;
//! let solution = solver.solve()?;
//! assert_eq!(solution.status(), Status::Solved);
//! assert!((solution.x[0] - 0.0).abs() < 1e-6 && (solution.x[1] - 1.0).abs() < 1e-6);
//! # Ok(())
//! # }
//! ```

mod core;
mod filter;
mod iterate;
pub mod kkt;
mod mpcc;
mod nlp;
mod problem_data;
mod restoration;
mod settings;
mod status;

use std::time::Instant;

use crate::check::NlpCallbacks;

pub use mpcc::complementarity_violation;
pub use nlp::{ComplementarityPair, ComplementaritySide, MixedComplementarity, Nlp};
pub use settings::{
    BarrierStrategy, LinearSolver, MpccStrategy, Settings, SettingsBuilder, SettingsError,
};
pub use status::{Info, IterationRecord, Solution, Status, Timings};

use self::core::{Algorithm, Outcome, Perturbation, StartPoint};
use kkt::{DenseLdl, KktBackend, KktError, KktPattern, SparseLdl};
use mpcc::{MpccNlp, MpccStructure};
use problem_data::Kind;
use problem_data::ProblemData;
use restoration::RestorationKkt;

/// Errors in the input of a solve (numerical trouble is a [`Status`], not an error).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolverError {
    /// A setting is out of range.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// A sparsity pattern is inconsistent with the dimensions.
    #[error(transparent)]
    Pattern(#[from] KktError),
    /// Lower bound above upper bound, NaN, or an infinite bound on the wrong side.
    #[error("{what} {index}: invalid bounds [{lower}, {upper}]")]
    Bounds {
        /// `"variable"` or `"constraint"`.
        what: &'static str,
        /// Which one.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A warm-start vector has the wrong length.
    #[error("warm start: {what} has length {found}, expected {expected}")]
    WarmStartLength {
        /// Which vector.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The problem's dimension.
        expected: usize,
    },
    /// A complementarity pair refers to a variable or row that does not exist, or to a side
    /// without exactly one finite bound.
    #[error("complementarity pair {index}: {why}")]
    Complementarity {
        /// Which pair.
        index: usize,
        /// What is wrong.
        why: String,
    },
}

/// A warm start: primal and (optionally) dual values from an earlier solve.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WarmStart {
    /// Primal point (length `n`).
    pub x: Vec<f64>,
    /// Constraint multipliers (length `m`), if known.
    pub y: Option<Vec<f64>>,
    /// Lower-bound multipliers (length `n`), if known.
    pub z_lower: Option<Vec<f64>>,
    /// Upper-bound multipliers (length `n`), if known.
    pub z_upper: Option<Vec<f64>>,
    /// Initial barrier parameter for this start (small values suit a good start).
    pub mu: Option<f64>,
    /// Relative bound push for this start.
    pub bound_push: Option<f64>,
}

impl WarmStart {
    /// Primal and dual values of a solution, with `μ = 1e-4` and bound push `1e-4`.
    pub fn from_solution(s: &Solution) -> Self {
        WarmStart {
            x: s.x.clone(),
            y: Some(s.y.clone()),
            z_lower: Some(s.z_lower.clone()),
            z_upper: Some(s.z_upper.clone()),
            mu: Some(1e-4),
            bound_push: Some(1e-4),
        }
    }
}

fn make_backend(
    pattern: &KktPattern,
    settings: &Settings,
) -> Result<Box<dyn KktBackend>, KktError> {
    let dim = pattern.n + pattern.m;
    let dense = match settings.linear_solver {
        LinearSolver::Dense => true,
        LinearSolver::Sparse => false,
        LinearSolver::Auto => dim <= settings.dense_threshold,
    };
    Ok(if dense {
        Box::new(DenseLdl::new(pattern)?)
    } else {
        Box::new(SparseLdl::with_ordering(pattern, settings.sparse_ordering)?)
    })
}

/// The validated KKT structure of `problem`, or of its complementarity wrapper (whose
/// structure is returned too, for the first solve).
fn build_pattern(
    problem: &dyn Nlp,
    pairs: &[ComplementarityPair],
    mixed: &[MixedComplementarity],
    mpcc: MpccStrategy,
    lift: bool,
) -> Result<(KktPattern, Option<MpccStructure>), SolverError> {
    let (pattern, structure) = if pairs.is_empty() && mixed.is_empty() {
        let (jr, jc) = problem.jacobian_structure();
        let (hr, hc) = problem.hessian_structure();
        let pattern = KktPattern {
            n: problem.num_vars(),
            m: problem.num_cons(),
            hess_rows: hr,
            hess_cols: hc,
            jac_rows: jr,
            jac_cols: jc,
        };
        (pattern, None)
    } else {
        // The structure does not depend on the penalty / relaxation parameter.
        let st = MpccStructure::new(problem, pairs, mixed, lift)?;
        let w = MpccNlp::new(problem, &st, mpcc, 1.0);
        let (jr, jc) = w.jacobian_structure();
        let (hr, hc) = w.hessian_structure();
        let pattern = KktPattern {
            n: w.num_vars(),
            m: w.num_cons(),
            hess_rows: hr,
            hess_cols: hc,
            jac_rows: jr,
            jac_cols: jc,
        };
        (pattern, Some(st))
    };
    kkt::validate_pattern(&pattern)?;
    Ok((pattern, structure))
}

/// The interior-point solver, built once per problem structure and solved any number of
/// times (with changed data and warm starts).
pub struct Solver<P: Nlp> {
    problem: P,
    settings: Settings,
    pairs: Vec<ComplementarityPair>,
    mixed: Vec<MixedComplementarity>,
    kkt: Box<dyn KktBackend>,
    /// The validated structure `kkt` was built for (the problem's, or its MPCC wrapper's);
    /// every solve uses it rather than asking the problem again.
    pattern: KktPattern,
    /// The complementarity strategy and side lifting `pattern` was built for (relaxation adds
    /// rows, lifting variables).
    pattern_mpcc: (MpccStrategy, bool),
    /// The structure of the MPCC wrapper, kept across solves while the bounds stay the same.
    mpcc_structure: Option<MpccStructure>,
    warm: Option<WarmStart>,
    record: bool,
    /// The last run's first successful inertia correction (with `perturbation_memory`, the
    /// next run starts there).
    perturbation: Option<Perturbation>,
    /// The restoration phase's KKT backend, kept from one restoration phase to the next.
    restoration_kkt: RestorationKkt,
}

impl<P: Nlp> std::fmt::Debug for Solver<P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solver")
            .field("n", &self.problem.num_vars())
            .field("m", &self.problem.num_cons())
            .field("pairs", &self.pairs.len())
            .field("linear_solver", &self.kkt.name())
            .finish_non_exhaustive()
    }
}

impl<P: Nlp> Solver<P> {
    /// Checks the settings and the sparsity patterns and sets up the KKT solver (its symbolic
    /// analysis is done here, once).
    ///
    /// # Errors
    /// [`SolverError::Settings`], [`SolverError::Pattern`], [`SolverError::Complementarity`].
    pub fn new(problem: P, settings: Settings) -> Result<Self, SolverError> {
        settings.validate()?;
        let pairs = problem.complementarity_pairs();
        let mixed = problem.mixed_complementarity();
        let (pattern, mpcc_structure) = build_pattern(
            &problem,
            &pairs,
            &mixed,
            settings.mpcc,
            settings.mpcc_lift_sides,
        )?;
        let kkt = make_backend(&pattern, &settings)?;
        Ok(Solver {
            pattern_mpcc: (settings.mpcc, settings.mpcc_lift_sides),
            problem,
            settings,
            pairs,
            mixed,
            kkt,
            pattern,
            mpcc_structure,
            warm: None,
            record: false,
            perturbation: None,
            restoration_kkt: RestorationKkt::default(),
        })
    }

    /// The problem.
    pub fn problem(&self) -> &P {
        &self.problem
    }

    /// The problem, to change its data before the next solve (not its sparsity patterns).
    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.problem
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replaces the settings (the linear solver choice stays that of construction; a changed
    /// complementarity strategy rebuilds the KKT solver at the next solve).
    ///
    /// # Errors
    /// [`SettingsError`] if a field is out of range.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), SettingsError> {
        settings.validate()?;
        self.settings = settings;
        Ok(())
    }

    /// Forgets what earlier solves left for the next one (the inertia-correction memory of
    /// [`Settings::perturbation_memory`] and a warm start not yet used), keeping the symbolic
    /// analysis: the next solve runs exactly as that of a new `Solver` with the same problem
    /// and settings, without repeating the ordering and the analysis (for a caller that starts
    /// a new, independent sequence of solves, such as a planner at the start of an episode).
    pub fn forget_history(&mut self) {
        self.perturbation = None;
        self.warm = None;
    }

    /// Keep a per-iteration log in [`Solution::log`].
    pub fn set_record_iterations(&mut self, record: bool) {
        self.record = record;
    }

    /// Starts the next solve from this point (used once, then cleared).
    ///
    /// # Errors
    /// [`SolverError::WarmStartLength`] for vectors of the wrong length.
    pub fn set_warm_start(&mut self, warm: WarmStart) -> Result<(), SolverError> {
        let (n, m) = (self.problem.num_vars(), self.problem.num_cons());
        let check = |what, v: Option<&Vec<f64>>, expected| match v {
            Some(v) if v.len() != expected => Err(SolverError::WarmStartLength {
                what,
                found: v.len(),
                expected,
            }),
            _ => Ok(()),
        };
        check("x", Some(&warm.x), n)?;
        check("y", warm.y.as_ref(), m)?;
        check("z_lower", warm.z_lower.as_ref(), n)?;
        check("z_upper", warm.z_upper.as_ref(), n)?;
        self.warm = Some(warm);
        Ok(())
    }

    /// Solves the problem.
    ///
    /// # Errors
    /// Only for invalid input ([`SolverError::Bounds`], [`SolverError::Complementarity`]);
    /// every numerical outcome is a [`Status`] in the returned [`Solution`].
    pub fn solve(&mut self) -> Result<Solution, SolverError> {
        let t0 = Instant::now();
        let deadline = self.settings.time_limit.map(|d| t0 + d);
        let (n, m) = (self.problem.num_vars(), self.problem.num_cons());
        let wanted = (self.settings.mpcc, self.settings.mpcc_lift_sides);
        if self.pattern_mpcc != wanted && !(self.pairs.is_empty() && self.mixed.is_empty()) {
            // The relaxation has rows the penalty has not, lifting has variables the
            // unlifted wrapper has not: new structure, new backend.
            let (pattern, structure) =
                build_pattern(&self.problem, &self.pairs, &self.mixed, wanted.0, wanted.1)?;
            self.kkt = make_backend(&pattern, &self.settings)?;
            self.pattern = pattern;
            self.mpcc_structure = structure;
            self.pattern_mpcc = wanted;
            self.perturbation = None;
        }
        let warm = self.warm.take();
        let mut start = match &warm {
            Some(w) => StartPoint {
                x: Some(w.x.clone()),
                y: w.y.clone(),
                zl: w.z_lower.clone(),
                zu: w.z_upper.clone(),
                s: None,
                mu: w.mu,
                bound_push: w.bound_push,
                perturbation: None,
            },
            None => StartPoint::default(),
        };
        start.perturbation = self.perturbation;
        let mut solution = if self.pairs.is_empty() && self.mixed.is_empty() {
            let nlp: &dyn Nlp = &self.problem;
            let (out, data_stats) = run_once(
                nlp,
                &self.pattern,
                &self.settings,
                self.kkt.as_mut(),
                &mut self.restoration_kkt,
                &start,
                self.record,
                deadline,
            )?;
            self.perturbation = out.first_perturbation.or(self.perturbation);
            finish(nlp, &self.pattern, out, data_stats, n, m, 0, 0.0)
        } else {
            // Outer loop over the penalty / relaxation parameter.
            let mut param = match self.settings.mpcc {
                MpccStrategy::Penalty => self.settings.mpcc_init,
                MpccStrategy::Relaxation => self.settings.mpcc_relax_init,
            };
            // The wrapper minimises `−f` of a maximisation as a minimisation, so its `y` is
            // the negative of the reported one (`L = f + yᵀc`); `z` keep their sign.
            let y_sign = if self.problem.maximize() { -1.0 } else { 1.0 };
            if let Some(y) = start.y.as_mut() {
                y.iter_mut().for_each(|v| *v *= y_sign);
            }
            // Reused while the bounds stay the same; put back after the outer loop.
            let structure = match self.mpcc_structure.take() {
                Some(s) if s.matches(&self.problem, self.settings.mpcc_lift_sides) => s,
                _ => MpccStructure::new(
                    &self.problem,
                    &self.pairs,
                    &self.mixed,
                    self.settings.mpcc_lift_sides,
                )?,
            };
            let mut total: Option<Solution> = None;
            let mut outer = 0;
            let polish_on =
                self.settings.mpcc_polish_after > 0 && self.settings.mpcc == MpccStrategy::Penalty;
            let mut polish = Polish::NotStarted;
            let solution = loop {
                outer += 1;
                let fixed = match &polish {
                    Polish::Active { fixed, .. } => fixed.clone(),
                    _ => Vec::new(),
                };
                let w = MpccNlp::new(&self.problem, &structure, self.settings.mpcc, param)
                    .with_fixed(fixed);
                let (nw, mw) = (w.num_vars(), w.num_cons());
                // The wrapper may have more variables (mixed splits) and rows (relaxation).
                if let Some(x) = start.x.as_mut() {
                    w.extend_point(x);
                }
                if let Some(y) = start.y.as_mut() {
                    y.resize(mw, 0.0);
                }
                for z in [start.zl.as_mut(), start.zu.as_mut()].into_iter().flatten() {
                    z.resize(nw, 0.0);
                }
                if outer == 1
                    && self.settings.mpcc_pair_duals
                    && self.settings.mpcc == MpccStrategy::Penalty
                {
                    let x = match &start.x {
                        Some(x) => x.clone(),
                        None => {
                            let mut x = vec![0.0; n];
                            self.problem.initial_point(&mut x);
                            w.extend_point(&mut x);
                            x
                        }
                    };
                    let push = start.bound_push.unwrap_or(self.settings.bound_push);
                    let y = start.y.get_or_insert_with(|| vec![0.0; mw]);
                    let zl = start.zl.get_or_insert_with(|| vec![0.0; nw]);
                    let zu = start.zu.get_or_insert_with(|| vec![0.0; nw]);
                    w.add_pair_duals(&x, push, y, zl, zu);
                }
                // `max_iter` bounds the iterations of the whole solve, over all outer solves.
                let used = total.as_ref().map_or(0, |t| t.info.iterations);
                let mut run_settings = self.settings.clone();
                run_settings.max_iter = self.settings.max_iter.saturating_sub(used).max(1);
                if polish_on {
                    let budget = match polish {
                        Polish::NotStarted => self.settings.mpcc_polish_after,
                        Polish::Active { .. } => self.settings.mpcc_polish_iter,
                        Polish::Abandoned => usize::MAX,
                    };
                    run_settings.max_iter = run_settings.max_iter.min(budget);
                }
                let (out, stats) = run_once(
                    &w,
                    &self.pattern,
                    &run_settings,
                    self.kkt.as_mut(),
                    &mut self.restoration_kkt,
                    &start,
                    self.record,
                    deadline,
                )?;
                // The polish's runs, with fixed sides and fewer indefinite penalty blocks, do
                // not set the inertia-correction memory for the next solve.
                if !matches!(polish, Polish::Active { .. }) {
                    self.perturbation = out.first_perturbation.or(self.perturbation);
                }
                let full = finish(&w, &self.pattern, out, stats, nw, mw, outer, 0.0);
                let mut sol = full.clone();
                if let Polish::Active { fixed, .. } = &polish {
                    sol.info.mpcc_polish_fixed = fixed.len();
                }
                sol.x.truncate(n);
                sol.z_lower.truncate(n);
                sol.z_upper.truncate(n);
                sol.y.truncate(m);
                sol.y.iter_mut().for_each(|v| *v *= y_sign);
                let viol =
                    complementarity_violation(&self.problem, &self.pairs, &self.mixed, &sol.x);
                sol.info.complementarity_pairs = viol;
                sol.constraints = vec![0.0; m];
                self.problem.constraints(&sol.x, &mut sol.constraints);
                sol.info.objective = self.problem.objective(&sol.x);
                if let Some(prev) = &total {
                    sol.info.iterations += prev.info.iterations;
                    sol.info.restoration_iterations += prev.info.restoration_iterations;
                    sol.info.factorizations += prev.info.factorizations;
                    sol.info.objective_evals += prev.info.objective_evals;
                    sol.info.trial_points += prev.info.trial_points;
                    let mut log = prev.log.clone();
                    log.extend(sol.log.drain(..));
                    sol.log = log;
                    let t = &mut sol.info.timings;
                    t.function_evals += prev.info.timings.function_evals;
                    t.hessian_evals += prev.info.timings.hessian_evals;
                    t.factorization += prev.info.timings.factorization;
                    t.linear_solves += prev.info.timings.linear_solves;
                    t.line_search += prev.info.timings.line_search;
                }
                let done_ok = sol.info.status.is_solved() && viol <= self.settings.mpcc_tol;
                if polish_on
                    && !done_ok
                    && sol.info.iterations < self.settings.max_iter
                    && full.x.iter().all(|v| v.is_finite())
                    && outer < self.settings.mpcc_max_outer.max(1)
                {
                    let (ratio, threshold) = (
                        self.settings.mpcc_polish_ratio,
                        self.settings.mpcc_polish_threshold,
                    );
                    let mu = self.settings.mpcc_polish_mu;
                    let next = match &mut polish {
                        // Start the polish on the branches the iterate is clearly on.
                        Polish::NotStarted => {
                            let fixed = w.branch_fixes(&full.x, ratio, threshold, &[]);
                            let st = restart_point(&full, &fixed, mu, self.perturbation);
                            polish = Polish::Active {
                                fixed,
                                from: Box::new(full.clone()),
                                param,
                            };
                            Some(st)
                        }
                        // A polish run solved, but the free pairs' complementarity is not
                        // met: a larger penalty, and the pairs now clearly on a branch fixed.
                        Polish::Active { fixed, .. } if sol.info.status.is_solved() => {
                            param *= self.settings.mpcc_factor;
                            let more = w.branch_fixes(&full.x, ratio, threshold, fixed);
                            fixed.extend(more);
                            Some(restart_point(&full, fixed, mu, self.perturbation))
                        }
                        // A polish run without a solution: back to the penalty where the
                        // polish started, or the end of the solve.
                        Polish::Active {
                            from, param: p0, ..
                        } if self.settings.mpcc_polish_resume => {
                            param = *p0;
                            let mu = from.info.mu.clamp(1e-6, 1e-2);
                            let st = restart_point(from, &[], mu, self.perturbation);
                            polish = Polish::Abandoned;
                            Some(st)
                        }
                        Polish::Active { .. } | Polish::Abandoned => None,
                    };
                    if let Some(st) = next {
                        start = st;
                        total = Some(sol);
                        continue;
                    }
                }
                let stop = done_ok
                    || !sol.info.status.is_solved()
                    || outer >= self.settings.mpcc_max_outer.max(1)
                    || sol.info.iterations >= self.settings.max_iter;
                if stop {
                    if !done_ok && sol.info.status.is_solved() {
                        sol.info.status = Status::ComplementarityNotSatisfied;
                    }
                    break sol;
                }
                start = restart_point(
                    &full,
                    &[],
                    (full.info.mu * 10.0).clamp(1e-6, 1e-2),
                    self.perturbation,
                );
                match self.settings.mpcc {
                    MpccStrategy::Penalty => param *= self.settings.mpcc_factor,
                    MpccStrategy::Relaxation => {
                        param = (param / self.settings.mpcc_factor).min(param.powf(1.5))
                    }
                }
                total = Some(sol);
            };
            self.mpcc_structure = Some(structure);
            solution
        };
        solution.info.timings.total = t0.elapsed();
        solution.info.linear_solver = self.kkt.name();
        Ok(solution)
    }
}

/// Where a penalty solve stands with the branch polish ([`Settings::mpcc_polish_after`]).
enum Polish {
    NotStarted,
    /// Polishing with these sides fixed; `from` is the penalty run's solution the polish
    /// started from, and `param` the penalty then.
    Active {
        fixed: Vec<(usize, f64)>,
        from: Box<Solution>,
        param: f64,
    },
    /// Given up (a polish run without a solution): the plain penalty from there on.
    Abandoned,
}

/// The warm start of the next outer run from a run's full (wrapper-sized) solution: its
/// point with the `fixed` variables at their values (the branch polish's), its multipliers,
/// the barrier parameter `mu`, bound push 1e-6 and the inertia-correction memory.
fn restart_point(
    full: &Solution,
    fixed: &[(usize, f64)],
    mu: f64,
    perturbation: Option<Perturbation>,
) -> StartPoint {
    let mut x = full.x.clone();
    for &(j, v) in fixed {
        x[j] = v;
    }
    StartPoint {
        x: Some(x),
        y: Some(full.y.clone()),
        zl: Some(full.z_lower.clone()),
        zu: Some(full.z_upper.clone()),
        s: None,
        mu: Some(mu),
        bound_push: Some(1e-6),
        perturbation,
    }
}

/// One interior-point run on `nlp`, whose structure is `pattern` (that of `kkt`); a
/// restoration phase factors with the backend kept in `restoration_kkt`.
#[allow(clippy::too_many_arguments)]
fn run_once(
    nlp: &dyn Nlp,
    pattern: &KktPattern,
    settings: &Settings,
    kkt: &mut dyn KktBackend,
    restoration_kkt: &mut RestorationKkt,
    start: &StartPoint,
    record: bool,
    deadline: Option<Instant>,
) -> Result<(Outcome, DataStats), SolverError> {
    let mut data = ProblemData::new(nlp, pattern, settings).map_err(|e| SolverError::Bounds {
        what: e.what,
        index: e.index,
        lower: e.lower,
        upper: e.upper,
    })?;
    let mut out = Algorithm::new(&mut data, settings, kkt, record, deadline)
        .with_restoration_kkt(restoration_kkt)
        .run(start, None);
    // Honour the original variable bounds (the iteration works with relaxed ones).
    for j in 0..data.n {
        out.it.x[j] = out.it.x[j].max(data.xl0[j]).min(data.xu0[j]);
    }
    let mut constraints = vec![0.0; data.m];
    nlp.constraints(&out.it.x[..data.n], &mut constraints);
    // Violation of the original (unrelaxed, unscaled) row bounds; x is inside its bounds.
    let mut violation = 0.0f64;
    for (i, &c) in constraints.iter().enumerate() {
        if data.ckind[i] != Kind::Free {
            violation = violation.max(data.cl0[i] - c).max(c - data.cu0[i]);
        }
    }
    let stats = DataStats {
        obj_scale: data.obj_scale,
        con_scale: data.con_scale.clone(),
        violation,
        constraints,
        evals: data.stats,
    };
    Ok((out, stats))
}

struct DataStats {
    obj_scale: f64,
    con_scale: Vec<f64>,
    violation: f64,
    /// `c(x)` at the returned point.
    constraints: Vec<f64>,
    evals: problem_data::EvalStats,
}

/// Unscales the outcome into a [`Solution`].
#[allow(clippy::too_many_arguments)]
fn finish(
    nlp: &dyn Nlp,
    pattern: &KktPattern,
    out: Outcome,
    st: DataStats,
    n: usize,
    m: usize,
    outer: usize,
    pair_viol: f64,
) -> Solution {
    let it = &out.it;
    let os = st.obj_scale;
    let x = it.x[..n].to_vec();
    let y: Vec<f64> = (0..m).map(|i| it.y[i] * st.con_scale[i] / os).collect();
    let z_lower: Vec<f64> = it.zl[..n].iter().map(|z| z / os.abs()).collect();
    let z_upper: Vec<f64> = it.zu[..n].iter().map(|z| z / os.abs()).collect();
    let constraints = st.constraints;
    let mut g = vec![0.0; n];
    nlp.gradient(&x, &mut g);
    // Stationarity of the problem the iteration minimised (`−f` for a maximisation):
    // `sign·(∇f + Jᵀy) − z_L + z_U = 0`.
    let sign = if nlp.maximize() { -1.0 } else { 1.0 };
    let (jr, jc) = (&pattern.jac_rows, &pattern.jac_cols);
    let mut jv = vec![0.0; jr.len()];
    nlp.jacobian_values(&x, &mut jv);
    let mut r = g;
    for (k, (&row, &col)) in jr.iter().zip(jc).enumerate() {
        r[col] += jv[k] * y[row];
    }
    r.iter_mut().for_each(|v| *v *= sign);
    let mut lower = vec![0.0; n];
    let mut upper = vec![0.0; n];
    nlp.variable_bounds(&mut lower, &mut upper);
    let mut dual = 0.0f64;
    let mut compl = 0.0f64;
    for j in 0..n {
        if lower[j] == upper[j] {
            continue;
        }
        dual = dual.max((r[j] - z_lower[j] + z_upper[j]).abs());
        if lower[j].is_finite() {
            compl = compl.max(((x[j] - lower[j]) * z_lower[j]).abs());
        }
        if upper[j].is_finite() {
            compl = compl.max(((upper[j] - x[j]) * z_upper[j]).abs());
        }
    }
    let info = Info {
        status: out.status,
        iterations: out.iterations,
        restoration_iterations: out.restoration_iterations,
        mpcc_outer: outer,
        mpcc_polish_fixed: 0,
        objective: nlp.objective(&x),
        constraint_violation: st.violation,
        dual_infeasibility: dual,
        complementarity: compl,
        kkt_error: out.kkt_error,
        complementarity_pairs: pair_viol,
        mu: out.mu,
        factorizations: out.factorizations,
        objective_evals: st.evals.objective_evals,
        trial_points: out.trial_points,
        linear_solver: "",
        timings: Timings {
            total: Default::default(),
            function_evals: st.evals.function_time,
            hessian_evals: st.evals.hessian_time,
            factorization: out.factor_time,
            linear_solves: out.solve_time,
            line_search: out.line_search_time,
        },
    };
    Solution {
        info,
        x,
        y,
        z_lower,
        z_upper,
        constraints,
        log: out.log,
    }
}
