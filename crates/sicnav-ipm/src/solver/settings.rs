//! Solver settings: a plain struct with [`Default`] values (those of IPOPT where it has one)
//! and a builder that validates them.

use std::time::Duration;

/// How the barrier parameter `μ` is driven to zero.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BarrierStrategy {
    /// Fiacco–McCormick: solve each barrier problem to `κ_ε μ`, then
    /// `μ ← max(ε/10, min(κ_μ μ, μ^θ_μ))` (Wächter & Biegler 2006, eq. 7).
    #[default]
    Monotone,
    /// `μ` from the current complementarity with the LOQO centrality rule
    /// `μ = σ(ξ)·(average complementarity)`, `σ = 0.1·min(0.05(1−ξ)/ξ, 2)³`,
    /// `ξ = min_i(s_i z_i)/avg`, falling back to monotone updates when the overall
    /// optimality error stops decreasing.
    Adaptive,
}

/// Which linear solver factors the KKT matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// Dense below [`Settings::dense_threshold`] rows, sparse above.
    #[default]
    Auto,
    /// Dense `LDLᵀ` ([`DenseLdl`](crate::solver::kkt::DenseLdl)).
    Dense,
    /// Sparse `LDLᵀ` with faer ([`SparseLdl`](crate::solver::kkt::SparseLdl)).
    Sparse,
}

/// How complementarity pairs `0 ≤ a ⊥ b ≥ 0` are handled.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum MpccStrategy {
    /// ℓ1 penalty (Leyffer, López-Calva & Nocedal 2006, "IPM-pen"): minimise
    /// `f + π Σ a_k b_k` with `a, b ≥ 0` kept by the barrier; `π` is multiplied by
    /// `penalty_factor` and the problem re-solved (warm) while `max_k min(a_k, b_k)` is
    /// above the complementarity tolerance.
    #[default]
    Penalty,
    /// Scholtes regularisation: `a_k b_k ≤ t` with `t` driven to zero by
    /// `t ← min(t/κ, t^1.5)` over a sequence of warm-started solves (so `min(a, b) ≤ √t`
    /// falls superlinearly).
    Relaxation,
}

