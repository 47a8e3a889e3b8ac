//! MPC parameters with their reference values (sicnav-controller spec §0.2, §1.1, §1.6–§1.9).
//! Lengths in m, speeds in m/s, angles in rad, times in s.

use std::time::Duration;

use serde::{Deserialize, Serialize};
use sicnav_weights::{KdeConfig, UpdateConfig, WeightForm};

/// Stage-cost weights (the diagonal of `Q`, `Q_N`, `R` of §1.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// `q_x`, `q_y`: position error.
    pub position: f64,
    /// `q_θ` on each of `sin Δθ`, `cos Δθ` (a constant at unit `(s, c)`, kept for fidelity).
    pub heading: f64,
    /// `q_v_prev`: speed (against the reference 0).
    pub speed: f64,
    /// `q_v_prev_dot`: longitudinal acceleration.
    pub acceleration: f64,
    /// `q_om_prev_dot`: angular acceleration.
    pub angular_acceleration: f64,
    /// `r_ω`: turn rate.
    pub turn_rate: f64,
    /// `term_q_coeff`: terminal factor on position and speed.
    pub terminal: f64,
    /// `term_q_theta`: extra terminal factor on the heading and speed terms.
    pub terminal_heading: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            position: 1.0,
            heading: 0.05,
            speed: 2.5,
            acceleration: 3.5,
            angular_acceleration: 0.1,
            turn_rate: 50.0,
            terminal: 75.0,
            terminal_heading: 2.0,
        }
    }
}

impl Weights {
    /// The T-RO code's hard-coded cost (§1.12, `mpc_env.py` L103-107): `Q = diag(1, 1, 0, …)`
    /// on the position, `Q_N = 100·Q`, `R = 0.1` on ω, nothing on the heading, the speed and
    /// the speed changes.
    pub fn tro() -> Self {
        Weights {
            position: 1.0,
            heading: 0.0,
            speed: 0.0,
            acceleration: 0.0,
            angular_acceleration: 0.0,
            turn_rate: 0.1,
            terminal: 100.0,
            terminal_heading: 0.0,
        }
    }
}

/// Which human model the MPC uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HumanModel {
    /// Constant velocity, no lower level (the MPC-CVMM baseline, §1.13).
    #[default]
    ConstantVelocity,
    /// One ORCA QP per human per stage through its KKT conditions (the bilevel SICNav model,
    /// §1.4), goals by CVG (§1.8); parameters in [`OrcaModel`].
    OrcaKkt,
}

/// Where the goals `g_i` of the lower-level humans come from (§1.8).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalModel {
    /// Constant-velocity goals `g = p + goal_horizon·v`, fixed over the horizon (SICNav-CVG).
    #[default]
    Cvg,
    /// Goals from weighted prediction samples, re-weighted inside the horizon by the predicted
    /// human positions (SICNav-JMID / SICNav-iMID, eqs. 5–6).
    Samples(SampleModel),
}

/// The sample-based goal model: how many samples to draw and keep, and the in-horizon update
/// (§1.8, §4.1–4.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SampleModel {
    /// Joint samples (JMID, one weight vector) or individual ones (iMID, one per human).
    pub form: WeightForm,
    /// Samples drawn per step by the built-in predictor (reference 100; a custom predictor
    /// chooses its own number).
    pub candidates: usize,
    /// Samples kept by the KDE top-k selection (reference 15).
    pub keep: usize,
    /// Past positions handed to the predictor, the current one included (reference 6), taken
    /// from the simulator's per-human history.
    pub history: usize,
    /// KDE of the top-k selection (§4.3).
    pub kde: KdeConfig,
    /// The weight update (κ = 2^10, floors, stateful).
    pub update: UpdateConfig,
    /// The slacked "stay near the predictions" rows (§1.7).
    pub near_predictions: bool,
    /// Velocity noise (m/s, standard deviation per axis) of the built-in noisy
    /// constant-velocity predictor, used when no other predictor is given.
    pub cv_noise: f64,
    /// Seed of the built-in predictor (reset at every episode).
    pub seed: u64,
}

impl SampleModel {
    /// The reference joint model (JMID): 100 samples → top 15 by the joint KDE, 6 past frames.
    pub fn joint() -> Self {
        SampleModel {
            form: WeightForm::Joint,
            candidates: 100,
            keep: 15,
            history: 6,
            kde: KdeConfig::joint_reference(),
            update: UpdateConfig::reference(),
            near_predictions: true,
            cv_noise: 0.2,
            seed: 0,
        }
    }

