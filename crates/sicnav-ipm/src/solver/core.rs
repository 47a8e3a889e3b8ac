//! The primal-dual interior-point iteration with a filter line search (Wächter & Biegler,
//! "On the implementation of an interior-point filter line-search algorithm for large-scale
//! nonlinear programming", Math. Program. 106, 2006; equation numbers refer to that paper).

use std::time::{Duration, Instant};

use super::filter::Filter;
use super::iterate::{
    barrier_gradient, barrier_value, fold4, fraction_to_boundary, push_inside, row_residual, theta,
    theta_inf, Direction, Iterate, PointEval,
};
use super::kkt::{KktBackend, KktValues};
use super::problem_data::{Kind, ProblemData};
use super::restoration::{self, RestorationKkt};
use super::settings::{BarrierStrategy, Settings};
use super::status::{IterationRecord, Status};

/// `s_max` of the scaled optimality error (eq. 5).
const S_MAX: f64 = 100.0;
/// `κ_ε` of the barrier-problem tolerance (eq. 7).
const KAPPA_EPS: f64 = 10.0;
/// `κ_μ`, `θ_μ` of the monotone update (eq. 7).
const KAPPA_MU: f64 = 0.2;
const THETA_MU: f64 = 1.5;
/// Filter and switching-condition constants (§2.3 / IPOPT defaults).
const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const DELTA_SWITCH: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-8;
const GAMMA_ALPHA: f64 = 0.05;
const KAPPA_SOC: f64 = 0.99;
/// Bound-multiplier safeguard `κ_Σ` (eq. 16).
const KAPPA_SIGMA: f64 = 1e10;
/// Inertia correction (Algorithm IC).
const DELTA_W_INIT: f64 = 1e-4;
const DELTA_W_MIN: f64 = 1e-20;
const DELTA_W_MAX: f64 = 1e40;
const KAPPA_W_PLUS_FIRST: f64 = 100.0;
const KAPPA_W_PLUS: f64 = 8.0;
const KAPPA_W_MINUS: f64 = 1.0 / 3.0;
const DELTA_C_BASE: f64 = 1e-8;
const KAPPA_C: f64 = 0.25;

/// Starting values given by the caller (warm start); each may be absent.
#[derive(Debug, Clone, Default)]
pub(crate) struct StartPoint {
    pub(crate) x: Option<Vec<f64>>,
    pub(crate) y: Option<Vec<f64>>,
    pub(crate) zl: Option<Vec<f64>>,
    pub(crate) zu: Option<Vec<f64>>,
    /// Slacks (only the restoration phase passes them).
    pub(crate) s: Option<Vec<f64>>,
    /// Initial barrier parameter (overrides `mu_init`).
    pub(crate) mu: Option<f64>,
    /// Bound push for this start (overrides `bound_push`).
    pub(crate) bound_push: Option<f64>,
    /// The first iteration's successful perturbation of an earlier run on the same pattern
    /// (used when `perturbation_memory` is set; see [`Perturbation`]).
    pub(crate) perturbation: Option<Perturbation>,
}

/// The regularisation `(δ_w, δ_c > 0)` with which a run's first KKT factorisation had the
/// right inertia. With `perturbation_memory`, the next run of the same [`Solver`] starts its
/// first inertia correction there instead of at `δ_w = δ_c = 0`: a warm-started sequence of
/// similar problems (the MPC) needs about the same first perturbation every time, and the
/// unperturbed attempts fail on every solve (two wasted factorisations of about 19).
///
/// [`Solver`]: crate::solver::Solver
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Perturbation {
    pub(crate) delta_w: f64,
    pub(crate) delta_c: bool,
}

/// A check the restoration phase uses to stop early: called with `(x, s)` of an accepted
/// iterate, returns `true` to stop.
pub(crate) type StopHook<'h> = &'h mut dyn FnMut(&[f64], &[f64]) -> bool;

/// What a run of the iteration produced.
#[derive(Debug, Clone, Default)]
pub(crate) struct Outcome {
    pub(crate) status: Status,
    pub(crate) it: Iterate,
    pub(crate) iterations: usize,
    pub(crate) restoration_iterations: usize,
    pub(crate) factorizations: usize,
    pub(crate) kkt_error: f64,
    pub(crate) mu: f64,
    pub(crate) factor_time: Duration,
    pub(crate) solve_time: Duration,
    /// Time in [`Algorithm::evaluate_trial`] (the line search's and the second-order
    /// corrections' trial points) and the number of such points.
    pub(crate) line_search_time: Duration,
    pub(crate) trial_points: usize,
    pub(crate) log: Vec<IterationRecord>,
    pub(crate) stopped_by_hook: bool,
    /// The first iteration's successful perturbation (main phase; `None` before one).
    pub(crate) first_perturbation: Option<Perturbation>,
}

/// The `μ`-independent parts of the optimality error at the current iterate (eq. 5):
/// `‖∇L‖∞`, `‖c̃‖∞` and the scalings `s_d`, `s_c`.
#[derive(Debug, Clone, Copy)]
struct Residuals {
    dual: f64,
    primal: f64,
    sd: f64,
    sc: f64,
}

/// The state of one run.
pub(crate) struct Algorithm<'p, 'a, 'k> {
    pub(crate) p: &'p mut ProblemData<'a>,
    settings: Settings,
    kkt: &'k mut dyn KktBackend,
    it: Iterate,
    ev: PointEval,
    mu: f64,
    tau: f64,
    filter: Filter,
    theta_max: f64,
    theta_min: f64,
    delta_w_last: f64,
    // KKT scratch
    hess: Vec<f64>,
    diag_x: Vec<f64>,
    diag_c: Vec<f64>,
    sigma_s: Vec<f64>,
    rhat_x: Vec<f64>,
    rhat_s: Vec<f64>,
    rhs: Vec<f64>,
    // bookkeeping
    out: Outcome,
    start: Instant,
    deadline: Option<Instant>,
    record: bool,
    acceptable_count: usize,
    /// Iteration count when `best` last improved.
    best_at: usize,
    /// Whether `finish` returns `best` (a stall exit).
    return_best: bool,
    best: Option<(f64, f64, Iterate)>,
    soc_count: usize,
    tiny_steps: usize,
    last_perturbed: bool,
    last_delta_c: bool,
    /// The perturbation the first factorisation tries (from an earlier run), consumed there.
    first_try: Option<Perturbation>,
    short_steps: usize,
    adaptive_free: bool,
    /// Whether this run is a restoration phase (its iterations are logged as such).
    restoration_phase: bool,
    /// The restoration phase's backend kept across runs (a run without one builds its own).
    restoration_kkt: Option<&'k mut RestorationKkt>,
    last_kkt_errors: Vec<f64>,
    /// `SICNAV_IPM_TRACE` is set (read once, not per trial point).
    trace: bool,
    // per-iteration scratch (no allocation on the hot path)
    grad_lag: Vec<f64>,
    base_x: Vec<f64>,
}

