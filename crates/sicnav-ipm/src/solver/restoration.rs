//! The feasibility-restoration phase (Wächter & Biegler 2006, §3.3): from the current point
//! `x̄`, solve
//!
//! ```text
//! min  ρ Σ (p_i + n_i) + ζ/2 ‖D_R (x − x̄)‖²   s.t.  c_L ≤ c(x) − p + n ≤ c_U,  x_L ≤ x ≤ x_U,  p, n ≥ 0
//! ```
//!
//! (eq. 30, `ρ = 1000`, `ζ = √μ`, `D_R = diag(min(1, 1/|x̄_j|))`) with the same interior-point
//! method, until the original problem's violation has dropped by 10 % and the point is
//! acceptable to the original filter. If the restoration problem converges at a point of
//! nonzero violation, the problem is locally infeasible.

use std::time::Instant;

use super::core::{Algorithm, StartPoint};
use super::filter::Filter;
use super::iterate::{barrier_value, row_residual, Iterate};
use super::kkt::{DenseLdl, KktBackend, KktOrdering, KktPattern, SparseLdl};
use super::nlp::Nlp;
use super::problem_data::{Kind, ProblemData};
use super::settings::{LinearSolver, Settings};
use super::status::Status;
use crate::check::NlpCallbacks;

const RHO: f64 = 1000.0;

/// The restoration phase's KKT backend, kept by a [`Solver`](super::Solver) from one
/// restoration phase to the next: its symbolic analysis (the AMD ordering and the elimination
/// tree of a KKT system of dimension `n + 3m`; 5.2–6.9 ms for SICNav-JMID N = 8's 2,432 on a
/// host running about 2.5× slow) depends only on the structure, which every restoration phase
/// of the same problem shares. A phase whose structure or linear-solver settings differ builds
/// a new one.
#[derive(Default)]
pub(crate) struct RestorationKkt {
    entry: Option<RestorationEntry>,
    /// Backends built so far.
    builds: usize,
}

struct RestorationEntry {
    pattern: KktPattern,
    key: (LinearSolver, KktOrdering, usize),
    backend: Box<dyn KktBackend>,
}

impl RestorationKkt {
    /// The backend for `pattern` under `settings`: the kept one if it was built for the same,
    /// otherwise a new one (kept in its place). `None` if the backend cannot be built.
    fn backend_for(
        &mut self,
        pattern: KktPattern,
        settings: &Settings,
    ) -> Option<(&KktPattern, &mut dyn KktBackend)> {
        let key = (
            settings.linear_solver,
            settings.sparse_ordering,
            settings.dense_threshold,
        );
        let kept = self
            .entry
            .as_ref()
            .is_some_and(|e| e.key == key && e.pattern == pattern);
        if !kept {
            self.entry = None;
            let dim = pattern.n + pattern.m;
            let backend: Box<dyn KktBackend> = match settings.linear_solver {
                LinearSolver::Dense => Box::new(DenseLdl::new(&pattern).ok()?),
                LinearSolver::Auto if dim <= settings.dense_threshold => {
                    Box::new(DenseLdl::new(&pattern).ok()?)
                }
                LinearSolver::Sparse | LinearSolver::Auto => {
                    Box::new(SparseLdl::with_ordering(&pattern, settings.sparse_ordering).ok()?)
                }
            };
            self.entry = Some(RestorationEntry {
                pattern,
                key,
                backend,
            });
            self.builds += 1;
        }
        let e = self.entry.as_mut()?;
        Some((&e.pattern, e.backend.as_mut()))
    }
}

/// The restoration NLP over the scaled original problem. Variables `(x, p, n)`.
struct RestorationNlp<'a> {
    base: &'a dyn Nlp,
    n: usize,
    m: usize,
    con_scale: Vec<f64>,
    xl: Vec<f64>,
    xu: Vec<f64>,
    cl: Vec<f64>,
    cu: Vec<f64>,
    free_row: Vec<bool>,
    xr: Vec<f64>,
    dr2: Vec<f64>,
    zeta: f64,
    x0: Vec<f64>,
    /// Rows of the base Jacobian entries (their count is the base's `nnz`).
    base_jac_rows: &'a [usize],
    base_hess: usize,
    /// Scaled multipliers for the base Hessian (scratch).
    lambda: std::cell::RefCell<Vec<f64>>,
}