    /// The reference individual model (iMID): per-human KDE (bandwidth 0.05 m) and weights.
    pub fn individual() -> Self {
        SampleModel {
            form: WeightForm::Individual,
            kde: KdeConfig::individual_reference(),
            ..Self::joint()
        }
    }
}

/// The MPC's model of the humans' ORCA (policy `[humans]`, `[mpc_env]` of §0.2, §1.4, §1.8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrcaModel {
    /// ORCA time horizon τ against agents (s).
    pub time_horizon: f64,
    /// ORCA time horizon τ_obst against walls (s).
    pub time_horizon_obst: f64,
    /// Model radius of a human `r + safety_space + 0.01` (m).
    pub human_radius: f64,
    /// Model radius of the robot `r + 0.01` (m).
    pub robot_radius: f64,
    /// Human speed limit `v_max` (m/s).
    pub max_speed: f64,
    /// Human acceleration limit `a_max` (m/s²).
    pub max_acceleration: f64,
    /// `orca_ksi_scaling` σ of the relaxations ξ, ξ2. It scales only the variables `ξ`, which
    /// the transcription eliminates, so it changes neither the solution nor the iterations;
    /// it is kept for the QP solvers of the warm start and for reading `ξ` back
    /// ([`crate::MpcProblem::relaxations`]).
    pub ksi_scaling: f64,
    /// CVG goal horizon: `g = p + horizon·v` (s).
    pub goal_horizon: f64,
    /// Line invalidation radius of the agent lines (m/s).
    pub invalidation_radius: f64,
    /// Initial ℓ1 complementarity penalty π₀ of the solver.
    pub penalty_init: f64,
    /// Factor by which π grows between outer solves.
    pub penalty_factor: f64,
    /// Maximum outer (penalty) solves.
    pub penalty_max_outer: usize,
    /// The solver's complementarity tolerance on `max min(a, b)`: a solve whose pairs meet it
    /// ends the outer loop.
    pub complementarity_tol: f64,
    /// Acceptance: largest `|a·b|` over the complementarity pairs (the reference's
    /// `λ ⊙ g = 0` residual, §1.9).
    pub acceptance_complementarity: f64,
    /// Acceptance: the solution's cost must not exceed the warm start's (§1.9, KKT model
    /// without MID).
    pub require_cost_decrease: bool,
    /// Debug: recompute every lower-level QP at each accepted solution
    /// ([`verify_lower_level`](crate::verify_lower_level)) and store the result in the report.
    pub verify: bool,
}

impl Default for OrcaModel {
    fn default() -> Self {
        OrcaModel {
            time_horizon: 2.5,
            time_horizon_obst: 1.5,
            human_radius: 0.20 + 0.05 + 0.01,
            robot_radius: 0.25 + 0.01,
            max_speed: 1.5,
            max_acceleration: 2.0,
            ksi_scaling: 1e-2,
            goal_horizon: 3.0,
            invalidation_radius: 20.0,
            penalty_init: 100.0,
            penalty_factor: 10.0,
            penalty_max_outer: 3,
            complementarity_tol: 1e-3,
            acceptance_complementarity: 5e-2,
            require_cost_decrease: true,
            verify: false,
        }
    }
}

/// How a solve without a previous plan to shift is started (an episode's first solve, or one
/// after a fallback).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColdStart {
    /// The controls of the ORCA-as-robot policy rolled out over the horizon (§1.10).
    OrcaRollout,
    /// The plan of the single-level MPC with constant-velocity humans (the MPC-CVMM problem
    /// of the same configuration), itself started from the ORCA rollout. Only the bilevel
    /// model ([`HumanModel::OrcaKkt`]) uses it; for the others it is the ORCA rollout.
    /// Measured on 2026-12-24 (docs/mpc.md): SICNav-CVG at `N = 8` ends 5 instead of 20 of
    /// 40 episodes' first solves at the iteration limit (38 → 21 iterations on average).
    #[default]
    SingleLevel,
}

