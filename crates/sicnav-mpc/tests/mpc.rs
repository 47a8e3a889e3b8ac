//! MPC-CVMM: exact derivatives of the transcription, and closed-loop behaviour on the
//! reference corridor.

mod common;
use common::first_observation;

use sicnav_ipm::{check_derivatives, Nlp, NlpCallbacks};
use sicnav_mpc::{ColdStart, Decision, MpcConfig, MpcData, MpcPlanner, MpcProblem};
use sicnav_sim::{run_episode, Planner, ScenarioConfig};

fn data(n: usize) -> MpcData {
    MpcData {
        initial: [0.1, -0.5, 1.0, 0.0, 0.3, 0.1, 0.0, 0.0],
        goal: [0.0, 1.0],
        humans: (0..n)
            .map(|k| vec![[0.2 + 0.1 * k as f64, 0.3], [-0.4, 0.8 - 0.05 * k as f64]])
            .collect(),
        human_states: vec![[0.2, 0.3, 0.0, 0.5], [-0.4, 0.8, 0.1, -0.6]],
        human_goals: vec![[0.2, 1.8], [-0.1, -1.0]],
        separation: vec![0.47, 0.47],
        walls: vec![
            ([-0.875, -3.0], [-0.875, 3.0]),
            ([0.875, -3.0], [0.875, 3.0]),
        ],
        samples: None,
    }
}

#[test]
fn derivatives_of_the_transcription_match_finite_differences() {
    for config in [MpcConfig::reference(), MpcConfig::paper()] {
        let p = MpcProblem::new(&config, data(config.horizon));
        let n = p.num_vars();
        let mut seed = 7u64;
        for trial in 0..20 {
            let z: Vec<f64> = (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1.2
                })
                .collect();
            let report = check_derivatives(&p, &z, 1e-6);
            assert!(report.passes(1e-5), "trial {trial}: {report:?}");
        }
    }
}

#[test]
fn reference_configuration_is_valid() {
    assert!(MpcConfig::reference().validate().is_ok());
    assert!(MpcConfig::paper().validate().is_ok());
    assert!(MpcConfig::sicnav_cvg().validate().is_ok());
    let bad = MpcConfig {
        horizon: 0,
        ..MpcConfig::reference()
    };
    assert!(MpcPlanner::new("x", bad).is_err());
    // Solver options: NaN or nonpositive tolerances and pushes outside (0, 0.5) are errors.
    for (tol, mu, push) in [
        (f64::NAN, 1e-2, 1e-2),
        (0.0, 1e-2, 1e-2),
        (1e-4, -1.0, 1e-2),
        (1e-4, 1e-2, 0.5),
        (1e-4, 1e-2, f64::NAN),
    ] {
        let mut c = MpcConfig::sicnav_cvg();
        c.solver.tolerance = tol;
        c.solver.warm_start_mu = mu;
        c.solver.warm_start_bound_push = push;
        assert!(c.validate().is_err(), "{tol} {mu} {push}");
    }
    let mut old = MpcConfig::sicnav_cvg();
    old.solver = sicnav_mpc::SolverOptions::before_2026_12_22();
    assert!(old.validate().is_ok());
}

#[test]
fn bounds_and_sizes() {
    let config = MpcConfig::reference();
    let p = MpcProblem::new(&config, data(config.horizon));
    let l = p.layout();
    assert_eq!(p.num_vars(), 4 * (2 + 8 + 2 + 2 + 2));
    assert_eq!(p.num_cons(), 4 * (8 + 2 + 2 + 2));
    let (mut lo, mut hi) = (vec![0.0; p.num_vars()], vec![0.0; p.num_vars()]);
    p.variable_bounds(&mut lo, &mut hi);
    assert_eq!((lo[l.control(0)], hi[l.control(0)]), (-0.95, 0.95));
    assert!((hi[l.control(0) + 1] - 60f64.to_radians()).abs() < 1e-12);
}

#[test]
fn mpc_cvmm_reaches_the_goal_in_the_corridor() {
    let scenario = ScenarioConfig::reference();
    let mut successes = 0;
    let mut steps = 0;
    let mut collisions = 0;
    for seed in 0..4u64 {
        let mut planner = MpcPlanner::mpc_cvmm();
        let episode = run_episode(&scenario, seed, &mut planner as &mut dyn Planner).unwrap();
        successes += usize::from(episode.metrics.success);
        steps += episode.metrics.steps;
        collisions += episode.metrics.collision_steps;
    }
    assert_eq!(collisions, 0, "collision steps in episodes 0..4");
    assert_eq!(
        successes, 4,
        "{successes}/4 episodes reached the goal in {steps} steps"
    );
}

