//! End-to-end behaviour of the interior-point solver on small problems with known answers:
//! statuses (solved, infeasible, unbounded, invalid numbers, limits), warm starts, settings
//! and input validation, maximisation, fixed variables, complementarity strategies.

use std::time::Duration;

use sicnav_ipm::solver::kkt::KktError;
use sicnav_ipm::solver::MixedComplementarity;
use sicnav_ipm::{
    ComplementarityPair, ComplementaritySide, LinearSolver, MpccStrategy, Nlp, NlpCallbacks,
    Settings, Solver, SolverError, Status, WarmStart,
};

/// `min Σ w_j (x_j − t_j)² + a·x₀x₁` with linear rows `A x` and the bounds given.
#[derive(Clone)]
struct Toy {
    target: Vec<f64>,
    weight: Vec<f64>,
    cross: f64,
    rows: Vec<Vec<(usize, f64)>>,
    row_lower: Vec<f64>,
    row_upper: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    x0: Vec<f64>,
    nan_objective: bool,
    /// The gradient is NaN where `x₀` exceeds this (objective and rows stay finite).
    nan_gradient_above: f64,
    maximize: bool,
    pairs: Vec<ComplementarityPair>,
    mixed: Vec<MixedComplementarity>,
}

impl Toy {
    fn new(target: &[f64]) -> Self {
        let n = target.len();
        Toy {
            target: target.to_vec(),
            weight: vec![1.0; n],
            cross: 0.0,
            rows: Vec::new(),
            row_lower: Vec::new(),
            row_upper: Vec::new(),
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
            x0: vec![0.0; n],
            nan_objective: false,
            nan_gradient_above: f64::INFINITY,
            maximize: false,
            pairs: Vec::new(),
            mixed: Vec::new(),
        }
    }
    fn row(mut self, coefs: &[(usize, f64)], lower: f64, upper: f64) -> Self {
        self.rows.push(coefs.to_vec());
        self.row_lower.push(lower);
        self.row_upper.push(upper);
        self
    }
}

impl NlpCallbacks for Toy {
    fn num_vars(&self) -> usize {
        self.target.len()
    }
    fn num_cons(&self) -> usize {
        self.rows.len()
    }
    fn objective(&self, x: &[f64]) -> f64 {
        if self.nan_objective {
            return f64::NAN;
        }
        let s: f64 = (0..x.len())
            .map(|j| self.weight[j] * (x[j] - self.target[j]).powi(2))
            .sum();
        s + self.cross * x[0] * x[1]
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) {
        for j in 0..x.len() {
            g[j] = 2.0 * self.weight[j] * (x[j] - self.target[j]);
        }
        g[0] += self.cross * x[1];
        g[1] += self.cross * x[0];
        if x[0] > self.nan_gradient_above {
            g[0] = f64::NAN;
        }
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) {
        for (i, r) in self.rows.iter().enumerate() {
            c[i] = r.iter().map(|&(j, a)| a * x[j]).sum();
        }
    }
    fn jacobian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let mut rows = Vec::new();
        let mut cols = Vec::new();
        for (i, r) in self.rows.iter().enumerate() {
            for &(j, _) in r {
                rows.push(i);
                cols.push(j);
            }
        }
        (rows, cols)
    }
    fn jacobian_values(&self, _x: &[f64], vals: &mut [f64]) {
        let mut k = 0;
        for r in &self.rows {
            for &(_, a) in r {
                vals[k] = a;
                k += 1;
            }
        }
    }
    fn hessian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let n = self.target.len();
        let mut rows: Vec<usize> = (0..n).collect();
        let mut cols: Vec<usize> = (0..n).collect();
        rows.push(1);
        cols.push(0);
        (rows, cols)
    }
    fn hessian_values(&self, _x: &[f64], sigma: f64, _lambda: &[f64], vals: &mut [f64]) {
        let n = self.target.len();
        for j in 0..n {
            vals[j] = sigma * 2.0 * self.weight[j];
        }
        vals[n] = sigma * self.cross;
    }
}

impl Nlp for Toy {
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.row_lower);
        upper.copy_from_slice(&self.row_upper);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }
    fn maximize(&self) -> bool {
        self.maximize
    }
    fn complementarity_pairs(&self) -> Vec<ComplementarityPair> {
        self.pairs.clone()
    }
    fn mixed_complementarity(&self) -> Vec<MixedComplementarity> {
        self.mixed.clone()
    }
}

fn solve(p: Toy, settings: Settings) -> sicnav_ipm::Solution {
    Solver::new(p, settings).unwrap().solve().unwrap()
}

#[test]
fn projection_onto_a_halfplane_is_solved_with_both_backends() {
    // min (x0−1)² + (x1−2)²  s.t.  x0 + x1 ≤ 1  →  x = (0, 1), y = 2.
    for ls in [LinearSolver::Dense, LinearSolver::Sparse] {
        let p = Toy::new(&[1.0, 2.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0);
        let s = solve(
            p,
            Settings {
                linear_solver: ls,
                ..Settings::default()
            },
        );
        assert_eq!(s.status(), Status::Solved, "{ls:?}");
        assert!(
            (s.x[0]).abs() < 1e-7 && (s.x[1] - 1.0).abs() < 1e-7,
            "{:?}",
            s.x
        );
        assert!((s.y[0] - 2.0).abs() < 1e-6, "y = {:?}", s.y);
        assert!(s.info.linear_solver.contains(if ls == LinearSolver::Dense {
            "dense"
        } else {
            "sparse"
        }));
    }
}

#[test]
fn contradictory_rows_end_locally_infeasible() {
    let p = Toy::new(&[0.0, 0.0])
        .row(&[(0, 1.0), (1, 1.0)], 1.0, f64::INFINITY)
        .row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 0.0);
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::LocallyInfeasible, "{:?}", s.info);
}

#[test]
fn row_incompatible_with_bounds_ends_locally_infeasible() {
    let mut p = Toy::new(&[0.0, 0.0]).row(&[(0, 1.0), (1, 1.0)], 3.0, 3.0);
    p.upper = vec![1.0, 1.0];
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::LocallyInfeasible, "{:?}", s.info);
}