impl<'p, 'a, 'k> Algorithm<'p, 'a, 'k> {
    pub(crate) fn new(
        p: &'p mut ProblemData<'a>,
        settings: &Settings,
        kkt: &'k mut dyn KktBackend,
        record: bool,
        deadline: Option<Instant>,
    ) -> Self {
        let (n, m) = (p.n, p.m);
        let nh = p.hess_rows.len();
        Algorithm {
            settings: settings.clone(),
            kkt,
            it: Iterate::zeros(n, m),
            ev: PointEval {
                f: 0.0,
                grad: vec![0.0; n],
                c: vec![0.0; m],
                jac: vec![0.0; p.jac_rows.len()],
            },
            mu: settings.mu_init,
            tau: settings.tau_min,
            filter: Filter::default(),
            theta_max: 0.0,
            theta_min: 0.0,
            delta_w_last: 0.0,
            hess: vec![0.0; nh],
            diag_x: vec![0.0; n],
            diag_c: vec![0.0; m],
            sigma_s: vec![0.0; m],
            rhat_x: vec![0.0; n],
            rhat_s: vec![0.0; m],
            rhs: vec![0.0; n + m],
            out: Outcome::default(),
            start: Instant::now(),
            deadline,
            record,
            acceptable_count: 0,
            best_at: 0,
            return_best: false,
            best: None,
            soc_count: 0,
            tiny_steps: 0,
            last_perturbed: false,
            last_delta_c: false,
            first_try: None,
            short_steps: 0,
            adaptive_free: settings.barrier == BarrierStrategy::Adaptive,
            restoration_phase: false,
            restoration_kkt: None,
            last_kkt_errors: Vec::new(),
            trace: std::env::var_os("SICNAV_IPM_TRACE").is_some(),
            grad_lag: vec![0.0; n],
            base_x: vec![0.0; n],
            p,
        }
    }

    // ----- evaluation --------------------------------------------------------------------

    fn eval_full(&mut self, x: &[f64]) -> Option<PointEval> {
        let f = self.p.objective(x)?;
        let mut e = PointEval {
            f,
            grad: vec![0.0; self.p.n],
            c: vec![0.0; self.p.m],
            jac: vec![0.0; self.p.jac_rows.len()],
        };
        let ok = self.p.gradient(x, &mut e.grad)
            && self.p.constraints(x, &mut e.c)
            && self.p.jacobian(x, &mut e.jac);
        ok.then_some(e)
    }

    /// Evaluates `f, ∇f, c, J` at the current `x` into `ev`, in place; `known` are `f` and
    /// `c` already evaluated there (the accepted trial point). `false` if a value is not
    /// finite (`ev` is then partly overwritten).
    fn eval_current(&mut self, known: Option<(f64, Vec<f64>)>) -> bool {
        match known {
            Some((f, c)) => {
                self.ev.f = f;
                self.ev.c = c;
            }
            None => {
                let Some(f) = self.p.objective(&self.it.x) else {
                    return false;
                };
                self.ev.f = f;
                if !self.p.constraints(&self.it.x, &mut self.ev.c) {
                    return false;
                }
            }
        }
        self.p.gradient(&self.it.x, &mut self.ev.grad)
            && self.p.jacobian(&self.it.x, &mut self.ev.jac)
    }

    // ----- initialisation ----------------------------------------------------------------

    /// Sets the starting point (§3.6): `x` pushed inside its bounds, slacks from `c(x)`,
    /// bound multipliers, least-squares constraint multipliers.
    fn initialize(&mut self, start: &StartPoint) -> Result<(), Status> {
        let (n, m) = (self.p.n, self.p.m);
        let push = start.bound_push.unwrap_or(self.settings.bound_push);
        let mut x = vec![0.0; n];
        match &start.x {
            Some(x0) => x.copy_from_slice(x0),
            None => self.p.nlp.initial_point(&mut x),
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(Status::InvalidNumber);
        }
        for j in 0..n {
            x[j] = match self.p.xkind[j] {
                Kind::Fixed => self.p.xl[j],
                k => push_inside(
                    x[j],
                    if k.has_lower() {
                        self.p.xl[j]
                    } else {
                        f64::NEG_INFINITY
                    },
                    if k.has_upper() {
                        self.p.xu[j]
                    } else {
                        f64::INFINITY
                    },
                    push,
                ),
            };
        }
        self.p
            .set_scaling(&x, self.settings.nlp_scaling_max_gradient);
        let ev = self.eval_full(&x).ok_or(Status::InvalidNumber)?;
        let mut s = vec![0.0; m];
        for i in 0..m {
            s[i] = match self.p.ckind[i] {
                Kind::Fixed => self.p.cl[i],
                Kind::Free => 0.0,
                _ => match &start.s {
                    Some(s0) => s0[i],
                    None => push_inside(ev.c[i], self.p.cl[i], self.p.cu[i], push),
                },
            };
        }
        self.it.x = x;
        self.it.s = s;
        self.ev = ev;
        let zinit = self.settings.bound_mult_init;
        for j in 0..n {
            let k = self.p.xkind[j];
            let given = |v: &Option<Vec<f64>>| v.as_ref().map(|v| v[j]).filter(|v| *v > 0.0);
            self.it.zl[j] = if k.has_lower() {
                given(&start.zl).map_or(zinit, |v| v * self.p.obj_scale.abs())
            } else {
                0.0
            };
            self.it.zu[j] = if k.has_upper() {
                given(&start.zu).map_or(zinit, |v| v * self.p.obj_scale.abs())
            } else {
                0.0
            };
        }
        for i in 0..m {
            let k = self.p.ckind[i];
            let free = matches!(k, Kind::Fixed | Kind::Free);
            self.it.vl[i] = if !free && k.has_lower() { zinit } else { 0.0 };
            self.it.vu[i] = if !free && k.has_upper() { zinit } else { 0.0 };
        }
        if let Some(mu) = start.mu {
            self.mu = mu;
        }
        // Constraint multipliers.
        let mut have_y = false;
        if let Some(y0) = &start.y {
            for i in 0..m {
                self.it.y[i] = y0[i] * self.p.obj_scale / self.p.con_scale[i];
            }
            have_y = true;
        } else if !self.settings.least_squares_init_duals {
            let mut y = vec![0.0; m];
            if self.p.nlp.initial_duals(&mut y) {
                for i in 0..m {
                    self.it.y[i] = y[i] * self.p.obj_scale / self.p.con_scale[i];
                }
            }
            have_y = true;
        }
        if !have_y && m > 0 {
            self.least_squares_multipliers();
        }
        // Slack multipliers consistent with y where possible (−y − v_L + v_U = 0).
        if start.y.is_some() {
            for i in 0..m {
                let k = self.p.ckind[i];
                if matches!(k, Kind::Fixed | Kind::Free) {
                    continue;
                }
                let y = self.it.y[i];
                if k.has_lower() && -y > 0.0 {
                    self.it.vl[i] = self.it.vl[i].max(-y);
                }
                if k.has_upper() && y > 0.0 {
                    self.it.vu[i] = self.it.vu[i].max(y);
                }
            }
        }
        let th = theta(self.p, &self.ev.c, &self.it.s);
        self.theta_max = 1e4 * th.max(1.0);
        self.theta_min = 1e-4 * th.max(1.0);
        self.tau = self.settings.tau_min.max(1.0 - self.mu);
        Ok(())
    }