/// Interior-point iteration counts of a planner's solves.
#[derive(Debug, Default, Clone, Copy)]
struct IterationCounts {
    /// Iterations of every solve.
    all: usize,
    /// Iterations of the warm-started (shifted-plan) solves.
    warm_started: usize,
    /// Solves that ended at the iteration limit.
    at_limit: usize,
    /// Solves of 40 iterations or more.
    long: usize,
    /// The most iterations of a solve.
    most: usize,
    /// Solves whose solution came from a branch-polish run.
    polished: usize,
}

impl IterationCounts {
    /// Counts the solve of `r`.
    fn add(&mut self, r: &sicnav_mpc::StepReport) {
        self.all += r.iterations;
        if r.shifted_start {
            self.warm_started += r.iterations;
        }
        self.at_limit += usize::from(r.status == sicnav_ipm::Status::MaxIterations);
        self.long += usize::from(r.iterations >= 40);
        self.most = self.most.max(r.iterations);
        self.polished += usize::from(r.polish_fixed > 0);
    }
}

/// A planner that counts its solves' iterations.
struct Counting<'a> {
    inner: &'a mut MpcPlanner,
    counts: IterationCounts,
}

impl Planner for Counting<'_> {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn reset(&mut self, first: &sicnav_sim::Observation) {
        self.inner.reset(first);
    }
    fn plan(&mut self, o: &sicnav_sim::Observation) -> sicnav_sim::Action {
        let a = self.inner.plan(o);
        self.counts.add(self.inner.last_report());
        a
    }
}

/// Corridor episodes `0..episodes` with planner `name` under `config` (its budget raised to
/// `budget_s` so that no solve is cut by time): successes and iteration counts.
fn corridor_counts(
    name: &str,
    mut config: MpcConfig,
    budget_s: u64,
    episodes: u64,
) -> (usize, IterationCounts) {
    config.time_budget = std::time::Duration::from_secs(budget_s);
    let scenario = ScenarioConfig::reference();
    let mut planner = MpcPlanner::new(name, config).unwrap();
    let mut counting = Counting {
        inner: &mut planner,
        counts: IterationCounts::default(),
    };
    let mut successes = 0;
    for seed in 0..episodes {
        let e = run_episode(&scenario, seed, &mut counting as &mut dyn Planner).unwrap();
        successes += usize::from(e.metrics.success);
    }
    (successes, counting.counts)
}

/// Lifting the lower level's primal rows into slack variables for the complementarity
/// penalty (`SolverOptions::lift_pair_rows`) leaves fewer SICNav-CVG solves at the iteration
/// limit and needs fewer iterations, with the same successes: corridor episodes 0..12 (3 → 1
/// solves at the limit; over 500 release episodes 242 → 59).
#[test]
fn lifted_pair_rows_leave_fewer_solves_at_the_limit() {
    let run = |lift: bool| {
        let mut config = MpcConfig::sicnav_cvg();
        config.solver.lift_pair_rows = lift;
        let (successes, counts) = corridor_counts("sicnav-cvg", config, 5, 12);
        assert_eq!(successes, 12, "lift_pair_rows = {lift}");
        counts
    };
    let (off, on) = (run(false), run(true));
    assert!(
        on.at_limit < off.at_limit && on.all < off.all,
        "lifted: {on:?}; not lifted: {off:?}"
    );
}

/// Starting a solve without a previous plan from the single-level MPC's plan
/// (`ColdStart::SingleLevel`) instead of the ORCA-robot rollout takes fewer iterations and
/// leaves fewer solves at the iteration limit: the first solves of corridor episodes 0..10 of
/// SICNav-CVG at `N = 8` (over 40 release episodes 20 → 5 at the limit, 38 → 21 iterations on
/// average). The single-level solve's own iterations are reported, and only the bilevel model
/// runs it.
#[test]
fn single_level_cold_start_saves_first_solve_iterations() {
    let first_solves = |cold: ColdStart| {
        let mut config = MpcConfig::sicnav_cvg();
        config.horizon = 8;
        config.solver.cold_start = cold;
        config.time_budget = std::time::Duration::from_secs(5);
        let mut planner = MpcPlanner::new("sicnav-cvg", config).unwrap();
        let mut counts = IterationCounts::default();
        let mut single_level = 0;
        for seed in 0..10 {
            let o = first_observation(seed);
            planner.reset(&o);
            planner.plan(&o);
            let r = planner.last_report();
            assert!(!r.shifted_start);
            counts.add(r);
            single_level += r.cold_start_iterations;
        }
        (counts, single_level)
    };
    let (orca, none) = first_solves(ColdStart::OrcaRollout);
    let (single, used) = first_solves(ColdStart::SingleLevel);
    assert_eq!(none, 0);
    assert!(used >= 10, "single-level iterations {used}");
    assert!(
        single.all < orca.all && single.at_limit < orca.at_limit,
        "single-level start: {single:?}; ORCA rollout: {orca:?}"
    );
    // MPC-CVMM is the single-level problem itself: no second solve.
    let o = first_observation(0);
    let mut cvmm = MpcPlanner::new("mpc-cvmm", MpcConfig::reference()).unwrap();
    cvmm.reset(&o);
    cvmm.plan(&o);
    assert_eq!(cvmm.last_report().cold_start_iterations, 0);
}

