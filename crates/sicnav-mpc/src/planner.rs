//! The MPC as a [`sicnav_sim::Planner`]: observation → data, warm start, solve within the time
//! budget, acceptance test and fallback chain (sicnav-controller spec §1.9, §1.10).
//!
//! Per control step:
//! 1. The initial state is read from the observation (`v_prev` = the signed forward speed,
//!    `ω_prev` = the observed turn rate; the reference's `+‖velocity‖` and `0` with
//!    [`MpcConfig::bug_compatible_initial_state`]).
//! 2. Warm start: the previous solution's controls shifted by one stage (last control
//!    repeated) and rolled out exactly through the dynamics; without an accepted previous
//!    solution, a cold start ([`SolverOptions::cold_start`](crate::SolverOptions)): a
//!    rollout of the ORCA-as-robot policy ([`OrcaRobot`]) over the horizon on the predicted
//!    humans, and with the bilevel model by default the plan of the single-level MPC started
//!    from it ([`crate::single_level_start`]). Slacks start at the rows' violations. With the ORCA-KKT model the
//!    humans are rolled forward along that robot trajectory with their own lower-level QPs
//!    ([`crate::warm_start`]). With the shifted plan, the multipliers of its robot rows are
//!    shifted the same way ([`SolverOptions::shift_duals`](crate::SolverOptions)).
//! 3. The NLP is solved with sicnav-ipm, with the remaining time budget as its deadline.
//! 4. Acceptance: status solved, acceptable, iteration limit or time limit, and largest
//!    violation of the dynamics and bounds ≤ [`MpcConfig::acceptance_violation`]. With the
//!    ORCA-KKT human model also a remaining complementarity (`ComplementarityNotSatisfied`)
//!    whose largest product `|λ_j g_j|` is at most
//!    [`OrcaModel::acceptance_complementarity`](crate::OrcaModel) (the reference's `λ ⊙ g`
//!    residual), and, if [`OrcaModel::require_cost_decrease`](crate::OrcaModel), a cost not
//!    above the warm start's (§1.9).
//! 5. Otherwise, in order: the first control of the ORCA-robot warm start; the previous
//!    accepted plan shifted (at most `N` times in a row); the emergency brake.
//!
//! The planner never panics on an observation and always returns a finite action.

use std::time::Instant;

use sicnav_dynamics::{emergency_brake, TimeStep, UnicycleLimits};
use sicnav_ipm::{LinearSolver, MpccStrategy, Settings, Solver, Status, WarmStart};
use sicnav_sim::planners::OrcaRobot;
use sicnav_sim::{Action, HumanObservation, Observation, Planner, RobotObservation, Vec2};

use rand::rngs::StdRng;
use rand::SeedableRng;
use sicnav_weights::{
    top_k_individual, top_k_joint, ConstantVelocity, History, NoisyConstantVelocity, Predictor,
    WeightForm,
};

use crate::config::{ColdStart, GoalModel, HumanModel, MpcConfig, SampleModel, SolverOptions};
use crate::error::MpcError;
use crate::problem::{Layout, MpcData, MpcProblem, SampleGoals, NX};
use crate::single_level_start::SingleLevelStart;
use crate::verify::{verify_lower_level, LowerLevelCheck};
use crate::warm_start::{shifted_robot_duals, start_from_controls};

/// Which option produced the applied action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Decision {
    /// No step planned yet.
    #[default]
    None,
    /// The MPC solution passed the acceptance test.
    Mpc,
    /// The ORCA-robot warm start (the MPC solution was rejected).
    WarmStart,
    /// The previous plan, shifted.
    PreviousPlan,
    /// The emergency brake.
    Brake,
}