#[test]
fn unbounded_objective_is_reported() {
    // max (x0 − 1)² + ... with no bounds: maximising a convex quadratic diverges.
    let mut p = Toy::new(&[1.0, 0.0]);
    p.maximize = true;
    p.lower[1] = -1.0;
    p.upper[1] = 1.0;
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::Unbounded, "{:?}", s.info);
}

#[test]
fn maximization_of_a_concave_function() {
    // max −(x0−1)² − (x1+2)²: Toy maximises its objective with weights −1.
    let mut p = Toy::new(&[1.0, -2.0]);
    p.weight = vec![-1.0, -1.0];
    p.maximize = true;
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::Solved);
    assert!((s.x[0] - 1.0).abs() < 1e-8 && (s.x[1] + 2.0).abs() < 1e-8);
    assert!(s.info.objective.abs() < 1e-12);
}

#[test]
fn nan_objective_at_the_start_is_an_invalid_number() {
    let mut p = Toy::new(&[0.0, 0.0]);
    p.nan_objective = true;
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::InvalidNumber);
}

#[test]
fn non_finite_start_is_an_invalid_number() {
    let mut p = Toy::new(&[0.0, 0.0]);
    p.x0 = vec![f64::NAN, 0.0];
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::InvalidNumber);
}

#[test]
fn fixed_variables_stay_fixed() {
    let mut p = Toy::new(&[1.0, 2.0, 3.0]).row(&[(0, 1.0), (1, 1.0), (2, 1.0)], 0.0, 0.0);
    p.lower[1] = 0.5;
    p.upper[1] = 0.5;
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::Solved);
    assert_eq!(s.x[1], 0.5);
    // min (x0−1)² + (x2−3)² s.t. x0 + x2 = −0.5 → x0 = 1 − 2.25, x2 = 3 − 2.25.
    assert!(
        (s.x[0] + 1.25).abs() < 1e-7 && (s.x[2] - 0.75).abs() < 1e-7,
        "{:?}",
        s.x
    );
}