/// The branch polish (`SolverOptions::branch_polish_after`) shortens the long solves with
/// the same successes: SICNav-CVG at `N = 8`, corridor episodes 0..8 (3 → 0 solves of ≥ 40
/// iterations, the longest 50 → 39; over 100 release episodes 93 → 10 solves of ≥ 40, with
/// 38 → 30 lower levels off by more than 1e-3 m/s). Below `branch_polish_min_horizon` it is
/// off and the solves are the same.
#[test]
fn branch_polish_shortens_the_long_solves_at_n8() {
    let run = |after: usize, horizon: usize, min_horizon: usize, episodes: u64| {
        let mut config = MpcConfig::sicnav_cvg();
        config.horizon = horizon;
        config.solver.branch_polish_after = after;
        config.solver.branch_polish_min_horizon = min_horizon;
        let (successes, counts) = corridor_counts("sicnav-cvg", config, 5, episodes);
        assert_eq!(
            successes as u64, episodes,
            "polish after {after}, N = {horizon}"
        );
        counts
    };
    let (off, on) = (run(0, 8, 8, 8), run(20, 8, 8, 8));
    assert!(
        on.long < off.long && on.most < off.most,
        "with the polish: {on:?}; without: {off:?}"
    );
    assert!(on.polished > 0 && off.polished == 0, "{on:?} / {off:?}");
    let (off4, on4) = (run(0, 4, 8, 2), run(20, 4, 8, 2));
    assert_eq!((off4.all, off4.at_limit), (on4.all, on4.at_limit));
    assert_eq!(on4.polished, 0);
}

/// SICNav-CVG polishes at every horizon, the presets derived from it only from `N = 8`
/// (docs/mpc.md, nineteenth session).
#[test]
fn branch_polish_horizons_of_the_presets() {
    assert_eq!(MpcConfig::sicnav_cvg().solver.branch_polish_min_horizon, 4);
    for c in [
        MpcConfig::sicnav_np(),
        MpcConfig::sicnav_tro(),
        MpcConfig::sicnav_jmid(),
        MpcConfig::sicnav_imid(),
        MpcConfig::reference(),
    ] {
        assert_eq!(c.solver.branch_polish_min_horizon, 8);
        assert_eq!(c.solver.branch_polish_after, 20);
    }
}

/// Starting each warm-started solve with the previous plan's robot-row multipliers
/// (`SolverOptions::shift_duals`) takes fewer iterations than starting them at zero, with
/// the same outcome: MPC-CVMM, corridor episodes 0..4 (over 500 episodes of the release closed
/// loop 9.56 → 8.74 iterations per solve).
#[test]
fn shifted_duals_save_iterations() {
    let run = |shift: bool| {
        let mut config = MpcConfig::reference();
        config.solver.shift_duals = shift;
        let (successes, counts) = corridor_counts("mpc-cvmm", config, 2, 4);
        assert_eq!(successes, 4, "shift_duals = {shift}");
        counts.warm_started
    };
    let (off, on) = (run(false), run(true));
    assert!(
        on < off,
        "iterations of the warm-started solves: {on} with the shifted duals, {off} without"
    );
}

#[test]
fn first_step_is_planned_by_the_mpc() {
    let obs = first_observation(0);
    let mut planner = MpcPlanner::mpc_cvmm();
    planner.reset(&obs);
    let a = planner.plan(&obs);
    let r = planner.last_report().clone();
    eprintln!("{r:?} action {a:?}");
    assert_eq!(r.decision, Decision::Mpc, "{r:?}");
    assert!(a.v.abs() <= 0.95 && a.omega.abs() <= std::f64::consts::FRAC_PI_3 + 1e-9);
}

#[test]
fn bad_observation_gives_a_finite_action() {
    let mut planner = MpcPlanner::mpc_cvmm();
    let mut obs = first_observation(0);
    obs.robot.position.x = f64::NAN;
    let a = planner.plan(&obs);
    assert!(a.v.is_finite() && a.omega.is_finite());
    assert_eq!(planner.last_report().decision, Decision::Brake);
}