/// What happened in the last planning call.
#[derive(Debug, Clone, Default)]
pub struct StepReport {
    /// Which option was applied.
    pub decision: Decision,
    /// The solver status (Unsolved if the solver did not run).
    pub status: Status,
    /// Interior-point iterations.
    pub iterations: usize,
    /// Largest violation of the dynamics and bounds at the solution.
    pub violation: f64,
    /// Wall-clock time of the whole call (s).
    pub time: f64,
    /// Time in the solver (s).
    pub solve_time: f64,
    /// Whether the warm start was the shifted previous plan (else a cold start,
    /// [`SolverOptions::cold_start`](crate::SolverOptions)).
    pub shifted_start: bool,
    /// Interior-point iterations of the cold start's single-level solve (0 if none ran or it
    /// was not used: [`ColdStart::SingleLevel`](crate::ColdStart)).
    pub cold_start_iterations: usize,
    /// Outer (penalty) solves of the complementarity loop (branch-polish runs included).
    pub outer: usize,
    /// Complementarity sides the branch polish held at their bounds in the run that gave
    /// the solution (0: not a polish run, or one that fixed nothing;
    /// [`SolverOptions::branch_polish_after`](crate::SolverOptions)).
    pub polish_fixed: usize,
    /// Solver time (s) in function evaluations, Hessian evaluations, KKT factorisations and
    /// KKT solves.
    pub solver_times: [f64; 4],
    /// Solver time (s) evaluating the line search's trial points (second-order corrections'
    /// included; its objective and constraint evaluations are part of `solver_times[0]`).
    pub line_search_time: f64,
    /// Trial points the line search and the second-order corrections evaluated.
    pub trial_points: usize,
    /// Largest complementarity product `|a·b|` at the solution (ORCA-KKT model).
    pub complementarity: f64,
    /// Cost of the warm start and of the solution.
    pub costs: [f64; 2],
    /// Lower-level QPs of the warm start that failed.
    pub warm_start_failures: usize,
    /// KKT factorisations of the solve (all inertia-correction attempts).
    pub factorizations: usize,
    /// Iterations of the solve spent in the feasibility restoration phase (included in
    /// `iterations`).
    pub restoration_iterations: usize,
    /// Variables and rows of the NLP.
    pub size: [usize; 2],
    /// Independent check of the solution ([`crate::OrcaModel::verify`]).
    pub verification: Option<LowerLevelCheck>,
    /// Why no MPC solution was attempted or kept, when an error stopped it (a failed
    /// prediction, a solver set-up error); the fallback was applied.
    pub error: Option<MpcError>,
}

/// An accepted solution kept for the next steps' warm starts and fallbacks.
#[derive(Debug, Clone)]
struct PreviousPlan {
    /// The primal solution.
    z: Vec<f64>,
    /// Its constraint multipliers (the next warm start's robot rows,
    /// [`SolverOptions::shift_duals`](crate::SolverOptions)).
    y: Vec<f64>,
    /// How many times in a row it was applied as the fallback.
    used: usize,
}

/// The MPC planner.
pub struct MpcPlanner {
    name: String,
    config: MpcConfig,
    solver: Option<Solver<MpcProblem>>,
    /// The last accepted solution and how many times in a row it was reused.
    previous: Option<PreviousPlan>,
    orca: OrcaRobot,
    /// The ORCA-robot action for the current observation, when the rollout computed it this
    /// step (the fallback reuses it instead of solving the same QP again).
    orca_action: Option<Action>,
    limits: UnicycleLimits,
    report: StepReport,
    /// The predictor of the sample-based goal model ([`GoalModel::Samples`]).
    predictor: Option<Box<dyn Predictor + Send>>,
    /// Whether `predictor` was supplied by the user (else the built-in noisy constant
    /// velocity, re-seeded at every episode).
    custom_predictor: bool,
    /// The single-level problem of the cold start ([`ColdStart::SingleLevel`]), made at the
    /// first cold start of the bilevel model.
    single_level: Option<SingleLevelStart>,
}