/// How each MPC solve is started and when it stops (sicnav-ipm settings the planner sets;
/// the reference acados stops at 1e-3 on every residual, §1.9).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SolverOptions {
    /// Interior-point tolerance on the scaled KKT error (the violation and complementarity
    /// tolerances are 1e-4; a solve also ends after three iterations at the acceptable
    /// level 1e-4).
    pub tolerance: f64,
    /// Initial barrier parameter μ₀ of a warm-started solve.
    pub warm_start_mu: f64,
    /// Relative bound push of the warm start: how far inside its bounds every variable and
    /// slack starts (the inactive multipliers λ, which the warm start has at 0, start here).
    pub warm_start_bound_push: f64,
    /// Start with multipliers that cancel the complementarity penalty's gradient at the warm
    /// start ([`sicnav_ipm::Settings::mpcc_pair_duals`]): the warm start's lower levels are
    /// solved, so every pair holds there, and without them the penalty `π = 100` makes a
    /// dual infeasibility of about `π·max(λ, g)` that costs the first iterations.
    pub complementarity_duals: bool,
    /// Stall exit ([`sicnav_ipm::Settings::stall_iter`]): stop and return the best iterate
    /// once it is within [`SolverOptions::stall_tolerance`] and this many iterations have
    /// not improved it (0: off).
    pub stall_iterations: usize,
    /// The optimality error of the stall exit (the reference acados' tolerance 1e-3, §1.9).
    pub stall_tolerance: f64,
    /// Start a solve whose warm start is the shifted previous plan with that plan's
    /// multipliers of the robot rows shifted the same way (dynamics, speed changes,
    /// separations, walls; stage `k` takes those of stage `k + 1`, the last keeps its own;
    /// the lower-level and sample rows start at zero as before). Measured on 2026-12-24
    /// (docs/mpc.md): one iteration fewer at the median for every SICNav preset.
    pub shift_duals: bool,
    /// Give each lower-level primal row that is a complementarity side its own slack
    /// variable, so that the penalty's products `λ_j·t_j` are of variables
    /// ([`sicnav_ipm::Settings::mpcc_lift_sides`]). Without it the product `λ_j·g_j(x)`
    /// is negative wherever `g_j` is violated, and the iteration-limited solves were seen
    /// trading a violated lower level (stationarity off by ~1) for that penalty. Measured on
    /// 2026-12-24 (docs/mpc.md): SICNav-CVG 242 → 59 iteration-limited solves in 500
    /// episodes.
    pub lift_pair_rows: bool,
    /// How a solve without a previous plan is started.
    pub cold_start: ColdStart,
    /// Branch polish ([`sicnav_ipm::Settings::mpcc_polish_after`]; 0: off): after this
    /// many penalty iterations without a solution, the complementarity pairs clearly on one
    /// branch (`λ_j` or its lower-level row's slack `t_j` at 0) are fixed there and the
    /// restricted problem is solved, for at most
    /// [`SolverOptions::branch_polish_iterations`] iterations per run; a run without a
    /// solution ends the solve with its best iterate (which the §1.9 acceptance test then
    /// judges). Only for horizons of at least [`SolverOptions::branch_polish_min_horizon`].
    /// Measured on 2026-12-25 (docs/mpc.md "Speed"): at N = 8 the solves of ≥ 40
    /// iterations fall from 191 to 20 of 2,230 (SICNav-CVG, 200 episodes; lower levels off
    /// by more than 1e-3 m/s 82 → 51) and from 181 to 35 of 1,135 (SICNav-JMID, 100
    /// episodes; 110 → 116), with the same successes.
    pub branch_polish_after: usize,
    /// Iteration budget of each branch-polish run (0 counts as 1).
    pub branch_polish_iterations: usize,
    /// The branch polish applies to horizons `N ≥` this: 8 by default (at N = 4 it
    /// shortened the tails as well, but left more lower levels off by more than 1e-3 m/s for
    /// SICNav-JMID, SICNav-T-RO and SICNav-np), 4 in [`MpcConfig::sicnav_cvg`].
    pub branch_polish_min_horizon: usize,
}

impl Default for SolverOptions {
    /// The measured choice of 2026-12-22 (docs/mpc.md: SICNav-CVG needs 14.0 instead of
    /// 18.95 iterations per solve over 30 corridor episodes, with the same closed loop), with
    /// the shifted multipliers and the lifted pair rows of 2026-12-24.
    fn default() -> Self {
        SolverOptions {
            tolerance: 1e-4,
            warm_start_mu: 1e-2,
            warm_start_bound_push: 1e-2,
            complementarity_duals: true,
            stall_iterations: 3,
            stall_tolerance: 1e-3,
            shift_duals: true,
            lift_pair_rows: true,
            cold_start: ColdStart::SingleLevel,
            branch_polish_after: 20,
            branch_polish_iterations: 15,
            branch_polish_min_horizon: 8,
        }
    }
}

