//! SICNav-JMID / iMID (goals from weighted prediction samples) and SICNav-np: registration,
//! a first step checked by the independent lower-level verification, a custom predictor,
//! typed prediction errors, closed-loop runs, and that a reset planner plans as a new one.

mod common;
use common::first_observation;

use sicnav_mpc::{planner, Decision, MpcConfig, MpcError, MpcPlanner, PLANNER_NAMES};
use sicnav_sim::{run_episode, Planner, ScenarioConfig};
use sicnav_weights::{ConstantVelocity, History, Predictor, Samples, WeightsError};

fn slow(mut config: MpcConfig) -> MpcConfig {
    // Generous budget: the test profile is slower than release.
    config.time_budget = std::time::Duration::from_millis(2000);
    config
}

#[test]
fn sample_planners_are_named() {
    for name in ["sicnav-jmid", "sicnav-imid", "sicnav-np", "sicnav-tro"] {
        assert!(PLANNER_NAMES.contains(&name));
        assert_eq!(planner(name).expect("planner").name(), name);
    }
}

/// The first step of SICNav-JMID and -iMID: accepted, and every human's velocity in the plan
/// is that human's own lower-level QP solution at the plan's states (whose goals come from the
/// re-weighted samples).
#[test]
fn first_steps_match_the_lower_level_solutions() {
    for config in [MpcConfig::sicnav_jmid(), MpcConfig::sicnav_imid()] {
        let mut config = slow(config);
        config.orca.verify = true;
        let mut accepted = 0;
        for index in 0..3 {
            let obs = first_observation(index);
            let mut p = MpcPlanner::new("sample", config.clone()).expect("config");
            p.reset(&obs);
            let a = p.plan(&obs);
            assert!(a.v.is_finite() && a.omega.is_finite());
            let r = p.last_report().clone();
            if r.decision != Decision::Mpc {
                continue;
            }
            // A solve stopped by the iteration limit is accepted on the §1.9 residuals alone
            // (complementarity ≤ 5e-2), which bound the lower-level error only loosely; the
            // converged ones must match the independent QPs to the solver's accuracy.
            let converged = matches!(
                r.status,
                sicnav_ipm::Status::Solved | sicnav_ipm::Status::SolvedToAcceptableLevel
            );
            if !converged {
                assert!(r.complementarity <= config.orca.acceptance_complementarity);
                continue;
            }
            accepted += 1;
            let check = r.verification.expect("verification");
            assert_eq!(check.failed, 0);
            assert!(check.max_velocity_error < 1e-3, "{index} {check:?} {r:?}");
            // 248 CVG variables + 3 updates × (15 + 1 + 6) (joint) + 12 near slacks.
            assert!(r.size[0] > 248, "{:?}", r.size);
        }
        assert!(
            accepted >= 2,
            "{accepted}/3 first steps converged and accepted"
        );
    }
}

/// A predictor that returns a fixed number of steps (deterministic constant velocity).
struct Steps(usize);

impl Predictor for Steps {
    fn predict(&mut self, history: &History) -> Result<Samples, WeightsError> {
        ConstantVelocity::new(self.0).predict(history)
    }
}

/// Deterministic constant velocity for all but the last human (a model that drops one).
struct DropsOne;

impl Predictor for DropsOne {
    fn predict(&mut self, history: &History) -> Result<Samples, WeightsError> {
        let n = history.n_humans().saturating_sub(1);
        let fewer = History::new(history.humans()[..n].to_vec(), history.dt(), history.time())?;
        ConstantVelocity::new(8).predict(&fewer)
    }
}