impl std::fmt::Debug for MpcPlanner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MpcPlanner")
            .field("name", &self.name)
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl MpcPlanner {
    /// A planner with this configuration, named `name` on the command line.
    ///
    /// # Errors
    /// [`MpcError::Config`] for an invalid configuration.
    pub fn new(name: &str, config: MpcConfig) -> Result<Self, MpcError> {
        config.validate()?;
        Ok(Self::build(name, config))
    }

    fn build(name: &str, config: MpcConfig) -> Self {
        let limits = UnicycleLimits {
            v_min: config.v_bounds[0],
            v_max: config.v_bounds[1],
            omega_min: config.omega_bounds[0],
            omega_max: config.omega_bounds[1],
            max_linear_acceleration: config.max_acceleration,
            braking_deceleration: config.max_deceleration,
            radius: config.robot_radius,
            ..UnicycleLimits::reference()
        };
        MpcPlanner {
            name: name.to_string(),
            solver: None,
            previous: None,
            orca: OrcaRobot::default(),
            orca_action: None,
            limits,
            report: StepReport::default(),
            predictor: Self::default_predictor(&config),
            custom_predictor: false,
            single_level: None,
            config,
        }
    }

    /// The built-in predictor of the sample model: constant velocity with Gaussian velocity
    /// noise, `max(N, 8)` steps of Δt, seeded by [`SampleModel::seed`].
    fn default_predictor(config: &MpcConfig) -> Option<Box<dyn Predictor + Send>> {
        match config.goals {
            GoalModel::Samples(sm) => Some(Box::new(NoisyConstantVelocity::new(
                ConstantVelocity::new(config.horizon.max(8)),
                sm.candidates,
                sm.cv_noise,
                StdRng::seed_from_u64(sm.seed),
            ))),
            GoalModel::Cvg => None,
        }
    }

    /// A planner whose sample-based goal model ([`GoalModel::Samples`]) takes its samples from
    /// `predictor` (e.g. a JMID model). The predictor must return samples of every observed
    /// human, in observation order, spaced Δt, with at least `N` steps.
    ///
    /// # Errors
    /// [`MpcError::Config`] for an invalid configuration or one without sample goals.
    pub fn with_predictor(
        name: &str,
        config: MpcConfig,
        predictor: Box<dyn Predictor + Send>,
    ) -> Result<Self, MpcError> {
        config.validate()?;
        if !matches!(config.goals, GoalModel::Samples(_)) {
            return Err(MpcError::Config("a predictor needs GoalModel::Samples"));
        }
        let mut p = Self::build(name, config);
        p.predictor = Some(predictor);
        p.custom_predictor = true;
        Ok(p)
    }

    /// The MPC-CVMM baseline with the reference configuration.
    pub fn mpc_cvmm() -> Self {
        // The reference configuration is valid (a test checks it).
        Self::build("mpc-cvmm", MpcConfig::reference())
    }

    /// SICNav-CVG: the bilevel ORCA-KKT human model with CVG goals.
    pub fn sicnav_cvg() -> Self {
        Self::build("sicnav-cvg", MpcConfig::sicnav_cvg())
    }

    /// SICNav-np: SICNav-CVG with the T-RO code's human-model assumption
    /// ([`MpcConfig::sicnav_np`]).
    pub fn sicnav_np() -> Self {
        Self::build("sicnav-np", MpcConfig::sicnav_np())
    }

    /// SICNav-T-RO: the T-RO code's human model and cost ([`MpcConfig::sicnav_tro`]).
    pub fn sicnav_tro() -> Self {
        Self::build("sicnav-tro", MpcConfig::sicnav_tro())
    }

    /// SICNav-JMID with the built-in noisy constant-velocity predictor (joint samples).
    pub fn sicnav_jmid() -> Self {
        Self::build("sicnav-jmid", MpcConfig::sicnav_jmid())
    }

    /// SICNav-iMID with the built-in noisy constant-velocity predictor (individual samples).
    pub fn sicnav_imid() -> Self {
        Self::build("sicnav-imid", MpcConfig::sicnav_imid())
    }

    /// The configuration.
    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// What happened in the last call.
    pub fn last_report(&self) -> &StepReport {
        &self.report
    }

    fn initial_state(&self, r: &RobotObservation) -> [f64; NX] {
        let (s, c) = r.heading.sin_cos();
        let (v, w) = if self.config.bug_compatible_initial_state {
            (r.velocity.abs(), 0.0)
        } else {
            (r.speed, r.omega)
        };
        [r.position.x, r.position.y, s, c, v, w, 0.0, 0.0]
    }

    /// Samples for this step: the predictor's output on the history, reduced to the top-k by
    /// the KDE (§4.3).
    fn predict(&mut self, obs: &Observation, sm: &SampleModel) -> Result<SampleGoals, MpcError> {
        let err = |e: sicnav_weights::WeightsError| MpcError::Prediction(e.to_string());
        // The last `history` positions of each human as the simulator recorded them (spaced
        // by its step, warm-up included), the current one last.
        let past = obs
            .humans
            .iter()
            .map(|h| {
                let from = h.history.len().saturating_sub(sm.history);
                let mut p: Vec<[f64; 2]> = h.history[from..].iter().map(|v| [v.x, v.y]).collect();
                if p.is_empty() {
                    p.push([h.position.x, h.position.y]);
                }
                p
            })
            .collect();
        let history = History::new(past, obs.time_step, obs.time)
            .and_then(|h| {
                h.with_velocities(
                    obs.humans
                        .iter()
                        .map(|h| [h.velocity.x, h.velocity.y])
                        .collect(),
                )
            })
            .map_err(err)?;
        let predictor = self
            .predictor
            .as_mut()
            .ok_or_else(|| MpcError::Prediction("no predictor".into()))?;
        let raw = predictor.predict(&history).map_err(err)?;
        if raw.n_humans() != obs.humans.len() {
            return Err(MpcError::Prediction(format!(
                "{} humans predicted, {} observed",
                raw.n_humans(),
                obs.humans.len()
            )));
        }
        let aligned = (raw.first_time() - (obs.time + self.config.dt)).abs() <= 1e-6;
        if raw.n_steps() < self.config.horizon
            || (raw.dt() - self.config.dt).abs() > 1e-9
            || !aligned
        {
            return Err(MpcError::Prediction(format!(
                "samples of {} steps of {} s from t = {} s; the MPC needs at least {} steps of \
                 {} s from t = {} s",
                raw.n_steps(),
                raw.dt(),
                raw.first_time(),
                self.config.horizon,
                self.config.dt,
                obs.time + self.config.dt
            )));
        }
        let top = match sm.form {
            WeightForm::Joint => top_k_joint(&raw, sm.keep, &sm.kde),
            WeightForm::Individual => top_k_individual(&raw, sm.keep, &sm.kde),
        }
        .map_err(err)?;
        Ok(SampleGoals {
            samples: top.samples,
            update: sm.update,
            near_predictions: sm.near_predictions,
        })
    }

    fn data(&mut self, obs: &Observation) -> Result<MpcData, MpcError> {
        let mut data = self.cvg_data(obs);
        if let GoalModel::Samples(sm) = self.config.goals {
            if self.config.human_model == HumanModel::OrcaKkt && !obs.humans.is_empty() {
                let sg = self.predict(obs, &sm)?;
                data.human_goals = sg.initial_goals();
                data.samples = Some(sg);
            }
        }
        Ok(data)
    }

    fn cvg_data(&self, obs: &Observation) -> MpcData {
        let n = self.config.horizon;
        let dt = self.config.dt;
        let humans = (0..n)
            .map(|k| {
                let t = (k + 1) as f64 * dt;
                obs.humans
                    .iter()
                    .map(|h| {
                        [
                            h.position.x + t * h.velocity.x,
                            h.position.y + t * h.velocity.y,
                        ]
                    })
                    .collect()
            })
            .collect();
        let gh = self.config.orca.goal_horizon;
        MpcData {
            initial: self.initial_state(&obs.robot),
            goal: [obs.goal.x, obs.goal.y],
            humans,
            human_states: obs
                .humans
                .iter()
                .map(|h| [h.position.x, h.position.y, h.velocity.x, h.velocity.y])
                .collect(),
            human_goals: obs
                .humans
                .iter()
                .map(|h| {
                    [
                        h.position.x + gh * h.velocity.x,
                        h.position.y + gh * h.velocity.y,
                    ]
                })
                .collect(),
            separation: obs
                .humans
                .iter()
                .map(|h| self.config.separation(h.radius))
                .collect(),
            walls: obs
                .walls
                .iter()
                .map(|w| ([w.a.x, w.a.y], [w.b.x, w.b.y]))
                .collect(),
            samples: None,
        }
    }

    /// The controls of a start without a previous plan ([`SolverOptions::cold_start`]): the
    /// ORCA-robot rollout, or with [`ColdStart::SingleLevel`] and the bilevel model the plan
    /// of the single-level MPC started from it (the rollout if that solve is not usable).
    ///
    /// [`SolverOptions::cold_start`]: crate::SolverOptions
    fn cold_start(&mut self, obs: &Observation, t0: Instant) -> Vec<[f64; 2]> {
        let rollout = self.orca_rollout(obs);
        if self.config.solver.cold_start != ColdStart::SingleLevel
            || self.config.human_model != HumanModel::OrcaKkt
        {
            return rollout;
        }
        let remaining = self.config.time_budget.as_secs_f64() - t0.elapsed().as_secs_f64();
        let settings = self.settings(remaining);
        let data = self.cvg_data(obs);
        let max_violation = self.config.acceptance_violation;
        let single = self
            .single_level
            .get_or_insert_with(|| SingleLevelStart::new(&self.config));
        match single.solve(data, &rollout, settings, max_violation) {
            Some(plan) => {
                self.report.cold_start_iterations = plan.iterations;
                plan.controls
            }
            None => rollout,
        }
    }

    /// Controls of the ORCA-robot policy over the horizon, on constant-velocity humans.
    fn orca_rollout(&mut self, obs: &Observation) -> Vec<[f64; 2]> {
        let dt = self.config.dt;
        let mut o = obs.clone();
        let mut controls = Vec::with_capacity(self.config.horizon);
        for k in 0..self.config.horizon {
            let a = self.orca.plan(&o);
            if k == 0 {
                self.orca_action = Some(a);
            }
            let (v, w) = if a.v.is_finite() && a.omega.is_finite() {
                (a.v, a.omega)
            } else {
                (0.0, 0.0)
            };
            let v = v.clamp(self.config.v_bounds[0], self.config.v_bounds[1]);
            let w = w.clamp(self.config.omega_bounds[0], self.config.omega_bounds[1]);
            controls.push([v, w]);
            // Advance the robot (rotate then translate) and the humans (constant velocity).
            let heading = o.robot.heading + w * dt;
            let vel = Vec2::new(v * heading.cos(), v * heading.sin());
            o.robot = RobotObservation {
                position: o.robot.position + vel.scale(dt),
                heading,
                speed: v,
                omega: w,
                velocity: vel,
                ..o.robot
            };
            o.humans = o
                .humans
                .iter()
                .map(|h| HumanObservation {
                    position: h.position + h.velocity.scale(dt),
                    ..h.clone()
                })
                .collect();
            o.time += dt;
        }
        controls
    }

    fn brake(&self, obs: &Observation) -> Action {
        let dt = TimeStep::new(self.config.dt).ok();
        let v = if obs.robot.speed.is_finite() {
            obs.robot.speed
        } else {
            0.0
        };
        match dt.and_then(|dt| emergency_brake(v, &self.limits, dt).ok()) {
            Some(a) if a.v.is_finite() && a.omega.is_finite() => a,
            _ => Action { v: 0.0, omega: 0.0 },
        }
    }

    fn observation_ok(obs: &Observation) -> bool {
        let r = &obs.robot;
        let finite = |v: Vec2| v.x.is_finite() && v.y.is_finite();
        finite(r.position)
            && r.heading.is_finite()
            && r.speed.is_finite()
            && r.omega.is_finite()
            && finite(obs.goal)
            && obs.time_step > 0.0
            && obs.humans.iter().all(|h| {
                finite(h.position) && finite(h.velocity) && h.radius.is_finite() && h.radius >= 0.0
            })
            && obs.walls.iter().all(|w| finite(w.a) && finite(w.b))
    }

    fn settings(&self, remaining: f64) -> Settings {
        let m = &self.config.orca;
        Settings {
            tol: self.config.solver.tolerance,
            acceptable_tol: 1e-4,
            acceptable_iter: 3,
            stall_iter: self.config.solver.stall_iterations,
            stall_tol: self.config.solver.stall_tolerance,
            max_iter: self.config.max_iterations,
            time_limit: Some(std::time::Duration::from_secs_f64(remaining.max(0.0))),
            linear_solver: LinearSolver::Auto,
            mpcc: MpccStrategy::Penalty,
            mpcc_init: m.penalty_init,
            mpcc_factor: m.penalty_factor,
            mpcc_max_outer: m.penalty_max_outer,
            mpcc_tol: m.complementarity_tol,
            // The MPC's Hessian stays indefinite from iteration to iteration: reuse δ_w (and
            // δ_c, which plain AMD needs for the dynamics equalities; AMD's fill is about a
            // sixth of the constraints-after-variables order's on this KKT).
            perturbation_memory: true,
            sparse_ordering: sicnav_ipm::solver::kkt::KktOrdering::Amd,
            // Constraint multipliers start at zero rather than at the least-squares estimate:
            // with the estimate (which AMD's zero equality pivots made fail silently until
            // 2026-12-15, so every solve had started from zero) SICNav-CVG needs 20.0
            // iterations per solve instead of 18.95 (30 closed-loop episodes, 30 instead of
            // 21 at the iteration limit): the penalised complementarity pairs keep the bound
            // multipliers far from the estimate's stationarity anyway. (With the pair duals
            // the start's `y` is given, and no estimate is made either way.)
            least_squares_init_duals: false,
            mpcc_pair_duals: self.config.solver.complementarity_duals,
            mpcc_lift_sides: self.config.solver.lift_pair_rows,
            mpcc_polish_after: if self.config.horizon
                >= self.config.solver.branch_polish_min_horizon
            {
                self.config.solver.branch_polish_after
            } else {
                0
            },
            mpcc_polish_iter: self.config.solver.branch_polish_iterations.max(1),
            // A polish run without a solution ends the solve: the acceptance test judges its
            // best iterate, and the fallbacks cover a rejection (resuming the penalty gave
            // back most of the shorter tail, docs/mpc.md).
            mpcc_polish_resume: false,
            ..Settings::default()
        }
    }

    /// The accepted solution, if any.
    fn solve(&mut self, obs: &Observation, t0: Instant) -> Result<Option<PreviousPlan>, MpcError> {
        let data = self.data(obs)?;
        let layout = Layout::of(&self.config, &data);
        let remaining = self.config.time_budget.as_secs_f64() - t0.elapsed().as_secs_f64();
        let settings = self.settings(remaining);
        let needs_new = self
            .solver
            .as_ref()
            .is_none_or(|s| s.problem().layout() != layout);
        if needs_new {
            let problem = MpcProblem::new(&self.config, data);
            self.solver = Some(
                Solver::new(problem, settings.clone())
                    .map_err(|e| MpcError::Solver(e.to_string()))?,
            );
            self.previous = None;
        } else if let Some(solver) = self.solver.as_mut() {
            solver.problem_mut().set_data(data);
        }
        let shifted = self.previous.as_ref().map(|PreviousPlan { z, .. }| {
            let mut u: Vec<[f64; 2]> = (0..layout.horizon)
                .map(|k| [z[layout.control(k)], z[layout.control(k) + 1]])
                .collect();
            u.remove(0);
            let last = u.last().copied().unwrap_or([0.0, 0.0]);
            u.push(last);
            u
        });
        self.report.shifted_start = shifted.is_some();
        // The cold start (the ORCA-robot rollout, N QPs, and possibly the single-level solve)
        // only when there is no previous plan to shift.
        let controls = match shifted {
            Some(u) => u,
            None => self.cold_start(obs, t0),
        };
        let Some(solver) = self.solver.as_ref() else {
            return Err(MpcError::Solver("no solver".into()));
        };
        let (start, failed) = start_from_controls(solver.problem(), &controls);
        self.report.warm_start_failures = failed;
        let start_cost = sicnav_ipm::NlpCallbacks::objective(solver.problem(), &start);
        // The deadline counts the prediction and the warm start already spent.
        let remaining = self.config.time_budget.as_secs_f64() - t0.elapsed().as_secs_f64();
        let settings = self.settings(remaining);
        let Some(solver) = self.solver.as_mut() else {
            return Err(MpcError::Solver("no solver".into()));
        };
        // The shifted plan's multipliers of the robot rows (the cold start, used when there
        // is no previous plan, has no duals to go with it).
        let y = self
            .previous
            .as_ref()
            .filter(|_| self.config.solver.shift_duals)
            .and_then(|p| shifted_robot_duals(&solver.problem().layout(), &p.y));
        prime_solver(solver, start, y, settings, &self.config.solver)?;
        let ts = Instant::now();
        let sol = solver
            .solve()
            .map_err(|e| MpcError::Solver(e.to_string()))?;
        self.report.solve_time = ts.elapsed().as_secs_f64();
        self.report.status = sol.status();
        self.report.iterations = sol.info.iterations;
        self.report.outer = sol.info.mpcc_outer;
        self.report.polish_fixed = sol.info.mpcc_polish_fixed;
        self.report.factorizations = sol.info.factorizations;
        self.report.restoration_iterations = sol.info.restoration_iterations;
        self.report.size = [sol.x.len(), sol.constraints.len()];
        let tm = &sol.info.timings;
        self.report.solver_times = [
            tm.function_evals.as_secs_f64(),
            tm.hessian_evals.as_secs_f64(),
            tm.factorization.as_secs_f64(),
            tm.linear_solves.as_secs_f64(),
        ];
        self.report.line_search_time = tm.line_search.as_secs_f64();
        self.report.trial_points = sol.info.trial_points;
        let problem = solver.problem();
        let (violation, complementarity) = problem.violation_and_complementarity(&sol.x);
        self.report.violation = violation;
        let lower = problem.layout().lower_level;
        let m = &self.config.orca;
        self.report.complementarity = complementarity;
        let cost = sicnav_ipm::NlpCallbacks::objective(problem, &sol.x);
        self.report.costs = [start_cost, cost];
        let usable = usable_status(sol.status())
            || (lower && sol.status() == Status::ComplementarityNotSatisfied);
        let finite = sol.x.iter().all(|v| v.is_finite());
        let kkt_ok = !lower
            || (complementarity <= m.acceptance_complementarity
                && (!m.require_cost_decrease || cost <= start_cost));
        let accepted = usable && finite && violation <= self.config.acceptance_violation && kkt_ok;
        if accepted && lower && m.verify {
            self.report.verification = Some(verify_lower_level(problem, &sol.x));
        }
        Ok(accepted.then(|| PreviousPlan {
            z: sol.x,
            y: sol.y,
            used: 0,
        }))
    }
}