impl SolverOptions {
    /// The settings used until 2026-12-22: tolerance 1e-6 (acceptable 1e-4), bound push
    /// 1e-3, multipliers from zero.
    pub fn before_2026_12_22() -> Self {
        SolverOptions {
            tolerance: 1e-6,
            warm_start_mu: 1e-2,
            warm_start_bound_push: 1e-3,
            complementarity_duals: false,
            stall_iterations: 0,
            stall_tolerance: 1e-3,
            shift_duals: false,
            lift_pair_rows: false,
            cold_start: ColdStart::OrcaRollout,
            branch_polish_after: 0,
            branch_polish_iterations: 15,
            branch_polish_min_horizon: 8,
        }
    }
}

/// The MPC configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MpcConfig {
    /// Number of stages `N`.
    pub horizon: usize,
    /// Time step Δt (s).
    pub dt: f64,
    /// Cost weights.
    pub weights: Weights,
    /// Multiply every stage cost and stage slack penalty by Δt (acados v0.2.6 quirk, §1.1).
    pub scale_stage_costs_by_dt: bool,
    /// Robot radius (m).
    pub robot_radius: f64,
    /// Extra buffer of the robot–human separation (`rob_len_buffer`) (m); `d_j = r_h + r_rob +
    /// buffer + 0.01`.
    pub robot_buffer: f64,
    /// Speed bounds `[v_min, v_max]` (m/s).
    pub v_bounds: [f64; 2],
    /// Turn-rate bounds `[ω_min, ω_max]` (rad/s).
    pub omega_bounds: [f64; 2],
    /// Speed-change limit `a` (m/s²).
    pub max_acceleration: f64,
    /// Braking limit `d` (m/s², positive).
    pub max_deceleration: f64,
    /// Quadratic slack penalty `Z`.
    pub slack_quadratic: f64,
    /// Linear slack penalty `z`.
    pub slack_linear: f64,
    /// The human model.
    pub human_model: HumanModel,
    /// Parameters of the ORCA human model ([`HumanModel::OrcaKkt`]).
    #[serde(default)]
    pub orca: OrcaModel,
    /// The goals of the ORCA human model.
    #[serde(default)]
    pub goals: GoalModel,
    /// Wall-clock budget of one planning call (s).
    pub time_budget: Duration,
    /// Interior-point iteration limit per solve (over the complementarity penalty's outer
    /// solves together, as the reference acados' 50 SQP iterations bound its whole solve).
    ///
    /// A lower limit bounds the worst-case time per step: at `N = 8`, 30 or 20 instead of
    /// the presets' 50 kept every success of SICNav-CVG (200 reference episodes) and
    /// SICNav-JMID (100) with navigation times within 0.03 s and contact steps within ±2,
    /// but the accepted plans' lower levels were off the exact ORCA response by more than
    /// 1e-3 m/s 1.8 to 4.2 times as often (docs/mpc.md, "Speed", eighteenth session).
    pub max_iterations: usize,
    /// Tolerances and warm-start settings of the solver.
    #[serde(default)]
    pub solver: SolverOptions,
    /// Acceptance: largest constraint violation of an accepted solution (§1.9: 5e-2; the
    /// T-RO code's 1e-3 in [`MpcConfig::sicnav_tro`], §1.12).
    pub acceptance_violation: f64,
    /// Use the reference's initial state: `v_prev = +‖velocity‖`, `ω_prev = 0` (§1.2).
    pub bug_compatible_initial_state: bool,
}

impl MpcConfig {
    /// The reference configuration (Diffusion version, `N = 4`, Δt = 0.25 s).
    pub fn reference() -> Self {
        MpcConfig {
            horizon: 4,
            dt: 0.25,
            weights: Weights::default(),
            scale_stage_costs_by_dt: true,
            robot_radius: 0.25,
            robot_buffer: 0.01,
            v_bounds: [-0.95, 0.95],
            omega_bounds: [-(60f64.to_radians() - 0.001), 60f64.to_radians()],
            max_acceleration: 0.5,
            max_deceleration: 1.5,
            slack_quadratic: 1e4,
            slack_linear: 10.0,
            human_model: HumanModel::ConstantVelocity,
            orca: OrcaModel::default(),
            goals: GoalModel::Cvg,
            time_budget: Duration::from_millis(50),
            max_iterations: 100,
            solver: SolverOptions::default(),
            acceptance_violation: 5e-2,
            bug_compatible_initial_state: false,
        }
    }