#[test]
fn zero_time_limit_returns_max_time() {
    let p = Toy::new(&[1.0, 2.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0);
    let s = solve(
        p,
        Settings {
            time_limit: Some(Duration::ZERO),
            ..Settings::default()
        },
    );
    assert_eq!(s.status(), Status::MaxTime);
    assert!(s.x.iter().all(|v| v.is_finite()));
}

#[test]
fn iteration_limit_returns_the_best_iterate() {
    let p = Toy::new(&[1.0, 2.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0);
    let s = solve(
        p,
        Settings {
            max_iter: 2,
            ..Settings::default()
        },
    );
    assert_eq!(s.status(), Status::MaxIterations);
    assert_eq!(s.info.iterations, 2);
}

#[test]
fn warm_start_from_the_solution_needs_few_iterations() {
    let p = Toy::new(&[1.0, 2.0, -1.0])
        .row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0)
        .row(&[(1, 1.0), (2, -1.0)], 0.5, 4.0);
    let mut solver = Solver::new(p, Settings::default()).unwrap();
    let cold = solver.solve().unwrap();
    assert_eq!(cold.status(), Status::Solved);
    solver
        .set_warm_start(WarmStart::from_solution(&cold))
        .unwrap();
    let warm = solver.solve().unwrap();
    assert_eq!(warm.status(), Status::Solved);
    assert!(
        warm.info.iterations < cold.info.iterations,
        "warm {} vs cold {}",
        warm.info.iterations,
        cold.info.iterations
    );
    for (a, b) in warm.x.iter().zip(&cold.x) {
        assert!((a - b).abs() < 1e-6);
    }
}

#[test]
fn invalid_input_is_a_typed_error() {
    let p = Toy::new(&[1.0, 2.0]);
    assert!(matches!(Settings::builder().tol(-1.0).build(), Err(e) if e.name == "tol"));
    let mut solver = Solver::new(p.clone(), Settings::default()).unwrap();
    let wrong = WarmStart {
        x: vec![0.0; 3],
        ..WarmStart::default()
    };
    assert!(matches!(
        solver.set_warm_start(wrong),
        Err(SolverError::WarmStartLength { what: "x", .. })
    ));
    let mut bad = p.clone();
    bad.lower[0] = 2.0;
    bad.upper[0] = 1.0;
    assert!(matches!(
        Solver::new(bad, Settings::default()).unwrap().solve(),
        Err(SolverError::Bounds { index: 0, .. })
    ));
    let mut nan_bound = p.clone();
    nan_bound.lower[1] = f64::NAN;
    assert!(matches!(
        Solver::new(nan_bound, Settings::default()).unwrap().solve(),
        Err(SolverError::Bounds { index: 1, .. })
    ));
    let out_of_range = p.row(&[(5, 1.0)], 0.0, 1.0);
    assert!(matches!(
        Solver::new(out_of_range, Settings::default()),
        Err(SolverError::Pattern(KktError::PatternIndex { .. }))
    ));
}

#[test]
fn settings_builder_sets_fields() {
    let s = Settings::builder()
        .tol(1e-9)
        .max_iter(7)
        .verbose(false)
        .build()
        .unwrap();
    assert_eq!(s.tol, 1e-9);
    assert_eq!(s.max_iter, 7);
}

/// `min (x0 − 1)² + (x1 − 1)²  s.t.  0 ≤ x0 ⊥ x1 ≥ 0`, started at (1, ½).
fn scholtes_toy() -> Toy {
    let mut p = Toy::new(&[1.0, 1.0]);
    p.lower = vec![0.0, 0.0];
    p.x0 = vec![1.0, 0.5];
    p.pairs = vec![ComplementarityPair {
        a: ComplementaritySide::Variable(0),
        b: ComplementaritySide::Variable(1),
    }];
    p
}

/// `min (x0 − 1)² + (x1 − 1)²  s.t.  0 ≤ x0 ⊥ x1 ≥ 0`: local solutions (1, 0) and (0, 1), f = 1.
fn scholtes_like(strategy: MpccStrategy) -> sicnav_ipm::Solution {
    solve(
        scholtes_toy(),
        Settings {
            mpcc: strategy,
            ..Settings::default()
        },
    )
}

#[test]
fn complementarity_pair_by_penalty() {
    let s = scholtes_like(MpccStrategy::Penalty);
    assert_eq!(s.status(), Status::Solved, "{:?}", s.info);
    assert!((s.info.objective - 1.0).abs() < 1e-6, "{:?}", s.x);
    assert!(s.x[0].min(s.x[1]) < 1e-7);
}

#[test]
fn complementarity_pair_by_relaxation() {
    let s = scholtes_like(MpccStrategy::Relaxation);
    assert_eq!(s.status(), Status::Solved, "{:?}", s.info);
    assert!((s.info.objective - 1.0).abs() < 1e-5, "{:?}", s.x);
    assert!(s.info.complementarity_pairs <= 1e-7);
    assert!(s.info.mpcc_outer >= 2);
}

/// The objective's sense is read at every solve, not kept with the MPCC wrapper's
/// structure: minimising then maximising `(x0 − 1)² + (x1 − 1)²` on `[0, 2]²` (upper bounds as rows) with
/// `x0 ⊥ x1` gives 1 and then 2.
#[test]
fn a_changed_objective_sense_is_seen_by_the_next_solve() {
    let mut p = Toy::new(&[1.0, 1.0])
        .row(&[(0, 1.0)], f64::NEG_INFINITY, 2.0)
        .row(&[(1, 1.0)], f64::NEG_INFINITY, 2.0);
    p.lower = vec![0.0, 0.0];
    p.x0 = vec![1.0, 0.5];
    p.pairs = vec![ComplementarityPair {
        a: ComplementaritySide::Variable(0),
        b: ComplementaritySide::Variable(1),
    }];
    let mut solver = Solver::new(p, Settings::default()).unwrap();
    let first = solver.solve().unwrap();
    assert!((first.info.objective - 1.0).abs() < 1e-6, "{:?}", first.x);
    solver.problem_mut().maximize = true;
    solver.problem_mut().x0 = vec![1.5, 0.2];
    let second = solver.solve().unwrap();
    assert!(second.status().is_solved(), "{:?}", second.info);
    assert!((second.info.objective - 2.0).abs() < 1e-6, "{:?}", second.x);
}

/// The solver keeps the MPCC wrapper's structure across solves; a changed bound of a pair's
/// side must be seen by the next solve (the pair then reads `(x0 − ½)(x1 − ½) = 0`).
#[test]
fn a_changed_side_bound_is_seen_by_the_next_solve() {
    let mut solver = Solver::new(scholtes_toy(), Settings::default()).unwrap();
    let first = solver.solve().unwrap();
    assert!((first.info.objective - 1.0).abs() < 1e-6, "{:?}", first.x);
    solver.problem_mut().lower = vec![0.5, 0.5];
    solver.problem_mut().x0 = vec![1.0, 0.7];
    let second = solver.solve().unwrap();
    assert_eq!(second.status(), Status::Solved, "{:?}", second.info);
    assert!(
        (second.info.objective - 0.25).abs() < 1e-6,
        "{:?}",
        second.x
    );
    assert!(second.info.complementarity_pairs <= 1e-7);
    assert!(
        (second.x[0] - 0.5).min(second.x[1] - 0.5).abs() < 1e-7,
        "{:?}",
        second.x
    );
}

/// `min (x0 − 2)² + (x1 − 1)²  s.t.  0 ≤ x0 ⊥ (x0 + x1 − 1) ≥ 0`, started at (½, ½): at
/// (2, 1) the row is 2 > 0 so x0 must be 0: best is x0 = 0, x1 = 1 (row 0 ≥ 0 ✓), f = 4; or
/// row = 0 with x0 free: x0 + x1 = 1 → min (x0−2)² + (x0)² → x0 = 1, x1 = 0, f = 2.
fn constraint_side_toy() -> Toy {
    let mut p = Toy::new(&[2.0, 1.0]).row(&[(0, 1.0), (1, 1.0)], 1.0, f64::INFINITY);
    p.lower[0] = 0.0;
    p.x0 = vec![0.5, 0.5];
    p.pairs = vec![ComplementarityPair {
        a: ComplementaritySide::Variable(0),
        b: ComplementaritySide::Constraint(0),
    }];
    p
}

#[test]
fn complementarity_with_a_constraint_side() {
    let s = solve(constraint_side_toy(), Settings::default());
    assert_eq!(s.status(), Status::Solved, "{:?}", s.info);
    assert!(
        (s.info.objective - 2.0).abs() < 1e-6,
        "x = {:?}, f = {}",
        s.x,
        s.info.objective
    );
}

#[test]
fn bad_complementarity_pair_is_rejected() {
    let mut p = Toy::new(&[1.0, 1.0]);
    p.pairs = vec![ComplementarityPair {
        a: ComplementaritySide::Variable(0),
        b: ComplementaritySide::Variable(1),
    }];
    assert!(matches!(
        Solver::new(p, Settings::default()),
        Err(SolverError::Complementarity { index: 0, .. })
    ));
}

#[test]
fn iteration_log_is_recorded_on_request() {
    let p = Toy::new(&[1.0, 2.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0);
    let mut solver = Solver::new(p, Settings::default()).unwrap();
    solver.set_record_iterations(true);
    let s = solver.solve().unwrap();
    assert_eq!(s.log.len(), s.info.iterations);
    assert!(s
        .log
        .iter()
        .all(|r| r.alpha_primal > 0.0 && r.alpha_primal <= 1.0));
}

#[test]
fn maximization_reports_duals_of_its_lagrangian() {
    // max −(x0−1)² − (x1−2)²  s.t.  x0 + x1 ≤ 1  →  x = (0, 1); ∇f = (2, 2), so the
    // multiplier of L = f + yᵀc is y = −2 and the reported dual infeasibility vanishes.
    let mut p = Toy::new(&[1.0, 2.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0);
    p.weight = vec![-1.0, -1.0];
    p.maximize = true;
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::Solved);
    assert!(
        s.x[0].abs() < 1e-7 && (s.x[1] - 1.0).abs() < 1e-7,
        "{:?}",
        s.x
    );
    assert!((s.y[0] + 2.0).abs() < 1e-6, "y = {:?}", s.y);
    assert!(
        s.info.dual_infeasibility < 1e-6,
        "dual infeasibility {}",
        s.info.dual_infeasibility
    );
}

#[test]
fn maximization_with_a_pair_reports_the_same_dual_convention() {
    // max −(x0−1)² − (x1−1)²  s.t.  x0 + x1 ≤ 0.5,  0 ≤ x0 ⊥ x1 ≥ 0: at (0.5, 0) the row holds
    // x0 in the interior, ∂f/∂x0 = 1, so y = −1 as without the pair (at (0, 0.5) likewise);
    // the wrapper minimises −f, its multiplier must be reported with the plain sign.
    for strategy in [MpccStrategy::Penalty, MpccStrategy::Relaxation] {
        let mut p = Toy::new(&[1.0, 1.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 0.5);
        p.weight = vec![-1.0, -1.0];
        p.maximize = true;
        p.lower = vec![0.0, 0.0];
        p.x0 = vec![0.4, 0.05];
        p.pairs = vec![ComplementarityPair {
            a: ComplementaritySide::Variable(0),
            b: ComplementaritySide::Variable(1),
        }];
        let s = solve(
            p,
            Settings {
                mpcc: strategy,
                ..Settings::default()
            },
        );
        assert_eq!(s.status(), Status::Solved, "{strategy:?}: {:?}", s.info);
        assert!(
            (s.x[0] + s.x[1] - 0.5).abs() < 1e-5 && s.x[0].min(s.x[1]) < 1e-5,
            "{:?}",
            s.x
        );
        assert!((s.y[0] + 1.0).abs() < 1e-4, "{strategy:?}: y = {:?}", s.y);
    }
}

#[test]
fn warm_start_of_a_scaled_problem_keeps_its_bound_multipliers() {
    // Steep objective (gradient 4e3 at the start, so it is scaled by 1/40): the warm start
    // must map the reported z back into the scaled problem.
    let mut p = Toy::new(&[-1.0, 2.0]).row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0);
    p.weight = vec![1e3, 1e3];
    p.lower = vec![0.0, f64::NEG_INFINITY];
    let mut solver = Solver::new(p, Settings::default()).unwrap();
    let cold = solver.solve().unwrap();
    assert_eq!(cold.status(), Status::Solved);
    assert!(cold.z_lower[0] > 1.0, "{:?}", cold.z_lower);
    solver
        .set_warm_start(WarmStart::from_solution(&cold))
        .unwrap();
    let warm = solver.solve().unwrap();
    assert_eq!(warm.status(), Status::Solved);
    assert!(
        warm.info.iterations <= 3,
        "warm {} vs cold {}",
        warm.info.iterations,
        cold.info.iterations
    );
    assert!((warm.z_lower[0] - cold.z_lower[0]).abs() < 1e-4 * cold.z_lower[0]);
}

#[test]
fn warm_start_with_mixed_complementarity_and_as_many_rows_as_variables() {
    // n = m = 2: x0 ∈ [0, 1] ⊥ the free row x0 − x1, and x1 ≥ 0.25. The warm start's
    // z vectors (length n) must be extended to the wrapper's variables, not its rows.
    let mut p = Toy::new(&[0.5, 0.5])
        .row(&[(0, 1.0), (1, -1.0)], f64::NEG_INFINITY, f64::INFINITY)
        .row(&[(1, 1.0)], 0.25, f64::INFINITY);
    p.lower[0] = 0.0;
    p.upper[0] = 1.0;
    p.mixed = vec![MixedComplementarity {
        variable: 0,
        constraint: 0,
    }];
    let mut solver = Solver::new(p, Settings::default()).unwrap();
    let cold = solver.solve().unwrap();
    assert!(cold.status().is_solved(), "{:?}", cold.info);
    solver
        .set_warm_start(WarmStart::from_solution(&cold))
        .unwrap();
    let warm = solver.solve().unwrap();
    assert!(warm.status().is_solved(), "{:?}", warm.info);
    for (a, b) in warm.x.iter().zip(&cold.x) {
        assert!((a - b).abs() < 1e-5, "{:?} vs {:?}", warm.x, cold.x);
    }
}

#[test]
fn switching_the_complementarity_strategy_rebuilds_the_kkt_solver() {
    // The relaxation adds a row per pair, so the KKT structure of the penalty no longer fits.
    let mut solver = Solver::new(scholtes_toy(), Settings::default()).unwrap();
    assert_eq!(solver.solve().unwrap().status(), Status::Solved);
    solver
        .set_settings(Settings {
            mpcc: MpccStrategy::Relaxation,
            ..Settings::default()
        })
        .unwrap();
    let s = solver.solve().unwrap();
    assert_eq!(s.status(), Status::Solved, "{:?}", s.info);
    assert!((s.info.objective - 1.0).abs() < 1e-5, "{:?}", s.x);
}

#[test]
fn invalid_number_after_a_step_returns_the_last_finite_iterate() {
    // The line search sees finite f and c at x₀ ≈ 1, the gradient there is NaN: the
    // solve ends InvalidNumber, but with a point where everything is finite.
    let mut p = Toy::new(&[1.0, 2.0]);
    p.nan_gradient_above = 0.5;
    let s = solve(p, Settings::default());
    assert_eq!(s.status(), Status::InvalidNumber);
    assert!(s.x[0] <= 0.5, "{:?}", s.x);
    assert!(s.info.kkt_error.is_finite(), "{:?}", s.info);
}

/// The Hock–Schittkowski problems hs001–hs030 that read (index, problem).
fn hs_problems() -> Vec<(usize, sicnav_ipm::NlProblem)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/nlp-tests/hs/nl");
    (1..=30)
        .filter_map(|k| {
            sicnav_ipm::NlProblem::read(dir.join(format!("hs{k:03}.nl")))
                .ok()
                .map(|p| (k, p))
        })
        .collect()
}

/// The objectives of two solves of hs`k` agree to 1e-5 (relative, at least absolute).
fn assert_same_objective(k: usize, what: &str, a: &sicnav_ipm::Solution, b: &sicnav_ipm::Solution) {
    let scale = a.info.objective.abs().max(1.0);
    assert!(
        (a.info.objective - b.info.objective).abs() <= 1e-5 * scale,
        "hs{k:03}{what}: {} vs {}",
        a.info.objective,
        b.info.objective
    );
}

/// The line search's trial points are counted: on hs001–hs030 (without restoration) at
/// least the rejected trials of the iteration log and at most one accepted point and
/// `max_soc` corrections more per iteration; with their evaluation time reported whenever a
/// trial point was evaluated.
#[test]
fn line_search_trial_points_are_counted() {
    let (mut rejected, mut checked) = (0usize, 0usize);
    for (k, problem) in hs_problems() {
        let settings = Settings::default();
        let max_soc = settings.max_soc;
        let mut solver = Solver::new(&problem, settings).unwrap();
        solver.set_record_iterations(true);
        let s = solver.solve().unwrap();
        if s.info.restoration_iterations > 0 || s.info.mpcc_outer > 1 {
            continue;
        }
        let trials: usize = s.log.iter().map(|r| r.line_search_trials).sum();
        let n = s.log.len();
        assert!(
            s.info.trial_points >= trials,
            "hs{k:03}: {} < {trials}",
            s.info.trial_points
        );
        assert!(
            s.info.trial_points <= trials + n * (1 + max_soc),
            "hs{k:03}: {} trial points in {n} iterations",
            s.info.trial_points
        );
        if s.info.trial_points > 0 {
            assert!(s.info.timings.line_search > Duration::ZERO, "hs{k:03}");
        }
        rejected += trials;
        checked += 1;
    }
    assert!(
        checked >= 20 && rejected > 0,
        "{checked} problems, {rejected} rejected trials"
    );
}

/// On the Hock–Schittkowski problems hs001–hs030, reusing δ_w must keep every result and save
/// factorisations overall; the plain AMD sparse order must keep every result too.
#[test]
fn perturbation_memory_saves_factorisations_on_nonconvex_problems() {
    let (mut plain_f, mut memory_f) = (0usize, 0usize);
    for (k, problem) in hs_problems() {
        let run = |memory: bool| {
            let settings = Settings {
                perturbation_memory: memory,
                ..Settings::default()
            };
            Solver::new(&problem, settings).unwrap().solve().unwrap()
        };
        let (a, b) = (run(false), run(true));
        assert_eq!(a.status().is_solved(), b.status().is_solved(), "hs{k:03}");
        // The plain AMD sparse order (with δ_c where its equality pivots are zero) reaches
        // the same results.
        let amd = Settings {
            perturbation_memory: true,
            linear_solver: sicnav_ipm::LinearSolver::Sparse,
            sparse_ordering: sicnav_ipm::solver::kkt::KktOrdering::Amd,
            ..Settings::default()
        };
        let c = Solver::new(&problem, amd).unwrap().solve().unwrap();
        assert_eq!(
            a.status().is_solved(),
            c.status().is_solved(),
            "hs{k:03} (AMD)"
        );
        // hs013 has no constraint qualification at x*: where a method stops depends on its path.
        if a.status().is_solved() && k != 13 {
            assert_same_objective(k, " AMD", &a, &c);
        }
        if a.status().is_solved() {
            assert_same_objective(k, "", &a, &b);
        }
        plain_f += a.info.factorizations;
        memory_f += b.info.factorizations;
    }
    assert!(plain_f > 0);
    assert!(
        memory_f < plain_f,
        "memory {memory_f} vs plain {plain_f} factorisations"
    );
}

/// After `forget_history` a solver solves bitwise as a new one (its memory of the previous
/// solve's inertia correction is gone); without it, the second solve differs (the test
/// below), so the check can fail.
#[test]
fn a_solver_that_forgot_its_history_solves_as_a_new_one() {
    let mut changed = 0;
    for (k, problem) in hs_problems() {
        let settings = Settings {
            perturbation_memory: true,
            ..Settings::default()
        };
        let fresh = Solver::new(&problem, settings.clone())
            .unwrap()
            .solve()
            .unwrap();
        let mut solver = Solver::new(&problem, settings).unwrap();
        let _ = solver.solve().unwrap();
        let remembered = solver.solve().unwrap();
        solver.forget_history();
        let forgot = solver.solve().unwrap();
        assert_eq!(forgot.x, fresh.x, "hs{k:03}");
        assert_eq!(forgot.info.iterations, fresh.info.iterations, "hs{k:03}");
        assert_eq!(
            forgot.info.factorizations, fresh.info.factorizations,
            "hs{k:03}"
        );
        if remembered.info.factorizations != fresh.info.factorizations {
            changed += 1;
        }
    }
    assert!(changed > 0, "no problem's second solve used the memory");
}

/// With perturbation memory, a second solve of the same `Solver` starts its first inertia
/// correction at the first solve's (the MPC's sequence of warm-started solves): on hs001–hs030
/// solved twice from the same start, the second solves reach the same results with fewer
/// factorisations in all, and without the memory both solves are identical.
#[test]
fn perturbation_memory_carries_over_to_the_next_solve() {
    let (mut first_f, mut second_f, mut compared) = (0usize, 0usize, 0usize);
    for (k, problem) in hs_problems() {
        for memory in [false, true] {
            let settings = Settings {
                perturbation_memory: memory,
                ..Settings::default()
            };
            let mut solver = Solver::new(&problem, settings).unwrap();
            let a = solver.solve().unwrap();
            let b = solver.solve().unwrap();
            if !memory {
                assert_eq!(a.info.factorizations, b.info.factorizations, "hs{k:03}");
                assert_eq!(a.x, b.x, "hs{k:03}");
                continue;
            }
            assert_eq!(a.status().is_solved(), b.status().is_solved(), "hs{k:03}");
            if a.status().is_solved() && k != 13 {
                assert_same_objective(k, " (second solve)", &a, &b);
            }
            first_f += a.info.factorizations;
            second_f += b.info.factorizations;
            compared += 1;
        }
    }
    assert!(compared >= 20, "{compared} problems read");
    assert!(
        second_f < first_f,
        "second solves {second_f} vs first {first_f} factorisations"
    );
}

/// `x₀ + x₁ ≥ 1` and `x₀ + x₁ ≤ 0`: locally infeasible, so every solve enters the restoration
/// phase.
fn infeasible_toy() -> Toy {
    Toy::new(&[0.0, 0.0])
        .row(&[(0, 1.0), (1, 1.0)], 1.0, f64::INFINITY)
        .row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 0.0)
}