/// Solver settings. Construct with [`Settings::default`] or [`SettingsBuilder`].
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Desired (scaled) overall optimality error `ε_tol`.
    pub tol: f64,
    /// Absolute tolerance on the unscaled constraint violation at termination.
    pub constr_viol_tol: f64,
    /// Absolute tolerance on the unscaled dual infeasibility at termination.
    pub dual_inf_tol: f64,
    /// Absolute tolerance on the unscaled complementarity at termination.
    pub compl_inf_tol: f64,
    /// "Acceptable" optimality error: stop after `acceptable_iter` consecutive iterates below it.
    pub acceptable_tol: f64,
    /// Consecutive acceptable iterates needed (0 disables the acceptable test).
    pub acceptable_iter: usize,
    /// Stall exit: once the best iterate so far is feasible (`constr_viol_tol`) with an
    /// overall optimality error `E_0 ≤ stall_tol`, and `stall_iter` further iterations have
    /// not improved it, the solve stops and returns that best iterate with
    /// [`Status::SolvedToAcceptableLevel`](crate::solver::Status::SolvedToAcceptableLevel).
    /// For iterations that reach a tolerance the application accepts and then wander off
    /// (ill-conditioned or degenerate KKT systems). 0 (the default) disables it.
    pub stall_iter: usize,
    /// The optimality error below which [`Settings::stall_iter`] applies (positive; only
    /// values above `tol` have an effect, since a run below `tol` has already stopped).
    pub stall_tol: f64,
    /// Iteration limit of a solve: with complementarity pairs, of all the penalty /
    /// relaxation outer solves together (until 2026-12-24 each outer solve had its own).
    pub max_iter: usize,
    /// Wall-clock deadline per solve; the best iterate found is returned with
    /// [`Status::MaxTime`](crate::solver::Status::MaxTime).
    pub time_limit: Option<Duration>,
    /// Initial barrier parameter `μ₀`.
    pub mu_init: f64,
    /// Barrier update rule.
    pub barrier: BarrierStrategy,
    /// Minimum fraction-to-the-boundary parameter `τ_min`.
    pub tau_min: f64,
    /// Relative bound relaxation (IPOPT's `bound_relax_factor`).
    pub bound_relax_factor: f64,
    /// Gradient-based NLP scaling: scale functions so that their gradients at the start have
    /// max-norm at most this (0 disables scaling).
    pub nlp_scaling_max_gradient: f64,
    /// Push the starting point at least this (relative) far inside its bounds.
    pub bound_push: f64,
    /// Initial value of the bound multipliers.
    pub bound_mult_init: f64,
    /// Least-squares constraint multiplier estimates larger than this are discarded.
    pub constr_mult_init_max: f64,
    /// Use a least-squares estimate of the initial constraint multipliers (otherwise the
    /// problem's or the warm start's).
    pub least_squares_init_duals: bool,
    /// Second-order corrections tried per line search.
    pub max_soc: usize,
    /// Allow the feasibility-restoration phase.
    pub restoration: bool,
    /// Inertia correction: after an iteration that needed `δ_w > 0`, start the next one at
    /// `δ_w_last/3` instead of trying `δ_w = 0` first, and keep `δ_c > 0` when the last
    /// factorisation needed it (saves a factorisation per iteration on problems whose Hessian
    /// stays indefinite, such as penalised MPCCs, and with the [`Amd`] sparse order). The
    /// memory also spans solves: a solve of the same [`Solver`](crate::Solver) starts its
    /// first inertia correction at the `(δ_w, δ_c)` that worked in the previous solve's first
    /// iteration (a warm-started sequence of similar problems, such as the MPC's, needs about
    /// the same one every time).
    ///
    /// [`Amd`]: crate::solver::kkt::KktOrdering::Amd
    pub perturbation_memory: bool,
    /// KKT linear solver.
    pub linear_solver: LinearSolver,
    /// `Auto`: dense below this many KKT rows (`n + m`).
    pub dense_threshold: usize,
    /// Elimination order of the sparse backend.
    pub sparse_ordering: crate::solver::kkt::KktOrdering,
    /// Complementarity strategy.
    pub mpcc: MpccStrategy,
    /// Complementarity tolerance on `max_k min(a_k, b_k)`.
    pub mpcc_tol: f64,
    /// Initial penalty `π` (penalty strategy).
    pub mpcc_init: f64,
    /// Initial relaxation `t` (relaxation strategy).
    pub mpcc_relax_init: f64,
    /// Factor `κ` by which `π` grows (penalty) or `t` shrinks at least (relaxation).
    pub mpcc_factor: f64,
    /// Maximum number of outer complementarity solves.
    pub mpcc_max_outer: usize,
    /// Penalty strategy: start the first outer solve with multipliers that cancel the
    /// penalty's gradient `π(b∇a + a∇b)` at the starting point, for every pair with exactly
    /// one side at its bound (the sides' bound multipliers `z = πb` and constraint
    /// multipliers `y = ∓πa`, added to those of the warm start, or to zero without one: the
    /// least-squares estimate is then not made). Without them a start whose pairs hold
    /// (`a = 0 < b` or `b = 0 < a`) has a dual infeasibility of order `π·max(a, b)`, which
    /// the interior point removes with short steps over several iterations.
    pub mpcc_pair_duals: bool,
    /// Penalty and relaxation strategies: give every pair side that is a constraint row
    /// `c_i ≥ l` (or `≤ u`) its own variable `t ≥ 0` with the row `c_i − t = l` (`c_i + t =
    /// u`), so that the products `P_k = a_k b_k` are of variables (the form of the ℓ1 elastic
    /// mode of Leyffer, López-Calva & Nocedal). Without it `P_k` uses the row's value, which is
    /// negative wherever the row is violated: the penalty `π Σ P_k` then rewards violating a
    /// row whose partner is large, and the iterates can trade primal infeasibility for
    /// penalty. Measured on 2026-12-24: MacMPEC 2,015 → 1,813 iterations over the 85
    /// instances solved both ways (the same 194 of 211 pass), SICNav-CVG's closed loop 242 →
    /// 59 iteration-limited solves in 500 episodes.
    pub mpcc_lift_sides: bool,
    /// Penalty strategy, branch polish (0: off): when a penalty run ends, at the latest after
    /// this many iterations, without a solution that satisfies the complementarity, each
    /// pair whose two sides are variables and whose smaller side `s` is clearly at its
    /// bound (`s ≤ mpcc_polish_ratio · (larger side)` and `s ≤ mpcc_polish_threshold`) has
    /// that side fixed at its bound, and the problem restricted to these branches is solved
    /// from the current iterate (the tightened NLP of MPCC theory, here keeping the penalty
    /// on the pairs not fixed). Every point of a branch satisfies its pair exactly, and the
    /// restricted problem has no penalty cross term `π` at the fixed pairs, which is where
    /// the penalised problem's Hessian is indefinite. A polish run that ends without a
    /// solution is handled as [`Settings::mpcc_polish_resume`] says; one that ends with the
    /// free pairs' complementarity above [`Settings::mpcc_tol`] multiplies `π` by
    /// [`Settings::mpcc_factor`], fixes the pairs now clearly on a branch and runs again
    /// (within [`Settings::mpcc_max_outer`] runs in all). The penalty's runs before the
    /// polish alone set the inertia-correction memory for the next solve.
    pub mpcc_polish_after: usize,
    /// A polish run that ends without a solution hands the remaining iterations back to the
    /// penalty, from the iterate where the polish started (`true`, the default), or ends
    /// the solve with the polish's best iterate (`false`: for a caller with a deadline that
    /// judges the iterate itself, as the MPC's acceptance test does).
    pub mpcc_polish_resume: bool,
    /// Iteration budget of each polish run.
    pub mpcc_polish_iter: usize,
    /// Branch identification: the smaller side at most this fraction of the larger.
    pub mpcc_polish_ratio: f64,
    /// Branch identification: the smaller side at most this (absolute).
    pub mpcc_polish_threshold: f64,
    /// Barrier parameter `μ` that every polish run starts from.
    pub mpcc_polish_mu: f64,
    /// Print one line per iteration to standard error.
    pub verbose: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            tol: 1e-8,
            constr_viol_tol: 1e-4,
            dual_inf_tol: 1.0,
            compl_inf_tol: 1e-4,
            acceptable_tol: 1e-6,
            acceptable_iter: 15,
            stall_iter: 0,
            stall_tol: 1e-6,
            max_iter: 3000,
            time_limit: None,
            mu_init: 0.1,
            barrier: BarrierStrategy::Monotone,
            tau_min: 0.99,
            bound_relax_factor: 1e-8,
            nlp_scaling_max_gradient: 100.0,
            bound_push: 1e-2,
            bound_mult_init: 1.0,
            constr_mult_init_max: 1e3,
            least_squares_init_duals: true,
            max_soc: 4,
            restoration: true,
            perturbation_memory: false,
            linear_solver: LinearSolver::Auto,
            dense_threshold: 40,
            sparse_ordering: crate::solver::kkt::KktOrdering::ConstraintsAfterNeighbours,
            mpcc: MpccStrategy::Penalty,
            mpcc_tol: 1e-7,
            mpcc_init: 10.0,
            mpcc_relax_init: 1.0,
            mpcc_factor: 10.0,
            mpcc_max_outer: 10,
            mpcc_pair_duals: false,
            mpcc_lift_sides: true,
            mpcc_polish_after: 0,
            mpcc_polish_resume: true,
            mpcc_polish_iter: 15,
            mpcc_polish_ratio: 0.1,
            mpcc_polish_threshold: 1e-2,
            mpcc_polish_mu: 1e-4,
            verbose: false,
        }
    }
}