    /// Least-squares multipliers (IPOPT's `constr_mult_init`): solve
    /// `[I Jᵀ; J D] [w; y] = [−(∇f − z_L + z_U); b]`, discard if `‖y‖∞ > constr_mult_init_max`.
    /// `D` is −1 on inequality rows and 0 on equality rows; when that system has zero pivots
    /// in the elimination order (an order such as AMD that eliminates an equality row before
    /// its variables meets an exact zero), it is factored again with `D = −δ_c` on the
    /// equality rows (`δ_c` = 1e-8, IPOPT's base of its own `δ_c`), which makes it
    /// quasi-definite, and the solution is refined twice against the unregularised system.
    fn least_squares_multipliers(&mut self) {
        let (n, m) = (self.p.n, self.p.m);
        let zero_h = vec![0.0; self.hess.len()];
        let dx: Vec<f64> = (0..n).map(|_| 1.0).collect();
        // D₀: −1 on inequality rows, 0 on equality rows.
        let dc0: Vec<f64> = (0..m)
            .map(|i| {
                if matches!(self.p.ckind[i], Kind::Fixed) {
                    0.0
                } else {
                    -1.0
                }
            })
            .collect();
        let mut ok = false;
        let mut regularized = false;
        for delta_c in [0.0, DELTA_C_BASE] {
            regularized = delta_c > 0.0;
            let dc: Vec<f64> = dc0
                .iter()
                .map(|&d| if d == 0.0 { -delta_c } else { d })
                .collect();
            let vals = KktValues {
                hess: &zero_h,
                diag_x: &dx,
                jac: &self.ev.jac,
                diag_c: &dc,
            };
            let t = Instant::now();
            let inertia = self.kkt.factor(&vals);
            self.out.factorizations += 1;
            self.out.factor_time += t.elapsed();
            ok = matches!(inertia, Ok(i) if i.zero == 0);
            if ok || !matches!(inertia, Ok(i) if i.zero > 0) {
                break;
            }
        }
        let mut rhs = vec![0.0; n + m];
        for j in 0..n {
            rhs[j] = -(self.ev.grad[j] - self.it.zl[j] + self.it.zu[j]);
        }
        for i in 0..m {
            rhs[n + i] = if matches!(self.p.ckind[i], Kind::Fixed | Kind::Free) {
                0.0
            } else {
                -(-self.it.vl[i] + self.it.vu[i])
            };
        }
        let b = regularized.then(|| rhs.clone());
        let mut solved = ok && self.kkt.solve(&mut rhs).is_ok();
        if let (true, Some(b)) = (solved, &b) {
            // Two refinement steps against the unregularised system (the δ_c error shrinks
            // by a factor of about δ_c per step).
            for _ in 0..2 {
                // K₀ x = [w + Jᵀy; J w + D₀ y], r = b − K₀ x.
                let (w, y) = rhs.split_at(n);
                let mut kx: Vec<f64> = w
                    .iter()
                    .copied()
                    .chain(dc0.iter().zip(y).map(|(d, v)| d * v))
                    .collect();
                let (kx_x, kx_c) = kx.split_at_mut(n);
                self.p.jac_t_mul_add(&self.ev.jac, y, kx_x);
                self.p.jac_mul_add(&self.ev.jac, w, kx_c);
                let mut r: Vec<f64> = b.iter().zip(&kx).map(|(b, k)| b - k).collect();
                if self.kkt.solve(&mut r).is_err() {
                    solved = false;
                    break;
                }
                rhs.iter_mut().zip(&r).for_each(|(a, d)| *a += d);
            }
        }
        if solved {
            let y = &rhs[n..];
            let ymax = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if ymax.is_finite() && ymax <= self.settings.constr_mult_init_max {
                self.it.y.copy_from_slice(y);
                return;
            }
        }
        self.it.y.iter_mut().for_each(|v| *v = 0.0);
    }

    // ----- residuals ---------------------------------------------------------------------

    fn slacks_x(&self, j: usize) -> (f64, f64) {
        (self.it.x[j] - self.p.xl[j], self.p.xu[j] - self.it.x[j])
    }

    fn slacks_s(&self, i: usize) -> (f64, f64) {
        (self.it.s[i] - self.p.cl[i], self.p.cu[i] - self.it.s[i])
    }

    fn is_ineq(&self, i: usize) -> bool {
        !matches!(self.p.ckind[i], Kind::Fixed | Kind::Free)
    }

    /// `‖∇L‖∞`, `‖c̃‖∞`, `s_d`, `s_c` at the current iterate.
    fn residuals(&mut self) -> Residuals {
        let (n, m) = (self.p.n, self.p.m);
        self.grad_lag.copy_from_slice(&self.ev.grad);
        self.p
            .jac_t_mul_add(&self.ev.jac, &self.it.y, &mut self.grad_lag);
        let mut dual = 0.0f64;
        let (mut zsum, mut zcount) = (0.0, 0usize);
        for j in 0..n {
            if self.p.xkind[j] == Kind::Fixed {
                continue;
            }
            let r = self.grad_lag[j] - self.it.zl[j] + self.it.zu[j];
            dual = dual.max(r.abs());
            if self.p.xkind[j].has_lower() {
                zsum += self.it.zl[j];
                zcount += 1;
            }
            if self.p.xkind[j].has_upper() {
                zsum += self.it.zu[j];
                zcount += 1;
            }
        }
        for i in 0..m {
            if !self.is_ineq(i) {
                continue;
            }
            let r = -self.it.y[i] - self.it.vl[i] + self.it.vu[i];
            dual = dual.max(r.abs());
            if self.p.ckind[i].has_lower() {
                zsum += self.it.vl[i];
                zcount += 1;
            }
            if self.p.ckind[i].has_upper() {
                zsum += self.it.vu[i];
                zcount += 1;
            }
        }
        let ysum: f64 = self.it.y.iter().map(|v| v.abs()).sum();
        let sd = (S_MAX.max((ysum + zsum) / ((m + zcount).max(1) as f64))) / S_MAX;
        let sc = (S_MAX.max(zsum / (zcount.max(1) as f64))) / S_MAX;
        let primal = theta_inf(self.p, &self.ev.c, &self.it.s);
        Residuals {
            dual,
            primal,
            sd,
            sc,
        }
    }

    /// `‖complementarity − μ‖∞` at the current iterate.
    fn complementarity(&self, mu: f64) -> f64 {
        let mut compl = 0.0f64;
        for j in 0..self.p.n {
            if self.p.xkind[j] == Kind::Fixed {
                continue;
            }
            let (dl, du) = self.slacks_x(j);
            if self.p.xkind[j].has_lower() {
                compl = compl.max((dl * self.it.zl[j] - mu).abs());
            }
            if self.p.xkind[j].has_upper() {
                compl = compl.max((du * self.it.zu[j] - mu).abs());
            }
        }
        for i in 0..self.p.m {
            if !self.is_ineq(i) {
                continue;
            }
            let (dl, du) = self.slacks_s(i);
            if self.p.ckind[i].has_lower() {
                compl = compl.max((dl * self.it.vl[i] - mu).abs());
            }
            if self.p.ckind[i].has_upper() {
                compl = compl.max((du * self.it.vu[i] - mu).abs());
            }
        }
        compl
    }

    /// Scaled optimality error `E_μ` (eq. 5) from the residuals of the current iterate.
    fn kkt_error_with(&self, r: &Residuals, mu: f64) -> f64 {
        (r.dual / r.sd)
            .max(r.primal)
            .max(self.complementarity(mu) / r.sc)
    }

    /// Scaled optimality error `E_μ` (eq. 5).
    fn kkt_error(&mut self, mu: f64) -> f64 {
        let r = self.residuals();
        self.kkt_error_with(&r, mu)
    }

    /// Unscaled violation of the relaxed bounds the iteration works with (what the
    /// termination test measures, as IPOPT does).
    fn unscaled_violation(p: &ProblemData<'_>, x: &[f64], c_scaled: &[f64]) -> f64 {
        // Maxima in four chains ([`fold4`]).
        let rows = fold4(
            p.m,
            0.0f64,
            |v, i| {
                if p.ckind[i] == Kind::Free {
                    return v;
                }
                let c = c_scaled[i] / p.con_scale[i];
                let (l, u) = (p.cl_unscaled[i], p.cu_unscaled[i]);
                v.max(l - c).max(c - u)
            },
            f64::max,
        );
        let vars = fold4(
            p.n,
            0.0f64,
            |v, j| v.max(p.xl[j] - x[j]).max(x[j] - p.xu[j]),
            f64::max,
        );
        rows.max(vars)
    }