    /// SICNav-CVG: the reference configuration with the bilevel ORCA-KKT human model, and
    /// at most 50 interior-point iterations per solve (the reference acados'
    /// `nlp_solver_max_iter`, §1.9): the solves that would run longer are the hard tail, which
    /// the cap halves at unchanged closed-loop metrics (docs/mpc.md). The branch polish
    /// ([`SolverOptions::branch_polish_after`]) is on at every horizon here: at N = 4 it cut
    /// the solves of ≥ 40 iterations from 107 to 4 in 500 reference episodes with the lower
    /// levels as close (45 → 41 off by more than 1e-3 m/s) and the same closed loop (500/500,
    /// 32 → 33 contact steps). The presets derived from this one polish only from N = 8:
    /// at N = 4 the polish loosened their lower levels.
    pub fn sicnav_cvg() -> Self {
        MpcConfig {
            human_model: HumanModel::OrcaKkt,
            max_iterations: 50,
            solver: SolverOptions {
                branch_polish_min_horizon: 4,
                ..SolverOptions::default()
            },
            ..Self::reference()
        }
    }

    /// SICNav-np: SICNav-CVG with the human-model assumption of the authors' T-RO code
    /// (§1.12, `campc.py` L1285-1314): goals `g = p + 2v` with `v_pref = g − p`, i.e. each
    /// modelled human prefers twice its current velocity, capped at
    /// `human_v_max_assumption` = 0.5 m/s (instead of the RA-L code's 1.49 m/s toward
    /// `p + 3v`). Here `v_pref = (g − p)/Δt`, so the goal horizon is `2Δt`; the speed cap
    /// is the lower level's `v_max`. Everything else as [`MpcConfig::sicnav_cvg`].
    pub fn sicnav_np() -> Self {
        let mut c = Self::sicnav_cvg();
        c.orca.goal_horizon = 2.0 * c.dt;
        c.orca.max_speed = 0.5;
        c.solver.branch_polish_min_horizon = SolverOptions::default().branch_polish_min_horizon;
        c
    }

    /// SICNav-T-RO: [`MpcConfig::sicnav_np`] (the T-RO human model) with the T-RO code's cost
    /// ([`Weights::tro`]) and no Δt scaling of the stage costs (an acados quirk the CasADi
    /// code does not have), i.e. the authors' earlier SICNav as far as its cost and human
    /// model go. Not reproduced from §1.12: its robot state `[x, y, θ, v_prev]` and input
    /// rows, the lower level without the acceleration disc, one slack per constraint type with
    /// penalties 1e9, IPOPT. The RA-L weights' turn rate `r_ω = 50` is what leaves the robot
    /// beside the goal in a point-stabilisation minimum (Table II notes in docs/mpc.md);
    /// with `R = 0.1` it turns.
    ///
    /// Acceptance as in the T-RO code (§1.12): a solution is kept only with a constraint
    /// violation below 1e-3, IPOPT's `acceptable_constr_viol_tol` and the `inf_pr < 1e-3`
    /// its callback asks of an iterate kept at `Maximum_Iterations_Exceeded`, instead of the
    /// acados code's 5e-2 (§1.9). An iteration-limited solve between the two planned the
    /// one contact step this preset had in 500 reference episodes (docs/mpc.md).
    pub fn sicnav_tro() -> Self {
        MpcConfig {
            acceptance_violation: 1e-3,
            ..Self::sicnav_np().with_tro_cost()
        }
    }

    /// This configuration with the T-RO code's cost: [`Weights::tro`] and no Δt scaling of
    /// the stage costs (§1.12).
    pub fn with_tro_cost(self) -> Self {
        MpcConfig {
            weights: Weights::tro(),
            scale_stage_costs_by_dt: false,
            ..self
        }
    }

    /// SICNav-JMID: the bilevel model with goals from joint prediction samples (§1.8), the
    /// relaxation scaling σξ forced to 1 and no cost-decrease requirement, as in the
    /// reference's MID path (§1.4, §1.9).
    pub fn sicnav_jmid() -> Self {
        let mut c = Self::sicnav_cvg();
        c.orca.ksi_scaling = 1.0;
        c.orca.require_cost_decrease = false;
        c.goals = GoalModel::Samples(SampleModel::joint());
        c.solver.branch_polish_min_horizon = SolverOptions::default().branch_polish_min_horizon;
        c
    }