/// An invalid setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid setting {name} = {value}: {why}")]
pub struct SettingsError {
    /// The field.
    pub name: &'static str,
    /// Its value, formatted.
    pub value: String,
    /// What it must satisfy.
    pub why: &'static str,
}

impl Settings {
    /// Checks every field's range.
    ///
    /// # Errors
    /// The first field out of range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let positive: [(&'static str, f64); 10] = [
            ("tol", self.tol),
            ("constr_viol_tol", self.constr_viol_tol),
            ("dual_inf_tol", self.dual_inf_tol),
            ("compl_inf_tol", self.compl_inf_tol),
            ("acceptable_tol", self.acceptable_tol),
            ("stall_tol", self.stall_tol),
            ("mu_init", self.mu_init),
            ("bound_push", self.bound_push),
            ("bound_mult_init", self.bound_mult_init),
            ("mpcc_tol", self.mpcc_tol),
        ];
        for (name, value) in positive {
            if !(value > 0.0 && value.is_finite()) {
                return Err(SettingsError {
                    name,
                    value: value.to_string(),
                    why: "must be positive and finite",
                });
            }
        }
        if !(self.tau_min > 0.0 && self.tau_min < 1.0) {
            return Err(SettingsError {
                name: "tau_min",
                value: self.tau_min.to_string(),
                why: "must lie in (0, 1)",
            });
        }
        if !(self.bound_relax_factor >= 0.0 && self.bound_relax_factor < 1e-2) {
            return Err(SettingsError {
                name: "bound_relax_factor",
                value: self.bound_relax_factor.to_string(),
                why: "must lie in [0, 1e-2)",
            });
        }
        if !(self.nlp_scaling_max_gradient >= 0.0) {
            return Err(SettingsError {
                name: "nlp_scaling_max_gradient",
                value: self.nlp_scaling_max_gradient.to_string(),
                why: "must be ≥ 0",
            });
        }
        if !(self.mpcc_init > 0.0 && self.mpcc_relax_init > 0.0 && self.mpcc_factor > 1.0) {
            return Err(SettingsError {
                name: "mpcc_init/mpcc_factor",
                value: format!("{}/{}", self.mpcc_init, self.mpcc_factor),
                why: "need mpcc_init > 0 and mpcc_factor > 1",
            });
        }
        if !(self.mpcc_polish_ratio > 0.0
            && self.mpcc_polish_threshold > 0.0
            && self.mpcc_polish_mu > 0.0
            && self.mpcc_polish_mu.is_finite()
            && self.mpcc_polish_iter > 0)
        {
            return Err(SettingsError {
                name: "mpcc_polish_ratio/threshold/mu/iter",
                value: format!(
                    "{}/{}/{}/{}",
                    self.mpcc_polish_ratio,
                    self.mpcc_polish_threshold,
                    self.mpcc_polish_mu,
                    self.mpcc_polish_iter
                ),
                why: "need ratio, threshold and a finite mu > 0 and iter ≥ 1",
            });
        }
        if self.max_iter == 0 {
            return Err(SettingsError {
                name: "max_iter",
                value: "0".into(),
                why: "must be ≥ 1",
            });
        }
        Ok(())
    }

    /// A builder starting from the defaults.
    pub fn builder() -> SettingsBuilder {
        SettingsBuilder::default()
    }
}