/// Prepares `solver` for a solve from `start` (and the row multipliers `y`, if any): the
/// problem's start (the slacks' reference), the `settings` and the warm start with the
/// options' `μ₀` and bound push. Shared by the planner's solve and the single-level cold
/// start.
pub(crate) fn prime_solver(
    solver: &mut Solver<MpcProblem>,
    start: Vec<f64>,
    y: Option<Vec<f64>>,
    settings: Settings,
    options: &SolverOptions,
) -> Result<(), MpcError> {
    solver.problem_mut().set_start(&start);
    solver
        .set_settings(settings)
        .map_err(|e| MpcError::Solver(e.to_string()))?;
    solver
        .set_warm_start(WarmStart {
            x: start,
            y,
            z_lower: None,
            z_upper: None,
            mu: Some(options.warm_start_mu),
            bound_push: Some(options.warm_start_bound_push),
        })
        .map_err(|e| MpcError::Solver(e.to_string()))
}

/// The solver statuses whose solution the acceptance test of §1.9 may keep: solved,
/// acceptable, or stopped by the iteration or time limit (its best iterate).
pub(crate) fn usable_status(status: Status) -> bool {
    matches!(
        status,
        Status::Solved | Status::SolvedToAcceptableLevel | Status::MaxIterations | Status::MaxTime
    )
}