    /// SICNav-iMID: as [`MpcConfig::sicnav_jmid`] with individual samples and weights.
    pub fn sicnav_imid() -> Self {
        MpcConfig {
            goals: GoalModel::Samples(SampleModel::individual()),
            ..Self::sicnav_jmid()
        }
    }

    /// The paper's horizon: `T = 2 s`, `N = 8`.
    pub fn paper() -> Self {
        MpcConfig {
            horizon: 8,
            ..Self::reference()
        }
    }

    /// Wall clearance `ρ = r_rob + buffer`, buffer = `v_max Δt − r + 0.01` if `v_max Δt ≥ r`
    /// else 0.05 (§1.7).
    pub fn wall_clearance(&self) -> f64 {
        let reach = self.v_bounds[1] * self.dt;
        let buffer = if reach >= self.robot_radius {
            reach - self.robot_radius + 0.01
        } else {
            0.05
        };
        self.robot_radius + buffer
    }

    /// Robot–human separation distance for a human of radius `r_h`.
    pub fn separation(&self, human_radius: f64) -> f64 {
        human_radius + self.robot_radius + self.robot_buffer + 0.01
    }

    /// Checks the values.
    ///
    /// # Errors
    /// [`MpcError::Config`](crate::MpcError::Config) naming the first bad field.
    pub fn validate(&self) -> Result<(), crate::MpcError> {
        let bad = |what: &'static str| Err(crate::MpcError::Config(what));
        if self.horizon == 0 || self.horizon > 100 {
            return bad("horizon must be in 1..=100");
        }
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return bad("dt must be positive");
        }
        if !(self.v_bounds[0] < self.v_bounds[1] && self.omega_bounds[0] < self.omega_bounds[1]) {
            return bad("v_bounds / omega_bounds must be increasing");
        }
        if !(self.max_acceleration > 0.0 && self.max_deceleration > 0.0) {
            return bad("max_acceleration and max_deceleration must be positive");
        }
        if !(self.slack_quadratic >= 0.0 && self.slack_linear >= 0.0) {
            return bad("slack penalties must be nonnegative");
        }
        if self.max_iterations == 0 {
            return bad("max_iterations must be positive");
        }
        let so = &self.solver;
        let positive_ok = [so.tolerance, so.warm_start_mu, so.stall_tolerance]
            .iter()
            .all(|v| *v > 0.0 && v.is_finite());
        let push_ok = so.warm_start_bound_push > 0.0 && so.warm_start_bound_push < 0.5;
        if !(positive_ok && push_ok) {
            return bad(
                "solver tolerance, warm-start mu and stall tolerance must be positive, bound push in (0, 0.5)",
            );
        }
        let m = &self.orca;
        let positive = [
            m.time_horizon,
            m.time_horizon_obst,
            m.human_radius,
            m.robot_radius,
            m.max_speed,
            m.max_acceleration,
            m.ksi_scaling,
            m.invalidation_radius,
            m.penalty_init,
            m.complementarity_tol,
        ];
        if !positive.iter().all(|v| *v > 0.0 && v.is_finite()) {
            return bad("orca model parameters must be positive and finite");
        }
        if m.penalty_factor.is_nan() || m.penalty_factor <= 1.0 || m.penalty_max_outer == 0 {
            return bad("orca penalty_factor must exceed 1 and penalty_max_outer be positive");
        }
        if let GoalModel::Samples(sm) = &self.goals {
            if sm.candidates == 0 || sm.keep == 0 || sm.history == 0 {
                return bad("sample model candidates, keep and history must be positive");
            }
            if sm.update.validate().is_err() || sm.kde.validate().is_err() {
                return bad("sample model update or KDE parameters out of range");
            }
            if sm.update.renormalise_goals {
                return bad(
                    "renormalised goals are not transcribed (the reference does not use them)",
                );
            }
            if !(sm.cv_noise.is_finite() && sm.cv_noise >= 0.0) {
                return bad("sample model cv_noise must be finite and nonnegative");
            }
        }
        Ok(())
    }
}

impl Default for MpcConfig {
    fn default() -> Self {
        Self::reference()
    }
}