impl NlpCallbacks for RestorationNlp<'_> {
    fn num_vars(&self) -> usize {
        self.n + 2 * self.m
    }
    fn num_cons(&self) -> usize {
        self.m
    }
    fn objective(&self, v: &[f64]) -> f64 {
        let (x, pn) = v.split_at(self.n);
        let penalty: f64 = pn.iter().sum::<f64>() * RHO;
        let prox: f64 = (0..self.n)
            .map(|j| self.dr2[j] * (x[j] - self.xr[j]).powi(2))
            .sum();
        penalty + 0.5 * self.zeta * prox
    }
    fn gradient(&self, v: &[f64], g: &mut [f64]) {
        for j in 0..self.n {
            g[j] = self.zeta * self.dr2[j] * (v[j] - self.xr[j]);
        }
        g[self.n..].iter_mut().for_each(|g| *g = RHO);
    }
    fn constraints(&self, v: &[f64], c: &mut [f64]) {
        self.base.constraints(&v[..self.n], c);
        for i in 0..self.m {
            c[i] = c[i] * self.con_scale[i] - v[self.n + i] + v[self.n + self.m + i];
        }
    }
    fn jacobian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let (mut r, mut c) = self.base.jacobian_structure();
        for i in 0..self.m {
            r.push(i);
            c.push(self.n + i);
            r.push(i);
            c.push(self.n + self.m + i);
        }
        (r, c)
    }
    fn jacobian_values(&self, v: &[f64], vals: &mut [f64]) {
        let nj = self.base_jac_rows.len();
        self.base.jacobian_values(&v[..self.n], &mut vals[..nj]);
        for (val, &r) in vals[..nj].iter_mut().zip(self.base_jac_rows) {
            *val *= self.con_scale[r];
        }
        for i in 0..self.m {
            vals[nj + 2 * i] = -1.0;
            vals[nj + 2 * i + 1] = 1.0;
        }
    }
    fn hessian_structure(&self) -> (Vec<usize>, Vec<usize>) {
        let (mut r, mut c) = self.base.hessian_structure();
        for j in 0..self.n {
            r.push(j);
            c.push(j);
        }
        (r, c)
    }
    fn hessian_values(&self, v: &[f64], sigma: f64, lambda: &[f64], vals: &mut [f64]) {
        let mut lam = self.lambda.borrow_mut();
        for (l, (&y, &s)) in lam.iter_mut().zip(lambda.iter().zip(&self.con_scale)) {
            *l = y * s;
        }
        self.base
            .hessian_values(&v[..self.n], 0.0, &lam, &mut vals[..self.base_hess]);
        for j in 0..self.n {
            vals[self.base_hess + j] = sigma * self.zeta * self.dr2[j];
        }
    }
}

impl Nlp for RestorationNlp<'_> {
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[..self.n].copy_from_slice(&self.xl);
        upper[..self.n].copy_from_slice(&self.xu);
        for i in 0..2 * self.m {
            let free = self.free_row[i % self.m];
            lower[self.n + i] = 0.0;
            upper[self.n + i] = if free { 0.0 } else { f64::INFINITY };
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.cl);
        upper.copy_from_slice(&self.cu);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }
}

/// What the restoration phase returns.
pub(crate) struct Restored {
    pub(crate) point: Option<(Vec<f64>, Vec<f64>)>,
    pub(crate) status: Status,
    pub(crate) iterations: usize,
    pub(crate) factorizations: usize,
    pub(crate) factor_time: std::time::Duration,
    pub(crate) solve_time: std::time::Duration,
    pub(crate) line_search_time: std::time::Duration,
    pub(crate) trial_points: usize,
    pub(crate) evals: super::problem_data::EvalStats,
    pub(crate) log: Vec<super::status::IterationRecord>,
}