impl Planner for MpcPlanner {
    fn name(&self) -> &str {
        &self.name
    }

    /// Starts an episode: forgets the previous plan and the solver's history (its
    /// inertia-correction memory, [`Solver::forget_history`]; the solver itself and its
    /// symbolic analysis are kept, 1–2.6 ms per episode on the presets), and re-seeds the
    /// built-in predictor, so that a reset planner plans exactly as a new one (a custom
    /// predictor keeps its own state).
    fn reset(&mut self, _first: &Observation) {
        self.previous = None;
        if let Some(solver) = self.solver.as_mut() {
            solver.forget_history();
        }
        if let Some(s) = self.single_level.as_mut() {
            s.forget_history();
        }
        if !self.custom_predictor {
            self.predictor = Self::default_predictor(&self.config);
        }
        self.orca = OrcaRobot::default();
        self.report = StepReport::default();
    }

    fn plan(&mut self, obs: &Observation) -> Action {
        let t0 = Instant::now();
        self.report = StepReport::default();
        self.orca_action = None;
        if !Self::observation_ok(obs) {
            self.report.decision = Decision::Brake;
            self.previous = None;
            return Action { v: 0.0, omega: 0.0 };
        }
        let result = self.solve(obs, t0);
        if let Err(e) = &result {
            self.report.error = Some(e.clone());
        }
        let action = match result {
            Ok(Some(plan)) => {
                self.report.decision = Decision::Mpc;
                let a = Action {
                    v: plan.z[0],
                    omega: plan.z[1],
                };
                self.previous = Some(plan);
                a
            }
            _ => {
                // Fallback chain: ORCA-robot warm start, previous plan (≤ N times), brake.
                let a = match self.orca_action.take() {
                    Some(a) => a,
                    None => self.orca.plan(obs),
                };
                if a.v.is_finite() && a.omega.is_finite() {
                    self.report.decision = Decision::WarmStart;
                    self.previous = None;
                    a
                } else if let Some(plan) = self
                    .previous
                    .take()
                    .filter(|p| p.used < self.config.horizon)
                {
                    self.report.decision = Decision::PreviousPlan;
                    let l = self.solver.as_ref().map(|s| s.problem().layout());
                    let k = plan.used + 1;
                    let a = match l {
                        Some(l) if k < l.horizon => Action {
                            v: plan.z[l.control(k)],
                            omega: plan.z[l.control(k) + 1],
                        },
                        _ => self.brake(obs),
                    };
                    self.previous = Some(PreviousPlan { used: k, ..plan });
                    a
                } else {
                    self.report.decision = Decision::Brake;
                    self.brake(obs)
                }
            }
        };
        self.report.time = t0.elapsed().as_secs_f64();
        let v = action
            .v
            .clamp(self.config.v_bounds[0], self.config.v_bounds[1]);
        let w = action
            .omega
            .clamp(self.config.omega_bounds[0], self.config.omega_bounds[1]);
        if v.is_finite() && w.is_finite() {
            Action { v, omega: w }
        } else {
            Action { v: 0.0, omega: 0.0 }
        }
    }
}