/// Builder for [`Settings`]: `Settings::builder().tol(1e-9).verbose(true).build()?`.
#[derive(Debug, Clone, Default)]
pub struct SettingsBuilder {
    settings: Settings,
}

macro_rules! setters {
    ($($name:ident: $ty:ty),* $(,)?) => {
        impl SettingsBuilder {
            $(
                #[doc = concat!("Sets [`Settings::", stringify!($name), "`].")]
                pub fn $name(mut self, value: $ty) -> Self {
                    self.settings.$name = value;
                    self
                }
            )*
        }
    };
}

setters!(
    tol: f64, constr_viol_tol: f64, dual_inf_tol: f64, compl_inf_tol: f64, acceptable_tol: f64,
    acceptable_iter: usize, stall_iter: usize, stall_tol: f64, max_iter: usize,
    time_limit: Option<Duration>, mu_init: f64,
    barrier: BarrierStrategy, tau_min: f64, bound_relax_factor: f64,
    nlp_scaling_max_gradient: f64, bound_push: f64, bound_mult_init: f64,
    constr_mult_init_max: f64, least_squares_init_duals: bool, max_soc: usize,
    restoration: bool, perturbation_memory: bool, linear_solver: LinearSolver, dense_threshold: usize,
    sparse_ordering: crate::solver::kkt::KktOrdering,
    mpcc: MpccStrategy, mpcc_tol: f64, mpcc_init: f64, mpcc_relax_init: f64, mpcc_factor: f64,
    mpcc_max_outer: usize, mpcc_pair_duals: bool, mpcc_lift_sides: bool,
    mpcc_polish_after: usize, mpcc_polish_resume: bool, mpcc_polish_iter: usize, mpcc_polish_ratio: f64,
    mpcc_polish_threshold: f64, mpcc_polish_mu: f64, verbose: bool,
);

impl SettingsBuilder {
    /// Validates and returns the settings.
    ///
    /// # Errors
    /// [`SettingsError`] for a field out of range.
    pub fn build(self) -> Result<Settings, SettingsError> {
        self.settings.validate()?;
        Ok(self.settings)
    }
}