    /// The termination test with tolerances `tol` (scaled error), `viol`, `dual`, `compl`
    /// (unscaled), given the residuals `r`, the complementarity `c = ‖XZe‖∞` and the unscaled
    /// violation of the relaxed bounds at the current iterate.
    #[allow(clippy::too_many_arguments)]
    fn converged_with(
        &self,
        r: &Residuals,
        c: f64,
        unscaled_viol: f64,
        tol: f64,
        viol: f64,
        dual: f64,
        compl: f64,
    ) -> bool {
        let d = r.dual;
        let e = (d / r.sd).max(r.primal).max(c / r.sc);
        let scale = self.p.obj_scale.abs();
        if self.trace {
            eprintln!("    conv: e={e:.2e} (d={d:.2e} pr={:.2e} c={c:.2e} sd={:.2e} sc={:.2e}) viol={unscaled_viol:.2e} scale={scale:.2e}", r.primal, r.sd, r.sc);
        }
        e <= tol && unscaled_viol <= viol && d / scale <= dual && c / scale <= compl
    }

    /// The acceptable-level termination test at the current iterate.
    fn acceptable_now(&mut self) -> bool {
        let r = self.residuals();
        let c = self.complementarity(0.0);
        let v = Self::unscaled_violation(self.p, &self.it.x, &self.ev.c);
        self.converged_with(&r, c, v, self.settings.acceptable_tol, 1e-2, 1e10, 1e-2)
    }

    // ----- main loop ---------------------------------------------------------------------