#[test]
fn restoration_respects_the_iteration_limit_and_the_log_flag() {
    // The restoration phase's iterations count against max_iter.
    let s = solve(
        infeasible_toy(),
        Settings {
            max_iter: 6,
            ..Settings::default()
        },
    );
    assert!(s.info.iterations <= 6, "{:?}", s.info);
    assert!(!s.status().is_solved());
    // Without restoration no log record claims to be in it.
    let mut solver = Solver::new(
        infeasible_toy(),
        Settings {
            restoration: false,
            ..Settings::default()
        },
    )
    .unwrap();
    solver.set_record_iterations(true);
    let s = solver.solve().unwrap();
    assert!(!s.status().is_solved());
    assert!(s.log.iter().all(|r| !r.restoration), "{:?}", s.log.first());
}

#[test]
fn restoration_iterations_appear_in_the_log_and_the_statistics() {
    let mut solver = Solver::new(infeasible_toy(), Settings::default()).unwrap();
    solver.set_record_iterations(true);
    let s = solver.solve().unwrap();
    assert_eq!(s.status(), Status::LocallyInfeasible);
    assert!(s.info.restoration_iterations > 0);
    assert_eq!(s.log.len(), s.info.iterations, "{:?}", s.info);
    assert_eq!(
        s.log.iter().filter(|r| r.restoration).count(),
        s.info.restoration_iterations
    );
    assert!(s.log.windows(2).all(|w| w[1].iter == w[0].iter + 1));
}