/// A user-supplied predictor drives the sample model; one with too short a horizon or the
/// wrong number of humans is reported as `MpcError::Prediction` in the step report and the
/// fallback is applied (never a panic).
#[test]
fn custom_predictors_are_used_and_checked() {
    let obs = first_observation(1);
    assert!(obs.humans.len() >= 2);
    let config = slow(MpcConfig::sicnav_jmid());
    // One deterministic sample: the KDE keeps it with weight 1.
    let mut good =
        MpcPlanner::with_predictor("jmid-cv", config.clone(), Box::new(Steps(8))).expect("ok");
    good.reset(&obs);
    good.plan(&obs);
    assert_eq!(good.last_report().decision, Decision::Mpc);
    assert!(good.last_report().error.is_none());
    let bad: [(&str, Box<dyn Predictor + Send>); 2] = [
        ("short", Box::new(Steps(2))),
        ("drops one", Box::new(DropsOne)),
    ];
    for (what, predictor) in bad {
        let mut p = MpcPlanner::with_predictor(what, config.clone(), predictor).expect("ok");
        p.reset(&obs);
        let a = p.plan(&obs);
        assert!(a.v.is_finite() && a.omega.is_finite());
        let r = p.last_report();
        assert_ne!(r.decision, Decision::Mpc, "{what}");
        assert!(
            matches!(r.error, Some(MpcError::Prediction(_))),
            "{what}: {:?}",
            r.error
        );
    }
    assert!(
        MpcPlanner::with_predictor("cvg", MpcConfig::sicnav_cvg(), Box::new(Steps(8))).is_err()
    );
}

#[test]
fn sample_planners_reach_the_goal_in_the_corridor() {
    let scenario = ScenarioConfig::reference();
    for (name, config) in [
        ("sicnav-jmid", MpcConfig::sicnav_jmid()),
        ("sicnav-np", MpcConfig::sicnav_np()),
    ] {
        let mut config = config;
        config.time_budget = std::time::Duration::from_millis(300);
        let mut successes = 0;
        for seed in 0..2u64 {
            let mut p = MpcPlanner::new(name, config.clone()).expect("config");
            let e = run_episode(&scenario, seed, &mut p as &mut dyn Planner).expect("run");
            successes += usize::from(e.metrics.success && e.metrics.collision_steps == 0);
        }
        assert_eq!(
            successes, 2,
            "{name}: {successes}/2 collision-free successes"
        );
    }
}

/// Episode 32 of the reference corridor ends 0.29 m beside the goal for every planner with
/// the RA-L weights (a turn costs more than the terminal error it removes); with the T-RO
/// code's cost SICNav reaches it, without touching anyone.
#[test]
fn sicnav_tro_reaches_the_goal_of_episode_32() {
    assert_tro_succeeds_without_contact(32);
}

/// SICNav-T-RO's episode `seed` of the reference corridor reaches the goal and touches no
/// one.
fn assert_tro_succeeds_without_contact(seed: u64) {
    let scenario = ScenarioConfig::reference();
    let mut p = MpcPlanner::new("sicnav-tro", slow(MpcConfig::sicnav_tro())).expect("config");
    let e = run_episode(&scenario, seed, &mut p as &mut dyn Planner).expect("run");
    assert!(
        e.metrics.success && e.metrics.collision_steps == 0,
        "episode {seed}: {:?}",
        e.metrics
    );
}

/// Episode 2 of the reference corridor: with the acados code's acceptance (violation ≤ 5e-2,
/// §1.9) SICNav-T-RO kept an iteration-limited solve of violation 2.8e-2 at t = 0.5 s that
/// planned a 10.6 cm separation violation, and touched a human (−2.2 cm) at the next step;
/// the T-RO code's 1e-3 (§1.12) falls back to the warm start there instead.
#[test]
fn sicnav_tro_passes_episode_2_without_contact() {
    assert_tro_succeeds_without_contact(2);
}

/// Episodes with one planner give the actions of new planners: `reset` forgets the
/// plan, the history, the solver state and re-seeds the built-in predictor. The budget is
/// generous so that no solve is cut by the clock.
#[test]
fn a_reset_planner_plans_as_a_new_one() {
    let scenario = ScenarioConfig::reference();
    let config = slow(MpcConfig::sicnav_jmid());
    let mut reused = MpcPlanner::new("jmid", config.clone()).expect("config");
    // A first episode, so that every compared one starts from a used planner.
    run_episode(&scenario, 3, &mut reused as &mut dyn Planner).expect("run");
    for seed in [4u64, 5] {
        let a = run_episode(&scenario, seed, &mut reused as &mut dyn Planner).expect("run");
        let mut fresh = MpcPlanner::new("jmid", config.clone()).expect("config");
        let b = run_episode(&scenario, seed, &mut fresh as &mut dyn Planner).expect("run");
        assert_eq!(a.metrics.steps, b.metrics.steps, "seed {seed}");
        assert_eq!(
            a.metrics.path_length_m, b.metrics.path_length_m,
            "seed {seed}"
        );
    }
}