    /// Runs the iteration from `start`. `hook` (restoration only) may stop it early.
    pub(crate) fn run(mut self, start: &StartPoint, mut hook: Option<StopHook<'_>>) -> Outcome {
        self.start = Instant::now();
        if self.settings.perturbation_memory {
            self.first_try = start.perturbation;
        }
        if let Err(status) = self.initialize(start) {
            self.out.status = status;
            self.out.it = self.it.clone();
            return self.out;
        }
        let status = loop {
            // Termination tests.
            let res = self.residuals();
            let compl0 = self.complementarity(0.0);
            let e0 = (res.dual / res.sd).max(res.primal).max(compl0 / res.sc);
            self.track_best(e0);
            let uviol = Self::unscaled_violation(self.p, &self.it.x, &self.ev.c);
            if self.converged_with(
                &res,
                compl0,
                uviol,
                self.settings.tol,
                self.settings.constr_viol_tol,
                self.settings.dual_inf_tol,
                self.settings.compl_inf_tol,
            ) {
                break Status::Solved;
            }
            if self.settings.acceptable_iter > 0
                && self.converged_with(
                    &res,
                    compl0,
                    uviol,
                    self.settings.acceptable_tol,
                    1e-2,
                    1e10,
                    1e-2,
                )
            {
                self.acceptable_count += 1;
                if self.acceptable_count >= self.settings.acceptable_iter {
                    break Status::SolvedToAcceptableLevel;
                }
            } else {
                self.acceptable_count = 0;
            }
            if self.stalled() {
                self.return_best = true;
                break Status::SolvedToAcceptableLevel;
            }
            if self.out.iterations >= self.settings.max_iter {
                break Status::MaxIterations;
            }
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                break Status::MaxTime;
            }
            let xnorm = self.it.x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if xnorm > 1e20
                || (self.ev.f < -1e20 * self.p.obj_scale.abs().max(1e-300)
                    && theta_inf(self.p, &self.ev.c, &self.it.s) < self.settings.constr_viol_tol)
            {
                break Status::Unbounded;
            }
            // Barrier parameter.
            self.update_barrier(&res, e0);
            if self.trace {
                eprintln!(
                    "  iter {:>3} mu={:.2e} e0={e0:.2e} pr={:.2e} du={:.2e} co={compl0:.2e}",
                    self.out.iterations, self.mu, res.primal, res.dual
                );
                self.trace_dual_residual();
            }
            // Step.
            match self.iteration(&mut hook) {
                Ok(()) => {}
                Err(status) => break status,
            }
            if self.out.stopped_by_hook {
                break Status::Solved;
            }
        };
        self.finish(status)
    }

    fn track_best(&mut self, e0: f64) {
        let th = theta_inf(self.p, &self.ev.c, &self.it.s);
        let better = match &self.best {
            None => true,
            Some((bt, be, _)) => {
                let feasible = th <= self.settings.constr_viol_tol;
                let best_feasible = *bt <= self.settings.constr_viol_tol;
                (feasible && (!best_feasible || e0 < *be))
                    || (!feasible && !best_feasible && th < *bt)
            }
        };
        if better {
            self.best_at = self.out.iterations;
            match &mut self.best {
                Some((bt, be, it)) => {
                    (*bt, *be) = (th, e0);
                    it.clone_from(&self.it);
                }
                None => self.best = Some((th, e0, self.it.clone())),
            }
        }
    }

    /// The stall exit of [`Settings::stall_iter`].
    fn stalled(&self) -> bool {
        let s = &self.settings;
        s.stall_iter > 0
            && self.out.iterations >= self.best_at + s.stall_iter
            && self
                .best
                .as_ref()
                .is_some_and(|(th, e, _)| *th <= s.constr_viol_tol && *e <= s.stall_tol)
    }

    fn finish(mut self, status: Status) -> Outcome {
        let use_best = self.return_best
            || matches!(
                status,
                Status::MaxIterations
                | Status::MaxTime
                | Status::RestorationFailed
                | Status::StepTooSmall
                | Status::NumericalError
                // A non-finite value after a step (not at the start, where there is no best
                // iterate yet): return the last point where everything was finite.
                | Status::InvalidNumber
            );
        let mut moved = false;
        if use_best {
            if let Some((_, _, it)) = self.best.take() {
                moved = it.x != self.it.x;
                self.it = it;
            }
        }
        // `ev` belongs to the current `x` unless the best iterate replaced it or the last
        // evaluation failed.
        let ev_ok = !moved && status != Status::InvalidNumber;
        self.out.kkt_error = if ev_ok || self.eval_current(None) {
            self.kkt_error(0.0)
        } else {
            f64::NAN
        };
        self.out.status = status;
        self.out.mu = self.mu;
        self.out.it = self.it;
        self.out
    }

    /// Smallest barrier parameter: `max(1e-11, min(ε_tol, compl_inf_tol·|s_f|)/11)` (IPOPT's
    /// rule; the unscaled complementarity tolerance is met also when the objective is scaled
    /// down).
    fn mu_min(&self) -> f64 {
        let s = &self.settings;
        (s.tol.min(s.compl_inf_tol * self.p.obj_scale.abs()) / 11.0)
            .max(1e-11)
            .min(s.tol / 10.0)
    }

    /// `res` and `e0 = E_0` are those of the current iterate.
    fn update_barrier(&mut self, res: &Residuals, e0: f64) {
        let mu_min = self.mu_min();
        if self.adaptive_free {
            // LOQO rule on the average complementarity.
            let (mut sum, mut min, mut count) = (0.0, f64::INFINITY, 0usize);
            let mut add = |v: f64| {
                sum += v;
                min = min.min(v);
                count += 1;
            };
            for j in 0..self.p.n {
                let (dl, du) = self.slacks_x(j);
                if self.p.xkind[j].has_lower() {
                    add(dl * self.it.zl[j]);
                }
                if self.p.xkind[j].has_upper() {
                    add(du * self.it.zu[j]);
                }
            }
            for i in 0..self.p.m {
                if !self.is_ineq(i) {
                    continue;
                }
                let (dl, du) = self.slacks_s(i);
                if self.p.ckind[i].has_lower() {
                    add(dl * self.it.vl[i]);
                }
                if self.p.ckind[i].has_upper() {
                    add(du * self.it.vu[i]);
                }
            }
            if count == 0 {
                self.mu = mu_min;
                return;
            }
            let avg = sum / count as f64;
            let xi = (min / avg).clamp(1e-12, 1.0);
            let sigma = 0.1 * (0.05 * (1.0 - xi) / xi).min(2.0).powi(3);
            let new_mu = (sigma * avg).max(mu_min).min(1e5);
            // Globalisation: leave the free mode when the optimality error stalls.
            let e = e0;
            self.last_kkt_errors.push(e);
            let k = self.last_kkt_errors.len();
            if k > 5 && e > 0.999 * self.last_kkt_errors[k - 5] {
                self.adaptive_free = false;
                self.mu = self.mu.max(mu_min);
                self.filter.clear();
                return;
            }
            if new_mu != self.mu {
                self.filter.clear();
            }
            self.mu = new_mu;
            self.tau = self.settings.tau_min.max(1.0 - self.mu);
            return;
        }
        loop {
            if self.mu <= mu_min || self.kkt_error_with(res, self.mu) > KAPPA_EPS * self.mu {
                break;
            }
            let new_mu = mu_min.max((KAPPA_MU * self.mu).min(self.mu.powf(THETA_MU)));
            self.mu = new_mu;
            self.tau = self.settings.tau_min.max(1.0 - self.mu);
            self.filter.clear();
        }
    }

    // ----- one iteration -----------------------------------------------------------------

    /// Builds and factors the KKT matrix with inertia correction; returns `δ_w`.
    fn factor_kkt(&mut self) -> Result<f64, Status> {
        let (n, m) = (self.p.n, self.p.m);
        if !self.p.hessian(&self.it.x, 1.0, &self.it.y, &mut self.hess) {
            return Err(Status::InvalidNumber);
        }
        for j in 0..n {
            if self.p.xkind[j] == Kind::Fixed {
                self.base_x[j] = 1.0;
                continue;
            }
            let (dl, du) = self.slacks_x(j);
            let mut sg = 0.0;
            if self.p.xkind[j].has_lower() {
                sg += self.it.zl[j] / dl;
            }
            if self.p.xkind[j].has_upper() {
                sg += self.it.zu[j] / du;
            }
            self.base_x[j] = sg;
        }
        for i in 0..m {
            self.sigma_s[i] = 0.0;
            if !self.is_ineq(i) {
                continue;
            }
            let (dl, du) = self.slacks_s(i);
            if self.p.ckind[i].has_lower() {
                self.sigma_s[i] += self.it.vl[i] / dl;
            }
            if self.p.ckind[i].has_upper() {
                self.sigma_s[i] += self.it.vu[i] / du;
            }
        }
        // With perturbation memory, an iteration after a perturbed one starts at κ_w⁻·δ_w_last
        // (the unperturbed attempt fails on problems whose Hessian stays indefinite).
        // The first factorisation of a run may start from an earlier run's (see
        // `Perturbation`).
        let first_try = self.first_try.take();
        let mut delta_w = if let Some(p) = first_try {
            p.delta_w
        } else if self.settings.perturbation_memory
            && self.last_perturbed
            && self.delta_w_last > 0.0
        {
            DELTA_W_MIN.max(KAPPA_W_MINUS * self.delta_w_last)
        } else {
            0.0
        };
        // Likewise δ_c when the last factorisation had zero pivots (a sparse order that puts
        // equality rows first).
        let mut delta_c = if first_try.is_some_and(|p| p.delta_c)
            || (self.settings.perturbation_memory && self.last_delta_c)
        {
            DELTA_C_BASE * self.mu.powf(KAPPA_C)
        } else {
            0.0
        };
        let mut attempts = 0;
        loop {
            for j in 0..n {
                let fixed = self.p.xkind[j] == Kind::Fixed;
                self.diag_x[j] = self.base_x[j] + if fixed { 0.0 } else { delta_w };
            }
            for i in 0..m {
                self.diag_c[i] = match self.p.ckind[i] {
                    Kind::Free => -1.0,
                    Kind::Fixed => -delta_c,
                    _ => -1.0 / self.sigma_s[i] - delta_c,
                };
            }
            let vals = KktValues {
                hess: &self.hess,
                diag_x: &self.diag_x,
                jac: &self.ev.jac,
                diag_c: &self.diag_c,
            };
            let t = Instant::now();
            let inertia = self.kkt.factor(&vals).map_err(|_| Status::NumericalError)?;
            self.out.factor_time += t.elapsed();
            self.out.factorizations += 1;
            attempts += 1;
            if inertia.is_correct(n, m) {
                if delta_w > 0.0 {
                    self.delta_w_last = delta_w;
                }
                self.last_perturbed = delta_w > 0.0;
                self.last_delta_c = delta_c > 0.0;
                if self.out.first_perturbation.is_none() && !self.in_restoration() {
                    self.out.first_perturbation = Some(Perturbation {
                        delta_w,
                        delta_c: delta_c > 0.0,
                    });
                }
                return Ok(delta_w);
            }
            if inertia.zero > 0 && delta_c == 0.0 {
                delta_c = DELTA_C_BASE * self.mu.powf(KAPPA_C);
                if attempts == 1 {
                    continue;
                }
            }
            if delta_w == 0.0 {
                delta_w = if self.delta_w_last == 0.0 {
                    DELTA_W_INIT
                } else {
                    DELTA_W_MIN.max(KAPPA_W_MINUS * self.delta_w_last)
                };
            } else {
                delta_w *= if self.delta_w_last == 0.0 {
                    KAPPA_W_PLUS_FIRST
                } else {
                    KAPPA_W_PLUS
                };
            }
            if delta_w > DELTA_W_MAX {
                return Err(Status::NumericalError);
            }
        }
    }

    /// Barrier-Lagrangian residuals `r̂_x`, `r̂_s` used by the right-hand sides.
    fn barrier_residuals(&mut self) {
        let (n, m) = (self.p.n, self.p.m);
        self.rhat_x.copy_from_slice(&self.ev.grad);
        self.p
            .jac_t_mul_add(&self.ev.jac, &self.it.y, &mut self.rhat_x);
        for j in 0..n {
            self.rhat_x[j] = if self.p.xkind[j] == Kind::Fixed {
                0.0
            } else {
                self.rhat_x[j]
                    + barrier_gradient(
                        self.p.xkind[j],
                        self.it.x[j],
                        self.p.xl[j],
                        self.p.xu[j],
                        self.mu,
                    )
            };
        }
        for i in 0..m {
            self.rhat_s[i] = if self.is_ineq(i) {
                -self.it.y[i]
                    + barrier_gradient(
                        self.p.ckind[i],
                        self.it.s[i],
                        self.p.cl[i],
                        self.p.cu[i],
                        self.mu,
                    )
            } else {
                0.0
            };
        }
    }

    /// Solves for the full direction with the constraint residual `cres` (`c̃` for the normal
    /// step, the accumulated `c_soc` for a second-order correction).
    fn direction(&mut self, cres: &[f64]) -> Result<Direction, Status> {
        let (n, m) = (self.p.n, self.p.m);
        for j in 0..n {
            self.rhs[j] = -self.rhat_x[j];
        }
        for i in 0..m {
            self.rhs[n + i] = match self.p.ckind[i] {
                Kind::Free => 0.0,
                Kind::Fixed => -cres[i],
                _ => -cres[i] - self.rhat_s[i] / self.sigma_s[i],
            };
        }
        let t = Instant::now();
        self.kkt
            .solve(&mut self.rhs)
            .map_err(|_| Status::NumericalError)?;
        self.out.solve_time += t.elapsed();
        if self.rhs.iter().any(|v| !v.is_finite()) {
            return Err(Status::NumericalError);
        }
        let mut d = Iterate::zeros(n, m);
        d.x.copy_from_slice(&self.rhs[..n]);
        d.y.copy_from_slice(&self.rhs[n..]);
        for j in 0..n {
            if self.p.xkind[j] == Kind::Fixed {
                d.x[j] = 0.0;
                continue;
            }
            let (dl, du) = self.slacks_x(j);
            if self.p.xkind[j].has_lower() {
                d.zl[j] = self.mu / dl - self.it.zl[j] - self.it.zl[j] / dl * d.x[j];
            }
            if self.p.xkind[j].has_upper() {
                d.zu[j] = self.mu / du - self.it.zu[j] + self.it.zu[j] / du * d.x[j];
            }
        }
        for i in 0..m {
            if !self.is_ineq(i) {
                if self.p.ckind[i] == Kind::Free {
                    d.y[i] = -self.it.y[i];
                }
                continue;
            }
            d.s[i] = (d.y[i] - self.rhat_s[i]) / self.sigma_s[i];
            let (dl, du) = self.slacks_s(i);
            if self.p.ckind[i].has_lower() {
                d.vl[i] = self.mu / dl - self.it.vl[i] - self.it.vl[i] / dl * d.s[i];
            }
            if self.p.ckind[i].has_upper() {
                d.vu[i] = self.mu / du - self.it.vu[i] + self.it.vu[i] / du * d.s[i];
            }
        }
        Ok(d)
    }

    /// Largest primal and dual steps by the fraction-to-the-boundary rule (eq. 15).
    fn max_steps(&self, d: &Direction) -> (f64, f64) {
        let tau = self.tau;
        let (mut prim, mut dual) = (1.0f64, 1.0f64);
        for j in 0..self.p.n {
            let k = self.p.xkind[j];
            let (dl, du) = self.slacks_x(j);
            if k.has_lower() {
                prim = fraction_to_boundary(prim, dl, d.x[j], tau);
                dual = fraction_to_boundary(dual, self.it.zl[j], d.zl[j], tau);
            }
            if k.has_upper() {
                prim = fraction_to_boundary(prim, du, -d.x[j], tau);
                dual = fraction_to_boundary(dual, self.it.zu[j], d.zu[j], tau);
            }
        }
        for i in 0..self.p.m {
            if !self.is_ineq(i) {
                continue;
            }
            let k = self.p.ckind[i];
            let (dl, du) = self.slacks_s(i);
            if k.has_lower() {
                prim = fraction_to_boundary(prim, dl, d.s[i], tau);
                dual = fraction_to_boundary(dual, self.it.vl[i], d.vl[i], tau);
            }
            if k.has_upper() {
                prim = fraction_to_boundary(prim, du, -d.s[i], tau);
                dual = fraction_to_boundary(dual, self.it.vu[i], d.vu[i], tau);
            }
        }
        (prim, dual)
    }

    /// Trace: the largest entries of the dual residual `∇L − z_L + z_U`.
    fn trace_dual_residual(&self) {
        let mut r: Vec<(f64, usize)> = (0..self.p.n)
            .filter(|&j| self.p.xkind[j] != Kind::Fixed)
            .map(|j| (self.grad_lag[j] - self.it.zl[j] + self.it.zu[j], j))
            .collect();
        r.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
        let top: Vec<String> = r
            .iter()
            .take(8)
            .map(|&(v, j)| {
                format!(
                    "x{j}={:.2e}:{v:.1e}(g{:.1e} zl{:.1e} zu{:.1e})",
                    self.it.x[j], self.grad_lag[j], self.it.zl[j], self.it.zu[j]
                )
            })
            .collect();
        eprintln!("    dual residual: {}", top.join(" "));
    }

    /// Trace: the entries that limit the primal and dual fraction-to-boundary steps.
    fn trace_step_limits(&self, d: &Direction) {
        let tau = self.tau;
        let mut worst: [(f64, String); 2] = [(1.0, String::new()), (1.0, String::new())];
        // One bounded entry: its distance to the bound and step, its multiplier and step.
        let mut note = |name: String, (v, dv): (f64, f64), (z, dz): (f64, f64)| {
            for (w, (val, dval), label) in
                [(0, (v, dv), &name), (1, (z, dz), &format!("z[{name}]"))]
            {
                let a = fraction_to_boundary(1.0, val, dval, tau);
                if a < worst[w].0 {
                    worst[w] = (a, format!("{label} v={val:.2e} d={dval:.2e}"));
                }
            }
        };
        for j in 0..self.p.n {
            let k = self.p.xkind[j];
            let (dl, du) = self.slacks_x(j);
            if k.has_lower() {
                note(format!("x{j}-l"), (dl, d.x[j]), (self.it.zl[j], d.zl[j]));
            }
            if k.has_upper() {
                note(format!("u-x{j}"), (du, -d.x[j]), (self.it.zu[j], d.zu[j]));
            }
        }
        for i in (0..self.p.m).filter(|&i| self.is_ineq(i)) {
            let k = self.p.ckind[i];
            let (dl, du) = self.slacks_s(i);
            if k.has_lower() {
                note(format!("s{i}-l"), (dl, d.s[i]), (self.it.vl[i], d.vl[i]));
            }
            if k.has_upper() {
                note(format!("u-s{i}"), (du, -d.s[i]), (self.it.vu[i], d.vu[i]));
            }
        }
        eprintln!(
            "    step limits: primal {:.3e} at {}; dual {:.3e} at {}",
            worst[0].0, worst[0].1, worst[1].0, worst[1].1
        );
    }

    /// Directional derivative of the barrier function along `(Δx, Δs)`.
    fn barrier_slope(&self, d: &Direction) -> f64 {
        let mut g = 0.0;
        for j in 0..self.p.n {
            if self.p.xkind[j] != Kind::Fixed {
                g += (self.ev.grad[j]
                    + barrier_gradient(
                        self.p.xkind[j],
                        self.it.x[j],
                        self.p.xl[j],
                        self.p.xu[j],
                        self.mu,
                    ))
                    * d.x[j];
            }
        }
        for i in 0..self.p.m {
            if self.is_ineq(i) {
                g += barrier_gradient(
                    self.p.ckind[i],
                    self.it.s[i],
                    self.p.cl[i],
                    self.p.cu[i],
                    self.mu,
                ) * d.s[i];
            }
        }
        g
    }

    fn trial_point(&self, d: &Direction, alpha: f64) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = self
            .it
            .x
            .iter()
            .zip(&d.x)
            .map(|(x, dx)| x + alpha * dx)
            .collect();
        let s: Vec<f64> = self
            .it
            .s
            .iter()
            .zip(&d.s)
            .map(|(s, ds)| s + alpha * ds)
            .collect();
        (x, s)
    }

    /// `(f, c, θ, φ)` at a trial point; `None` if an evaluation is not finite or a slack not
    /// positive.
    fn evaluate_trial(&mut self, x: &[f64], s: &[f64]) -> Option<(f64, Vec<f64>, f64, f64)> {
        let t = Instant::now();
        let trial = self.evaluate_trial_point(x, s);
        self.out.line_search_time += t.elapsed();
        self.out.trial_points += 1;
        trial
    }

    /// The work of [`Algorithm::evaluate_trial`], which times and counts it.
    fn evaluate_trial_point(&mut self, x: &[f64], s: &[f64]) -> Option<(f64, Vec<f64>, f64, f64)> {
        let f = self.p.objective(x)?;
        let mut c = vec![0.0; self.p.m];
        if !self.p.constraints(x, &mut c) {
            return None;
        }
        let th = theta(self.p, &c, s);
        let phi = barrier_value(self.p, f, x, s, self.mu)?;
        Some((f, c, th, phi))
    }

    /// The acceptance test of the filter line search (§2.3, A-5.4): returns whether the trial
    /// is accepted and whether the step is an h-type step (filter augmented).
    fn acceptable(
        &self,
        theta0: f64,
        phi0: f64,
        slope: f64,
        alpha: f64,
        th: f64,
        phi: f64,
    ) -> Option<bool> {
        if th > self.theta_max {
            return None;
        }
        let eps = 10.0 * f64::EPSILON * phi0.abs().max(1.0);
        if !self.filter.acceptable(th, phi) {
            return None;
        }
        let switching =
            slope < 0.0 && alpha * (-slope).powf(S_PHI) > DELTA_SWITCH * theta0.powf(S_THETA);
        if theta0 <= self.theta_min && switching {
            // f-type step: Armijo.
            if phi - phi0 <= ETA_PHI * alpha * slope + eps {
                return Some(false);
            }
            return None;
        }
        if th <= (1.0 - GAMMA_THETA) * theta0 || phi - (phi0 - GAMMA_PHI * theta0) <= eps {
            return Some(true);
        }
        None
    }

    fn alpha_min(&self, theta0: f64, slope: f64) -> f64 {
        let mut a = GAMMA_THETA;
        if slope < 0.0 {
            a = a.min(GAMMA_PHI * theta0 / (-slope));
            if theta0 <= self.theta_min {
                a = a.min(DELTA_SWITCH * theta0.powf(S_THETA) / (-slope).powf(S_PHI));
            }
        }
        GAMMA_ALPHA * a
    }

    fn iteration(&mut self, hook: &mut Option<StopHook<'_>>) -> Result<(), Status> {
        let delta_w = match self.factor_kkt() {
            Ok(dw) => dw,
            Err(Status::NumericalError) if self.settings.restoration && !self.in_restoration() => {
                return self.restore(hook);
            }
            Err(s) => return Err(s),
        };
        self.barrier_residuals();
        let cres: Vec<f64> = (0..self.p.m)
            .map(|i| row_residual(self.p, &self.ev.c, &self.it.s, i))
            .collect();
        let d = self.direction(&cres)?;
        let (alpha_max, alpha_z) = self.max_steps(&d);
        if self.trace {
            eprintln!("    δ_w = {delta_w:.2e}");
            self.trace_step_limits(&d);
        }
        let theta0 = theta(self.p, &self.ev.c, &self.it.s);
        let phi0 = barrier_value(self.p, self.ev.f, &self.it.x, &self.it.s, self.mu)
            .ok_or(Status::NumericalError)?;
        let slope = self.barrier_slope(&d);

        // Negligible step: accept it in full (IPOPT's tiny-step rule).
        let step_rel =
            d.x.iter()
                .zip(&self.it.x)
                .fold(0.0f64, |a, (dx, x)| a.max(dx.abs() / (1.0 + x.abs())));
        if step_rel < 10.0 * f64::EPSILON && theta0 < 1e-4 {
            // Count only tiny steps taken at the smallest μ: the duals must have had one
            // step at that μ before the stop.
            let at_min = self.mu <= self.mu_min() * (1.0 + 1e-12);
            if at_min {
                self.tiny_steps += 1;
            }
            if self.tiny_steps > 1 {
                // Nothing left to move: stop, successfully if the acceptable test holds.
                return Err(if self.acceptable_now() {
                    Status::SolvedToAcceptableLevel
                } else {
                    Status::StepTooSmall
                });
            }
            self.accept(
                &d,
                (alpha_max, alpha_z),
                None,
                delta_w,
                0,
                false,
                theta0,
                phi0,
            )?;
            if !at_min {
                self.mu = (self.mu * KAPPA_MU).max(self.mu_min());
                self.tau = self.settings.tau_min.max(1.0 - self.mu);
                self.filter.clear();
            }
            return Ok(());
        }
        self.tiny_steps = 0;

        let amin = self.alpha_min(theta0, slope);
        let mut alpha = alpha_max;
        let mut trials = 0;
        loop {
            let (x, s) = self.trial_point(&d, alpha);
            let trial = self.evaluate_trial(&x, &s);
            if trial.is_none() && self.trace {
                eprintln!("    trial α={alpha:.3e} (α_max={alpha_max:.3e}, α_min={amin:.3e}) not evaluable: x={x:?} s={s:?} xl={:?} xu={:?}", self.p.xl, self.p.xu);
            }
            if let Some((f, c, th, phi)) = trial {
                let tiny_alpha = alpha < 1e-4 * alpha_max.max(1e-300) && alpha < 1e-3;
                if self.trace {
                    eprintln!("    trial α={alpha:.3e} θ={th:.3e} φ={phi:.10e} | θ0={theta0:.3e} φ0={phi0:.10e} slope={slope:.3e} θmin={:.1e}", self.theta_min);
                }
                if let Some(h_type) = self.acceptable(theta0, phi0, slope, alpha, th, phi) {
                    // Many tiny accepted steps in a row: the method is stuck; restore.
                    self.short_steps = if tiny_alpha { self.short_steps + 1 } else { 0 };
                    if self.short_steps >= 10
                        && self.settings.restoration
                        && !self.in_restoration()
                        && theta0 > self.settings.constr_viol_tol
                    {
                        self.short_steps = 0;
                        return self.restore(hook);
                    }
                    return self.accept_with(
                        &d,
                        (alpha, alpha_z),
                        Some((f, c)),
                        delta_w,
                        trials,
                        h_type,
                        theta0,
                        phi0,
                        hook,
                    );
                }
                // Second-order correction after the first rejected trial (A-5.5).
                if trials == 0 && th >= theta0 && self.settings.max_soc > 0 {
                    if let Some(r) = self.second_order_correction(
                        &cres, &c, &s, alpha, theta0, phi0, slope, delta_w, hook,
                    )? {
                        return Ok(r);
                    }
                }
            }
            trials += 1;
            alpha *= 0.5;
            if alpha < amin || trials > 60 {
                // IPOPT's rule: a line-search failure at an acceptable point ends there.
                if self.settings.acceptable_iter > 0 && self.acceptable_now() {
                    return Err(Status::SolvedToAcceptableLevel);
                }
                if !self.settings.restoration || self.in_restoration() {
                    return Err(Status::RestorationFailed);
                }
                if theta0 <= self.settings.tol && slope > -1e-14 {
                    // Feasible and no descent possible: nothing left to gain.
                    return Err(Status::StepTooSmall);
                }
                return self.restore(hook);
            }
        }
    }

    /// Up to `max_soc` corrections `c_soc ← α c_soc + c̃(x_soc)` solved with the same matrix.
    #[allow(clippy::too_many_arguments)]
    fn second_order_correction(
        &mut self,
        cres: &[f64],
        c_trial: &[f64],
        s_trial: &[f64],
        alpha0: f64,
        theta0: f64,
        phi0: f64,
        slope: f64,
        delta_w: f64,
        hook: &mut Option<StopHook<'_>>,
    ) -> Result<Option<()>, Status> {
        let m = self.p.m;
        let mut csoc: Vec<f64> = (0..m)
            .map(|i| alpha0 * cres[i] + row_residual(self.p, c_trial, s_trial, i))
            .collect();
        let mut theta_old = theta0;
        for _ in 0..self.settings.max_soc {
            let d = self.direction(&csoc)?;
            let (a, az) = self.max_steps(&d);
            let (x, s) = self.trial_point(&d, a);
            let Some((f, c, th, phi)) = self.evaluate_trial(&x, &s) else {
                return Ok(None);
            };
            self.soc_count += 1;
            if self.trace {
                eprintln!(
                    "    soc α={a:.3e} θ={th:.3e} φ={phi:.10e} | θ0={theta0:.3e} φ0={phi0:.10e}"
                );
            }
            if let Some(h_type) = self.acceptable(theta0, phi0, slope, alpha0, th, phi) {
                self.accept_with(
                    &d,
                    (a, az),
                    Some((f, c)),
                    delta_w,
                    0,
                    h_type,
                    theta0,
                    phi0,
                    hook,
                )?;
                return Ok(Some(()));
            }
            if th > KAPPA_SOC * theta_old {
                return Ok(None);
            }
            theta_old = th;
            for i in 0..m {
                csoc[i] = a * csoc[i] + row_residual(self.p, &c, &s, i);
            }
        }
        Ok(None)
    }

    #[allow(clippy::too_many_arguments)]
    fn accept_with(
        &mut self,
        d: &Direction,
        steps: (f64, f64),
        known: Option<(f64, Vec<f64>)>,
        delta_w: f64,
        trials: usize,
        h_type: bool,
        theta0: f64,
        phi0: f64,
        hook: &mut Option<StopHook<'_>>,
    ) -> Result<(), Status> {
        self.accept(d, steps, known, delta_w, trials, h_type, theta0, phi0)?;
        if let Some(h) = hook.as_mut() {
            if h(&self.it.x, &self.it.s) {
                self.out.stopped_by_hook = true;
            }
        }
        Ok(())
    }

    /// Takes the steps `(α, α_z)`, updates the filter, evaluates the new point (`known`: its
    /// `f` and `c` from the line search), applies the multiplier safeguard (eq. 16).
    #[allow(clippy::too_many_arguments)]
    fn accept(
        &mut self,
        d: &Direction,
        (alpha, alpha_z): (f64, f64),
        known: Option<(f64, Vec<f64>)>,
        delta_w: f64,
        trials: usize,
        h_type: bool,
        theta0: f64,
        phi0: f64,
    ) -> Result<(), Status> {
        if h_type {
            self.filter
                .add((1.0 - GAMMA_THETA) * theta0, phi0 - GAMMA_PHI * theta0);
        }
        let (n, m) = (self.p.n, self.p.m);
        for j in 0..n {
            self.it.x[j] += alpha * d.x[j];
            self.it.zl[j] += alpha_z * d.zl[j];
            self.it.zu[j] += alpha_z * d.zu[j];
        }
        for i in 0..m {
            self.it.s[i] += alpha * d.s[i];
            self.it.y[i] += alpha * d.y[i];
            self.it.vl[i] += alpha_z * d.vl[i];
            self.it.vu[i] += alpha_z * d.vu[i];
        }
        // The trial point was x + α Δx computed the same way, so `known` is exact here.
        if !self.eval_current(known) {
            return Err(Status::InvalidNumber);
        }
        self.safeguard_multipliers();
        self.out.iterations += 1;
        if self.record || self.settings.verbose {
            let Residuals { dual, primal, .. } = self.residuals();
            let rec = IterationRecord {
                iter: self.out.iterations,
                objective: self.ev.f / self.p.obj_scale,
                inf_pr: primal,
                inf_du: dual,
                mu: self.mu,
                step_norm: d.x.iter().fold(0.0f64, |a, v| a.max(v.abs())) * alpha,
                regularization: delta_w,
                alpha_dual: alpha_z,
                alpha_primal: alpha,
                line_search_trials: trials,
                restoration: self.in_restoration(),
            };
            if self.settings.verbose {
                eprintln!(
                    "{:4}{} {:+.8e} {:.2e} {:.2e} {:5.1} {:.2e} {:4.1} {:.2e} {:.2e} {}",
                    rec.iter,
                    if rec.restoration { "r" } else { " " },
                    rec.objective,
                    rec.inf_pr,
                    rec.inf_du,
                    rec.mu.log10(),
                    rec.step_norm,
                    if delta_w > 0.0 {
                        delta_w.log10()
                    } else {
                        f64::NEG_INFINITY
                    },
                    rec.alpha_dual,
                    rec.alpha_primal,
                    trials
                );
            }
            if self.record {
                self.out.log.push(rec);
            }
        }
        Ok(())
    }

    fn safeguard_multipliers(&mut self) {
        let mu = self.mu;
        let clamp = |z: f64, d: f64| z.max(mu / (KAPPA_SIGMA * d)).min(KAPPA_SIGMA * mu / d);
        for j in 0..self.p.n {
            let (dl, du) = self.slacks_x(j);
            if self.p.xkind[j].has_lower() {
                self.it.zl[j] = clamp(self.it.zl[j], dl);
            }
            if self.p.xkind[j].has_upper() {
                self.it.zu[j] = clamp(self.it.zu[j], du);
            }
        }
        for i in 0..self.p.m {
            if !self.is_ineq(i) {
                continue;
            }
            let (dl, du) = self.slacks_s(i);
            if self.p.ckind[i].has_lower() {
                self.it.vl[i] = clamp(self.it.vl[i], dl);
            }
            if self.p.ckind[i].has_upper() {
                self.it.vu[i] = clamp(self.it.vu[i], du);
            }
        }
    }

    fn in_restoration(&self) -> bool {
        self.restoration_phase
    }

    /// Keeps the restoration phase's KKT backend in `kkt` across runs (its symbolic analysis
    /// is then done once per structure instead of once per restoration phase).
    pub(crate) fn with_restoration_kkt(mut self, kkt: &'k mut RestorationKkt) -> Self {
        self.restoration_kkt = Some(kkt);
        self
    }

    /// Marks this run as a restoration phase (no nested restoration, log records flagged).
    pub(crate) fn as_restoration_phase(mut self) -> Self {
        self.restoration_phase = true;
        self
    }

    /// Feasibility restoration (§3.3): minimise the constraint violation from the current
    /// point, then continue from the restored point with a fresh filter entry.
    fn restore(&mut self, hook: &mut Option<StopHook<'_>>) -> Result<(), Status> {
        let _ = hook;
        let theta0 = theta(self.p, &self.ev.c, &self.it.s);
        let phi0 = barrier_value(self.p, self.ev.f, &self.it.x, &self.it.s, self.mu)
            .unwrap_or(f64::INFINITY);
        self.filter
            .add((1.0 - GAMMA_THETA) * theta0, phi0 - GAMMA_PHI * theta0);
        let remaining = self.deadline;
        let iterations_left = self
            .settings
            .max_iter
            .saturating_sub(self.out.iterations)
            .max(1);
        let mut own = RestorationKkt::default();
        let kkt = match self.restoration_kkt.as_deref_mut() {
            Some(kept) => kept,
            None => &mut own,
        };
        let result = restoration::restore(
            self.p,
            &self.settings,
            &self.it,
            self.mu,
            &self.filter,
            theta0,
            remaining,
            iterations_left,
            self.record,
            kkt,
        );
        // The restoration run's work counts in this run's statistics; its log records follow
        // this run's, renumbered.
        let base = self.out.iterations;
        self.out.iterations += result.iterations;
        self.out.restoration_iterations += result.iterations;
        self.out.factorizations += result.factorizations;
        self.out.factor_time += result.factor_time;
        self.out.solve_time += result.solve_time;
        self.out.line_search_time += result.line_search_time;
        self.out.trial_points += result.trial_points;
        self.p.stats.objective_evals += result.evals.objective_evals;
        self.p.stats.function_time += result.evals.function_time;
        self.p.stats.hessian_time += result.evals.hessian_time;
        self.out.log.extend(result.log.into_iter().map(|mut r| {
            r.iter += base;
            r
        }));
        match result.point {
            Some((x, s)) => {
                self.it.x = x;
                self.it.s = s;
                if !self.eval_current(None) {
                    return Err(Status::InvalidNumber);
                }
                // Fresh multipliers at the restored point.
                let zinit = self.settings.bound_mult_init;
                for j in 0..self.p.n {
                    self.it.zl[j] = if self.p.xkind[j].has_lower() {
                        self.it.zl[j].max(1e-8).min(zinit.max(self.it.zl[j]))
                    } else {
                        0.0
                    };
                    self.it.zu[j] = if self.p.xkind[j].has_upper() {
                        self.it.zu[j].max(1e-8).min(zinit.max(self.it.zu[j]))
                    } else {
                        0.0
                    };
                }
                self.least_squares_multipliers();
                self.safeguard_multipliers();
                Ok(())
            }
            None => Err(result.status),
        }
    }
}