/// A solver keeps its restoration phase's KKT backend (and its symbolic analysis) from one
/// restoration phase to the next; the kept backend must give every bit of what a new one
/// gives: the second solve of a kept solver against a new solver's first, both through the
/// restoration phase, sparse and dense.
#[test]
fn a_kept_restoration_backend_gives_the_same_solve() {
    for linear_solver in [LinearSolver::Sparse, LinearSolver::Dense] {
        let settings = Settings {
            linear_solver,
            ..Settings::default()
        };
        let mut kept = Solver::new(infeasible_toy(), settings.clone()).unwrap();
        kept.set_record_iterations(true);
        let first = kept.solve().unwrap();
        let second = kept.solve().unwrap();
        let mut new = Solver::new(infeasible_toy(), settings).unwrap();
        new.set_record_iterations(true);
        let fresh = new.solve().unwrap();
        assert!(fresh.info.restoration_iterations > 0, "{:?}", fresh.info);
        for s in [&first, &second] {
            assert_eq!(s.status(), fresh.status());
            assert_eq!(s.info.iterations, fresh.info.iterations);
            assert_eq!(
                s.info.restoration_iterations,
                fresh.info.restoration_iterations
            );
            assert_eq!(s.info.factorizations, fresh.info.factorizations);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&s.x), bits(&fresh.x), "{linear_solver:?}");
            assert_eq!(bits(&s.y), bits(&fresh.y), "{linear_solver:?}");
            let log = |s: &sicnav_ipm::Solution| {
                s.log
                    .iter()
                    .map(|r| {
                        (
                            r.objective.to_bits(),
                            r.inf_pr.to_bits(),
                            r.inf_du.to_bits(),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(log(s), log(&fresh), "{linear_solver:?}");
        }
    }
}

/// The least-squares estimate of the constraint multipliers must not depend on the sparse
/// elimination order: AMD eliminates an equality row before its variable here (the row has
/// the least degree), where the estimate's system `[I Jᵀ; J 0]` meets an exact zero pivot.
/// Started at the solution, the estimate makes the start optimal (no iteration); without it
/// (`y = 0`) the solver has to iterate.
#[test]
fn least_squares_multipliers_survive_an_equality_row_eliminated_first() {
    // min (x0 − 1)² + (x1 − 2)² + x0 x1  s.t.  x0 = 0.5, x1 = 0.25.
    let mut p = Toy::new(&[1.0, 2.0])
        .row(&[(0, 1.0)], 0.5, 0.5)
        .row(&[(1, 1.0)], 0.25, 0.25);
    p.cross = 1.0;
    p.x0 = vec![0.5, 0.25];
    for ordering in [
        sicnav_ipm::solver::kkt::KktOrdering::Amd,
        sicnav_ipm::solver::kkt::KktOrdering::ConstraintsAfterNeighbours,
    ] {
        let settings = Settings {
            linear_solver: LinearSolver::Sparse,
            sparse_ordering: ordering,
            ..Settings::default()
        };
        let s = solve(p.clone(), settings.clone());
        assert!(s.status().is_solved(), "{ordering:?}: {:?}", s.status());
        assert_eq!(s.info.iterations, 0, "{ordering:?}");
        // ∇f + Jᵀy = 0: y = −(2(x0 − 1) + x1, 2(x1 − 2) + x0) = (0.75, 3.0).
        assert!(
            (s.y[0] - 0.75).abs() < 1e-6 && (s.y[1] - 3.0).abs() < 1e-6,
            "{:?}",
            s.y
        );
        let without = Settings {
            least_squares_init_duals: false,
            ..settings
        };
        assert!(
            solve(p.clone(), without).info.iterations > 0,
            "{ordering:?}"
        );
    }
}

/// `min (x₀ − 3)² + (x₁ − 2)²  s.t.  x₀ ≤ 1 (row),  x₁ ≥ 0,  x₁ ⊥ (1 − x₀)`, started at `x0`.
fn upper_side_toy(x0: [f64; 2]) -> Toy {
    let mut p = Toy::new(&[3.0, 2.0]).row(&[(0, 1.0)], f64::NEG_INFINITY, 1.0);
    p.lower = vec![f64::NEG_INFINITY, 0.0];
    p.x0 = x0.to_vec();
    p.pairs = vec![ComplementarityPair {
        a: ComplementaritySide::Variable(1),
        b: ComplementaritySide::Constraint(0),
    }];
    p
}

/// The problem of [`upper_side_toy`], a lower level's
/// `λ ⊥ g` in miniature, with the penalty `π = 100`, started at `(x₀, x₁)`, first-iteration
/// dual infeasibility and the solution, with and without `mpcc_pair_duals`.
fn pair_duals_toy(x0: [f64; 2], pair_duals: bool) -> (f64, sicnav_ipm::Solution) {
    let p = upper_side_toy(x0);
    let settings = Settings {
        mpcc_init: 100.0,
        mpcc_pair_duals: pair_duals,
        least_squares_init_duals: false,
        nlp_scaling_max_gradient: 0.0,
        ..Settings::default()
    };
    let mut solver = Solver::new(p, settings).unwrap();
    solver.set_record_iterations(true);
    let s = solver.solve().unwrap();
    (s.log[0].inf_du, s)
}

#[test]
fn pair_duals_cancel_the_penalty_gradient_of_a_pair_that_holds() {
    // From (0.5, 0) the row is inactive (1 − x₀ = ½) and x₁ at its bound: the penalty's
    // gradient π(1 − x₀) = 50 on x₁ is most of the start's dual infeasibility, and the first
    // step is cut short at x₁'s bound. From (1, 0.5) the row is active and x₁ > 0: the
    // penalty's π x₁ = 50 on the row. With the pair duals both are cancelled (the log
    // records the iterate after the first step).
    for x0 in [[0.5, 0.0], [1.0, 0.5]] {
        let (du_off, off) = pair_duals_toy(x0, false);
        let (du_on, on) = pair_duals_toy(x0, true);
        let what = format!(
            "{x0:?}: off {:?} {:?}; on {:?} {:?}",
            off.info, off.log[0], on.info, on.log[0]
        );
        for s in [&off, &on] {
            assert!(s.status().is_solved(), "{what}");
            assert!(s.info.complementarity_pairs <= 1e-6, "{what}");
        }
        // The same local solution (the row active, x₀ = 1).
        assert!(
            (on.info.objective - off.info.objective).abs() < 1e-5,
            "{what}"
        );
        assert!(du_off > 3.0 * du_on, "{what}");
        assert!(on.info.iterations <= off.info.iterations, "{what}");
        assert!(on.info.factorizations < off.info.factorizations, "{what}");
    }
}

#[test]
fn pair_duals_leave_pairs_that_do_not_hold_or_are_degenerate_alone() {
    // (0.5, 0.5): neither side at its bound; (1, 0): both. Identical runs either way.
    for x0 in [[0.5, 0.5], [1.0, 0.0]] {
        let (du_off, off) = pair_duals_toy(x0, false);
        let (du_on, on) = pair_duals_toy(x0, true);
        assert_eq!(du_off.to_bits(), du_on.to_bits(), "{x0:?}");
        assert_eq!(off.x, on.x, "{x0:?}");
        assert_eq!(off.info.iterations, on.info.iterations, "{x0:?}");
    }
}

/// The stall exit stops once the best iterate is within `stall_tol` and `stall_iter`
/// iterations have not improved it, and returns that best iterate: the same point as a run
/// stopped by the iteration limit at the best iterate's iteration (which returns the best
/// iterate too). Off (`stall_iter = 0`) the run is bitwise the default one.
#[test]
fn stall_exit_returns_the_best_iterate() {
    // With x ≥ 0 its optimality error does not fall at every iteration.
    let toy = || {
        let mut t = Toy::new(&[1.0, 2.0, -1.0])
            .row(&[(0, 1.0), (1, 1.0)], f64::NEG_INFINITY, 1.0)
            .row(&[(1, 1.0), (2, -1.0)], 0.5, 4.0);
        t.lower = vec![0.0; 3];
        t
    };
    let full = solve(toy(), Settings::default());
    assert_eq!(full.status(), Status::Solved);
    let with_stall = |stall_iter: usize, stall_tol: f64| Settings {
        stall_iter,
        stall_tol,
        ..Settings::default()
    };
    let off = solve(toy(), with_stall(0, 1e10));
    assert_eq!(off.x, full.x);
    assert_eq!(off.info.iterations, full.info.iterations);
    // Any iterate counts as within tolerance: the first iteration that does not improve
    // on the best so far ends the solve.
    let stalled = solve(toy(), with_stall(1, 1e10));
    assert_eq!(stalled.status(), Status::SolvedToAcceptableLevel);
    assert!(
        stalled.info.iterations < full.info.iterations,
        "stalled after {} of {} iterations",
        stalled.info.iterations,
        full.info.iterations
    );
    let limited = solve(
        toy(),
        Settings {
            max_iter: stalled.info.iterations - 1,
            ..Settings::default()
        },
    );
    assert_eq!(limited.status(), Status::MaxIterations);
    assert_eq!(stalled.x, limited.x);
    assert!(stalled.x != full.x);
    // Below the tolerance the exit never applies.
    let tight = solve(toy(), with_stall(1, 1e-300));
    assert_eq!(tight.x, full.x);
    assert!(with_stall(1, 0.0).validate().is_err());
}

/// The lifted constraint sides ([`Settings::mpcc_lift_sides`]) change the path, not the
/// solution: the toys with a `variable ⊥ row` pair end at the same point either way.
#[test]
fn lifted_and_unlifted_pair_rows_reach_the_same_solution() {
    let upper_side = || upper_side_toy([0.5, 0.0]);
    for (name, make) in [
        ("row ≥ 1", &constraint_side_toy as &dyn Fn() -> Toy),
        ("row ≤ 1", &upper_side),
    ] {
        let run = |lift: bool| {
            solve(
                make(),
                Settings {
                    mpcc_lift_sides: lift,
                    ..Settings::default()
                },
            )
        };
        let (off, on) = (run(false), run(true));
        assert!(
            off.status().is_solved() && on.status().is_solved(),
            "{name}"
        );
        assert_eq!(
            on.x.len(),
            2,
            "{name}: the lifted variables are not reported"
        );
        assert_eq!(on.y.len(), 1, "{name}");
        for (a, b) in off.x.iter().zip(&on.x) {
            assert!(
                (a - b).abs() < 1e-6,
                "{name}: {:?} against {:?}",
                off.x,
                on.x
            );
        }
        assert!(
            on.info.complementarity_pairs <= 1e-7,
            "{name}: {:?}",
            on.info
        );
    }
}

/// `max_iter` bounds the whole solve of a complementarity problem, over all its outer solves:
/// the relaxation toy needs several outer solves; capped below their total it stops within
/// the cap (each outer solve used to get the full `max_iter`).
#[test]
fn iteration_limit_covers_all_outer_solves() {
    let settings = Settings {
        mpcc: MpccStrategy::Relaxation,
        ..Settings::default()
    };
    let full = solve(scholtes_toy(), settings.clone());
    assert!(full.info.mpcc_outer >= 2, "{:?}", full.info);
    let cap = full.info.iterations - 1;
    let capped = solve(
        scholtes_toy(),
        Settings {
            max_iter: cap,
            ..settings
        },
    );
    assert!(
        capped.info.iterations <= cap,
        "{} iterations with max_iter = {cap} (uncapped: {} in {} outer solves)",
        capped.info.iterations,
        full.info.iterations,
        full.info.mpcc_outer
    );
    assert!(!capped.status().is_solved() || capped.info.mpcc_outer < full.info.mpcc_outer);
}

/// The branch polish (`Settings::mpcc_polish_after`): cut the penalty's first run after one
/// iteration, identify `x1` (the smaller side) as the branch, hold it at its bound and solve
/// the rest: the solution is the penalty's local solution `(1, 0)`, with the pair exactly
/// complementary (`x1` is 0 bit for bit) and one side reported as fixed.
#[test]
fn branch_polish_holds_the_identified_side_at_its_bound() {
    let polish = Settings {
        mpcc_polish_after: 1,
        mpcc_polish_ratio: 0.9,
        mpcc_polish_threshold: 1.0,
        ..Settings::default()
    };
    let s = solve(scholtes_toy(), polish.clone());
    assert_eq!(s.status(), Status::Solved, "{:?}", s.info);
    assert_eq!(s.info.mpcc_polish_fixed, 1, "{:?}", s.info);
    assert_eq!(s.x[1], 0.0);
    assert!((s.x[0] - 1.0).abs() < 1e-6 && (s.info.objective - 1.0).abs() < 1e-6);
    assert_eq!(s.info.complementarity_pairs, 0.0);
    assert!(s.info.mpcc_outer >= 2);
    // A side that is not clearly at its bound is not fixed: with the default ratio 0.1 the
    // start's (1, ½) after one iteration has no clear branch, and the polish run is the
    // plain penalty's (nothing held).
    let unclear = solve(
        scholtes_toy(),
        Settings {
            mpcc_polish_after: 1,
            ..Settings::default()
        },
    );
    assert!(unclear.status().is_solved(), "{:?}", unclear.info);
    assert!(
        unclear.info.mpcc_outer >= 2,
        "the polish ran: {:?}",
        unclear.info
    );
    assert_eq!(unclear.info.mpcc_polish_fixed, 0, "{:?}", unclear.info);
    assert!(unclear.x[0].min(unclear.x[1]) < 1e-7);
}

/// A polish that starts later than the penalty needs changes nothing: every bit of the
/// solution and every count is the plain penalty's.
#[test]
fn branch_polish_after_convergence_is_bitwise_the_penalty() {
    let plain = solve(scholtes_toy(), Settings::default());
    let late = solve(
        scholtes_toy(),
        Settings {
            mpcc_polish_after: plain.info.iterations + 1,
            ..Settings::default()
        },
    );
    assert_eq!(plain.x, late.x);
    assert_eq!(plain.info.iterations, late.info.iterations);
    assert_eq!(plain.info.factorizations, late.info.factorizations);
    assert_eq!(late.info.mpcc_polish_fixed, 0);
}

/// A polish run that cannot finish in its budget (one iteration, from a cut-short penalty
/// run) ends the solve at the iteration limit without `mpcc_polish_resume`, and with it
/// hands the remaining iterations back to the penalty, which solves the problem.
#[test]
fn branch_polish_without_a_solution_stops_or_resumes() {
    let base = Settings {
        mpcc_polish_after: 1,
        mpcc_polish_iter: 1,
        mpcc_polish_ratio: 0.9,
        mpcc_polish_threshold: 1.0,
        ..Settings::default()
    };
    let stop = solve(
        scholtes_toy(),
        Settings {
            mpcc_polish_resume: false,
            ..base.clone()
        },
    );
    assert_eq!(stop.status(), Status::MaxIterations, "{:?}", stop.info);
    assert_eq!(stop.info.iterations, 2, "{:?}", stop.info);
    assert_eq!(stop.info.mpcc_polish_fixed, 1);
    let resume = solve(scholtes_toy(), base);
    assert_eq!(resume.status(), Status::Solved, "{:?}", resume.info);
    assert!(resume.info.iterations > 2);
    assert_eq!(resume.info.mpcc_polish_fixed, 0, "{:?}", resume.info);
    assert!((resume.info.objective - 1.0).abs() < 1e-6, "{:?}", resume.x);
}

#[test]
fn branch_polish_settings_are_validated() {
    for bad in [
        Settings {
            mpcc_polish_ratio: 0.0,
            ..Settings::default()
        },
        Settings {
            mpcc_polish_mu: f64::NAN,
            ..Settings::default()
        },
        Settings {
            mpcc_polish_iter: 0,
            ..Settings::default()
        },
    ] {
        assert!(bad.validate().is_err(), "{bad:?}");
    }
    assert!(Settings::builder().mpcc_polish_after(20).build().is_ok());
}