/// Runs the restoration phase from `it` with at most `max_iter` iterations.
#[allow(clippy::too_many_arguments)]
pub(crate) fn restore(
    p: &ProblemData<'_>,
    settings: &Settings,
    it: &Iterate,
    mu: f64,
    filter: &Filter,
    theta0: f64,
    deadline: Option<Instant>,
    max_iter: usize,
    record: bool,
    kkt: &mut RestorationKkt,
) -> Restored {
    let (n, m) = (p.n, p.m);
    let free_row: Vec<bool> = p.ckind.iter().map(|k| *k == Kind::Free).collect();
    let mut c = vec![0.0; m];
    p.nlp.constraints(&it.x, &mut c);
    for i in 0..m {
        c[i] = if free_row[i] {
            0.0
        } else {
            c[i] * p.con_scale[i]
        };
    }
    // Closed-form p, n for the current x (eq. 33).
    let mut x0 = it.x.clone();
    x0.resize(n + 2 * m, 0.0);
    for i in 0..m {
        let r = row_residual(p, &c, &it.s, i);
        if free_row[i] {
            continue;
        }
        let a = (mu - RHO * r) / (2.0 * RHO);
        let nn = a + (a * a + mu * r / (2.0 * RHO)).max(0.0).sqrt();
        let nn = nn.max(1e-12);
        x0[n + i] = (r + nn).max(1e-12);
        x0[n + m + i] = nn;
    }
    let (cl, cu): (Vec<f64>, Vec<f64>) = (0..m)
        .map(|i| {
            if free_row[i] {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                (p.cl[i], p.cu[i])
            }
        })
        .unzip();
    let rnlp = RestorationNlp {
        base: p.nlp,
        n,
        m,
        con_scale: p.con_scale.clone(),
        xl: p.xl.clone(),
        xu: p.xu.clone(),
        cl,
        cu,
        free_row: free_row.clone(),
        xr: it.x.clone(),
        dr2: it
            .x
            .iter()
            .map(|v| (1.0f64).min(1.0 / v.abs()).powi(2))
            .collect(),
        zeta: mu.sqrt(),
        x0,
        base_jac_rows: p.jac_rows,
        base_hess: p.hess_rows.len(),
        lambda: std::cell::RefCell::new(vec![0.0; m]),
    };
    let mut inner = settings.clone();
    inner.restoration = false;
    inner.nlp_scaling_max_gradient = 0.0;
    inner.bound_relax_factor = 0.0;
    inner.verbose = settings.verbose;
    inner.mpcc_max_outer = 0;
    inner.acceptable_iter = 0;
    inner.stall_iter = 0;
    inner.barrier = super::settings::BarrierStrategy::Monotone;
    inner.max_iter = max_iter.clamp(1, 500);
    let mut fail = Restored {
        point: None,
        status: Status::RestorationFailed,
        iterations: 0,
        factorizations: 0,
        factor_time: std::time::Duration::ZERO,
        solve_time: std::time::Duration::ZERO,
        line_search_time: std::time::Duration::ZERO,
        trial_points: 0,
        evals: super::problem_data::EvalStats::default(),
        log: Vec::new(),
    };
    let (jac_rows, jac_cols) = rnlp.jacobian_structure();
    let (hess_rows, hess_cols) = rnlp.hessian_structure();
    let pattern = KktPattern {
        n: n + 2 * m,
        m,
        hess_rows,
        hess_cols,
        jac_rows,
        jac_cols,
    };
    let Some((pattern, backend)) = kkt.backend_for(pattern, settings) else {
        return fail;
    };
    let Ok(mut data) = ProblemData::new(&rnlp, pattern, &inner) else {
        return fail;
    };
    // Stop as soon as the original problem's violation is 10 % lower and the point is
    // acceptable to the original filter.
    let mut hook = |v: &[f64], s: &[f64]| -> bool {
        let x = &v[..n];
        let mut c = vec![0.0; m];
        p.nlp.constraints(x, &mut c);
        for i in 0..m {
            c[i] = if free_row[i] {
                0.0
            } else {
                c[i] * p.con_scale[i]
            };
        }
        let th: f64 = (0..m).map(|i| row_residual(p, &c, s, i).abs()).sum();
        if !th.is_finite() || th > 0.9 * theta0 {
            return false;
        }
        let f = p.nlp.objective(x) * p.obj_scale;
        match barrier_value(p, f, x, s, mu) {
            Some(phi) => filter.acceptable(th, phi),
            None => false,
        }
    };
    let start = StartPoint {
        mu: Some(
            mu.max(theta0.min(1e3) / (m.max(1) as f64))
                .max(settings.tol),
        ),
        bound_push: Some(1e-8),
        s: Some(it.s.clone()),
        ..StartPoint::default()
    };
    let alg = Algorithm::new(&mut data, &inner, backend, record, deadline).as_restoration_phase();
    let out = alg.run(&start, Some(&mut hook));
    fail.iterations = out.iterations;
    fail.factorizations = out.factorizations;
    fail.factor_time = out.factor_time;
    fail.solve_time = out.solve_time;
    fail.line_search_time = out.line_search_time;
    fail.trial_points = out.trial_points;
    fail.evals = data.stats;
    fail.log = out.log.clone();
    let x: Vec<f64> = out.it.x[..n].to_vec();
    let s = out.it.s.clone();
    let mut c = vec![0.0; m];
    p.nlp.constraints(&x, &mut c);
    for i in 0..m {
        c[i] = if free_row[i] {
            0.0
        } else {
            c[i] * p.con_scale[i]
        };
    }
    let th: f64 = (0..m).map(|i| row_residual(p, &c, &s, i).abs()).sum();
    if out.stopped_by_hook {
        fail.point = Some((x, s));
        fail.status = Status::Solved;
        return fail;
    }
    match out.status {
        Status::Solved | Status::SolvedToAcceptableLevel | Status::StepTooSmall => {
            let pn: f64 = out.it.x[n..].iter().sum();
            if pn > 1e2 * settings.tol.max(1e-6) * (m.max(1) as f64)
                && th > settings.constr_viol_tol
            {
                fail.status = Status::LocallyInfeasible;
                fail
            } else if th < theta0 {
                fail.point = Some((x, s));
                fail.status = Status::Solved;
                fail
            } else {
                fail
            }
        }
        Status::MaxTime => {
            fail.status = Status::MaxTime;
            fail
        }
        _ => fail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A diagonal Hessian and one dense row over `n` variables.
    fn pattern(n: usize) -> KktPattern {
        KktPattern {
            n,
            m: 1,
            hess_rows: (0..n).collect(),
            hess_cols: (0..n).collect(),
            jac_rows: vec![0; n],
            jac_cols: (0..n).collect(),
        }
    }

    fn name(kkt: &mut RestorationKkt, p: KktPattern, s: &Settings) -> (usize, &'static str) {
        let (p, backend) = kkt.backend_for(p, s).expect("backend");
        (p.n, backend.name())
    }

    #[test]
    fn the_backend_is_kept_for_the_same_structure_and_settings() {
        let sparse = Settings {
            linear_solver: LinearSolver::Sparse,
            ..Settings::default()
        };
        let mut kkt = RestorationKkt::default();
        for _ in 0..3 {
            assert_eq!(name(&mut kkt, pattern(6), &sparse), (6, "faer-sparse-ldl"));
        }
        assert_eq!(kkt.builds, 1);
        // Another structure: a backend built for it.
        assert_eq!(name(&mut kkt, pattern(7), &sparse), (7, "faer-sparse-ldl"));
        assert_eq!(kkt.builds, 2);
        // Other linear-solver settings: rebuilt as well.
        let dense = Settings {
            linear_solver: LinearSolver::Dense,
            ..Settings::default()
        };
        assert_eq!(name(&mut kkt, pattern(7), &dense), (7, "dense-ldl"));
        assert_eq!(name(&mut kkt, pattern(7), &dense), (7, "dense-ldl"));
        assert_eq!(kkt.builds, 3);
    }
}
